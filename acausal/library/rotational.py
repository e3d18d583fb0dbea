"""1-D rotational mechanics (after Modelica.Mechanics.Rotational).

Conventions as in MSL: a flange's cut torque ``tau`` is positive into the component, so a
source that accelerates a flange in the positive direction has ``flange.tau = -tau``.
Components with a housing (gears, sources) have MSL's conditional support flange:
``useSupport=True`` adds ``support``, otherwise the housing is fixed
(:class:`PartialSupport`). The Coulomb friction elements (:class:`BearingFriction`,
:class:`Clutch`) and :class:`ElastoBacklash` switch at events (``docs/events.md``).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from acausal.connectors import RealInput, RealOutput
from acausal.connectors import RotationalFlange as Flange
from acausal.lang import (
    Constant,
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    der,
)
from acausal.lang.events import Discrete
from acausal.library.hybrid import PartialFriction
from acausal.math import if_else, noEvent, pi
from acausal.math import max as ac_max
from acausal.math import min as ac_min


class Inertia(Model):
    """Rotating inertia ``J dw/dt = tau_a + tau_b``; states phi, w. Parameter J [kg m2]."""

    J = Parameter(1.0, unit="kg.m2", min=0.0, description="moment of inertia")
    flange_a = Flange()
    flange_b = Flange()
    phi = Variable(unit="rad", state_select="prefer")
    w = Variable(unit="rad/s", state_select="prefer")

    def equations(self):
        yield self.flange_a.phi == self.phi
        yield self.flange_b.phi == self.phi
        yield der(self.phi) == self.w
        yield self.J * der(self.w) == self.flange_a.tau + self.flange_b.tau


class Spring(Model):
    """Torsion spring ``tau = c (phi_rel - phi_rel0)``. Parameter c [N m/rad]."""

    c = Parameter(1.0, unit="N.m/rad", min=0.0, description="spring constant")
    phi_rel0 = Parameter(0.0, unit="rad", description="unstretched spring angle")
    flange_a = Flange()
    flange_b = Flange()
    tau = Variable(unit="N.m")

    def equations(self):
        yield self.tau == self.c * (self.flange_b.phi - self.flange_a.phi - self.phi_rel0)
        yield self.flange_b.tau == self.tau
        yield self.flange_a.tau == -self.tau


class Fixed(Model):
    """Flange fixed at angle phi0 [rad]."""

    phi0 = Parameter(0.0, unit="rad", description="fixed angle of the flange")
    flange = Flange()

    def equations(self):
        yield self.flange.phi == self.phi0


class Torque(Model):
    """Torque given by the signal ``tau.u`` [N m] acting on the flange (positive direction)."""

    tau = RealInput()
    flange = Flange()

    def equations(self):
        yield self.flange.tau == -self.tau.u


class BearingFriction(PartialFriction):
    """Coulomb friction with stiction in a bearing (after Modelica's ``BearingFriction``).

    The two flanges are rigidly connected; the friction torque ``tau = tau_prop·w ±
    tau_Coulomb`` while sliding, within ``[-tau_Stiction, tau_Stiction]`` while stuck,
    acts against the support (fixed). Mode logic: :class:`~acausal.library.hybrid.
    PartialFriction`.

    Connectors
        ``flange_a``, ``flange_b``: :class:`RotationalFlange`.
    Parameters
        ``tau_prop`` [N.m.s/rad] (0), ``tau_Coulomb`` [N.m] (1), ``tau_Stiction`` [N.m] (1;
        at least ``tau_Coulomb``).
    """

    unit_force = Constant(1.0, unit="N.m", description="1 N.m: torque of the path parameter")
    unit_acceleration = Constant(1.0, unit="rad/s2",
                                 description="1 rad/s2: acceleration of the path parameter")
    tau_prop = Parameter(0.0, unit="N.m.s/rad", min=0.0, description="viscous friction coefficient")
    tau_Coulomb = Parameter(1.0, unit="N.m", min=0.0, description="Coulomb friction torque")
    tau_Stiction = Parameter(1.0, unit="N.m", min=0.0, description="breakaway (stiction) torque")
    flange_a = Flange()
    flange_b = Flange()
    phi = Variable(unit="rad")
    w = Variable(unit="rad/s", description="angular velocity")
    a = Variable(unit="rad/s2", description="angular acceleration")
    tau = Variable(unit="N.m", description="friction torque (positive against w)")

    def equations(self):
        yield self.flange_a.phi == self.phi
        yield self.flange_b.phi == self.phi
        yield self.w == der(self.phi)
        yield self.a == der(self.w)
        yield 0 == self.flange_a.tau + self.flange_b.tau - self.tau
        yield from self.friction_equations(self.w, self.a, self.tau_Stiction)
        yield self.tau == self.friction_force(self.tau_prop * self.w + self.tau_Coulomb,
                                              self.tau_prop * self.w - self.tau_Coulomb)


class Clutch(PartialFriction):
    """Dry clutch engaged by a normal force signal (after Modelica's ``Clutch``).

    ``fn = fn_max·f_normalized.u``; with ``fn > 0`` the transmitted torque is
    ``cgeo·fn·mu`` against the relative angular velocity ``w_rel`` while slipping and at
    most ``peak·cgeo·fn·mu`` while stuck; with ``fn <= 0`` the clutch is free (``free``,
    no torque). Mode logic: :class:`~acausal.library.hybrid.PartialFriction`.

    Connectors
        ``flange_a``, ``flange_b``: :class:`RotationalFlange`; ``f_normalized``:
        :class:`RealInput` (normal force over ``fn_max``, 0..1).
    States
        ``phi_rel`` [rad], ``w_rel`` [rad/s] (preferred): angle and angular velocity of
        ``flange_b`` relative to ``flange_a``.
    Parameters
        ``mu`` [1] (Coulomb friction coefficient, 0.5), ``peak`` [1] (stiction over Coulomb
        friction, >= 1, 1), ``cgeo`` [m] (geometry constant, 1), ``fn_max`` [N] (1).
    """

    unit_force = Constant(1.0, unit="N.m", description="1 N.m: torque of the path parameter")
    unit_acceleration = Constant(1.0, unit="rad/s2",
                                 description="1 rad/s2: acceleration of the path parameter")
    mu = Parameter(0.5, unit="1", min=0.0, description="friction coefficient")
    peak = Parameter(1.0, unit="1", min=1.0, description="stiction / Coulomb friction")
    cgeo = Parameter(1.0, unit="m", min=0.0, description="geometry constant")
    fn_max = Parameter(1.0, unit="N", min=0.0, description="maximum normal force")
    flange_a = Flange()
    flange_b = Flange()
    f_normalized = RealInput()
    phi_rel = Variable(unit="rad", start=0.0, state_select="prefer")
    w_rel = Variable(unit="rad/s", start=0.0, state_select="prefer")
    a_rel = Variable(unit="rad/s2")
    tau = Variable(unit="N.m", description="transmitted torque")
    fn = Variable(unit="N", description="normal force")
    free = Discrete(False, kind="boolean", description="not engaged (fn <= 0)")

    def equations(self):
        yield self.phi_rel == self.flange_b.phi - self.flange_a.phi
        yield self.w_rel == der(self.phi_rel)
        yield self.a_rel == der(self.w_rel)
        yield self.flange_b.tau == self.tau
        yield self.flange_a.tau == -self.tau
        yield self.fn == self.fn_max * self.f_normalized.u
        yield self.free == (self.fn <= 0)
        f0 = self.mu * self.cgeo * self.fn
        yield from self.friction_equations(self.w_rel, self.a_rel, self.peak * f0, self.free)
        yield self.tau == self.friction_force(f0, -f0)


# --------------------------------------------------------------------------------------
# support flange, compliant elements, gears (after Modelica.Mechanics.Rotational)
# --------------------------------------------------------------------------------------


class PartialSupport(Model, partial=True):
    """The conditional support flange (housing) of MSL's ``useSupport`` components.

    With ``useSupport=True`` (structural) the component has a flange ``support`` (its
    housing), which takes the reaction torque; otherwise the housing is fixed at angle 0
    (MSL: implicitly grounded).
    """

    useSupport = StructuralParameter(False, type=bool, description="enable support flange")

    def setup(self) -> None:
        if self.useSupport:
            self.declare("support", Flange())

    def phi_support(self) -> Any:
        """The angle of the housing: ``support.phi``, or 0."""
        return self.support.phi if self.useSupport else 0.0

    def support_equations(self, tau_support: Any) -> Iterator[Equation]:
        """With a support flange: the torque ``tau_support`` it takes (``support.tau``)."""
        if self.useSupport:
            yield self.support.tau == tau_support


class PartialCompliant(Model, partial=True):
    """Two flanges with a torque ``tau`` between them and their relative motion.

    After MSL's ``PartialCompliantWithRelativeStates``: ``phi_rel = flange_b.phi -
    flange_a.phi``,
    ``w_rel`` its derivative, ``flange_b.tau = tau``, ``flange_a.tau = -tau``.

    ``w_rel`` is written as the derivative of the flange angles (not of the variable
    ``phi_rel``), so the absolute angles of the connected inertias stay the states and no
    index reduction is needed (MSL prefers the relative states instead).
    """

    flange_a = Flange()
    flange_b = Flange()
    phi_rel = Variable(unit="rad", start=0.0, description="flange_b.phi - flange_a.phi")
    w_rel = Variable(unit="rad/s", start=0.0, description="relative angular velocity")
    tau = Variable(unit="N.m", description="torque between the flanges (= flange_b.tau)")

    def equations(self) -> Iterator[Equation]:
        yield self.phi_rel == self.flange_b.phi - self.flange_a.phi
        yield self.w_rel == der(self.flange_b.phi - self.flange_a.phi)
        yield self.flange_b.tau == self.tau
        yield self.flange_a.tau == -self.tau


class Damper(PartialCompliant):
    """Linear rotational damper ``tau = d w_rel`` (after MSL's ``Damper``).

    Connectors ``flange_a``, ``flange_b``; parameter ``d`` [N.m.s/rad] (0, >= 0).
    """

    d = Parameter(0.0, unit="N.m.s/rad", min=0.0, description="damping constant")

    def equations(self) -> Iterator[Equation]:
        yield from super().equations()
        yield self.tau == self.d * self.w_rel


class SpringDamper(PartialCompliant):
    """Linear rotational spring and damper in parallel.

    ``tau = c (phi_rel - phi_rel0) + d w_rel`` (after MSL's ``SpringDamper``).

    Connectors ``flange_a``, ``flange_b``. Parameters ``c`` [N.m/rad] (1e5, >= 0), ``d``
    [N.m.s/rad] (0, >= 0), ``phi_rel0`` [rad] (0; unstretched angle).
    """

    c = Parameter(1.0e5, unit="N.m/rad", min=0.0, description="spring constant")
    d = Parameter(0.0, unit="N.m.s/rad", min=0.0, description="damping constant")
    phi_rel0 = Parameter(0.0, unit="rad", description="unstretched spring angle")
    tau_c = Variable(unit="N.m", description="spring torque")
    tau_d = Variable(unit="N.m", description="damping torque")

    def equations(self) -> Iterator[Equation]:
        yield from super().equations()
        yield self.tau_c == self.c * (self.phi_rel - self.phi_rel0)
        yield self.tau_d == self.d * self.w_rel
        yield self.tau == self.tau_c + self.tau_d


class ElastoBacklash(PartialCompliant):
    """Backlash in series with a spring and a damper (after MSL's ``ElastoBacklash``).

    With ``phi_diff = phi_rel - phi_rel0`` and the gap ``|phi_diff| <= b/2``: no torque in
    the gap; in contact ``tau_c = c (phi_diff ∓ b/2)``, ``tau_d = d w_rel`` and ``tau = tau_c
    + min(tau_c, tau_d)`` (forward contact, ``tau = 0`` if that would pull; backward
    symmetrically), so the damper never makes the contact stick. ``b = 0`` is a plain
    spring-damper.

    Event formulation, as MSL: the contact conditions ``phi_diff > b/2`` and ``phi_diff <
    -b/2`` are zero crossings (state events); the limitation of the damping torque is
    ``noEvent``. MSL's modified characteristic during initialization is left out.

    Connectors ``flange_a``, ``flange_b``. Parameters ``c`` [N.m/rad] (1e5, > 0), ``d``
    [N.m.s/rad] (0), ``b`` [rad] (0, total backlash, >= 0), ``phi_rel0`` [rad] (0).
    """

    c = Parameter(1.0e5, unit="N.m/rad", min=1e-60, description="spring constant (> 0)")
    d = Parameter(0.0, unit="N.m.s/rad", min=0.0, description="damping constant")
    b = Parameter(0.0, unit="rad", min=0.0, description="total backlash")
    phi_rel0 = Parameter(0.0, unit="rad", description="unstretched spring angle")
    tau_c = Variable(unit="N.m", description="spring torque")
    tau_d = Variable(unit="N.m", description="damping torque")

    def equations(self) -> Iterator[Equation]:
        yield from super().equations()
        b_max = self.b / 2
        diff = self.phi_rel - self.phi_rel0
        plain = self.b <= _B_EPS
        fwd, bwd = diff > b_max, diff < -b_max
        yield self.tau_c == if_else(plain, self.c * diff, if_else(
            fwd, self.c * (diff - b_max), if_else(bwd, self.c * (diff + b_max), 0.0)))
        yield self.tau_d == self.d * self.w_rel
        s = self.tau_c + self.tau_d
        push = noEvent(if_else(s <= 0, 0.0, self.tau_c + ac_min(self.tau_c, self.tau_d)))
        pull = noEvent(if_else(s >= 0, 0.0, self.tau_c + ac_max(self.tau_c, self.tau_d)))
        yield self.tau == if_else(plain, s, if_else(fwd, push, if_else(bwd, pull, 0.0)))


#: MSL's minimum backlash below which :class:`ElastoBacklash` is a plain spring-damper.
_B_EPS = 1e-10


class IdealGear(PartialSupport):
    """Ideal gear without inertia or losses, transmission ratio ``ratio``.

    ``phi_a = ratio phi_b``, ``0 = ratio flange_a.tau + flange_b.tau`` (angles relative to
    the support; after MSL's ``IdealGear``).

    Power is conserved: ``flange_a.tau w_a + flange_b.tau w_b = 0``. With ``useSupport`` the
    housing takes ``-(flange_a.tau + flange_b.tau)``.

    Connectors ``flange_a``, ``flange_b``, ``support`` (if ``useSupport``). Parameters
    ``ratio`` [1] (1): ``flange_a.phi / flange_b.phi``. Structural: ``useSupport`` (False).
    """

    ratio = Parameter(1.0, unit="1", description="transmission ratio flange_a.phi/flange_b.phi")
    flange_a = Flange()
    flange_b = Flange()
    phi_a = Variable(unit="rad", description="angle of flange_a relative to the support")
    phi_b = Variable(unit="rad", description="angle of flange_b relative to the support")

    def equations(self) -> Iterator[Equation]:
        yield self.phi_a == self.flange_a.phi - self.phi_support()
        yield self.phi_b == self.flange_b.phi - self.phi_support()
        yield self.phi_a == self.ratio * self.phi_b
        yield 0 == self.ratio * self.flange_a.tau + self.flange_b.tau
        yield from self.support_equations(-self.flange_a.tau - self.flange_b.tau)


class IdealPlanetary(Model):
    """Ideal planetary gear box (after MSL's ``IdealPlanetary``), without inertia.

    Willis relation ``(1 + ratio) carrier.phi = sun.phi + ratio ring.phi`` with ``ratio =
    ringTeeth / sunTeeth``; torques ``ring.tau = ratio sun.tau``, ``carrier.tau = -(1 +
    ratio) sun.tau`` (no losses: the powers of the three flanges add up to zero).

    Connectors ``sun``, ``carrier``, ``ring``: :class:`RotationalFlange`. Parameters
    ``ratio`` [1] (2, > 0): number of ring teeth over number of sun teeth.
    """

    ratio = Parameter(2.0, unit="1", min=1e-60, description="ring teeth / sun teeth")
    sun = Flange()
    carrier = Flange()
    ring = Flange()

    def equations(self) -> Iterator[Equation]:
        yield (1 + self.ratio) * self.carrier.phi == self.sun.phi + self.ratio * self.ring.phi
        yield self.ring.tau == self.ratio * self.sun.tau
        yield self.carrier.tau == -(1 + self.ratio) * self.sun.tau


# --------------------------------------------------------------------------------------
# sources (after Modelica.Mechanics.Rotational.Sources)
# --------------------------------------------------------------------------------------


class ConstantTorque(PartialSupport):
    """Constant torque ``tau_constant`` accelerating the flange.

    ``flange.tau = -tau_constant`` (negative: a load in the positive direction); after
    MSL's ``ConstantTorque``. The support (if ``useSupport``) takes the reaction.

    Connectors ``flange``, ``support`` (if ``useSupport``). Parameters ``tau_constant``
    [N.m] (1). Structural: ``useSupport`` (False).
    """

    tau_constant = Parameter(1.0, unit="N.m", description="constant torque")
    flange = Flange()
    tau = Variable(unit="N.m", description="accelerating torque on the flange (= -flange.tau)")
    phi = Variable(unit="rad", description="flange angle relative to the support")
    w = Variable(unit="rad/s", description="flange speed relative to the support")

    def equations(self) -> Iterator[Equation]:
        yield self.phi == self.flange.phi - self.phi_support()
        yield self.w == der(self.flange.phi - self.phi_support())
        yield self.tau == -self.flange.tau
        yield self.tau == self.tau_constant
        yield from self.support_equations(-self.flange.tau)


class Speed(PartialSupport):
    """Flange driven at the angular velocity of the signal ``w_ref`` (after MSL's ``Speed``).

    ``exact=True``: ``w = w_ref.u`` exactly (the signal must then be differentiable if an
    inertia is driven). ``exact=False`` (default): through the first-order filter ``dw/dt =
    (w_ref.u - w) w_crit``, ``w_crit = 2π f_crit``, starting at ``w = w_ref.u``. The angle
    ``phi`` (relative to the support) starts at 0 (fixed).

    Connectors ``flange``, ``w_ref`` (:class:`RealInput`, rad/s), ``support`` (if
    ``useSupport``). Parameters ``f_crit`` [Hz] (50). Structural ``exact`` (False),
    ``useSupport`` (False).
    """

    exact = StructuralParameter(False, type=bool, description="exact, or filtered input")
    f_crit = Parameter(50.0, unit="Hz", min=1e-60, description="filter frequency")
    flange = Flange()
    w_ref = RealInput()
    phi = Variable(unit="rad", start=0.0, fixed=True, state_select="prefer",
                   description="flange angle relative to the support")
    w = Variable(unit="rad/s", description="flange speed relative to the support")

    def setup(self) -> None:
        super().setup()
        if not self.exact:
            self.declare("w_f", Variable(unit="rad/s", state_select="prefer",
                                         description="filtered speed (= w)"))

    def equations(self) -> Iterator[Equation]:
        yield self.phi == self.flange.phi - self.phi_support()
        yield self.w == der(self.phi)
        if self.exact:
            yield self.w == self.w_ref.u
        else:
            yield self.w_f == self.w
            yield der(self.w_f) == (self.w_ref.u - self.w_f) * 2 * pi * self.f_crit
        yield from self.support_equations(-self.flange.tau)

    def initial_equations(self) -> Iterator[Equation]:
        if not self.exact:
            yield self.w_f == self.w_ref.u


class Position(PartialSupport):
    """Flange driven to the angle of the signal ``phi_ref`` (after MSL's ``Position``).

    ``exact=True``: ``phi = phi_ref.u`` exactly (the signal is differentiated twice if an
    inertia is driven). ``exact=False`` (default): through MSL's critically damped
    second-order (Bessel) filter ``phi = phi_ref / (1 + (af/w_crit) s + (bf/w_crit²) s²)``,
    ``af = 1.3617``, ``bf = 0.6180``, ``w_crit = 2π f_crit``, starting at ``phi = phi_ref.u``
    with ``w = 0``.

    Connectors ``flange``, ``phi_ref`` (:class:`RealInput`, rad), ``support`` (if
    ``useSupport``). Parameters ``f_crit`` [Hz] (50). Structural ``exact`` (False),
    ``useSupport`` (False).
    """

    exact = StructuralParameter(False, type=bool, description="exact, or filtered input")
    f_crit = Parameter(50.0, unit="Hz", min=1e-60, description="filter frequency")
    flange = Flange()
    phi_ref = RealInput()
    phi = Variable(unit="rad", state_select="prefer",
                   description="flange angle relative to the support")

    def setup(self) -> None:
        super().setup()
        if not self.exact:
            self.declare("w", Variable(unit="rad/s", start=0.0, fixed=True,
                                       state_select="prefer", description="flange speed"))

    def equations(self) -> Iterator[Equation]:
        yield self.phi == self.flange.phi - self.phi_support()
        if self.exact:
            yield self.phi == self.phi_ref.u
        else:
            w_crit = 2 * pi * self.f_crit
            yield self.w == der(self.phi)
            yield der(self.w) == ((self.phi_ref.u - self.phi) * w_crit
                                  - _BESSEL_A * self.w) * (w_crit / _BESSEL_B)
        yield from self.support_equations(-self.flange.tau)

    def initial_equations(self) -> Iterator[Equation]:
        if not self.exact:
            yield self.phi == self.phi_ref.u


#: The s and s² coefficients of MSL's second-order Bessel filter of the position sources.
_BESSEL_A, _BESSEL_B = 1.3617, 0.6180


# --------------------------------------------------------------------------------------
# sensors (after Modelica.Mechanics.Rotational.Sensors); absolute ones take no torque,
# relative ones (torque, power) are rigid
# --------------------------------------------------------------------------------------


class AngleSensor(Model):
    """Ideal sensor of the absolute angle: ``phi.u = flange.phi`` [rad]."""

    flange = Flange()
    phi = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.tau == 0
        yield self.phi.u == self.flange.phi


class SpeedSensor(Model):
    """Ideal sensor of the absolute angular velocity: ``w.u = d(flange.phi)/dt`` [rad/s]."""

    flange = Flange()
    w = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.tau == 0
        yield self.w.u == der(self.flange.phi)


class AccSensor(Model):
    """Ideal sensor of the absolute angular acceleration ``a.u`` [rad/s2].

    ``a.u = d²(flange.phi)/dt²``; no torque.
    """

    flange = Flange()
    a = RealOutput()
    w = Variable(unit="rad/s", description="absolute angular velocity")

    def equations(self) -> Iterator[Equation]:
        yield self.flange.tau == 0
        yield self.w == der(self.flange.phi)
        yield self.a.u == der(self.w)


class TorqueSensor(Model):
    """Ideal sensor of the torque ``tau.u`` [N.m] between two rigidly connected flanges.

    ``tau.u = flange_a.tau``: the torque transmitted from ``flange_a`` to ``flange_b``.
    """

    flange_a = Flange()
    flange_b = Flange()
    tau = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.flange_a.phi == self.flange_b.phi
        yield 0 == self.flange_a.tau + self.flange_b.tau
        yield self.tau.u == self.flange_a.tau


class PowerSensor(Model):
    """Ideal sensor of the power ``power.u`` [W] between two rigidly connected flanges.

    ``power.u = flange_a.tau · d(flange_a.phi)/dt``: the power flowing from ``flange_a`` to
    ``flange_b``.
    """

    flange_a = Flange()
    flange_b = Flange()
    power = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.flange_a.phi == self.flange_b.phi
        yield 0 == self.flange_a.tau + self.flange_b.tau
        yield self.power.u == self.flange_a.tau * der(self.flange_a.phi)
