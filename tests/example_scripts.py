"""Import the scripts of ``examples/`` as modules in the tests (the folder is not a package)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str, *, reuse: bool = False) -> ModuleType:
    """Execute ``examples/NAME.py`` as module ``NAME`` (registered in ``sys.modules`` so the
    sweep workers can unpickle what it defines); ``reuse`` returns an already loaded one."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    if reuse and name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
