"""Time the whole ``acausal.compile()`` of an RC ladder of N stages, broken down by stage.

Targets (issue 16): the whole compile (flatten -> ready-to-simulate problem) of N = 1,000
stages (about 12k flat equations) under 1 s, of N = 10,000 under 10 s, growth per tenfold N
at most 11x. The ladder is the one of :mod:`benchmarks.structural_scaling`.

Stages printed (seconds; one line on the wall clock, one in CPU time of the process):

- ``flatten`` (of which ``units``: the unit check run inside flattening),
- the structural passes (``events`` ... ``tearing``, as in ``compiled.causal.timings``),
- ``codegen``: the expressions of the problem (assignments substituted, outputs),
  without ``problem``: the :class:`~acausal.problem.DAEProblem` set-up (``__post_init__``:
  checks and the packed CasADi function),
- ``statistics`` (the translation-log figures computed by ``compile``),
- ``total``: wall and CPU time of the ``acausal.compile`` call.

Every size is compiled in one process, so the compiler's imports are paid before the
minimum is taken. The first compile in a fresh interpreter, imports of the compiler
included, is printed apart, at N = 3 and 1,000.

The stages are taken from ``causal.timings`` where the pipeline records them; the unit check,
the problem set-up and the statistics are timed by wrapping their functions for the run,
so that the same script measures an older checkout (``PYTHONPATH=/path/to/checkout``).
Each size is compiled ``--repeat`` times (default 4, 2 from N = 10,000), the stage clock
alternating between wall and CPU, and the minimum of each figure kept: the machine may be
shared, and the minimum is the least disturbed run. The growth ratio is
the total over that of the previous N (10 means linear for a tenfold N).

pymoca (Modelica -> CasADi) compiles the same ladder, written in Modelica with the same
components and connections, at N = 100 and 300 in the same run when it is
importable (it is not a dependency; ``pip install pymoca`` in the benchmark's environment);
or in another interpreter given by ``--pymoca-python PATH`` (a subprocess, timed inside it:
``python3 -m venv /tmp/pymoca-venv && /tmp/pymoca-venv/bin/pip install pymoca casadi``);
otherwise the comparison is skipped. Run:
``python benchmarks/compile_scaling.py [N ...] [--repeat R] [--no-pymoca]
[--pymoca-python PATH]``.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import sys
import time
import types
from collections.abc import Callable, Iterator
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from structural_scaling import ladder  # noqa: E402

import acausal as ac  # noqa: E402

STRUCTURAL = ("events", "alias", "graph", "linear_reduce", "matching", "index_reduction",
              "blt", "tearing", "state_sets")
TARGETS = {1000: 1.0, 10000: 10.0}


@contextlib.contextmanager
def _wrapped(owner: Any, attr: str, sink: dict[str, float], key: str,
             clock: Callable[[], float]) -> Iterator[None]:
    """Replace ``owner.attr`` by a wrapper adding its time on ``clock`` to ``sink[key]``
    (nothing when ``owner`` has no ``attr``: an older checkout)."""
    if not hasattr(owner, attr):
        yield
        return
    original = getattr(owner, attr)

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return original(*args, **kwargs)
        finally:
            sink[key] = sink.get(key, 0.0) + clock() - t0

    setattr(owner, attr, timed)
    try:
        yield
    finally:
        setattr(owner, attr, original)


@contextlib.contextmanager
def _clock(modules: list[Any], clock: Callable[[], float]) -> Iterator[None]:
    """Make the stage timers of ``modules`` (their ``_time.perf_counter``) read ``clock``."""
    saved = [m._time for m in modules]
    for m in modules:
        m._time = types.SimpleNamespace(perf_counter=clock)
    try:
        yield
    finally:
        for m, t in zip(modules, saved):
            m._time = t


def compile_once(n: int, clock: str = "wall") -> dict[str, float]:
    """Compile the ladder of ``n`` stages once; the seconds of each stage on ``clock``
    (``"wall"`` or ``"cpu"``) and the total on both."""
    import acausal.compiled as compiled_mod
    import acausal.compiler.frontend.flatten as flatten_mod
    import acausal.compiler.pipeline as pipeline_mod
    from acausal.problem import DAEProblem

    tick = time.perf_counter if clock == "wall" else time.process_time
    model = ladder(n)
    extra: dict[str, float] = {}
    gc.collect()
    with contextlib.ExitStack() as stack:
        stack.enter_context(_clock([pipeline_mod, compiled_mod], tick))
        stack.enter_context(_wrapped(flatten_mod, "check_units", extra, "units", tick))
        stack.enter_context(_wrapped(DAEProblem, "__post_init__", extra, "problem", tick))
        stack.enter_context(_wrapped(compiled_mod, "compute", extra, "statistics", tick))
        cpu0, wall0 = time.process_time(), time.perf_counter()
        compiled = ac.compile(model)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    assert compiled.problem.n_x == n, compiled.problem.n_x
    tm = dict(compiled.causal.timings)
    out = {"flatten": tm.get("flatten", 0.0), "units": extra.get("units", 0.0)}
    out["structural"] = sum(tm.get(k, 0.0) for k in STRUCTURAL)
    for k in STRUCTURAL:
        if k in tm:
            out[k] = tm[k]
    out["codegen"] = tm.get("codegen", 0.0) - extra.get("problem", 0.0)
    out["problem"] = extra.get("problem", 0.0)
    out["statistics"] = extra.get("statistics", 0.0)
    out = {f"{k}_{clock}": v for k, v in out.items()}
    out["total_wall"], out["total_cpu"] = wall, cpu
    out["equations"] = float(len(compiled.flat.equations))
    return out


def run(n: int, repeat: int) -> dict[str, float]:
    """The minimum of every figure of :func:`compile_once` over ``repeat`` compiles, which
    alternate the stage clock (wall, CPU, wall, ...); ``repeat=1`` (for N = 100,000: one
    compile takes minutes) gives the stages on the wall clock only."""
    best: dict[str, float] = {}
    for k in range(max(1, repeat)):
        r = compile_once(n, "wall" if k % 2 == 0 else "cpu")
        for key, v in r.items():
            best[key] = min(best.get(key, v), v)
    return best


#: pymoca's compile of the Modelica text of the ladder: parse + CasADi model, timed inside
#: the interpreter that runs it, the minimum over ``repeat`` compiles as for acausal. The
#: parse bypasses pymoca's on-disk cache of parsed texts, which would otherwise serve the
#: repeats and every later run of the same N. The model must have the ladder's N states
#: (the same system as acausal's). Run in this process, or by another interpreter
#: (``--pymoca-python``) with the text on stdin and N and the repeat count as arguments.
_PYMOCA_CODE = """
import sys, time
from pymoca import parser
from pymoca.backends.casadi import generator


def pymoca_compile(src, n, repeat):
    best = float("inf")
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        model = generator.generate(parser.parse(src, bypass_cache=True), "Ladder")
        best = min(best, time.perf_counter() - t0)
        if len(model.states) != n:
            raise RuntimeError(f"pymoca's ladder has {len(model.states)} states, not {n}")
    return best
"""


def pymoca_time(n: int, python: str | None = None, repeat: int = 1) -> float | None:
    """Wall seconds of pymoca's Modelica -> CasADi model of the same ladder (the minimum over
    ``repeat`` compiles), or None when
    pymoca is not available. With ``python`` (an interpreter with pymoca installed, e.g.
    ``/tmp/pymoca-venv/bin/python``) pymoca runs there in a subprocess, timed inside it, so
    that pymoca need not share acausal's environment; otherwise in this process when
    importable."""
    src = _modelica_ladder(n)
    if python:
        import subprocess
        script = (_PYMOCA_CODE + "\nprint(pymoca_compile(sys.stdin.read(), int(sys.argv[1]),"
                  " int(sys.argv[2])))\n")
        try:
            out = subprocess.run([python, "-c", script, str(n), str(repeat)], input=src, text=True,
                                 capture_output=True, check=True, timeout=3600)
        except (OSError, subprocess.SubprocessError) as exc:
            print(f"pymoca through {python} failed: {exc}", flush=True)
            return None
        return float(out.stdout.split()[-1])
    namespace: dict[str, Any] = {}
    try:
        exec(_PYMOCA_CODE, namespace)  # noqa: S102 - the benchmark's own text
    except ImportError:
        return None
    return namespace["pymoca_compile"](src, n, repeat)


def _modelica_ladder(n: int) -> str:
    """Modelica text of the same RC ladder as :func:`structural_scaling.ladder`: the same
    components (a pin connector, a partial one-port, resistor, capacitor, ground, constant
    voltage, with the equations of ``acausal.library.electrical``) and the same
    ``connect`` statements, one component declaration per stage (pymoca 0.12 does not
    expand ``connect`` in ``for`` loops over component arrays). Not exercised where pymoca
    is not installed."""
    lines = [
        "connector Pin Real v; flow Real i; end Pin;",
        "partial model OnePort Pin p, n; Real v; Real i;",
        "equation v = p.v - n.v; 0 = p.i + n.i; i = p.i; end OnePort;",
        "model Resistor extends OnePort; parameter Real R = 1; equation v = R * i;"
        " end Resistor;",
        "model Capacitor extends OnePort(v(start = 0, fixed = true)); parameter Real C = 1;"
        " equation C * der(v) = i; end Capacitor;",
        "model Ground Pin p; equation p.v = 0; end Ground;",
        "model ConstantVoltage extends OnePort; parameter Real V = 1; equation v = V;"
        " end ConstantVoltage;",
        "model Ladder", "  ConstantVoltage src; Ground g;"]
    lines += [f"  Resistor r{k}; Capacitor c{k};" for k in range(n)]
    lines += ["equation", "  connect(src.n, g.p);", "  connect(src.p, r0.p);"]
    for k in range(n):
        lines.append(f"  connect(r{k}.n, c{k}.p); connect(c{k}.n, g.p);")
        if k + 1 < n:
            lines.append(f"  connect(r{k}.n, r{k + 1}.p);")
    lines.append("end Ladder;")
    return "\n".join(lines)


#: What a fresh interpreter runs to time a first compile: the language and the ladder are
#: imported before the clock starts, the compiler (imported on first use) after.
_FIRST_COMPILE = """
import sys, time
sys.path.insert(0, sys.argv[2])
from structural_scaling import ladder
import acausal as ac
model = ladder(int(sys.argv[1]))
t0 = time.perf_counter()
ac.compile(model)
print(time.perf_counter() - t0)
"""


def first_compile(n: int) -> float:
    """Wall seconds of the first ``acausal.compile`` of the ladder in a fresh interpreter:
    what a script waits for, the compiler's own imports included (``import acausal`` loads
    the language only; its time is not counted here)."""
    import subprocess

    out = subprocess.run([sys.executable, "-c", _FIRST_COMPILE, str(n),
                          os.path.dirname(os.path.abspath(__file__))],
                         capture_output=True, text=True, check=True, timeout=3600)
    return float(out.stdout.split()[-1])


def _fmt(row: dict[str, float], clock: str, keys: list[str]) -> str:
    return "  ".join(f"{k}={row[f'{k}_{clock}']:.3f}" for k in keys if f"{k}_{clock}" in row)


def main(argv: list[str] | None = None) -> None:
    """Command line: sizes, repeats, pymoca switch; prints one line per N and the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sizes", type=int, nargs="*", default=[100, 1000, 10000],
                    help="ladder stages N (default: 100 1000 10000)")
    ap.add_argument("--repeat", type=int, default=4,
                    help="compiles per N, alternating the stage clock (at most 2 for "
                         "N >= 10000; 1: stages on the wall clock only); minimum kept")
    ap.add_argument("--no-pymoca", action="store_true", help="skip the pymoca comparison")
    ap.add_argument("--pymoca-python", metavar="PATH", default=None,
                    help="interpreter with pymoca installed (pymoca is then run there, in a "
                         "subprocess; default: this interpreter, if pymoca imports)")
    args = ap.parse_args(argv)
    print(f"acausal from {os.path.dirname(ac.__file__)}", flush=True)
    previous, prev_n = None, 1
    results: dict[int, dict[str, float]] = {}
    for n in args.sizes:
        r = run(n, args.repeat if n < 10000 else min(args.repeat, 2))
        results[n] = r
        print(f"N={n:6d} eqs={int(r['equations']):7d}  total wall {r['total_wall']:.3f} s, "
              f"CPU {r['total_cpu']:.3f} s", flush=True)
        for clock in ("wall", "cpu"):
            print(f"   {clock:4s} " + _fmt(r, clock, ["flatten", "units", "structural",
                                                     "codegen", "problem", "statistics"]))
        print("   cpu  passes: " + _fmt(r, "cpu", list(STRUCTURAL)), flush=True)
        growth = (f"wall {r['total_wall'] / previous[0]:.1f}x, CPU "
                  f"{r['total_cpu'] / previous[1]:.1f}x for {n // prev_n}x N (target <= 11x "
                  "per 10x)" if previous else "-")
        target = TARGETS.get(n)
        verdict = (f"; target < {target:g} s wall: "
                   f"{'met' if r['total_wall'] < target else 'NOT met'}" if target else "")
        print(f"   growth {growth}{verdict}", flush=True)
        previous, prev_n = (r["total_wall"], r["total_cpu"]), n
    for n in (3, 1000):
        print(f"first compile in a fresh interpreter, N={n}: {first_compile(n):.3f} s wall "
              "(the compiler's imports included)", flush=True)
    if not args.no_pymoca:
        for n in (100, 300):
            repeat = args.repeat if n in results else 2
            t = pymoca_time(n, args.pymoca_python, repeat)
            if t is None:
                print("pymoca not available: comparison skipped", flush=True)
                break
            ours = (results[n] if n in results else run(n, repeat))["total_wall"]
            print(f"pymoca N={n}: {t:.3f} s vs acausal {ours:.3f} s: {t / ours:.1f}x "
                  f"(target >= 20x at N = 300)", flush=True)


if __name__ == "__main__":
    main()
