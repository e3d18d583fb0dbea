"""Small 1-D mechanical sources for driving and testing the SRPV components.

Translational flanges carry the position ``s`` [m] and the cut force ``f`` [N] (positive
into the component, i.e. the force acting on the component through the flange); rotational
flanges the angle ``phi`` [rad] and the torque ``tau`` [N m], likewise. These sources stand
in for the multibody mechanism in component tests (prescribed piston motion, a pulling
force, a fixed valve angle).
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.connectors import RotationalFlange, TranslationalFlange
from acausal.lang import Equation, Model, Parameter, time
from acausal.math import cos, min, pi, sin

__all__ = ["FixedPosition", "PrescribedMotion", "PrescribedForce", "PrescribedAngle"]


class FixedPosition(Model):
    """Flange held at a fixed position ``s0``; absorbs any force.

    Connectors
        ``flange``: :class:`TranslationalFlange`.
    Parameters
        ``s0`` [m]: position.
    """

    s0 = Parameter(0.0, unit="m")
    flange = TranslationalFlange()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.s == self.s0


class PrescribedMotion(Model):
    """Flange moved along ``s(t) = s0 + v0·t + a·sin(2π f t)``, whatever the force.

    So the velocity is ``v0 + 2π f a cos(2π f t)``: a constant sliding velocity (``a = 0``),
    a harmonic stroke (``v0 = 0``) or a velocity oscillating around a mean (both).

    Connectors
        ``flange``: :class:`TranslationalFlange`.
    Parameters
        ``s0`` [m], ``v0`` [m/s], ``a`` [m] (amplitude), ``f`` [Hz] (frequency).
    """

    s0 = Parameter(0.0, unit="m", description="position at t = 0")
    v0 = Parameter(0.0, unit="m/s", description="constant velocity")
    a = Parameter(0.0, unit="m", description="amplitude of the harmonic part")
    f = Parameter(1.0, unit="Hz", min=0.0, description="frequency of the harmonic part")
    flange = TranslationalFlange()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.s == self.s0 + self.v0 * time + self.a * sin(2.0 * pi * self.f * time)

    @staticmethod
    def velocity(t: float, v0: float, a: float, f: float) -> float:
        """The prescribed velocity at time ``t`` (for tests and plots)."""
        return v0 + 2.0 * pi * f * a * cos(2.0 * pi * f * t)


class PrescribedForce(Model):
    """Force ``F(t) = F·min(t/t_ramp, 1)`` pushing the connected component in ``+s``.

    A ramp from 0 to ``F`` in ``t_ramp``, then held. The source is massless, so
    ``flange.f = −F(t)``: the connected component receives ``+F(t)``.

    Connectors
        ``flange``: :class:`TranslationalFlange`.
    Parameters
        ``F`` [N]: final force; ``t_ramp`` [s]: ramp duration, > 0.
    """

    F = Parameter(0.0, unit="N", description="final force")
    t_ramp = Parameter(1.0, unit="s", min=0.0, description="ramp duration")
    flange = TranslationalFlange()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.f == -self.F * min(time / self.t_ramp, 1.0)


class PrescribedAngle(Model):
    """Rotational flange held at the angle ``phi`` (a valve disc angle set from outside).

    Connectors
        ``flange``: :class:`RotationalFlange`; any torque is absorbed.
    Parameters
        ``phi`` [rad]: angle (for the valve: 0 closed, π/2 fully open).
    """

    phi = Parameter(0.0, unit="rad")
    flange = RotationalFlange()

    def equations(self) -> Iterator[Equation]:
        yield self.flange.phi == self.phi
