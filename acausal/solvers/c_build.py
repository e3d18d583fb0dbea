"""C builds of the solvers' CasADi functions (``codegen=True``), compiled once, cached on disk.

Not the compiler's code generation (:mod:`acausal.compiler.backend.codegen` turns a causal
system into a :class:`~acausal.problem.DAEProblem`): this module takes the CasADi functions
that :mod:`acausal.solvers.problem_functions` builds from a problem and makes native code
of them, so that the integrators evaluate the model faster.

``compile_function(f)`` generates C for `f` together with its Jacobian and first-order
forward and reverse derivatives (the ``jac_``, ``fwd1_`` and ``adj1_`` functions that
``casadi.external`` looks up), compiles it with the machine's C compiler into a shared
library and loads it with :func:`casadi.external`. The library is named by a hash of the
serialized function, the CasADi version and the compiler flags, so the same model compiles
once per machine, also across processes (sweep workers) and sessions.

The cache directory is ``$ACAUSAL_CACHE_DIR`` or ``~/.cache/acausal``. The compiler is
``$CC`` or ``gcc``; its flags come from ``$ACAUSAL_CFLAGS`` (default ``-O1``: on generated
model code it compiles about three times faster than ``-O2`` and runs about as fast).
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from acausal.errors import SolverError
from acausal.solvers.counters import BUILD_COUNTS

__all__ = ["cache_dir", "compile_function"]


def cache_dir() -> Path:
    """Directory of compiled libraries (``$ACAUSAL_CACHE_DIR`` or ``~/.cache/acausal``)."""
    root = os.environ.get("ACAUSAL_CACHE_DIR")
    path = Path(root).expanduser() if root else Path.home() / ".cache" / "acausal"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _compiler() -> tuple[str, list[str]]:
    cc = os.environ.get("CC", "gcc")
    flags = shlex.split(os.environ.get("ACAUSAL_CFLAGS", "-O1"))
    return cc, flags


def compile_function(f: ca.Function) -> ca.Function:
    """Return `f` as a compiled external function (C code generation plus disk cache).

    Parameters
    ----------
    f : casadi.Function
        An SX or MX function without non-generatable parts (no rootfinder or integrator
        calls inside).

    Returns
    -------
    casadi.Function
        An external function with the same name and signature, and derivatives (Jacobian,
        one forward and one reverse direction) taken from the compiled library.

    Raises
    ------
    SolverError
        No C compiler, or the compilation failed (the compiler's output is in the message).
    """
    cc, flags = _compiler()
    name = f.name()
    key = hashlib.sha256("\n".join(
        [f.serialize(), ca.__version__, cc, *flags]).encode()).hexdigest()[:24]
    directory = cache_dir()
    lib = directory / f"{name}_{key}.so"
    if not lib.exists():
        if shutil.which(cc) is None:
            raise SolverError(f"codegen=True needs a C compiler; {cc!r} was not found "
                              "(set $CC, or use codegen=False)")
        BUILD_COUNTS["compile"] += 1
        with tempfile.TemporaryDirectory(dir=directory, prefix="build_") as tmp:
            source = f"{name}.c"
            gen = ca.CodeGenerator(source, {"with_header": False})
            gen.add(f)
            gen.add(f.jacobian())
            gen.add(f.forward(1))
            gen.add(f.reverse(1))
            gen.generate(tmp + os.sep)
            tmp_lib = Path(tmp) / f"{name}.so"
            cmd = [cc, *flags, "-shared", "-fPIC", str(Path(tmp) / source), "-o", str(tmp_lib),
                   "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                raise SolverError(f"compiling the generated code of {name!r} failed:\n"
                                  f"{' '.join(cmd)}\n{proc.stderr[-4000:]}")
            # Atomic rename: concurrent workers compiling the same function never see a
            # half-written library.
            os.replace(tmp_lib, lib)
    return ca.external(name, str(lib))
