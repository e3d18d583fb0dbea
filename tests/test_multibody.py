"""Tests of the spatial multibody library (acausal.components.multibody).

Three mechanisms: a pendulum (tree, 2 states), a spatial four-bar closed by a spherical joint
(1 DOF, one size-3 nonlinear loop-closure system), and the SRPV actuator linkage of
srpv-physics.md §2.3/§2.8 (piston coordinate as state, φ(s) against the closed form).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import acausal
from acausal import Model, connect
from acausal.components.multibody import (
    Body,
    Fixed,
    FixedTranslation,
    Prismatic,
    Revolute,
    Spherical,
    Universal,
    World,
    angular_velocity,
    planar_rotation,
    resolve1,
)
from acausal.errors import ModelDefinitionError
from acausal.library import rotational, translational

try:
    from acausal.components.srpv.laws import mechanism_phi
except ImportError:  # pragma: no cover - the SRPV laws are written in parallel
    def mechanism_phi(s, r, L):  # noqa: N803
        """Closed form of srpv-physics.md §2.3."""
        c = L - s
        P, Q, W = 2 * r * c, -2 * r * r, L * L - c * c - 2 * r * r
        return np.arcsin(W / np.sqrt(P * P + Q * Q)) - np.arctan2(Q, P)


def _has_simulate() -> bool:
    try:
        from acausal.solvers import simulate  # noqa: F401
    except ImportError:
        return False
    return True


needs_simulate = pytest.mark.skipif(not _has_simulate(), reason="acausal.solvers.simulate "
                                    "is not available yet")

G = 9.81
CONSERVATIVE = acausal.CompileOptions(solvability="conservative")


def _vec(res, name: str) -> np.ndarray:
    return np.stack([res[f"{name}[{i}]"] for i in range(3)], axis=1)


def _mat(res, name: str) -> np.ndarray:
    return np.stack([np.stack([res[f"{name}[{i},{j}]"] for j in range(3)], axis=1)
                     for i in range(3)], axis=1)


def _body_energy(res, name: str, m: float, r_cm, inertia) -> np.ndarray:
    """Kinetic + potential energy of Body ``name`` from its frame and velocities."""
    r_cm, inertia = np.asarray(r_cm, float), np.asarray(inertia, float)
    r0, R = _vec(res, f"{name}.frame_a.r_0"), _mat(res, f"{name}.frame_a.R")
    v0, w = _vec(res, f"{name}.v_0"), _vec(res, f"{name}.w_a")
    v_cm = v0 + np.einsum("kji,kj->ki", R, np.cross(w, r_cm))      # Rᵀ (w × r_CM)
    p_cm = r0 + np.einsum("kji,j->ki", R, r_cm)
    return (0.5 * m * np.sum(v_cm**2, axis=1) + 0.5 * np.einsum("ki,ij,kj->k", w, inertia, w)
            + m * G * p_cm[:, 1])


def _torn_nonlinear(m: acausal.CompiledModel) -> list[list[str]]:
    g = m.causal.graph
    return [[g.variables[v].name for v in st.torn.tearing_vars]
            for st in m.causal.steps if st.kind == "system" and not st.linear]


# ------------------------------------------------------------------------------------------
# helpers


def test_planar_rotation_and_angular_velocity() -> None:
    phi = 0.7
    for n in ([0, 0, 1], [1, 0, 0], [1.0, 2.0, -0.5]):
        e = np.asarray(n, float) / np.linalg.norm(n)
        R = np.array(ca.DM(planar_rotation(n, phi)))
        n_sym = ca.SX.sym("n", 3)
        Rs = np.array(ca.DM(ca.substitute(planar_rotation(n_sym, phi), n_sym, ca.DM(n))))
        assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(R @ e, e)                       # the axis is invariant
        # active rotation of a vector fixed in frame_b: x_a = Rᵀ x_b (Rodrigues, +phi)
        x = np.array([0.3, -0.2, 0.9])
        K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
        rod = np.eye(3) + np.sin(phi) * K + (1 - np.cos(phi)) * K @ K
        assert np.allclose(R.T @ x, rod @ x)
        assert np.allclose(Rs, R)                          # symbolic axis, same matrix
    assert np.allclose(np.array(ca.DM(planar_rotation([0, 0, 1], np.pi / 2))),
                       [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    # w = R der(R)ᵀ: rotation about n at rate 2 gives w = 2 e in the frame
    p = ca.SX.sym("p")
    n = [1.0, 2.0, -0.5]
    R = planar_rotation(n, p)
    w = ca.Function("w", [p], [angular_velocity(R, ca.jtimes(R, p, ca.SX(2.0)))])
    assert np.allclose(np.array(w(0.4)).ravel(), 2 * np.asarray(n) / np.linalg.norm(n))
    assert np.allclose(np.array(ca.DM(resolve1(np.eye(3)[[1, 2, 0]], [1, 2, 3]))).ravel(),
                       [3, 1, 2])


def test_body_without_world_is_an_error() -> None:
    class NoWorld(Model):
        ground = Fixed()
        rev = Revolute()
        body = Body(m=1.0)

        def equations(self):
            connect(self.ground.frame_b, self.rev.frame_a)
            connect(self.rev.frame_b, self.body.frame_a)
            return []

    with pytest.raises(ModelDefinitionError, match="needs a World"):
        acausal.flatten(NoWorld)


# ------------------------------------------------------------------------------------------
# 1. pendulum

L_PEND = 0.8


class Pendulum(Model):
    world = World()
    rev = Revolute(n=[0, 0, 1], phi={"start": 0.02, "fixed": True},
                   w={"start": 0.0, "fixed": True})
    rod = FixedTranslation(r=[0.0, -L_PEND, 0.0])
    bob = Body(m=1.3)

    def equations(self):
        connect(self.world.frame_b, self.rev.frame_a)
        connect(self.rev.frame_b, self.rod.frame_a)
        connect(self.rod.frame_b, self.bob.frame_a)
        return []


@pytest.fixture(scope="module")
def pendulum():
    return acausal.compile(Pendulum)


def test_pendulum_structure(pendulum) -> None:
    st = pendulum.statistics
    assert st.states == 2
    # the compiler names the velocity state der(rev.phi) (rev.w := der(rev.phi)); see report
    assert pendulum.states[0] == "rev.phi"
    assert pendulum.states[1] in ("rev.w", "der(rev.phi)")
    assert st.nonlinear_systems == []
    assert pendulum.statistics.for_component("bob").states == 0


@needs_simulate
def test_pendulum_small_angle_period(pendulum) -> None:
    res = pendulum.simulate(6.0, rtol=1e-10, atol=1e-12, n_points=3001)
    t, phi = res.time, res["rev.phi"]
    i = np.where((phi[:-1] > 0) & (phi[1:] <= 0))[0]
    crossings = t[i] - phi[i] * (t[i + 1] - t[i]) / (phi[i + 1] - phi[i])
    assert len(crossings) >= 3
    period = float(np.mean(np.diff(crossings)))
    expected = 2 * np.pi * np.sqrt(L_PEND / G)
    assert abs(period / expected - 1) < 1e-3
    # the bob hangs on a circle of radius L about the pivot
    r = _vec(res, "bob.frame_a.r_0")
    assert np.allclose(np.linalg.norm(r, axis=1), L_PEND, atol=1e-9)
    assert abs(res["rev.w"][0]) < 1e-12 and np.max(np.abs(res["rev.w"])) > 0.05


# ------------------------------------------------------------------------------------------
# 2. spatial four-bar: crank, coupler (universal + spherical cut), rocker

A_CR, B_CP, C_RK, D_GR = 0.4, 1.0, 0.8, 1.0       # crank, coupler, rocker, ground lengths
PHI1_0 = 1.0                                        # initial crank angle


def _fourbar_guesses(phi1: float) -> tuple[float, float]:
    B = np.array([A_CR * np.cos(phi1), A_CR * np.sin(phi1)])
    D = np.array([D_GR, 0.0])
    dist = np.linalg.norm(B - D)
    ex = (B - D) / dist
    ey = np.array([-ex[1], ex[0]])
    x = (C_RK**2 - B_CP**2 + dist**2) / (2 * dist)
    C = D + x * ex + np.sqrt(C_RK**2 - x**2) * ey
    phi2 = float(np.arctan2(C[1] - D[1], C[0] - D[0]))
    u = B - C
    return phi2, float(np.arctan2(-u[0], u[1]) - phi2)


PHI2_0, TH1_0 = _fourbar_guesses(PHI1_0)
I_CRANK = np.diag([0.001, 0.013, 0.013])
I_ROCKER = np.diag([0.001, 0.08, 0.08])
I_COUPLER = np.diag([0.17, 0.002, 0.17])


class FourBar(Model):
    world = World()
    crank = Revolute(n=[0, 0, 1], phi={"start": PHI1_0, "fixed": True},
                     w={"start": 0.0, "fixed": True})
    crank_rod = FixedTranslation(r=[A_CR, 0, 0])
    crank_body = Body(m=1.0, r_CM=[A_CR / 2, 0, 0], I=I_CRANK.tolist())
    pivot = Fixed(r=[D_GR, 0, 0])
    rocker = Revolute(n=[0, 0, 1], state_select="default", phi={"start": PHI2_0})
    rocker_rod = FixedTranslation(r=[C_RK, 0, 0])
    rocker_body = Body(m=1.5, r_CM=[C_RK / 2, 0, 0], I=I_ROCKER.tolist())
    joint_c = Universal(n_a=[0, 0, 1], n_b=[1, 0, 0], state_select="default",
                        phi_a={"start": TH1_0})
    coupler = FixedTranslation(r=[0, B_CP, 0])
    coupler_body = Body(m=2.0, r_CM=[0, B_CP / 2, 0], I=I_COUPLER.tolist())
    joint_b = Spherical()

    def equations(self):
        connect(self.world.frame_b, self.crank.frame_a)
        connect(self.crank.frame_b, self.crank_rod.frame_a)
        connect(self.crank.frame_b, self.crank_body.frame_a)
        connect(self.crank_rod.frame_b, self.joint_b.frame_a)
        connect(self.pivot.frame_b, self.rocker.frame_a)
        connect(self.rocker.frame_b, self.rocker_rod.frame_a)
        connect(self.rocker.frame_b, self.rocker_body.frame_a)
        connect(self.rocker_rod.frame_b, self.joint_c.frame_a)
        connect(self.joint_c.frame_b, self.coupler.frame_a)
        connect(self.joint_c.frame_b, self.coupler_body.frame_a)
        connect(self.coupler.frame_b, self.joint_b.frame_b)
        return []


@pytest.fixture(scope="module")
def fourbar():
    return acausal.compile(FourBar)


def test_fourbar_structure(fourbar) -> None:
    st = fourbar.statistics
    assert st.states == 2
    assert fourbar.states[0] == "crank.phi"
    assert st.nonlinear_systems_torn == [3]
    assert sorted(_torn_nonlinear(fourbar)[0]) == ["joint_c.phi_a", "joint_c.phi_b",
                                                   "rocker.phi"]
    assert all(n <= 24 for n in st.nonlinear_systems)


def _check_fourbar_run(m: acausal.CompiledModel) -> None:
    res = m.simulate(1.5, rtol=1e-9, atol=1e-10, n_points=301)
    p_b = _vec(res, "crank_rod.frame_b.r_0")        # crank pin
    p_c = _vec(res, "joint_c.frame_a.r_0")          # rocker pin
    assert np.max(np.abs(np.linalg.norm(p_b - p_c, axis=1) - B_CP)) < 1e-6
    assert np.max(np.abs(p_b - _vec(res, "coupler.frame_b.r_0"))) < 1e-6
    assert np.max(np.abs(res["joint_c.phi_b"])) < 1e-8          # stays planar
    E = (_body_energy(res, "crank_body", 1.0, [A_CR / 2, 0, 0], I_CRANK)
         + _body_energy(res, "rocker_body", 1.5, [C_RK / 2, 0, 0], I_ROCKER)
         + _body_energy(res, "coupler_body", 2.0, [0, B_CP / 2, 0], I_COUPLER))
    phi = res["crank.phi"]
    assert np.ptp(phi) > 1.0                                    # it really moved
    # energy is exchanged between the bodies (J), while the total stays constant
    assert np.ptp(_body_energy(res, "crank_body", 1.0, [A_CR / 2, 0, 0], I_CRANK)) > 0.1
    assert np.max(np.abs(E - E[0])) < 1e-5


@needs_simulate
@pytest.mark.parametrize("rule", ["permissive", "conservative"])
def test_fourbar_loop_closure_and_energy(rule: str, fourbar) -> None:
    # regression: with the permissive rule tearing used to solve the universal joint's force
    # transformation for frame_b.f[2] through a rotation entry that is 0 in planar motion
    # (NaN at initialization); safe solutions are now preferred when they cost no extra
    # tearing variables (and here they cost fewer: 7 instead of 17 for the large block)
    m = fourbar if rule == "permissive" else acausal.compile(FourBar, options=CONSERVATIVE)
    assert m.statistics.linear_systems_torn == [3, 7]
    _check_fourbar_run(m)


# ------------------------------------------------------------------------------------------
# 3. SRPV actuator linkage (srpv-physics.md §2.3, §2.8)

R_LEVER, L_ROD, J_DISC, M_PISTON = 0.035, 0.10, 4e-4, 0.5
S0 = 0.02


def _linkage_guesses(s: float) -> tuple[float, float]:
    phi = float(mechanism_phi(s, R_LEVER, L_ROD))
    u = np.array([R_LEVER * np.cos(phi) - R_LEVER, R_LEVER * np.sin(phi) + L_ROD - s])
    return phi, float(np.arctan2(-u[0], u[1]))


PHI_S0, TH1_S0 = _linkage_guesses(S0)


class ActuatorLinkage(Model):
    world = World()
    shaft = Revolute(n=[0, 0, 1], state_select="avoid", phi={"start": PHI_S0})
    disc = Body(m=0.0, I=np.diag([0.0, 0.0, J_DISC]).tolist())
    lever = FixedTranslation(r=[R_LEVER, 0, 0])
    rod_end = Spherical()
    cylinder = Fixed(r=[R_LEVER, -L_ROD, 0])
    piston = Prismatic(n=[0, 1, 0], s={"start": S0, "fixed": True},
                       v={"start": 0.0, "fixed": True})
    piston_body = Body(m=M_PISTON)
    pin = Universal(n_a=[0, 0, 1], n_b=[1, 0, 0], state_select="avoid",
                    phi_a={"start": TH1_S0})
    rod = FixedTranslation(r=[0, L_ROD, 0])

    def equations(self):
        connect(self.world.frame_b, self.shaft.frame_a)
        connect(self.shaft.frame_b, self.disc.frame_a)
        connect(self.shaft.frame_b, self.lever.frame_a)
        connect(self.lever.frame_b, self.rod_end.frame_a)
        connect(self.cylinder.frame_b, self.piston.frame_a)
        connect(self.piston.frame_b, self.piston_body.frame_a)
        connect(self.piston.frame_b, self.pin.frame_a)
        connect(self.pin.frame_b, self.rod.frame_a)
        connect(self.rod.frame_b, self.rod_end.frame_b)
        return []


@pytest.fixture(scope="module")
def linkage():
    return acausal.compile(ActuatorLinkage)


def test_linkage_structure(linkage) -> None:
    st = linkage.statistics
    assert linkage.states[0] == "piston.s" and st.states == 2
    assert linkage.states[1] in ("piston.v", "der(piston.s)")
    assert st.nonlinear_systems_torn == [3]
    assert sorted(_torn_nonlinear(linkage)[0]) == ["pin.phi_a", "pin.phi_b", "shaft.phi"]


@needs_simulate
def test_linkage_lever_angle_matches_closed_form(linkage) -> None:
    # the piston falls under gravity through most of the stroke; φ(s) follows the loop
    res = linkage.simulate(0.1, rtol=1e-10, atol=1e-12, n_points=101)
    s, phi = res["piston.s"], res["shaft.phi"]
    assert s[0] == pytest.approx(S0) and s[-1] < -0.005
    assert np.max(np.abs(phi - mechanism_phi(s, R_LEVER, L_ROD))) < 1e-8
    assert np.max(np.abs(res["pin.phi_b"])) < 1e-8
    # φ(0) = 0: the rod is vertical at mid-stroke (α = 45°)
    assert abs(float(np.interp(0.0, s[::-1], phi[::-1]))) < 1e-4
    # energy: piston (kinetic + potential) and disc inertia, no friction
    E = (0.5 * M_PISTON * res["piston.v"]**2 + 0.5 * J_DISC * res["shaft.w"]**2
         + M_PISTON * G * (s - L_ROD))
    assert np.max(np.abs(E - E[0])) < 1e-9 * M_PISTON * G
    assert np.max(np.abs(res["piston.v"])) > 0.1


@needs_simulate
def test_linkage_conservative_solvability_rule() -> None:
    m = acausal.compile(ActuatorLinkage, options=CONSERVATIVE)
    res = m.simulate(0.05, n_points=11)
    assert np.max(np.abs(res["shaft.phi"] - mechanism_phi(res["piston.s"], R_LEVER,
                                                          L_ROD))) < 1e-6


# ------------------------------------------------------------------------------------------
# joint flanges: sign conventions (a torsion spring on a revolute, a spring on a prismatic)

J_ROT, C_ROT, M_SLIDE, C_SLIDE = 0.02, 3.0, 0.7, 40.0


class Flanges(Model):
    world = World()
    rev = Revolute(n=[0, 0, 1], use_axis=True, phi={"start": 0.1, "fixed": True},
                   w={"start": 0.0, "fixed": True})
    wheel = Body(m=2.0, I=np.diag([0.0, 0.0, J_ROT]).tolist())
    rot_fixed = rotational.Fixed()
    torsion = rotational.Spring(c=C_ROT)
    slide = Prismatic(n=[1, 0, 0], use_axis=True, s={"start": 0.05, "fixed": True},
                      v={"start": 0.0, "fixed": True})
    block = Body(m=M_SLIDE)
    tr_fixed = translational.Fixed()
    spring = translational.Spring(c=C_SLIDE)

    def equations(self):
        connect(self.world.frame_b, self.rev.frame_a)
        connect(self.rev.frame_b, self.wheel.frame_a)
        connect(self.rot_fixed.flange, self.torsion.flange_a)
        connect(self.torsion.flange_b, self.rev.axis)
        connect(self.world.frame_b, self.slide.frame_a)
        connect(self.slide.frame_b, self.block.frame_a)
        connect(self.tr_fixed.flange, self.spring.flange_a)
        connect(self.spring.flange_b, self.slide.axis)
        return []


@needs_simulate
def test_joint_flanges_drive_the_joints() -> None:
    m = acausal.compile(Flanges)
    assert m.statistics.states == 4
    flat = m.flat
    assert any(v.name == "rev.axis.phi" for v in flat.variables)
    res = m.simulate(2.0, rtol=1e-10, atol=1e-12, n_points=2001)
    t = res.time
    assert np.allclose(res["rev.phi"], 0.1 * np.cos(np.sqrt(C_ROT / J_ROT) * t), atol=1e-6)
    assert np.allclose(res["slide.s"], 0.05 * np.cos(np.sqrt(C_SLIDE / M_SLIDE) * t), atol=1e-6)
    assert np.allclose(res["rev.tau"], -C_ROT * res["rev.phi"], atol=1e-8)


# ------------------------------------------------------------------------------------------
# spatial motion: a body with a full inertia tensor on a universal joint (gyroscopic terms)

I_SPATIAL = np.array([[0.05, 0.01, -0.004], [0.01, 0.03, 0.006], [-0.004, 0.006, 0.04]])
R_CM_SPATIAL = [0.05, -0.1, 0.02]


class UniversalPendulum(Model):
    world = World()
    joint = Universal(n_a=[1, 0, 0], n_b=[0, 0, 1],
                      phi_a={"start": 0.3, "fixed": True}, phi_b={"start": 0.2, "fixed": True},
                      w_a={"start": 1.5, "fixed": True}, w_b={"start": -2.0, "fixed": True})
    link = FixedTranslation(r=[0.0, -0.5, 0.1])
    body = Body(m=1.2, r_CM=R_CM_SPATIAL, I=I_SPATIAL.tolist())

    def equations(self):
        connect(self.world.frame_b, self.joint.frame_a)
        connect(self.joint.frame_b, self.link.frame_a)
        connect(self.link.frame_b, self.body.frame_a)
        return []


@needs_simulate
def test_universal_pendulum_conserves_energy() -> None:
    m = acausal.compile(UniversalPendulum)
    assert m.statistics.states == 4
    res = m.simulate(2.0, rtol=1e-10, atol=1e-12, n_points=401)
    E = _body_energy(res, "body", 1.2, R_CM_SPATIAL, I_SPATIAL)
    w = _vec(res, "body.w_a")
    assert np.max(np.linalg.norm(np.cross(w, w @ I_SPATIAL), axis=1)) > 0.01  # gyroscopic
    assert np.ptp(res["joint.phi_a"]) > 0.5 and np.ptp(res["joint.phi_b"]) > 0.5
    assert np.max(np.abs(E - E[0])) < 1e-7 * (1.0 + np.ptp(E) + abs(E[0]))


I_SPIN = np.array([[0.04, 0.0, 0.003], [0.0, 0.05, -0.002], [0.003, -0.002, 0.06]])
OMEGA = 7.0


class Spinner(Model):
    world = World()
    rev = Revolute(n=[0, 0, 1], phi={"start": 0.0, "fixed": True},
                   w={"start": OMEGA, "fixed": True})
    rotor = Body(m=3.0, I=I_SPIN.tolist())

    def equations(self):
        connect(self.world.frame_b, self.rev.frame_a)
        connect(self.rev.frame_b, self.rotor.frame_a)
        return []


@needs_simulate
def test_unbalanced_rotor_bearing_torque() -> None:
    # steady spin about z with products of inertia: t = w × (I w) = ω² (−I_yz, I_xz, 0)
    m = acausal.compile(Spinner)
    res = m.simulate(0.5, rtol=1e-10, atol=1e-12, n_points=11)
    assert np.allclose(res["rev.w"], OMEGA)
    t = _vec(res, "rotor.frame_a.t")
    assert np.allclose(t, OMEGA**2 * np.array([-I_SPIN[1, 2], I_SPIN[0, 2], 0.0]), atol=1e-9)
    f = _vec(res, "rotor.frame_a.f")                # holds the weight, resolved in the frame
    R = _mat(res, "rotor.frame_a.R")
    assert np.allclose(np.einsum("kji,kj->ki", R, f), [0.0, 3.0 * G, 0.0], atol=1e-9)
