"""Joints: revolute, prismatic, universal and the spherical loop-cut joint.

A joint of the tree computes ``frame_b``'s position and orientation from ``frame_a`` and its
joint coordinates, and transmits the cut force and torque back (massless joint). Kinematic
loops are closed by a :class:`Spherical` joint, which does *not* relate the orientations of
its two frames (both are already determined along the two branches of the loop), so no
orientation equation is redundant. This is Modelica MultiBody's "cut joint" rule without the
overdetermined-connector machinery.

Joint axes are parameters (symbols, changeable without recompiling), as in Modelica
MultiBody, so the rotation matrices are full 3×3 expressions. This matters for the structure:
with numeric axes a planar mechanism's out-of-plane equations decouple exactly (a loop closed
by a spherical joint splits into 2 + 1 position unknowns, and with the compiler's block-wise
dummy-derivative selection a prismatic coordinate can end up in a block of its own, where its
``state_select`` is not seen); with parameter axes the three loop-closure equations stay one
coupled system and the state-selection hints apply.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import casadi as ca

from acausal.components.multibody.frames import (
    axis_vector,
    planar_rotation,
    relative_rotation,
    resolve1,
)
from acausal.connectors import Frame, RotationalFlange, TranslationalFlange
from acausal.lang import Model, Parameter, StructuralParameter, Variable, der

__all__ = ["Revolute", "Prismatic", "Universal", "Spherical"]


def _rigid_transmission(a: Frame, b: Frame, R_rel: ca.SX,  # noqa: N803 - matrix name
                        r_rel_a: Any = None) -> list[Any]:
    """Force/torque balance of a massless joint: frame_a takes what frame_b transmits.

    ``r_rel_a`` is the vector from frame_a to frame_b resolved in frame_a (None: coincident).
    """
    f_b_a = resolve1(R_rel, b.f)
    t_b_a = resolve1(R_rel, b.t)
    eqs = [a.f + f_b_a == 0]
    if r_rel_a is None:
        eqs.append(a.t + t_b_a == 0)
    else:
        eqs.append(a.t + t_b_a + ca.cross(ca.SX(r_rel_a), f_b_a) == 0)
    return eqs


class Revolute(Model):
    """Revolute joint: frame_b rotates about the axis ``n`` of frame_a by the angle ``phi``.

    Connectors
    ----------
    frame_a, frame_b : Frame
        The two sides; their origins coincide.
    axis : RotationalFlange, only if ``use_axis=True``
        Drives or loads the joint: ``axis.phi = phi`` and ``axis.tau`` is the torque applied
        about ``n`` (acting on frame_b, reaction on frame_a). Without it the joint is free
        (no torque about the axis).

    Parameters
    ----------
    n : Parameter, shape 3 [1]
        Axis of rotation resolved in frame_a (= in frame_b); normalised. Default ``(0, 0, 1)``.
    use_axis : structural bool
        Add the ``axis`` flange (default False).
    state_select : structural str
        State-selection hint of ``phi`` and ``w`` (default ``"prefer"``).

    Variables
    ---------
    phi : [rad]
        Rotation angle of frame_b relative to frame_a (start 0).
    w : [rad/s]
        ``der(phi)``.
    tau : [N m]
        Driving torque about the axis (``= axis.tau``, zero without the flange).

    Notes
    -----
    States: ``phi``, ``w`` (preferred). Laws, with ``R_rel = planar_rotation(n, phi)``::

        frame_b.r_0 = frame_a.r_0,     frame_b.R = R_rel frame_a.R
        0 = frame_a.f + R_relᵀ frame_b.f,  0 = frame_a.t + R_relᵀ frame_b.t
        tau = −n · frame_b.t,          w = der(phi)
    """

    n = Parameter(default=[0.0, 0.0, 1.0], shape=3, unit="1",
                  description="axis of rotation, resolved in frame_a")
    use_axis = StructuralParameter(False, type=bool, description="add the axis flange")
    state_select = StructuralParameter("prefer", type=str,
                                       description="state_select of phi and w")
    frame_a = Frame()
    frame_b = Frame()

    def setup(self) -> None:
        self.declare("phi", Variable(start=0.0, unit="rad", state_select=self.state_select,
                                     description="rotation angle frame_a -> frame_b"))
        self.declare("w", Variable(start=0.0, unit="rad/s", state_select=self.state_select,
                                   description="relative angular velocity"))
        self.declare("tau", Variable(start=0.0, unit="N.m", description="driving torque"))
        if self.use_axis:
            self.declare("axis", RotationalFlange())

    def equations(self) -> Iterator[Any]:
        a, b = self.frame_a, self.frame_b
        R_rel = planar_rotation(self.n, self.phi)
        yield b.r_0 == a.r_0
        yield b.R == ca.mtimes(R_rel, a.R)
        yield from _rigid_transmission(a, b, R_rel)
        yield self.tau == -ca.dot(axis_vector(self.n), b.t)
        yield der(self.phi) == self.w
        if self.use_axis:
            yield self.axis.phi == self.phi
            yield self.axis.tau == self.tau
        else:
            yield self.tau == 0.0


class Prismatic(Model):
    """Prismatic joint: frame_b translates along the axis ``n`` of frame_a by ``s``.

    Connectors
    ----------
    frame_a, frame_b : Frame
        The two sides; ``frame_b`` keeps the orientation of ``frame_a``.
    axis : TranslationalFlange, only if ``use_axis=True``
        Drives or loads the joint: ``axis.s = s`` and ``axis.f`` is the force applied along
        ``n`` (acting on frame_b, reaction on frame_a). Without it the joint is free.

    Parameters
    ----------
    n : Parameter, shape 3 [1]
        Direction of translation resolved in frame_a; normalised. Default ``(1, 0, 0)``.
    use_axis : structural bool
        Add the ``axis`` flange (default False).
    state_select : structural str
        State-selection hint of ``s`` and ``v`` (default ``"prefer"``).

    Variables
    ---------
    s : [m]
        Relative position of frame_b along ``n`` (start 0).
    v : [m/s]
        ``der(s)``.
    f : [N]
        Driving force along the axis (``= axis.f``, zero without the flange).

    Notes
    -----
    States: ``s``, ``v`` (preferred). Laws::

        frame_b.r_0 = frame_a.r_0 + frame_a.Rᵀ (n s),   frame_b.R = frame_a.R
        0 = frame_a.f + frame_b.f,   0 = frame_a.t + frame_b.t + (n s) × frame_b.f
        f = −n · frame_b.f,          v = der(s)
    """

    n = Parameter(default=[1.0, 0.0, 0.0], shape=3, unit="1",
                  description="axis of translation, resolved in frame_a")
    use_axis = StructuralParameter(False, type=bool, description="add the axis flange")
    state_select = StructuralParameter("prefer", type=str,
                                       description="state_select of s and v")
    frame_a = Frame()
    frame_b = Frame()

    def setup(self) -> None:
        self.declare("s", Variable(start=0.0, unit="m", state_select=self.state_select,
                                   description="relative position along n"))
        self.declare("v", Variable(start=0.0, unit="m/s", state_select=self.state_select,
                                   description="relative velocity along n"))
        self.declare("f", Variable(start=0.0, unit="N", description="driving force"))
        if self.use_axis:
            self.declare("axis", TranslationalFlange())

    def equations(self) -> Iterator[Any]:
        a, b = self.frame_a, self.frame_b
        e = axis_vector(self.n)
        r_rel = e * self.s
        yield b.r_0 == a.r_0 + resolve1(a.R, r_rel)
        yield b.R == a.R
        yield from _rigid_transmission(a, b, ca.SX.eye(3), r_rel)
        yield self.f == -ca.dot(e, b.f)
        yield der(self.s) == self.v
        if self.use_axis:
            yield self.axis.s == self.s
            yield self.axis.f == self.f
        else:
            yield self.f == 0.0


class Universal(Model):
    """Universal (Cardan) joint: rotation ``phi_a`` about ``n_a``, then ``phi_b`` about ``n_b``.

    Connectors
    ----------
    frame_a, frame_b : Frame
        The two sides; their origins coincide.

    Parameters
    ----------
    n_a : Parameter, shape 3 [1]
        First axis, resolved in frame_a. Default ``(0, 0, 1)``.
    n_b : Parameter, shape 3 [1]
        Second axis, resolved in frame_b (fixed in the intermediate cross); must not be
        parallel to ``n_a`` (usually orthogonal to it). Default ``(1, 0, 0)``.
    state_select : structural str
        State-selection hint of the angles and rates (default ``"prefer"``).

    Variables
    ---------
    phi_a, phi_b : [rad]
        The two joint angles (start 0).
    w_a, w_b : [rad/s]
        Their derivatives.

    Notes
    -----
    States: ``phi_a, w_a, phi_b, w_b`` in a tree; in a loop the compiler keeps what the loop
    leaves free. Laws, with ``R_rel = planar_rotation(n_b, phi_b) planar_rotation(n_a, phi_a)``::

        frame_b.r_0 = frame_a.r_0,         frame_b.R = R_rel frame_a.R
        0 = frame_a.f + R_relᵀ frame_b.f,  0 = frame_a.t + R_relᵀ frame_b.t
        0 = n_a · frame_a.t,  0 = n_b · frame_b.t   (no torque about either axis)
        w_a = der(phi_a),     w_b = der(phi_b)
    """

    n_a = Parameter(default=[0.0, 0.0, 1.0], shape=3, unit="1",
                    description="first axis, resolved in frame_a")
    n_b = Parameter(default=[1.0, 0.0, 0.0], shape=3, unit="1",
                    description="second axis, resolved in frame_b")
    state_select = StructuralParameter("prefer", type=str,
                                       description="state_select of the angles and rates")
    frame_a = Frame()
    frame_b = Frame()

    def setup(self) -> None:
        for name, unit, what in (("phi_a", "rad", "angle about n_a"),
                                 ("phi_b", "rad", "angle about n_b"),
                                 ("w_a", "rad/s", "der(phi_a)"), ("w_b", "rad/s", "der(phi_b)")):
            self.declare(name, Variable(start=0.0, unit=unit, state_select=self.state_select,
                                        description=what))

    def equations(self) -> Iterator[Any]:
        a, b = self.frame_a, self.frame_b
        R_rel = ca.mtimes(planar_rotation(self.n_b, self.phi_b),
                          planar_rotation(self.n_a, self.phi_a))
        yield b.r_0 == a.r_0
        yield b.R == ca.mtimes(R_rel, a.R)
        yield from _rigid_transmission(a, b, R_rel)
        yield ca.dot(axis_vector(self.n_a), a.t) == 0
        yield ca.dot(axis_vector(self.n_b), b.t) == 0
        yield der(self.phi_a) == self.w_a
        yield der(self.phi_b) == self.w_b


class Spherical(Model):
    """Spherical joint (ball joint) used as the cut joint of a kinematic loop.

    The origins of the two frames coincide; no torque is transmitted, and the orientations
    are *not* related: both must be determined elsewhere (by the two branches of the loop
    that this joint closes). It therefore has no states of its own and cannot be used as the
    only joint between a body and the tree (Modelica's ``Spherical`` with
    ``angles_fixed``/states is not provided).

    Connectors
    ----------
    frame_a, frame_b : Frame
        The two sides of the cut.

    Parameters
    ----------
    None.

    Variables
    ---------
    None beyond the connectors.

    Notes
    -----
    No states. Laws (3 position constraints, 3 + 6 force/torque equations)::

        frame_b.r_0 = frame_a.r_0
        0 = frame_a.f + R_relᵀ frame_b.f      with R_rel = frame_b.R frame_a.Rᵀ
        0 = frame_a.t,   0 = frame_b.t
    """

    frame_a = Frame()
    frame_b = Frame()

    def equations(self) -> Iterator[Any]:
        a, b = self.frame_a, self.frame_b
        R_rel = relative_rotation(a.R, b.R)
        yield b.r_0 == a.r_0
        yield a.f + resolve1(R_rel, b.f) == 0
        yield a.t == 0
        yield b.t == 0
