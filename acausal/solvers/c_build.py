"""C builds of the solvers' CasADi functions (``codegen=True``), compiled once, cached on disk.

Not the compiler's code generation (:mod:`acausal.compiler.backend.codegen` turns a causal
system into a :class:`~acausal.problem.DAEProblem`): this module takes the CasADi functions
that :mod:`acausal.solvers.problem_functions` builds from a problem and makes native code
of them, so that the integrators evaluate the model faster.

``compile_function(f)`` generates C for `f` together with its Jacobian and first-order
forward and reverse derivatives (the ``jac_``, ``fwd1_`` and ``adj1_`` functions that
``casadi.external`` looks up), compiles it with the machine's C compiler into a shared
library and loads it with :func:`casadi.external`. The library is named by a hash of the
serialized function, the CasADi version, the compiler and its flags, so the same model
compiles once per machine, also across processes (sweep workers) and sessions.

How it is compiled was chosen by measurement (the two-valve oscillation case, 10 cells per
pipe, GCC 12; ``benchmarks/codegen_build.py``, figures in the README): GCC's ``-O1`` costs
10-15 s of CPU per MB of CasADi's generated code (most of it register allocation over one
long straight-line function), ``-O0`` 2-3 s, and ``-O0`` code runs about three times slower.
What IDAS evaluates is the function and its forward derivative: CasADi builds the DAE's
Jacobian from forward sweeps (with a colouring of the columns), not from the full Jacobian
``jac_``, which also holds the derivatives with respect to every parameter (the oracle's is
2.9 MB of C, against 0.3 MB for the function and 0.7 MB for its forward derivative). Compiling
the forward derivative with ``-O0`` as well cost the 60-s simulation 9.5 s of CPU instead of
4.6 s (SX functions: 8.2 s); compiling the Jacobian and the reverse derivative with ``-O1``
costs the build 64 s of compiler CPU instead of 27-35 s for the same simulation speed.
So each of the four is its own translation unit, compiled in parallel and linked into one
library: the function and its forward derivative with ``-O1``, the Jacobian and the reverse
derivative with ``-O0`` when they are longer than :data:`SMALL_UNIT` (a small model's
compile at ``-O1`` in a second).
``$ACAUSAL_CFLAGS`` replaces the flags of the function, its forward derivative and the short
units, ``$ACAUSAL_CFLAGS_DERIVATIVES`` those of a long Jacobian and reverse derivative;
``$CC`` is the compiler (``gcc``).

The cache directory is ``$ACAUSAL_CACHE_DIR`` or ``~/.cache/acausal``. Every call is recorded
in :data:`BUILD_LOG` and logged (logger ``acausal.codegen``): whether the library was
cached or built and how long the build took; :func:`summary` says it in one line
("C code: cached", "C code: built in 12 s").
"""

from __future__ import annotations

import hashlib
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from acausal.cache import cache_dir
from acausal.errors import SolverError
from acausal.solvers.counters import BUILD_COUNTS

__all__ = ["BUILD_LOG", "BuildRecord", "cache_dir", "compile_function", "compiler_flags",
           "summary", "unit_flags"]

LOG = logging.getLogger("acausal.codegen")

FUNCTION_FLAGS = "-O1"
"""Default flags of the function and its forward derivative, the two that integrators
evaluate (``$ACAUSAL_CFLAGS`` replaces them)."""
DERIVATIVE_FLAGS = "-O0"
"""Default flags of the Jacobian and the reverse derivative when their C code is longer than
:data:`SMALL_UNIT` (``$ACAUSAL_CFLAGS_DERIVATIVES`` replaces them)."""
SMALL_UNIT = 256_000
"""Bytes of C up to which the Jacobian and the reverse derivative are compiled with the
function's flags (about 3 s of ``-O1`` at most)."""


@dataclass(frozen=True)
class BuildRecord:
    """One :func:`compile_function` call: the function's name, whether its library came from
    the cache, the wall time of the build (generating and compiling; 0 when cached), the
    library, and the CPU time of the compiler's processes (what the build costs whatever
    the load of the machine; 0 when cached)."""

    name: str
    cached: bool
    seconds: float
    library: Path
    compiler_cpu_seconds: float = 0.0


BUILD_LOG: list[BuildRecord] = []
"""Every :func:`compile_function` call of this process, in order (:func:`summary` reads
it)."""


def summary(records: list[BuildRecord] | None = None) -> str:
    """One line on the C code of `records` (default: every build of this process):
    ``"C code: cached"``, ``"C code: built in 12 s"``, or for a mix ``"C code: built in 12 s
    (1 of 3 libraries cached)"``; ``"C code: none"`` when nothing was compiled."""
    records = BUILD_LOG if records is None else records
    if not records:
        return "C code: none"
    built = [r for r in records if not r.cached]
    if not built:
        return "C code: cached"
    seconds = sum(r.seconds for r in built)
    text = f"C code: built in {seconds:.3g} s" if seconds < 10 else \
        f"C code: built in {seconds:.0f} s"
    if len(built) < len(records):
        text += f" ({len(records) - len(built)} of {len(records)} libraries cached)"
    return text


def compiler_flags(prefix: str = "ACAUSAL") -> tuple[str, list[str], list[str]]:
    """The compiler (``$CC``, default ``gcc``), the flags of the units an integrator
    evaluates (``$<prefix>_CFLAGS``, default :data:`FUNCTION_FLAGS`) and those of a long
    unit it does not (``$<prefix>_CFLAGS_DERIVATIVES``, default :data:`DERIVATIVE_FLAGS`).

    One choice for every C build of acausal: ``codegen=True`` reads ``$ACAUSAL_CFLAGS...``,
    the FMU export (:mod:`acausal.fmi.export`) ``$ACAUSAL_FMU_CFLAGS...``."""
    cc = os.environ.get("CC", "gcc")
    flags = shlex.split(os.environ.get(f"{prefix}_CFLAGS", FUNCTION_FLAGS))
    deriv = shlex.split(os.environ.get(f"{prefix}_CFLAGS_DERIVATIVES", DERIVATIVE_FLAGS))
    return cc, flags, deriv


def unit_flags(nbytes: int, evaluated: bool, flags: list[str], deriv: list[str]) -> list[str]:
    """The flags of one translation unit of `nbytes` bytes of C: `flags` for a unit the
    integrator evaluates at every step or a short one (up to :data:`SMALL_UNIT`, which
    compiles at ``-O1`` in a few seconds at most), `deriv` for a long one it does not (the
    measurement in the module's docstring: ``-O1`` there costs compile time, not run
    time)."""
    return flags if evaluated or nbytes <= SMALL_UNIT else deriv


def _compiler() -> tuple[str, list[str], list[str]]:
    """The compiler, the flags of the function and its forward derivative, and those of a
    long Jacobian and reverse derivative (:func:`compiler_flags` of ``$ACAUSAL_...``)."""
    return compiler_flags("ACAUSAL")


def _children_cpu() -> float:
    """User and system CPU seconds of this process's finished child processes."""
    try:
        import resource
    except ImportError:  # not on Windows
        return 0.0
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(cmd: list[str], name: str) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SolverError(f"compiling the generated code of {name!r} failed:\n"
                          f"{' '.join(cmd)}\n{proc.stderr[-4000:]}")


def _build(f: ca.Function, lib: Path, cc: str, flags: list[str], deriv: list[str]) -> None:
    """Generate the four translation units of `f`, compile them in parallel and link them
    into `lib` (renamed into place atomically)."""
    name = f.name()
    # Each unit has its own file stem: CasADi prefixes the units' exported helper symbols
    # (``<stem>_casadi_version``, ...) with it, and one stem for all would clash at link time.
    parts = [("", f, True), ("_jac", f.jacobian(), False), ("_fwd", f.forward(1), True),
             ("_adj", f.reverse(1), False)]
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix="build_") as tmp:
        units = []
        for suffix, g, evaluated in parts:
            source = f"{name}{suffix}.c"
            gen = ca.CodeGenerator(source, {"with_header": False})
            gen.add(g)
            gen.generate(tmp + os.sep)
            path = Path(tmp) / source
            units.append((path, unit_flags(path.stat().st_size, evaluated, flags, deriv)))
        objects = [src.with_suffix(".o") for src, _ in units]
        cmds = [[cc, *opts, "-fPIC", "-c", str(src), "-o", str(obj)]
                for (src, opts), obj in zip(units, objects)]
        workers = max(1, min(len(cmds), os.cpu_count() or 1))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for future in [pool.submit(_run, cmd, name) for cmd in cmds]:
                future.result()
        tmp_lib = Path(tmp) / f"{name}.so"
        _run([cc, "-shared", *map(str, objects), "-o", str(tmp_lib), "-lm"], name)
        # Atomic rename: concurrent workers compiling the same function never see a
        # half-written library.
        os.replace(tmp_lib, lib)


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
    # imported here so that loading the solvers does not load the compiler
    from acausal.compiler.symbolic.external import external_calls

    if external_calls(f):
        raise SolverError(f"codegen=True: {f.name()!r} calls {external_calls(f)}, functions "
                          f"evaluated in Python (an imported FMU), whose C code cannot be "
                          f"generated; simulate this model with codegen=False")
    cc, flags, deriv = _compiler()
    name = f.name()
    key = hashlib.sha256("\n".join(
        [f.serialize(), ca.__version__, cc, *flags, "--derivatives", *deriv,
         f"--small-unit={SMALL_UNIT}"]
    ).encode()).hexdigest()[:24]
    lib = cache_dir() / f"{name}_{key}.so"
    if lib.exists():
        record = BuildRecord(name, True, 0.0, lib)
        LOG.info("C code of %s: cached (%s)", name, lib)
    else:
        if shutil.which(cc) is None:
            raise SolverError(f"codegen=True needs a C compiler; {cc!r} was not found "
                              "(set $CC, or use codegen=False)")
        BUILD_COUNTS["compile"] += 1
        t0, cpu0 = time.perf_counter(), _children_cpu()
        _build(f, lib, cc, flags, deriv)
        record = BuildRecord(name, False, time.perf_counter() - t0, lib,
                             _children_cpu() - cpu0)
        LOG.info("C code of %s: built in %.1f s (%s)", name, record.seconds, lib)
    BUILD_LOG.append(record)
    return ca.external(name, str(lib))
