"""Random linear networks against independent references (issue 6, randomized checks).

Hypothesis draws connected networks of linear electrical components (resistors,
capacitors, inductors, sine voltage sources, constant current sources, ground) and of 1-D
translational components (masses, springs, dampers, rigid rods, fixed flanges, constant
forces). Each is compiled with acausal and, independently, written down here as a linear
descriptor system ``E x' = A x + sum_k B_k w^(k)(t)`` by modified nodal analysis in numpy.

The reference is reduced to an ODE by the shuffle algorithm (row-compress ``E``,
differentiate the algebraic rows, repeat; the rows found on the way are the constraints
that a consistent initial value must satisfy) and integrated with ``solve_ivp``. Checked:

* every regular network compiles and simulates, its initial values satisfy all the
  reference's (hidden) constraints, and its response matches the reference's to 1e-6
  (relative to the signal's size; acausal at rtol 1e-10, the reference at 1e-11);
* the number of states equals the number of independent energy storages, computed twice
  independently: by rank arguments on the network graph (capacitors minus capacitor/source
  loops, inductors minus inductor/current-source cut sets) and as the dimension of the
  reference's consistent manifold;
* the compiler's causal plan of these real models is valid (an extension of
  ``test_structure_random``, which checks the passes on random bipartite graphs but not the
  plan the pipeline assembles): every step uses only states, earlier steps and itself, torn
  blocks evaluate their inner equations in order, every unknown is computed exactly once,
  and the index-1 system after Pantelides has a perfect matching (networkx Hopcroft-Karp).

Bugs found are strict xfails with minimal reproductions. Networks whose loops and cut
sets only a numerical, not a structural, analysis can see (:func:`structurally_deceptive`,
:func:`hidden_force_balance`) are found by the compiler's exact linear reduction
(``compiler/linear_reduce.py``); they are part of the random draws, and
``test_structurally_deceptive_circuits_match_nodal_analysis`` draws only such circuits.
``ACAUSAL_HYPOTHESIS_EXAMPLES=600`` runs many more (deterministic) examples.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import casadi as ca
import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import acausal as ac
from acausal import Model, connect
from acausal.library.electrical import (
    Capacitor,
    ConstantCurrent,
    Ground,
    Inductor,
    Resistor,
    SineVoltage,
)
from acausal.library.translational import ConstantForce, Damper, Fixed, Mass, RigidRod, Spring

SETTINGS = settings(max_examples=int(os.environ.get("ACAUSAL_HYPOTHESIS_EXAMPLES", "12")),
                    deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
STOP = 2.0
N_POINTS = 41
TIMES = np.linspace(0.0, STOP, N_POINTS)

# ---------------------------------------------------------------------------------------
# the reference: linear descriptor systems


@dataclass
class Descriptor:
    """``E x' = A x + sum_k B[k] w^(k)(t)``; ``w(t, k)`` is the k-th derivative of the
    input vector."""

    E: np.ndarray
    A: np.ndarray
    B: list[np.ndarray]
    w: object

    @property
    def n(self) -> int:
        return self.E.shape[0]

    def regular(self, rng: np.random.Generator) -> bool:
        """det(sE - A) is not identically zero (checked at two random complex s)."""
        n = self.n
        for _ in range(2):
            s = complex(*rng.normal(size=2))
            M = s * self.E - self.A
            if np.linalg.matrix_rank(M, tol=1e-9 * max(1.0, np.abs(M).max())) < n:
                return False
        return True


@dataclass
class Reduced:
    """The ODE ``x' = Einv (A x + sum_k B[k] w^(k))`` and the constraints
    ``C x + sum_k D[k] w^(k) = 0`` collected by the shuffle algorithm."""

    Einv: np.ndarray
    A: np.ndarray
    B: list[np.ndarray]
    C: np.ndarray
    D: list[np.ndarray]
    w: object

    def forcing(self, t: float, B: list[np.ndarray]) -> np.ndarray:
        out = np.zeros(B[0].shape[0]) if B else np.zeros(0)
        for k, Bk in enumerate(B):
            if Bk.size:
                out = out + Bk @ self.w(t, k)
        return out

    @property
    def n_dynamic(self) -> int:
        """Dimension of the consistent manifold (the number of states)."""
        n = self.A.shape[0]
        if self.C.shape[0] == 0:
            return n
        return n - np.linalg.matrix_rank(self.C, tol=1e-9)


def shuffle(sys_: Descriptor) -> Reduced:
    E, A, B = sys_.E.copy(), sys_.A.copy(), [b.copy() for b in sys_.B]
    n = sys_.n
    m_in = B[0].shape[1]
    C_rows: list[np.ndarray] = []
    D_rows: list[list[np.ndarray]] = []
    for _ in range(n + 1):
        U, S, _ = np.linalg.svd(E)
        r = int(np.sum(S > 1e-10 * max(1.0, S[0] if S.size else 1.0)))
        if r == n:
            K = max(len(D) for D in D_rows) if D_rows else 1
            D = [np.vstack([d[k] if k < len(d) else np.zeros((d[0].shape[0], m_in))
                            for d in D_rows]) if D_rows else np.zeros((0, m_in))
                 for k in range(K)]
            C = np.vstack(C_rows) if C_rows else np.zeros((0, n))
            return Reduced(np.linalg.inv(E), A, B, C, D, sys_.w)
        Ut = U.T
        TE, TA = Ut @ E, Ut @ A
        TB = [Ut @ b for b in B]
        A2 = TA[r:]
        B2 = [b[r:] for b in TB]
        assert np.abs(A2).max() > 1e-12, "singular pencil in the reference"
        C_rows.append(A2)
        D_rows.append(B2)
        # 0 = A2 x + sum B2_k w^(k)  ->  A2 x' = -sum B2_k w^(k+1)
        E = np.vstack([TE[:r], A2])
        A = np.vstack([TA[:r], np.zeros_like(A2)])
        K = len(B)
        B = [np.vstack([TB[k][:r] if k < K else np.zeros((r, m_in)),
                        -B2[k - 1] if k >= 1 else np.zeros((n - r, m_in))])
             for k in range(K + 1)]
    raise AssertionError("shuffle algorithm did not terminate (singular pencil)")


def consistent_initial_value(red: Reduced, pins: dict[int, float]) -> np.ndarray:
    """The x(0) with the given entries that satisfies every constraint; asserts that it is
    unique and that the pinned values (from acausal) are consistent."""
    n = red.A.shape[0]
    rows, rhs = [], []
    if red.C.shape[0]:
        rows.append(red.C)
        rhs.append(-red.forcing(0.0, red.D))
    P = np.zeros((len(pins), n))
    for r, (i, _) in enumerate(pins.items()):
        P[r, i] = 1.0
    rows.append(P)
    rhs.append(np.array(list(pins.values())))
    M, b = np.vstack(rows), np.concatenate(rhs)
    x0, *_ = np.linalg.lstsq(M, b, rcond=None)
    assert np.linalg.matrix_rank(M, tol=1e-9) == n, "initial value not unique"
    scale = 1.0 + np.abs(b).max()
    assert np.abs(M @ x0 - b).max() < 1e-7 * scale, (
        "acausal's initial values violate the network's constraints: "
        f"residual {np.abs(M @ x0 - b).max():.3g}")
    return x0


def integrate(red: Reduced, x0: np.ndarray) -> np.ndarray:
    def rhs(t, x):
        return red.Einv @ (red.A @ x + red.forcing(t, red.B))

    sol = solve_ivp(rhs, (0.0, STOP), x0, method="DOP853", t_eval=TIMES, rtol=1e-11,
                    atol=1e-12)
    assert sol.success, sol.message
    return sol.y.T


def assert_close(got: np.ndarray, want: np.ndarray, what: str) -> None:
    tol = 1e-6 * (1.0 + np.abs(want).max())
    err = np.abs(got - want).max()
    assert err < tol, f"{what}: deviation {err:.3g} from the reference (tolerance {tol:.3g})"


def rank(M: np.ndarray) -> int:
    return int(np.linalg.matrix_rank(M)) if M.size else 0


# ---------------------------------------------------------------------------------------
# electrical networks


@dataclass
class Branch:
    kind: str  # R C L V I
    a: int
    b: int
    value: float
    freq: float = 0.0


@dataclass
class Circuit:
    n_nodes: int  # node 0 is ground
    branches: list[Branch] = field(default_factory=list)

    def name(self, k: int) -> str:
        return f"{self.branches[k].kind.lower()}{k}"


@st.composite
def circuits(draw, kinds="RCLVI", weights=(4, 3, 3, 1, 1), min_dynamic=1, max_nodes=5,
             max_extra=4):
    n = draw(st.integers(2, max_nodes))
    pool = [k for k, w in zip(kinds, weights) for _ in range(w)]
    pairs = [(k, draw(st.integers(0, k - 1))) for k in range(1, n)]  # spanning tree
    pairs += [tuple(draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2,
                                  unique=True))) for _ in range(draw(st.integers(0, max_extra)))]
    branches = []
    for a, b in pairs:
        if draw(st.booleans()):
            a, b = b, a
        kind = draw(st.sampled_from(pool))
        value = draw(st.floats(0.5, 2.0))
        if kind == "I":
            value = draw(st.floats(-1.0, 1.0))
        freq = draw(st.floats(0.2, 1.0)) if kind == "V" else 0.0
        branches.append(Branch(kind, a, b, value, freq))
    c = Circuit(n, branches)
    assume(sum(b.kind in "CL" for b in branches) >= min_dynamic)
    return c


def circuit_model(c: Circuit) -> type:
    attrs: dict = {"gnd": Ground()}
    for k, b in enumerate(c.branches):
        make = {"R": lambda b: Resistor(R=b.value), "C": lambda b: Capacitor(C=b.value),
                "L": lambda b: Inductor(L=b.value),
                "V": lambda b: SineVoltage(V=b.value, f=b.freq),
                "I": lambda b: ConstantCurrent(I=b.value)}[b.kind]
        attrs[c.name(k)] = make(b)

    def equations(self):
        pins: dict[int, list] = {0: [self.gnd.p]}
        for k, b in enumerate(c.branches):
            comp = getattr(self, c.name(k))
            pins.setdefault(b.a, []).append(comp.p)
            pins.setdefault(b.b, []).append(comp.n)
        for node in pins.values():
            for other in node[1:]:
                connect(node[0], other)

    attrs["equations"] = equations
    return type("RandomCircuit", (Model,), attrs)


def circuit_descriptor(c: Circuit) -> tuple[Descriptor, dict]:
    """Modified nodal analysis. x = [e_1..e_{n-1}, inductor currents, source currents]."""
    n_e = c.n_nodes - 1
    Ls = [k for k, b in enumerate(c.branches) if b.kind == "L"]
    Vs = [k for k, b in enumerate(c.branches) if b.kind == "V"]
    Is = [k for k, b in enumerate(c.branches) if b.kind == "I"]
    idx_L = {k: n_e + j for j, k in enumerate(Ls)}
    idx_V = {k: n_e + len(Ls) + j for j, k in enumerate(Vs)}
    n = n_e + len(Ls) + len(Vs)
    m_in = len(Vs) + len(Is)
    E, A, B0 = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, max(m_in, 1)))

    def e(node):  # column of a node voltage, None for ground
        return node - 1 if node > 0 else None

    def add(M, row, node, value):
        if node > 0 and row is not None:
            M[row, node - 1] += value

    for k, b in enumerate(c.branches):
        ra, rb = e(b.a), e(b.b)  # KCL rows: current leaving the node through the branch
        for row, sgn in ((ra, 1.0), (rb, -1.0)):
            if row is None:
                continue
            if b.kind == "R":   # i = (e_a - e_b)/R ; KCL: sum i = 0  ->  0 = -sum i
                add(A, row, b.a, -sgn / b.value)
                add(A, row, b.b, sgn / b.value)
            elif b.kind == "C":  # i = C (e_a' - e_b')
                add(E, row, b.a, sgn * b.value)
                add(E, row, b.b, -sgn * b.value)
            elif b.kind == "L":
                A[row, idx_L[k]] -= sgn
            elif b.kind == "V":
                A[row, idx_V[k]] -= sgn
            elif b.kind == "I":
                B0[row, len(Vs) + Is.index(k)] -= sgn
        if b.kind == "L":  # L iL' = e_a - e_b
            r = idx_L[k]
            E[r, r] = b.value
            add(A, r, b.a, 1.0)
            add(A, r, b.b, -1.0)
        elif b.kind == "V":  # 0 = e_a - e_b - u
            r = idx_V[k]
            add(A, r, b.a, 1.0)
            add(A, r, b.b, -1.0)
            B0[r, Vs.index(k)] = -1.0
    amps = np.array([c.branches[k].value for k in Vs] + [c.branches[k].value for k in Is])
    omegas = np.array([2 * math.pi * c.branches[k].freq for k in Vs])

    def w(t: float, k: int) -> np.ndarray:
        out = np.zeros(max(m_in, 1))
        if Vs:
            out[:len(Vs)] = amps[:len(Vs)] * omegas ** k * np.sin(omegas * t + k * math.pi / 2)
        if Is and k == 0:
            out[len(Vs):m_in] = amps[len(Vs):]
        return out

    layout = {"n_e": n_e, "L": idx_L, "V": idx_V}
    return Descriptor(E, A, [B0], w), layout


def incidence(c: Circuit, kinds: str) -> np.ndarray:
    cols = [b for b in c.branches if b.kind in kinds]
    M = np.zeros((c.n_nodes, len(cols)))
    for j, b in enumerate(cols):
        M[b.a, j] += 1.0
        M[b.b, j] -= 1.0
    return M


def graph_state_count(c: Circuit) -> int:
    """Capacitors minus independent C/V loops plus inductors minus independent L/I cut sets
    (rank arguments on the incidence matrices of sub-networks)."""
    n_L = sum(b.kind == "L" for b in c.branches)
    from_c = rank(incidence(c, "CV")) - rank(incidence(c, "V"))
    from_l = n_L - (rank(incidence(c, "RCLV")) - rank(incidence(c, "RCV")))
    return from_c + from_l


def _components(c: Circuit, kinds: str) -> tuple[list[int], dict[int, list[Branch]]]:
    """Union-find over the branches of the given kinds: (root of each node, branches of
    each root)."""
    parent = list(range(c.n_nodes))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    sub = [b for b in c.branches if b.kind in kinds]
    for b in sub:
        parent[find(b.a)] = find(b.b)
    roots = [find(i) for i in range(c.n_nodes)]
    members: dict[int, list[Branch]] = {}
    for b in sub:
        members.setdefault(roots[b.a], []).append(b)
    return roots, members


def floating_capacitor_loop(c: Circuit) -> bool:
    """Whether a loop of capacitors and voltage sources lies in a C/V sub-network that does
    not contain the ground.

    The loop equations ``v_k = e_a - e_b`` with every node potential unknown are
    structurally regular although numerically singular: only the exact linear reduction
    finds the loop (see ``test_floating_capacitor_loop_*``).
    """
    roots, members = _components(c, "CV")
    for r, branches in members.items():
        n_nodes = sum(1 for x in roots if x == r)
        if r != roots[0] and len(branches) - n_nodes + 1 > 0:
            return True
    return False


def hidden_inductor_cut_set(c: Circuit) -> bool:
    """Whether an inductor/current-source cut set may hide behind internal currents: a
    sub-network connected by R/C/V branches, without the ground and with two or more nodes,
    that touches an inductor or current source (conservative; see
    ``test_hidden_inductor_cut_set``). The sum of its nodes' current balances constrains the
    inductor currents, but each balance alone contains unknown internal currents."""
    roots, _ = _components(c, "RCV")
    size = {r: roots.count(r) for r in set(roots)}
    return any(b.kind in "LI" and any(size[roots[x]] >= 2 and roots[x] != roots[0]
                                      for x in (b.a, b.b)) for b in c.branches)


def structurally_deceptive(c: Circuit) -> bool:
    """Networks whose constraints a purely structural analysis cannot see."""
    return floating_capacitor_loop(c) or hidden_inductor_cut_set(c)


def _node_voltage_names(c: Circuit) -> dict[int, str]:
    names = {0: "gnd.p.v"}
    for k, b in enumerate(c.branches):
        names.setdefault(b.a, f"{c.name(k)}.p.v")
        names.setdefault(b.b, f"{c.name(k)}.n.v")
    return names


def _regular(sys_: Descriptor) -> bool:
    return sys_.regular(np.random.default_rng(7))


def _check_circuit_against_reference(c: Circuit) -> None:
    sys_, layout = circuit_descriptor(c)
    red = shuffle(sys_)
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == red.n_dynamic == graph_state_count(c)
    # cvodes: IDAS returns inaccurate algebraic variables (test_idas_algebraic_outputs)
    res = m.simulate(STOP, solver="cvodes", n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    volt = _node_voltage_names(c)
    pins = {node - 1: float(res[name][0]) for node, name in volt.items() if node > 0}
    pins.update({i: float(res[f"{c.name(k)}.i"][0]) for k, i in layout["L"].items()})
    X = integrate(red, consistent_initial_value(red, pins))
    for node, name in volt.items():
        if node > 0:
            assert_close(res[name], X[:, node - 1], name)
    for k, i in list(layout["L"].items()) + list(layout["V"].items()):
        assert_close(res[f"{c.name(k)}.i"], X[:, i], f"{c.name(k)}.i")
    assert np.allclose(res["gnd.p.v"], 0.0)


@SETTINGS
@given(circuits())
def test_random_circuit_matches_nodal_analysis(c: Circuit):
    assume(_regular(circuit_descriptor(c)[0]))
    _check_circuit_against_reference(c)


@SETTINGS
@given(circuits(max_extra=5))
def test_structurally_deceptive_circuits_match_nodal_analysis(c: Circuit):
    # one regular draw in about twenty is deceptive: keep only those
    assume(structurally_deceptive(c) and _regular(circuit_descriptor(c)[0]))
    _check_circuit_against_reference(c)


@SETTINGS
@given(circuits(kinds="RCV", weights=(1, 4, 2), min_dynamic=2, max_extra=5))
def test_capacitor_loops_keep_the_right_number_of_states(c: Circuit):
    sys_, _ = circuit_descriptor(c)
    assume(_regular(sys_))
    expected = graph_state_count(c)
    assert expected == shuffle(sys_).n_dynamic
    n_c = sum(b.kind == "C" for b in c.branches)
    assert ac.compile(circuit_model(c)).statistics.states == expected <= n_c


@SETTINGS
@given(circuits(kinds="RLI", weights=(1, 4, 2), min_dynamic=2, max_extra=5))
def test_inductor_cut_sets_keep_the_right_number_of_states(c: Circuit):
    sys_, _ = circuit_descriptor(c)
    assume(_regular(sys_))
    expected = graph_state_count(c)
    assert expected == shuffle(sys_).n_dynamic
    assert ac.compile(circuit_model(c)).statistics.states == expected


def test_known_capacitor_loop_examples():
    # three capacitors in a triangle with ground: 2 states; a capacitor across a source: 0
    tri = Circuit(3, [Branch("C", 1, 0, 1.0), Branch("C", 2, 1, 1.0), Branch("C", 2, 0, 1.0),
                      Branch("R", 1, 0, 1.0)])
    assert graph_state_count(tri) == 2
    assert ac.compile(circuit_model(tri)).statistics.states == 2
    across = Circuit(2, [Branch("V", 1, 0, 1.0, 0.5), Branch("C", 1, 0, 1.0),
                         Branch("R", 1, 0, 1.0)])
    assert graph_state_count(across) == 0
    assert ac.compile(circuit_model(across)).statistics.states == 0


def test_floating_capacitor_loop_parallel_capacitors():
    # two capacitors in parallel between two nodes, each node to ground through a resistor
    c = Circuit(3, [Branch("I", 1, 0, 1.0), Branch("C", 1, 2, 1.0), Branch("C", 1, 2, 2.0),
                    Branch("R", 1, 0, 1.0), Branch("R", 2, 0, 1.0)])
    assert floating_capacitor_loop(c) and graph_state_count(c) == 1
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == 1
    m.simulate(0.1)


def test_floating_capacitor_loop_triangle():
    c = Circuit(4, [Branch("I", 1, 0, 1.0), Branch("C", 1, 2, 1.0), Branch("C", 2, 3, 1.0),
                    Branch("C", 3, 1, 1.0), Branch("R", 1, 0, 1.0), Branch("R", 2, 0, 1.0),
                    Branch("R", 3, 0, 1.0)])
    assert floating_capacitor_loop(c) and graph_state_count(c) == 2
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == 2
    for solver in ("idas", "cvodes", "BDF"):
        m.simulate(0.1, solver=solver)


def test_floating_capacitor_loop_capacitor_across_floating_source():
    c = Circuit(3, [Branch("V", 1, 2, 1.0, 0.5), Branch("C", 1, 2, 1.0),
                    Branch("R", 1, 0, 1.0), Branch("R", 2, 0, 1.0)])
    assert floating_capacitor_loop(c) and graph_state_count(c) == 0
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == 0
    m.simulate(0.1)


def test_hidden_inductor_cut_set():
    # node 1 joins three inductors to ground and two parallel resistors to node 2, which has
    # nothing else: the resistor currents cancel, so the inductor currents sum to zero
    c = Circuit(3, [Branch("L", 1, 0, 1.0), Branch("R", 2, 1, 1.0), Branch("L", 0, 1, 1.0),
                    Branch("L", 0, 1, 1.0), Branch("R", 1, 2, 1.0)])
    assert hidden_inductor_cut_set(c) and graph_state_count(c) == 2
    same = Circuit(3, [c.branches[i] for i in (0, 2, 3, 1, 4)])
    assert ac.compile(circuit_model(same)).statistics.states == 2  # found in this order
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == 2
    m.simulate(0.1)



@pytest.mark.parametrize("current", [1.0, 0.0])
def test_two_hidden_cut_sets_select_an_independent_state(current):
    # found by hypothesis: the cut sets {2, 3} (L2, L3 and the source) and {1, 2, 3} (L1 and
    # the source) fix l0.i = -I and l1.i + l2.i = -I; a structural matching may still pick
    # l0.i as the state, which the reduced row-echelon form of the constraints rules out
    c = Circuit(5, [Branch("L", 1, 0, 1.0), Branch("L", 2, 1, 1.0), Branch("L", 3, 1, 1.0),
                    Branch("I", 4, 2, current), Branch("R", 2, 3, 1.0), Branch("R", 4, 0, 1.0)])
    assert graph_state_count(c) == 1
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == 1 and m.states != ["l0.i"]
    _check_circuit_against_reference(c)

def test_idas_algebraic_outputs():
    # regression: IDAS's z at the output points was off (v1.i by 5.2 of amplitude 6.3) while
    # the states were right; z is now re-solved from x at every output point
    # a capacitor across a sine source whose current cancels out of the state equation: the
    # algebraic variable v1.i does not influence the step size
    c = Circuit(3, [Branch("C", 1, 0, 1.0), Branch("V", 2, 1, 1.0, 1.0),
                    Branch("R", 0, 1, 1.0), Branch("R", 0, 1, 1.0), Branch("C", 1, 2, 1.0),
                    Branch("R", 0, 1, 1.0)])
    sys_, layout = circuit_descriptor(c)
    red = shuffle(sys_)
    # the linear reduction finds c4.v = -v1.v(t) and makes every step explicit (no z at all);
    # without it v1.i stays algebraic, which is the case this regression test is about
    assert ac.compile(circuit_model(c)).problem.z_names == []
    m = ac.compile(circuit_model(c), options=ac.CompileOptions(linear_reduce=False))
    assert m.problem.z_names == ["v1.i"]
    res = m.simulate(STOP, solver="idas", n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    pins = {0: float(res["c0.p.v"][0]), 1: float(res["v1.p.v"][0])}
    X = integrate(red, consistent_initial_value(red, pins))
    assert_close(res["c0.p.v"], X[:, 0], "c0.p.v")  # the state is right
    assert_close(res["v1.i"], X[:, layout["V"][1]], "v1.i")


def test_idas_inductor_cut_set():
    # regression: IDAS failed at t = 0 (IDA_ERR_FAIL) with rtol <= 1e-8 on a sine source
    # driving two inductors in series, which cvodes and BDF integrated
    c = Circuit(3, [Branch("V", 1, 0, 1.0, 1.0), Branch("L", 2, 1, 1.0), Branch("L", 2, 0, 1.0)])
    m = ac.compile(circuit_model(c))
    assert m.statistics.states == graph_state_count(c) == 1
    ref = m.simulate(STOP, solver="cvodes", n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    res = m.simulate(STOP, solver="idas", n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    assert_close(res["l1.i"], ref["l1.i"], "l1.i")


# ---------------------------------------------------------------------------------------
# translational networks


@dataclass
class Link:
    kind: str  # spring damper rod
    a: int
    b: int
    value: float
    offset: float = 0.0


@dataclass
class Mechanism:
    n_nodes: int
    masses: dict[int, float]
    links: list[Link]
    fixed: dict[int, float]
    forces: dict[int, float]


@st.composite
def mechanisms(draw, rod_weight=1, max_nodes=5):
    n = draw(st.integers(1, max_nodes))
    masses = {j: draw(st.floats(0.5, 2.0)) for j in range(n) if draw(st.booleans())}
    pool = ["spring"] * 3 + ["damper"] * 2 + ["rod"] * rod_weight
    pairs = [(j, draw(st.integers(0, j - 1))) for j in range(1, n)]
    if n > 1:
        pairs += [tuple(draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2,
                                      unique=True))) for _ in range(draw(st.integers(0, 3)))]
    links = []
    for a, b in pairs:
        kind = draw(st.sampled_from(pool))
        value = draw(st.floats(0.5, 3.0))
        offset = draw(st.floats(-0.5, 0.5)) if kind != "damper" else 0.0
        links.append(Link(kind, a, b, value, offset))
    fixed = {j: draw(st.floats(-0.5, 0.5))
             for j in draw(st.sets(st.integers(0, n - 1), max_size=2))}
    forces = {j: draw(st.floats(-1.0, 1.0))
              for j in draw(st.sets(st.integers(0, n - 1), max_size=2))}
    assume(masses or any(lk.kind == "damper" for lk in links))
    return Mechanism(n, masses, links, fixed, forces)


def hidden_force_balance(mech: Mechanism) -> bool:
    """Whether a massless, free sub-assembly hangs from one node by two or more links.

    Its net force is known (zero, or the constant forces acting on it), so the forces of
    those links add up to a known value at the node; that is found numerically, not
    structurally (see ``test_hidden_force_balance_*``)."""
    loaded = set(mech.masses) | set(mech.fixed)
    for j in range(mech.n_nodes):
        G = nx.MultiGraph()
        G.add_nodes_from(k for k in range(mech.n_nodes) if k != j)
        G.add_edges_from((lk.a, lk.b) for lk in mech.links if j not in (lk.a, lk.b))
        for K in nx.connected_components(G):
            if K & loaded:
                continue
            to_j = sum(1 for lk in mech.links if {lk.a, lk.b} & K and j in (lk.a, lk.b))
            if to_j >= 2:
                return True
    return False


def mechanism_model(mech: Mechanism) -> type:
    attrs: dict = {}
    for j, mval in mech.masses.items():
        attrs[f"m{j}"] = Mass(m=mval)
    for k, lk in enumerate(mech.links):
        attrs[f"{lk.kind}{k}"] = {"spring": lambda lk: Spring(c=lk.value, s_rel0=lk.offset),
                                  "damper": lambda lk: Damper(d=lk.value),
                                  "rod": lambda lk: RigidRod(L=lk.offset)}[lk.kind](lk)
    for j, s0 in mech.fixed.items():
        attrs[f"fix{j}"] = Fixed(s0=s0)
    for j, F in mech.forces.items():
        attrs[f"force{j}"] = ConstantForce(F=F)

    def equations(self):
        at: dict[int, list] = {j: [] for j in range(mech.n_nodes)}
        for j in mech.masses:
            at[j].append(getattr(self, f"m{j}").flange_a)
        for k, lk in enumerate(mech.links):
            comp = getattr(self, f"{lk.kind}{k}")
            at[lk.a].append(comp.flange_a)
            at[lk.b].append(comp.flange_b)
        for j in mech.fixed:
            at[j].append(getattr(self, f"fix{j}").flange)
        for j in mech.forces:
            at[j].append(getattr(self, f"force{j}").flange)
        for flanges in at.values():
            for other in flanges[1:]:
                connect(flanges[0], other)

    attrs["equations"] = equations
    return type("RandomMechanism", (Model,), attrs)


def mechanism_descriptor(mech: Mechanism) -> Descriptor:
    """x = [q_0..q_{n-1}, v_0..v_{n-1}, rod forces, fixed reaction forces]."""
    n = mech.n_nodes
    rods = [k for k, lk in enumerate(mech.links) if lk.kind == "rod"]
    fixed = sorted(mech.fixed)
    N = 2 * n + len(rods) + len(fixed)
    E, A, b = np.zeros((N, N)), np.zeros((N, N)), np.zeros(N)
    q = list(range(n))
    v = list(range(n, 2 * n))
    lam_rod = {k: 2 * n + i for i, k in enumerate(rods)}
    lam_fix = {j: 2 * n + len(rods) + i for i, j in enumerate(fixed)}
    for j in range(n):
        E[q[j], q[j]] = 1.0           # q' = v
        A[q[j], v[j]] = 1.0
        E[v[j], v[j]] = mech.masses.get(j, 0.0)   # m v' = net force on the node
    bal = v  # the balance row of node j is row v[j]
    for k, lk in enumerate(mech.links):
        a, bb = lk.a, lk.b
        if lk.kind == "spring":  # f = c (q_b - q_a - s0): node b gets -f, node a +f
            for row, sgn in ((bal[bb], -1.0), (bal[a], 1.0)):
                A[row, q[bb]] += sgn * lk.value
                A[row, q[a]] -= sgn * lk.value
                b[row] -= sgn * lk.value * lk.offset
        elif lk.kind == "damper":
            for row, sgn in ((bal[bb], -1.0), (bal[a], 1.0)):
                A[row, v[bb]] += sgn * lk.value
                A[row, v[a]] -= sgn * lk.value
        else:  # rod: node b gets -lambda, node a +lambda; 0 = q_b - q_a - L
            A[bal[bb], lam_rod[k]] -= 1.0
            A[bal[a], lam_rod[k]] += 1.0
            r = lam_rod[k]
            A[r, q[bb]] = 1.0
            A[r, q[a]] = -1.0
            b[r] = -lk.offset
    for j, s0 in mech.fixed.items():  # 0 = q_j - s0, reaction lambda on node j: -lambda
        A[bal[j], lam_fix[j]] -= 1.0
        r = lam_fix[j]
        A[r, q[j]] = 1.0
        b[r] = -s0
    for j, F in mech.forces.items():
        b[bal[j]] += F

    def w(t: float, k: int) -> np.ndarray:
        return np.array([1.0 if k == 0 else 0.0])

    return Descriptor(E, A, [b[:, None]], w)


def _position_names(mech: Mechanism) -> dict[int, str]:
    names: dict[int, str] = {}
    for j in mech.masses:
        names[j] = f"m{j}.s"
    for k, lk in enumerate(mech.links):
        names.setdefault(lk.a, f"{lk.kind}{k}.flange_a.s")
        names.setdefault(lk.b, f"{lk.kind}{k}.flange_b.s")
    for j in mech.fixed:
        names.setdefault(j, f"fix{j}.flange.s")
    for j in mech.forces:
        names.setdefault(j, f"force{j}.flange.s")
    return names


@SETTINGS
@given(mechanisms())
def test_random_mechanism_matches_reference(mech: Mechanism):
    sys_ = mechanism_descriptor(mech)
    assume(_regular(sys_))
    names = _position_names(mech)
    assume(len(names) == mech.n_nodes)  # every node has a component
    red = shuffle(sys_)
    m = ac.compile(mechanism_model(mech))
    assert m.statistics.states == red.n_dynamic
    res = m.simulate(STOP, n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    pins = {j: float(res[name][0]) for j, name in names.items()}
    pins.update({mech.n_nodes + j: float(res[f"m{j}.v"][0]) for j in mech.masses})
    X = integrate(red, consistent_initial_value(red, pins))
    for j, name in names.items():
        assert_close(res[name], X[:, j], name)
    for j in mech.masses:
        assert_close(res[f"m{j}.v"], X[:, mech.n_nodes + j], f"m{j}.v")


@SETTINGS
@given(mechanisms(rod_weight=6))
def test_rigidly_coupled_masses_keep_the_right_number_of_states(mech: Mechanism):
    sys_ = mechanism_descriptor(mech)
    assume(_regular(sys_))
    assume(len(_position_names(mech)) == mech.n_nodes)
    assert ac.compile(mechanism_model(mech)).statistics.states == shuffle(sys_).n_dynamic


def test_known_rigid_coupling_examples():
    # two masses joined by a rod, one spring to a wall: one position and one velocity state
    wall = Mechanism(3, {0: 1.0, 1: 2.0}, [Link("rod", 0, 1, 1.0, 0.3),
                                           Link("spring", 1, 2, 2.0, 0.1)], {2: 0.0}, {})
    assert shuffle(mechanism_descriptor(wall)).n_dynamic == 2
    assert ac.compile(mechanism_model(wall)).statistics.states == 2
    # a mass fixed to the wall has no state at all
    pinned = Mechanism(1, {0: 1.0}, [], {0: 0.2}, {0: 1.0})
    assert shuffle(mechanism_descriptor(pinned)).n_dynamic == 0
    assert ac.compile(mechanism_model(pinned)).statistics.states == 0


def _simulate_against_reference(mech: Mechanism, solver: str) -> None:
    m = ac.compile(mechanism_model(mech))
    red = shuffle(mechanism_descriptor(mech))
    assert m.statistics.states == red.n_dynamic
    res = m.simulate(STOP, solver=solver, n_points=N_POINTS, rtol=1e-10, atol=1e-12)
    names = _position_names(mech)
    pins = {j: float(res[name][0]) for j, name in names.items()}
    pins.update({mech.n_nodes + j: float(res[f"m{j}.v"][0]) for j in mech.masses})
    X = integrate(red, consistent_initial_value(red, pins))
    for j, name in names.items():
        assert_close(res[name], X[:, j], name)


def test_hidden_force_balance_parallel_dampers():
    # mass at node 0, spring to node 1, two dampers from node 1 to the free node 2
    mech = Mechanism(3, {0: 1.0}, [Link("spring", 1, 0, 1.0, 0.2), Link("damper", 2, 1, 1.0),
                                   Link("damper", 1, 2, 0.5)], {}, {})
    assert hidden_force_balance(mech)
    _simulate_against_reference(mech, "idas")


@pytest.mark.parametrize("solver", ["idas", "cvodes", "BDF"])
def test_hidden_force_balance_kelvin_voigt(solver):
    mech = Mechanism(3, {0: 1.0}, [Link("spring", 1, 0, 1.0, 0.2), Link("damper", 2, 1, 1.0),
                                   Link("spring", 1, 2, 1.0, 0.1)], {}, {})
    assert hidden_force_balance(mech)
    _simulate_against_reference(mech, solver)


# ---------------------------------------------------------------------------------------
# the causal plan of real compiled models


def assert_plan_valid(m: ac.CompiledModel) -> None:
    cs = m.causal
    g = cs.graph
    s = g.structure
    index = {g.symbols[v].name(): v for v in range(s.n_vars)}
    uses = [{index[x.name()] for x in ca.symvar(g.residuals[e]) if x.name() in index}
            for e in range(s.n_eqs)]
    unknown = cs.selection.unknown_mask(s.n_vars)
    computed: list[int] = []
    done: set[int] = set()
    for step in cs.steps:
        own = set(step.vars)
        for e in step.eqs:
            missing = {v for v in uses[e] if unknown[v] and v not in done and v not in own}
            assert not missing, (f"step uses {[g.variables[v].name for v in missing]} "
                                 "before they are computed")
        if step.kind == "system" and step.torn is not None:
            known = done | set(step.torn.tearing_vars)
            for e, v in step.torn.inner:
                early = {w for w in uses[e] if w in own and w not in known and w != v}
                assert not early, "torn block: inner equation uses a later variable"
                assert v in uses[e]
                known.add(v)
            assert sorted(step.torn.tearing_vars + [v for _, v in step.torn.inner]) == \
                sorted(step.vars)
        else:
            assert len(step.eqs) == len(step.vars) == 1 and step.vars[0] in uses[step.eqs[0]]
        computed.extend(step.vars)
        done |= own
    occurring = {v for row in uses for v in row if unknown[v]}
    assert len(computed) == len(set(computed)), "a variable is computed twice"
    assert set(computed) == occurring, "unknowns left uncomputed"
    assert sum(len(st_.eqs) for st_ in cs.steps) == s.n_eqs == len(computed)
    # the index-1 system after Pantelides / dummy derivatives: perfect matching (networkx)
    G = nx.Graph()
    top = [("e", e) for e in range(s.n_eqs)]
    G.add_nodes_from(top)
    G.add_edges_from((("e", e), ("v", v)) for e in range(s.n_eqs) for v in s.incidence[e]
                     if unknown[v])
    assert len(nx.bipartite.hopcroft_karp_matching(G, top_nodes=top)) // 2 == s.n_eqs


@SETTINGS
@given(circuits(max_extra=5))
def test_causal_plan_of_random_circuits_is_valid(c: Circuit):
    sys_, _ = circuit_descriptor(c)
    assume(_regular(sys_))
    assert_plan_valid(ac.compile(circuit_model(c)))


@SETTINGS
@given(mechanisms(rod_weight=3))
def test_causal_plan_of_random_mechanisms_is_valid(mech: Mechanism):
    sys_ = mechanism_descriptor(mech)
    assume(_regular(sys_))
    assume(len(_position_names(mech)) == mech.n_nodes)
    assert_plan_valid(ac.compile(mechanism_model(mech)))


def test_reference_itself_on_an_rlc():
    # sanity of the reference: a series RLC driven by a sine has the textbook state count
    c = Circuit(4, [Branch("V", 1, 0, 1.0, 0.5), Branch("R", 1, 2, 1.0),
                    Branch("L", 2, 3, 1.0), Branch("C", 3, 0, 1.0)])
    sys_, _ = circuit_descriptor(c)
    red = shuffle(sys_)
    assert red.n_dynamic == graph_state_count(c) == 2
    x0 = consistent_initial_value(red, {0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0})
    X = integrate(red, x0)
    # i = C dv/dt: the source current equals the capacitor current at every point
    assert X.shape == (N_POINTS, sys_.n)
    assert_close(X[:, 4], -X[:, 3], "series current")
