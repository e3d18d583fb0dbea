"""Frames fixed in the world, rigid connections and rigid bodies.

Conventions as in Modelica MultiBody: ``frame.R`` maps world coordinates to frame coordinates
(``v_frame = R v_world``), the cut force ``f`` and cut torque ``t`` are resolved in the frame
and positive *into* the component (they act on the component).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import casadi as ca
import numpy as np

from acausal.components.multibody.frames import angular_velocity, resolve1
from acausal.connectors import Frame
from acausal.errors import ModelDefinitionError
from acausal.lang import Eq, Model, Parameter, Variable, der

__all__ = ["World", "Fixed", "FixedTranslation", "Body", "find_world"]


class World(Model):
    """Inertial frame and gravity field (Modelica ``MultiBody.World``, uniform gravity only).

    Every :class:`Body` takes its gravity from the nearest ``World`` declared in an enclosing
    model (the role of Modelica's ``inner world``), so a model with bodies needs exactly one
    ``World`` at its level or above.

    Connectors
    ----------
    frame_b : Frame
        The world frame: ``r_0 = 0``, ``R = I``.

    Parameters
    ----------
    g : Parameter, shape 3 [m/s2]
        Gravity acceleration vector resolved in the world frame (default ``(0, -9.81, 0)``:
        gravity along −y, as in Modelica).

    Notes
    -----
    No states. Laws: ``frame_b.r_0 = 0``, ``frame_b.R = I`` (the cut force and torque at
    ``frame_b`` are the reactions of the ground, determined by the connected components).
    """

    g = Parameter(default=[0.0, -9.81, 0.0], shape=3, unit="m/s2",
                  description="gravity acceleration, resolved in world")
    frame_b = Frame()

    def equations(self) -> Iterator[Any]:
        yield Eq(self.frame_b.r_0, np.zeros(3))
        yield Eq(self.frame_b.R, np.eye(3))


class Fixed(Model):
    """A frame fixed in the world at position ``r`` (Modelica ``Parts.Fixed``).

    Connectors
    ----------
    frame_b : Frame
        ``r_0 = r``, ``R = I`` (axes parallel to the world axes).

    Parameters
    ----------
    r : Parameter, shape 3 [m]
        Position of ``frame_b`` resolved in the world frame (default 0).

    Notes
    -----
    No states. Laws: ``frame_b.r_0 = r``, ``frame_b.R = I``.
    """

    r = Parameter(default=[0.0, 0.0, 0.0], shape=3, unit="m",
                  description="position of frame_b, resolved in world")
    frame_b = Frame()

    def equations(self) -> Iterator[Any]:
        yield self.frame_b.r_0 == self.r
        yield Eq(self.frame_b.R, np.eye(3))


class FixedTranslation(Model):
    """Massless rigid rod: frame_b is frame_a translated by ``r`` (``Parts.FixedTranslation``).

    Connectors
    ----------
    frame_a, frame_b : Frame
        The two ends; ``frame_b`` has the orientation of ``frame_a``.

    Parameters
    ----------
    r : Parameter, shape 3 [m]
        Vector from frame_a to frame_b, resolved in frame_a.

    Notes
    -----
    No states. Laws (kinematics, then the force and torque balance of a massless part)::

        frame_b.r_0 = frame_a.r_0 + frame_a.Rᵀ r
        frame_b.R   = frame_a.R
        0 = frame_a.f + frame_b.f
        0 = frame_a.t + frame_b.t + r × frame_b.f
    """

    r = Parameter(default=[0.0, 0.0, 0.0], shape=3, unit="m",
                  description="vector from frame_a to frame_b, resolved in frame_a")
    frame_a = Frame()
    frame_b = Frame()

    def equations(self) -> Iterator[Any]:
        a, b = self.frame_a, self.frame_b
        yield b.r_0 == a.r_0 + resolve1(a.R, self.r)
        yield b.R == a.R
        yield a.f + b.f == 0
        yield a.t + b.t + ca.cross(self.r, b.f) == 0


def find_world(component: Any) -> World:
    """The :class:`World` that ``component`` sees (Modelica's ``outer world`` lookup).

    Walks up from the component's parent to the top and returns the first ``World`` that is
    a direct sub-component of one of these models.

    Raises
    ------
    acausal.errors.ModelDefinitionError
        If there is no ``World`` or more than one at the same level.
    """
    node = getattr(component, "_parent", None)
    while node is not None:
        worlds = [c for c in getattr(node, "_children", []) if isinstance(c, World)]
        if len(worlds) > 1:
            names = ", ".join(w._path for w in worlds)
            raise ModelDefinitionError(
                f"{component._path}: more than one World in {node._path or '<top>'} "
                f"({names}); a model may contain only one World per level")
        if worlds:
            return worlds[0]
        node = getattr(node, "_parent", None)
    raise ModelDefinitionError(
        f"{component._path} ({type(component).__name__}) needs a World component in an "
        "enclosing model for its gravity field: add `world = World()` to the model")


class Body(Model):
    """Rigid body with mass, centre of mass and inertia (Modelica ``Parts.Body``).

    Newton–Euler equations written at ``frame_a``; gravity comes from the enclosing
    :class:`World`. The orientation and position of ``frame_a`` must be determined by the
    joints the body is attached to (a free body needs a joint with six degrees of freedom,
    which this library does not provide); the body's own velocities are therefore declared
    ``state_select="avoid"`` so that the joint coordinates become the states.

    Connectors
    ----------
    frame_a : Frame
        Body-fixed frame; the body is rigidly attached to it.

    Parameters
    ----------
    m : Parameter [kg]
        Mass (≥ 0).
    r_CM : Parameter, shape 3 [m]
        Centre of mass relative to frame_a, resolved in frame_a.
    I : Parameter, shape (3, 3) [kg m2]
        Inertia tensor about the centre of mass, resolved in frame_a (symmetric).

    Variables
    ---------
    v_0 : shape 3 [m/s]
        Velocity of the frame_a origin, resolved in world (``der(frame_a.r_0)``).
    w_a : shape 3 [rad/s]
        Angular velocity of frame_a resolved in frame_a (from ``skew(w_a) = R der(R)ᵀ``).

    Notes
    -----
    States: none of its own when attached to joints (the compiler picks the joint
    coordinates). Laws, with ``a_0 = der(v_0)``, ``z_a = der(w_a)``, ``g_0`` the world's
    gravity::

        f = m (R (a_0 − g_0) + z_a × r_CM + w_a × (w_a × r_CM))
        t = I z_a + w_a × (I w_a) + r_CM × f
    """

    m = Parameter(default=1.0, unit="kg", min=0.0, description="mass")
    r_CM = Parameter(default=[0.0, 0.0, 0.0], shape=3, unit="m",
                     description="centre of mass relative to frame_a, resolved in frame_a")
    I = Parameter(default=np.zeros((3, 3)).tolist(), shape=(3, 3), unit="kg.m2",  # noqa: E741
                  description="inertia tensor about the centre of mass, resolved in frame_a")
    frame_a = Frame()
    v_0 = Variable(start=0.0, shape=3, unit="m/s", state_select="avoid",
                   description="velocity of frame_a, resolved in world")
    w_a = Variable(start=0.0, shape=3, unit="rad/s", state_select="avoid",
                   description="angular velocity of frame_a, resolved in frame_a")

    def equations(self) -> Iterator[Any]:
        fa = self.frame_a
        g_0 = find_world(self).g
        R = fa.R
        yield self.v_0 == der(fa.r_0)
        yield self.w_a == angular_velocity(R, der(R))
        a_0 = der(self.v_0)
        z_a = der(self.w_a)
        w, r_cm = self.w_a, self.r_CM
        yield fa.f == self.m * (ca.mtimes(R, a_0 - g_0) + ca.cross(z_a, r_cm)
                                + ca.cross(w, ca.cross(w, r_cm)))
        yield fa.t == (ca.mtimes(self.I, z_a) + ca.cross(w, ca.mtimes(self.I, w))
                       + ca.cross(r_cm, fa.f))
