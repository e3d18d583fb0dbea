"""``Component._class_source`` (the "file.py:line" every message about a class shows) is
found from one parse per file, on first use; checked against ``inspect.getsourcelines``."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import subprocess
import sys

import acausal as ac
from acausal.lang.components import Component


def _classes() -> list[type]:
    out = []
    for pkg in ("acausal.library", "acausal.components", "acausal.connectors"):
        mod = importlib.import_module(pkg)
        names = [pkg] + [m.name for m in pkgutil.walk_packages(getattr(mod, "__path__", []),
                                                                  pkg + ".")]
        for name in names:
            m = importlib.import_module(name)
            out += [c for c in vars(m).values() if inspect.isclass(c)
                    and issubclass(c, Component) and c.__module__ == m.__name__]
    return out


def test_class_source_agrees_with_inspect_for_the_whole_library() -> None:
    classes = _classes()
    assert len(classes) > 150
    for cls in classes:
        path, _, line = cls._class_source.rpartition(":")
        assert path == inspect.getsourcefile(cls)
        assert int(line) == inspect.getsourcelines(cls)[1], cls


def test_classes_in_functions_and_same_names_in_one_scope() -> None:
    class Local(ac.Model):
        pass

    assert Local._class_source.endswith(f":{inspect.getsourcelines(Local)[1]}")
    made = []
    for _ in range(2):
        class Twice(ac.Model):
            pass

        made.append(Twice)
    assert all(c._class_source.endswith(f":{inspect.getsourcelines(c)[1]}") for c in made)
    Dynamic = type("Dynamic", (ac.Model,), {})
    assert Dynamic._class_source == ""  # no class statement anywhere


def test_importing_the_library_does_not_read_class_sources() -> None:
    """A structural check (no timing): after importing the library no class has looked up
    its source yet; that happens on first use only."""
    code = ("import acausal.library.electrical as e, acausal.components.srpv;"
            "print(sum('_class_source_value' in vars(c) for c in vars(e).values()"
            " if isinstance(c, type)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "0"
