"""Shared hybrid building blocks of the standard library: the Coulomb friction mode logic.

:class:`PartialFriction` is Modelica's ``PartialFriction`` (Otter, Elmqvist, Mattsson,
"Hybrid modeling in Modelica based on the synchronous data flow principle", CACSD 1999),
written with acausal's discrete variables: the friction element is in one of the modes
*forward* sliding, *stuck* or *backward* sliding (or *free*, not in contact), decided at
events from ``pre(mode)``. The structure of the equations never changes between modes: a
path parameter ``sa`` stands for the friction force while stuck and for the acceleration
(shifted by the maximum static friction force) while sliding, and the stuck mode constrains
the *acceleration* to zero (not the velocity), so the velocity stays a state and the index
of the DAE is the same in every mode.

The translational :class:`~acausal.library.translational.MassWithFriction`, the rotational
:class:`~acausal.library.rotational.BearingFriction` and
:class:`~acausal.library.rotational.Clutch` are built on it.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import casadi as ca

from acausal.lang import Constant, Equation, Model, Variable
from acausal.lang.events import Discrete, pre
from acausal.math import if_else, noEvent

__all__ = ["PartialFriction", "FORWARD", "STUCK", "BACKWARD", "FREE", "UNKNOWN"]

#: Modes of :class:`PartialFriction` (the values of Modelica's ``mode``).
FORWARD, STUCK, BACKWARD, FREE, UNKNOWN = 1, 0, -1, 2, 3


def _any(*items: Any) -> Any:
    """Logical or of Boolean expressions."""
    out = items[0]
    for x in items[1:]:
        out = ca.logic_or(out, x)
    return out


def _all(*items: Any) -> Any:
    """Logical and of Boolean expressions."""
    out = items[0]
    for x in items[1:]:
        out = ca.logic_and(out, x)
    return out


class PartialFriction(Model, partial=True):
    """Mode logic of Coulomb friction with stiction (after Modelica's ``PartialFriction``).

    A subclass defines the relative velocity ``v`` and acceleration ``a`` between the
    friction surfaces and the friction force ``f`` (positive against ``v``), and yields
    :meth:`friction_equations` and ``f == self.friction_force(forward, backward)``.

    Modes (``mode``): 1 *forward* sliding, 0 *stuck*, -1 *backward* sliding, 2 *free* (not
    in contact), 3 unknown (before the start event). In every mode the same equations hold,
    with mode-dependent coefficients:

    * stuck (``locked``): ``a = 0`` and ``f = sa`` (the path parameter is the force that
      keeps the surfaces together);
    * forward: ``a = sa - f0_max``, ``f = forward``; backward: ``a = sa + f0_max``,
      ``f = backward``; free: ``a = sa``, ``f = 0``.

    Transitions, from ``pre(mode)`` at each step of the event iteration (``sa`` then comes
    from the configuration of ``pre(mode)``, since acausal re-solves the continuous part
    after every step):

    * stuck: *start forward* when ``sa > f0_max``, *start backward* when ``sa < -f0_max``,
      else stay stuck (the test uses the sticking force, never a sliding configuration);
    * forward: stuck when ``v <= 0`` with ``a <= 0`` (the velocity has come back to zero;
      the next step then tests the sticking force, so a reversal goes through one stuck
      step); backward likewise with ``v >= 0``, ``a >= 0``; the acceleration test
      (``noEvent``) keeps a mode that has just started from rest (``v`` still 0, ``a``
      pointing away) from stopping at once;
    * free or unknown: forward if ``v > 0``, backward if ``v < 0``, else stuck; free
      whenever the subclass's ``free`` holds.

    Between events the modes are frozen; the zero crossings ``sa > f0_max``, ``sa < -f0_max``
    (while stuck) and ``v <= 0``, ``v >= 0`` (while sliding) end a mode.

    Difference from Modelica: there ``startForward``/``startBackward`` are Boolean variables
    that stay true while the velocity is still zero, and a sliding mode is entered only
    when the crossing ``v > 0`` is seen; a crossing that starts exactly at zero is not one
    that a root finder reports, so here a start from rest enters the sliding mode at once
    (the local ``start_forward``/``start_backward`` of :meth:`friction_equations`), and
    Modelica's ``v_small`` (the threshold for a direct reversal) is not needed.

    Discrete variables
        ``mode`` (integer, start 3 = unknown), ``locked`` (boolean: stuck).
    Continuous variables
        ``sa``: the path parameter.
    """

    sa = Variable(unit="1", description="path parameter of the friction characteristic")
    # Modelica's unitForce/unitAcceleration: the path parameter is dimensionless, so the
    # mode equations convert it explicitly (rotational subclasses: N.m and rad/s2)
    unit_force = Constant(1.0, unit="N", description="1 N: force of the path parameter")
    unit_acceleration = Constant(1.0, unit="m/s2",
                                 description="1 m/s2: acceleration of the path parameter")
    locked = Discrete(False, kind="boolean", description="stuck")
    mode = Discrete(UNKNOWN, kind="integer",
                    description="1 forward, 0 stuck, -1 backward, 2 free, 3 unknown")

    def friction_equations(self, v: Any, a: Any, f0_max: Any,
                           free: Any = False) -> Iterator[Equation]:
        """The mode logic and the acceleration equation.

        ``v``, ``a``: relative velocity and acceleration of the friction surfaces;
        ``f0_max``: the largest friction force while stuck (stiction, at least the Coulomb
        force of sliding); ``free``: a Boolean expression, true while the surfaces are not in
        contact (``False``: always in contact).
        """
        pm = pre(self.mode)
        sa = self.sa
        f0 = f0_max / self.unit_force
        start_forward = _all(pm == STUCK, sa > f0)
        start_backward = _all(pm == STUCK, sa < -f0)
        stop_forward = _all(v <= 0, noEvent(a <= 0))
        stop_backward = _all(v >= 0, noEvent(a >= 0))
        from_rest = if_else(v > 0, FORWARD, if_else(v < 0, BACKWARD, STUCK))
        mode = if_else(
            start_forward, FORWARD, if_else(
                start_backward, BACKWARD, if_else(
                    pm == FORWARD, if_else(stop_forward, STUCK, FORWARD), if_else(
                        pm == BACKWARD, if_else(stop_backward, STUCK, BACKWARD), if_else(
                            pm == STUCK, STUCK, from_rest)))))
        if free is not False:
            mode = if_else(free, FREE, mode)
        yield self.mode == mode
        yield self.locked == (self.mode == STUCK)
        m = self.mode
        yield a == self.unit_acceleration * if_else(
            self.locked, 0.0, if_else(m == FORWARD, sa - f0,
                                      if_else(m == BACKWARD, sa + f0, sa)))

    def friction_force(self, forward: Any, backward: Any) -> Any:
        """The friction force ``f``: ``sa`` while stuck, ``forward`` while sliding forward,
        ``backward`` while sliding backward, 0 while free (or before the start event)."""
        m = self.mode
        return if_else(self.locked, self.sa * self.unit_force,
                       if_else(m == FORWARD, forward, if_else(m == BACKWARD, backward, 0.0)))
