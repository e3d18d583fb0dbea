"""Small demo: an index-3 Cartesian pendulum and an RLC circuit, compiled and simulated.

Prints the causalization statistics and writes CSV files and plots into ``--out``.
Run: ``python examples/pendulum_demo.py --out out/demo``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import acausal as ac
from acausal.library.demos import RLC, Pendulum

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from _plotting import pyplot  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out/demo")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pyplot()  # the Agg backend for res.plot
    for cls, stop, names in ((Pendulum, 10.0, ["x", "y"]), (RLC, 20.0, ["c.v", "l.i"])):
        model = ac.compile(cls)
        print(model.statistics)
        res = model.simulate(stop, solver="idas", rtol=1e-8, atol=1e-10)
        res.to_pandas().to_csv(out / f"{cls.__name__}.csv")
        axes = np.atleast_1d(res.plot(names))  # one axis per unit
        axes[0].figure.savefig(out / f"{cls.__name__}.png", dpi=110)
        if cls is Pendulum:
            drift = np.max(np.abs(res["x"] ** 2 + res["y"] ** 2 - 1.0))
            print(f"constraint drift over {stop} s: {drift:.2e}")
        print(f"wrote {out / (cls.__name__ + '.csv')} and .png\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
