"""The command line keeps compiled models in the cache directory (issue 16): a second
``acausal simulate`` of an unchanged model loads it instead of compiling, and a change of the
model's file, of a project module it imports, or of the parameters compiles again.

The runs are separate processes (``python -m acausal.cli``), as a user's are, each with the
cache directory in ``tmp_path``; which path a run took is the ``--verbose`` line on stderr,
and the printed value is checked against the closed form ``x(t) = exp(-k t)``.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from acausal import cli

ROOT = Path(__file__).resolve().parents[1]

MODEL = '''
from acausal import Model, Parameter, Variable, der
from rates import RATE


class Decay(Model):
    """der(x) = -k x from x = 1: x(t) = exp(-k t)."""

    k = Parameter(RATE * SCALE)
    x = Variable(start=1.0, fixed=True)

    def equations(self):
        yield der(self.x) == -self.k * self.x
'''


@pytest.fixture(autouse=True)
def _fresh_modules(monkeypatch):
    # the in-process tests import this test's model and its helper module afresh
    for name in ("decay_model", "rates"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    yield
    for name in ("decay_model", "rates"):
        sys.modules.pop(name, None)


def _write(tmp_path: Path, rate: float, scale: float = 1.0) -> None:
    (tmp_path / "rates.py").write_text(f"RATE = {rate!r}\n")
    (tmp_path / "decay_model.py").write_text(f"SCALE = {scale!r}\n" + MODEL)


def _process(tmp_path: Path, *extra: str) -> subprocess.CompletedProcess:
    """One ``acausal simulate decay_model.py:Decay --stop-time 1 -v`` process."""
    env = dict(os.environ, ACAUSAL_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-m", "acausal.cli", "simulate",
                          "decay_model.py:Decay", "--stop-time", "1", "-v", *extra],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return out


def _run(tmp_path: Path, *extra: str) -> tuple[str, float]:
    """The verbose line on the model and the printed x(1) of one run."""
    out = _process(tmp_path, *extra)
    line = next(x for x in out.stderr.splitlines() if x.startswith("model: "))
    value = float(out.stdout.split("x(t=1) = ")[1].split()[0])
    return line, value


def _entries(tmp_path: Path) -> list[str]:
    return sorted(p.name for p in (tmp_path / "cache" / "models").iterdir())


def test_second_run_loads_from_the_cache_and_changes_invalidate(tmp_path):
    _write(tmp_path, rate=1.0)
    how, x1 = _run(tmp_path)
    assert how.startswith("model: compiled") and "cached as" in how
    assert x1 == pytest.approx(math.exp(-1.0), rel=1e-5)  # printed with 6 digits
    how, x1_again = _run(tmp_path)
    assert how.startswith("model: loaded from the cache"), how
    assert x1_again == x1

    # a change of the model's own file compiles again, and the new value is used
    _write(tmp_path, rate=1.0, scale=2.0)
    how, x2 = _run(tmp_path)
    assert how.startswith("model: compiled"), how
    assert x2 == pytest.approx(math.exp(-2.0), rel=1e-5)

    # a change of a project module the model imports (not the model's file) as well
    _write(tmp_path, rate=1.5, scale=2.0)
    how, x3 = _run(tmp_path)
    assert how.startswith("model: compiled"), how
    assert x3 == pytest.approx(math.exp(-3.0), rel=1e-5)
    how, _ = _run(tmp_path)
    assert how.startswith("model: loaded from the cache"), how
    # one entry per model, class and overrides: the edits replaced it, and its model file
    names = _entries(tmp_path)
    assert len([n for n in names if n.endswith(".json")]) == 1
    assert len([n for n in names if n.endswith(".pkl")]) == 1

    # other parameter overrides are another key; the same ones again hit it
    how, x4 = _run(tmp_path, "--param", "k=0.5")
    assert how.startswith("model: compiled"), how
    assert x4 == pytest.approx(math.exp(-0.5), rel=1e-5)
    how, x4_again = _run(tmp_path, "--param", "k=0.5")
    assert how.startswith("model: loaded from the cache") and x4_again == x4

    # --no-cache compiles and stores nothing
    before = _entries(tmp_path)
    how, _ = _run(tmp_path, "--no-cache")
    assert how.startswith("model: compiled") and "cache off" in how
    assert _entries(tmp_path) == before


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
def test_codegen_runs_say_whether_the_c_code_was_built_or_cached(tmp_path):
    _write(tmp_path, rate=1.0)
    lines = []
    for _ in range(2):
        out = _process(tmp_path, "--codegen")
        assert float(out.stdout.split("x(t=1) = ")[1].split()[0]) == pytest.approx(
            math.exp(-1.0), rel=1e-5)
        lines.append(out.stdout.splitlines()[-1])
    assert re.fullmatch(r"C code: built in [0-9.]+ s", lines[0]), lines[0]
    assert lines[1] == "C code: cached"


def test_unreadable_entry_is_compiled_again(tmp_path, monkeypatch, capsys):
    # in this process: the entry's model file is garbage, so the run compiles and rewrites it
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.syspath_prepend(str(tmp_path))
    _write(tmp_path, rate=1.0)
    spec = f"{tmp_path / 'decay_model.py'}:Decay"
    assert cli.main(["simulate", spec, "--stop-time", "1", "-v"]) == 0
    assert "model: compiled" in capsys.readouterr().err
    for pkl in (tmp_path / "cache" / "models").glob("*.pkl"):
        pkl.write_bytes(b"not a pickle")
    assert cli.main(["simulate", spec, "--stop-time", "1", "-v"]) == 0
    cap = capsys.readouterr()
    assert "model: compiled" in cap.err
    assert float(cap.out.split("x(t=1) = ")[1].split()[0]) == pytest.approx(math.exp(-1.0),
                                                                            rel=1e-5)
    assert cli.main(["simulate", spec, "--stop-time", "1", "-v"]) == 0
    assert "model: loaded from the cache" in capsys.readouterr().err


def test_stats_of_the_whole_model_come_from_the_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.syspath_prepend(str(tmp_path))
    _write(tmp_path, rate=1.0)
    spec = f"{tmp_path / 'decay_model.py'}:Decay"
    outputs = []
    for expected in ("model: compiled", "model: loaded from the cache"):
        assert cli.main(["stats", spec, "--report", "-v"]) == 0
        cap = capsys.readouterr()
        assert expected in cap.err
        outputs.append(cap.out)
    assert outputs[0] == outputs[1]  # the same statistics and report, loaded or compiled
    assert "Continuous time states: 1  (x)" in outputs[0]


def test_key_covers_overrides_and_the_model_class(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    _write(tmp_path, rate=1.0)
    model = cli.load_model(f"{tmp_path / 'decay_model.py'}:Decay")
    key = cli.model_key("decay_model.py:Decay", model, {})
    assert key == cli.model_key("decay_model.py:Decay", model, {})
    assert key != cli.model_key("decay_model.py:Decay", model, {"k": 2.0})
    assert key != cli.model_key("decay_model.py:Decay", model, {}, options="tearing off")

    class Decay(model):  # the same file, another class of the same name
        pass

    assert key != cli.model_key("decay_model.py:Decay", Decay, {})
    # the project files found are the model's module and what it imports, not the venv's
    files = cli.project_files()
    assert str((tmp_path / "decay_model.py").resolve()) in files
    assert str((tmp_path / "rates.py").resolve()) in files
    assert not any(f.startswith(sys.prefix + os.sep) for f in files)


def test_catalogue_default_is_the_catalogues_own():
    # the CLI writes the catalogue's default path out instead of importing the library
    from acausal.catalogue import DEFAULT_PATH

    parser = cli.build_parser()
    args = parser.parse_args(["catalogue"])
    assert Path(args.out) == DEFAULT_PATH
