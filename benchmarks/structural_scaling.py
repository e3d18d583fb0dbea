"""Compile an RC ladder of N stages and print the CPU time of every compiler pass.

Target (issue 3): N = 1,000 (about 10^4 flat equations) in under 2 s for all structural passes
together, N = 10,000 in under 25 s, on one core. "Passes" are everything after flattening:
alias elimination, graph, structural check, index reduction, BLT, tearing and the statistics
(code generation is not structural and not counted). Times are CPU seconds
(``time.process_time``), so that a loaded machine does not distort them.

Two ratios make the figures comparable across machines: ``growth``, the passes' time over that
of the previous N (10 means linear for a tenfold N), and ``vs nx``, the passes' time over
networkx's Hopcroft-Karp maximum matching of the same bipartite equation/variable graph,
measured in the same run (a baseline that itself scales near-linearly). Run:
``python benchmarks/structural_scaling.py [N ...]``.
"""

from __future__ import annotations

import argparse
import time
import types

import acausal as ac
from acausal.library.electrical import Capacitor, ConstantVoltage, Ground, Resistor

# The compiler and networkx are imported where used, so that importing ``ladder`` loads the
# language and the library only (compile_scaling times a first compile in a fresh process).


def ladder(n: int) -> type:
    """RC ladder: source - R - (C to ground) - R - (C to ground) ... n stages."""

    class Ladder(ac.Model):
        src = ConstantVoltage(V=1.0)
        g = Ground()
        rs = Resistor[n]
        cs = Capacitor[n]

        def equations(self):
            connect = ac.connect
            connect(self.src.n, self.g.p)
            connect(self.src.p, self.rs[0].p)
            for i in range(n):
                connect(self.rs[i].n, self.cs[i].p)
                connect(self.cs[i].n, self.g.p)
                if i + 1 < n:
                    connect(self.rs[i].n, self.rs[i + 1].p)
            return []

    return Ladder


def run(n: int) -> dict[str, float]:
    """Flatten and analyse the ladder of ``n`` stages; print and return CPU time per pass."""
    from acausal.compiler import pipeline
    from acausal.compiler.backend.statistics import compute
    from acausal.compiler.pipeline import analyse_structure

    model = ladder(n)
    # the pipeline times its passes with perf_counter (wall clock); measure CPU time instead
    pipeline._time = types.SimpleNamespace(perf_counter=time.process_time)
    try:
        cpu0 = time.process_time()
        flat = ac.flatten(model)
        cpu_flat = time.process_time() - cpu0
        cs = analyse_structure(flat)
        cpu1 = time.process_time()
        stats = compute(cs)
        cpu_stats = time.process_time() - cpu1
        cpu_all = time.process_time() - cpu0
    finally:
        pipeline._time = time
    assert stats.states == n
    timings = {"flatten": cpu_flat, **cs.timings, "statistics": cpu_stats,
               "passes": cpu_all - cpu_flat, "networkx_matching": _nx_matching(cs)}
    print(f"N={n:6d}  flat equations={len(flat.equations):7d}  states={stats.states:6d}  "
          + "  ".join(f"{k}={v:.3f}" for k, v in timings.items() if k != "passes")
          + f"  | CPU s: flatten {cpu_flat:.3f}, passes {cpu_all - cpu_flat:.3f}", flush=True)
    return timings


def _nx_matching(cs) -> float:
    """CPU time of networkx's Hopcroft-Karp on the compiled system's bipartite graph."""
    import networkx as nx

    s = cs.graph.structure
    G = nx.Graph()
    G.add_nodes_from((("e", e) for e in range(s.n_eqs)), bipartite=0)
    G.add_nodes_from((("v", v) for v in range(s.n_vars)), bipartite=1)
    G.add_edges_from((("e", e), ("v", v)) for e, row in enumerate(s.incidence) for v in row)
    t0 = time.process_time()
    nx.bipartite.hopcroft_karp_matching(G, top_nodes=[("e", e) for e in range(s.n_eqs)])
    return time.process_time() - t0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sizes", type=int, nargs="*", default=[100, 1000, 10000],
                    help="ladder stages N (default: 100 1000 10000)")
    sizes = ap.parse_args().sizes
    previous, prev_n = None, 1
    for n in sizes:
        t = run(n)
        growth = f"{t['passes'] / previous:.1f}x for {n // prev_n}x N" if previous else "-"
        print(f"         passes: growth {growth}, vs nx matching "
              f"{t['passes'] / t['networkx_matching']:.1f}x; target "
              f"{'< 2 s' if n == 1000 else '< 25 s' if n == 10000 else '-'}", flush=True)
        previous, prev_n = t["passes"], n
