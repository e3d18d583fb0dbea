"""The per-machine cache directory (``$ACAUSAL_CACHE_DIR`` or ``~/.cache/acausal``).

It holds what is expensive to redo and depends only on the machine and the package versions:
C builds of model functions and of the native segment library
(:mod:`acausal.solvers.c_build`, :mod:`acausal.solvers.simulation.native`), and the parsed
unit strings (:mod:`acausal.units`), so that pint is imported only for a
unit string this machine has not seen.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_dir"]


def cache_dir() -> Path:
    """The cache directory (``$ACAUSAL_CACHE_DIR`` or ``~/.cache/acausal``), created if
    missing."""
    root = os.environ.get("ACAUSAL_CACHE_DIR")
    path = Path(root).expanduser() if root else Path.home() / ".cache" / "acausal"
    path.mkdir(parents=True, exist_ok=True)
    return path
