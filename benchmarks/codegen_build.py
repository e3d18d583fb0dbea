"""First build of the generated C code (``codegen=True``) and what it buys, on the two-valve
oscillation case.

Compiles ``examples/oscillation_test_case.py`` (10 cells per pipe), then in a fresh cache
directory simulates with ``codegen=True``: the C build of each function (from
:data:`acausal.solvers.c_build.BUILD_LOG`), then the simulation of ``--stop`` seconds with the
C code and with CasADi's SX functions, interleaved so that the load of the machine affects both
alike, and a second process's start (the libraries loaded from the cache).

Run: ``.venv/bin/python benchmarks/codegen_build.py [--stop 60] [--repeat 2]``. Target (issue
16): the first build under 20 s. The compiler flags are those of
:mod:`acausal.solvers.c_build` (``$ACAUSAL_CFLAGS``, ``$ACAUSAL_CFLAGS_DERIVATIVES``); set
``ACAUSAL_CFLAGS_DERIVATIVES=-O1`` to measure the all-``-O1`` build against them.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).absolute().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "examples"))

SECOND = """
import sys, time
sys.path.insert(0, {root!r})
from acausal.compiled import CompiledModel
from acausal.solvers import c_build
m = CompiledModel.load({pkl!r})
t0 = time.perf_counter()
m.simulate(0.01, rtol=1e-5, atol=1e-6, output_interval=0.01, chunk_wall_time=None,
           codegen=True)
print(f"{{time.perf_counter() - t0:.2f}}", c_build.summary())
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    cache = tempfile.mkdtemp(prefix="acausal_codegen_bench_")
    os.environ["ACAUSAL_CACHE_DIR"] = cache

    from oscillation_test_case import OscillationTestCase

    import acausal
    from acausal.solvers import c_build

    t0 = time.perf_counter()
    m = acausal.compile(OscillationTestCase, {"n_cells": 10})
    print(f"compile: {time.perf_counter() - t0:.1f} s; flags: function "
          f"{os.environ.get('ACAUSAL_CFLAGS', c_build.FUNCTION_FLAGS)}, long derivatives "
          f"{os.environ.get('ACAUSAL_CFLAGS_DERIVATIVES', c_build.DERIVATIVE_FLAGS)}")
    opts = dict(rtol=1e-5, atol=1e-6, output_interval=0.01, chunk_wall_time=None)
    t0 = time.perf_counter()
    m.simulate(0.01, codegen=True, **opts)
    first = time.perf_counter() - t0
    for r in c_build.BUILD_LOG:
        print(f"  {r.name}: " + ("cached" if r.cached else f"built in {r.seconds:.1f} s "
              f"(compiler CPU {r.compiler_cpu_seconds:.1f} s)"))
    print(f"first codegen call (builds included): {first:.1f} s; {c_build.summary()}")
    m.simulate(0.01, **opts)  # SX functions built outside the timing too

    times: dict[bool, list[float]] = {True: [], False: []}
    cpu: dict[bool, list[float]] = {True: [], False: []}
    finals: dict[bool, float] = {}
    for _ in range(args.repeat):
        for codegen in (True, False):
            t0, c0 = time.perf_counter(), time.process_time()
            res = m.simulate(args.stop, codegen=codegen, **opts)
            times[codegen].append(time.perf_counter() - t0)
            cpu[codegen].append(time.process_time() - c0)
            finals[codegen] = float(res["valve1.port_b.p"][-1])
    for codegen, label in ((True, "C code"), (False, "SX functions")):
        ts = times[codegen]
        print(f"simulate {args.stop:g} s with {label}: wall median {statistics.median(ts):.2f}"
              f" s, best {min(ts):.2f} s; CPU best {min(cpu[codegen]):.2f} s (valve1 outlet "
              f"at the end {finals[codegen]:.1f} Pa, {res.stats.get('steps')} steps)")
    print(f"ratio SX / C code (best wall): {min(times[False]) / min(times[True]):.2f}, "
          f"(best CPU): {min(cpu[False]) / min(cpu[True]):.2f}")

    with tempfile.TemporaryDirectory() as tmp:
        pkl = str(Path(tmp) / "model.pkl")
        m.save(pkl)
        out = subprocess.run([sys.executable, "-c", SECOND.format(root=str(ROOT), pkl=pkl)],
                             capture_output=True, text=True, env=os.environ)
        print(f"another process, the libraries from the cache: {out.stdout.strip()} "
              f"{out.stderr[-500:]}")
    shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
