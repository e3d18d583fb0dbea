"""``import acausal`` loads the language only (issue 16): the compiler's graph libraries, SciPy,
the solvers and every optional extra are imported when first used.

Structural checks in a fresh interpreter (what ``sys.modules`` holds after the import), not
timings: the time is printed by ``python -X importtime -c "import acausal"``, and what it
cannot go below is CasADi's own import (the language's symbols are CasADi's)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

HEAVY = ("scipy", "scipy.optimize", "scipy.sparse", "scipy.integrate", "networkx", "sympy",
         "matplotlib", "pandas", "dask", "distributed", "control", "pint", "sksundae")
"""Modules that ``import acausal`` must not load (the extras, SciPy and the compiler's)."""


def _loaded_after(code: str, names: tuple[str, ...]) -> dict[str, bool]:
    """Which of `names` are in ``sys.modules`` after running `code` in a fresh interpreter."""
    probe = code + f"\nimport json, sys\nprint(json.dumps({{n: n in sys.modules for n in {names!r}}}))"
    with tempfile.TemporaryDirectory() as cache:  # a new machine: no parsed units cached
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                             cwd=ROOT, timeout=120, env=dict(os.environ, ACAUSAL_CACHE_DIR=cache))
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.splitlines()[-1])


def test_import_acausal_loads_no_solver_scipy_or_extra():
    loaded = _loaded_after("import acausal", HEAVY + ("acausal.compiler", "acausal.solvers",
                                                     "acausal.compiled", "casadi"))
    assert loaded.pop("casadi"), "the language's symbols are CasADi's: the probe is broken"
    assert [name for name, yes in loaded.items() if yes] == []


def test_writing_a_model_loads_no_compiler():
    # declaring and instantiating components is the language alone
    code = """
import acausal as ac
from acausal.connectors import Pin
class R(ac.Model):
    R = ac.Parameter(1.0)
    p = Pin(); n = Pin()
    def equations(self):
        yield self.p.v - self.n.v == self.R * self.p.i
        yield self.p.i + self.n.i == 0
R(R=2.0)
"""
    loaded = _loaded_after(code, ("acausal.compiler", "acausal.solvers", "networkx", "scipy"))
    assert [name for name, yes in loaded.items() if yes] == []


def test_compiling_a_model_loads_no_networkx():
    # networkx serves inspection (Structure.to_networkx, blt.dependency_graph) only: a first
    # compile does not pay its import
    code = """
import acausal as ac
from acausal.library.demos import RC
ac.compile(RC)
"""
    loaded = _loaded_after(code, ("networkx", "acausal.compiled"))
    assert loaded == {"networkx": False, "acausal.compiled": True}


def test_lazy_names_resolve_to_the_defining_modules():
    import acausal
    from acausal.compiled import CompiledModel, compile
    from acausal.compiler.frontend.flat import FlatSystem
    from acausal.compiler.frontend.flatten import flatten
    from acausal.compiler.structure.causal import CompileOptions

    assert acausal.compile is compile and acausal.CompiledModel is CompiledModel
    assert acausal.CompileOptions is CompileOptions
    assert acausal.flatten is flatten and acausal.FlatSystem is FlatSystem
    assert set(acausal.__all__) <= set(dir(acausal))
    for name in acausal.__all__:
        assert getattr(acausal, name) is not None, name


def test_lazy_solver_names_resolve_and_unknown_names_raise():
    import pytest

    import acausal
    import acausal.solvers as solvers
    from acausal.solvers.simulation import SOLVERS, simulate
    from acausal.solvers.sweeps import sweep

    assert solvers.simulate is simulate and solvers.SOLVERS is SOLVERS
    assert solvers.sweep is sweep
    for name in solvers.__all__:
        assert getattr(solvers, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        acausal.nonexistent  # noqa: B018
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        solvers.nonexistent  # noqa: B018


def test_one_submodule_of_the_solvers_does_not_load_the_rest():
    loaded = _loaded_after("import acausal.solvers.c_build",
                           ("acausal.solvers.simulation", "acausal.solvers.sweeps",
                            "scipy.optimize", "acausal.compiler"))
    assert [name for name, yes in loaded.items() if yes] == []


def test_top_level_simulate_takes_a_compiled_model():
    import numpy as np

    import acausal as ac
    from acausal.library.demos import RC

    m = ac.compile(RC)
    res = ac.simulate(m, 2.0, rtol=1e-8, atol=1e-10)
    # closed form: v(t) = V (1 - exp(-t / RC)) with V = 2 V, R = 10 ohm, C = 0.1 F
    t = res.time
    np.testing.assert_allclose(res["c.v"], 2.0 * (1.0 - np.exp(-t / 1.0)), atol=1e-6)
