"""The C builds of ``codegen=True`` (issue 16): four translation units compiled in parallel
(the function and its forward derivative with one set of flags, a long Jacobian and reverse
derivative with another), cached by content hash across processes, and
reported ("C code: cached" / "C code: built in 12 s").

The compiled function and its Jacobian, forward and reverse derivatives are compared with
CasADi's own evaluation of the SX function (its virtual machine, not the generated C), and
with closed-form derivatives of ``f(x, y) = (sin(x) y, x^2 + exp(y))``.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from acausal.errors import SolverError
from acausal.solvers import c_build
from acausal.solvers.counters import BUILD_COUNTS

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
ROOT = Path(__file__).resolve().parents[1]


def _function(name: str = "acausal_test_f") -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function(name, [x, y], [ca.vertcat(ca.sin(x) * y, x**2 + ca.exp(y))],
                       ["x", "y"], ["out"])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path))
    for var in ("ACAUSAL_CFLAGS", "ACAUSAL_CFLAGS_DERIVATIVES", "CC"):
        monkeypatch.delenv(var, raising=False)
    return tmp_path


def test_compiled_function_and_derivatives_match_the_closed_form(cache, monkeypatch):
    commands: list[list[str]] = []
    run = c_build._run

    def spy(cmd, name):
        commands.append(cmd)
        return run(cmd, name)

    monkeypatch.setattr(c_build, "_run", spy)
    monkeypatch.setattr(c_build, "SMALL_UNIT", 0)  # every unit counts as long here
    f = _function()
    g = c_build.compile_function(f)
    x, y = 0.7, -0.3
    np.testing.assert_allclose(g(x, y).full().ravel(), [math.sin(x) * y, x * x + math.exp(y)],
                               rtol=1e-14)
    jac = ca.Function("j", [xs := ca.MX.sym("x"), ys := ca.MX.sym("y")],
                      [ca.jacobian(g(xs, ys), ca.vertcat(xs, ys))])
    np.testing.assert_allclose(jac(x, y).full(),
                               [[math.cos(x) * y, math.sin(x)], [2 * x, math.exp(y)]],
                               rtol=1e-14)
    # forward and reverse derivatives of the library against CasADi's SX evaluation
    fwd_c, fwd_sx = g.forward(1), f.forward(1)
    adj_c, adj_sx = g.reverse(1), f.reverse(1)
    out = f(x, y)
    fwd_args, adj_args = [x, y, out, 0.3, -1.1], [x, y, out, ca.DM([0.4, 2.0])]
    for a, b in ((fwd_c.call(fwd_args), fwd_sx.call(fwd_args)),
                 (adj_c.call(adj_args), adj_sx.call(adj_args))):
        assert len(a) == len(b) > 0
        for u, v in zip(a, b):
            np.testing.assert_allclose(u.full(), v.full(), rtol=1e-14)
    # four units compiled (the function and its forward derivative -O1, a long Jacobian and
    # reverse derivative -O0), then one link
    compiles = [c for c in commands if "-c" in c]
    assert len(compiles) == 4 and len(commands) == 5
    flags = {Path(c[c.index("-c") + 1]).name: c[1] for c in compiles}
    assert flags == {"acausal_test_f.c": "-O1", "acausal_test_f_fwd.c": "-O1",
                     "acausal_test_f_jac.c": "-O0", "acausal_test_f_adj.c": "-O0"}
    assert "-shared" in commands[-1] and len(list(cache.glob("acausal_test_f_*.so"))) == 1


def test_short_derivatives_take_the_functions_flags(cache, monkeypatch):
    commands: list[list[str]] = []
    run = c_build._run
    monkeypatch.setattr(c_build, "_run", lambda cmd, name: (commands.append(cmd),
                                                            run(cmd, name))[1])
    monkeypatch.setenv("ACAUSAL_CFLAGS", "-O2")
    c_build.compile_function(_function("acausal_test_short"))
    assert sorted(c[1] for c in commands if "-c" in c) == ["-O2"] * 4


def test_cached_in_this_and_another_process_and_reported(cache):
    f = _function("acausal_test_cached")
    n0, log0 = BUILD_COUNTS["compile"], len(c_build.BUILD_LOG)
    c_build.compile_function(f)
    c_build.compile_function(_function("acausal_test_cached"))  # same content, new object
    assert BUILD_COUNTS["compile"] == n0 + 1
    built, cached = c_build.BUILD_LOG[log0:]
    assert not built.cached and built.seconds > 0 and cached.cached and cached.seconds == 0
    assert cached.library == built.library
    assert c_build.summary([cached]) == "C code: cached"
    code = f"""
import sys
sys.path.insert(0, {str(ROOT)!r})
import casadi as ca
from acausal.solvers import c_build
f = ca.Function.deserialize({f.serialize()!r})
g = c_build.compile_function(f)
print(c_build.BUILD_LOG[-1].cached, float(g(0.7, -0.3)[1]))
print(c_build.summary())
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ), timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    first, second = out.stdout.splitlines()
    assert first.split()[0] == "True"
    assert float(first.split()[1]) == pytest.approx(0.49 + math.exp(-0.3), rel=1e-14)
    assert second == "C code: cached"


def test_summary_wording():
    lib = Path("x.so")
    built = c_build.BuildRecord("a", False, 12.4, lib)
    quick = c_build.BuildRecord("b", False, 1.234, lib)
    hit = c_build.BuildRecord("c", True, 0.0, lib)
    assert c_build.summary([]) == "C code: none"
    assert c_build.summary([hit, hit]) == "C code: cached"
    assert c_build.summary([built]) == "C code: built in 12 s"
    assert c_build.summary([quick]) == "C code: built in 1.23 s"
    assert c_build.summary([built, hit]) == "C code: built in 12 s (1 of 2 libraries cached)"


def test_compiler_errors_name_the_function(cache, monkeypatch):
    monkeypatch.setenv("ACAUSAL_CFLAGS", "-fno-such-option-acausal")
    with pytest.raises(SolverError, match="(?s)'acausal_test_bad'.*no-such-option"):
        c_build.compile_function(_function("acausal_test_bad"))
    assert not list(cache.glob("acausal_test_bad_*.so"))
    monkeypatch.setenv("CC", "no-such-compiler-acausal")
    with pytest.raises(SolverError, match="(?s)needs a C compiler.*no-such-compiler-acausal"):
        c_build.compile_function(_function("acausal_test_bad"))


def test_the_result_says_whether_the_c_code_was_built_cached_or_loaded(tmp_path, monkeypatch):
    """``stats["c_code"]`` of a ``codegen=True`` run: built on the first run in an empty
    cache, loaded on a second run of the same problem, cached (on disk) for a new compile
    of the same model."""
    import acausal as ac
    from acausal.library.demos import RC

    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path))
    m = ac.compile(RC)
    first = m.simulate(1.0, codegen=True, n_points=3)
    assert first.stats["c_code"].startswith("C code: built in ")
    assert m.simulate(1.0, codegen=True, n_points=3).stats["c_code"] == \
        "C code: loaded in this process"
    again = ac.compile(RC).simulate(1.0, codegen=True, n_points=3)
    assert again.stats["c_code"] == "C code: cached"
    assert again["c.v"][-1] == first["c.v"][-1]
    assert "c_code" not in m.simulate(1.0, n_points=3).stats
