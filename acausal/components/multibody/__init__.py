"""A small spatial multibody library (after Modelica.Mechanics.MultiBody).

Components connect through :class:`acausal.connectors.Frame` (position ``r_0``, orientation
``R`` world → frame, cut force ``f`` and torque ``t`` resolved in the frame, positive into
the component). Trees are built from joints that compute ``frame_b`` from ``frame_a``;
kinematic loops are closed with a :class:`Spherical` joint, which does not relate
orientations. Bodies take gravity from the enclosing :class:`World`.

Components
----------
World, Fixed, FixedTranslation, Body
    Parts (:mod:`.parts`).
Revolute, Prismatic, Universal, Spherical
    Joints (:mod:`.joints`).
planar_rotation, resolve1, resolve2, relative_rotation, angular_velocity, unit_axis,
axis_vector
    Orientation helpers (:mod:`.frames`).

Notes
-----
Rotation matrices make many equation coefficients configuration-dependent (``cos φ``) or
parameter expressions that are zero for axis-aligned joints. Two compiler behaviours matter
for loops (see tests/test_multibody.py): under the default ``"permissive"`` solvability rule
tearing may divide by a rotation entry that vanishes (the planar four-bar fails with NaN;
``CompileOptions(solvability="conservative")`` works), and a parameter coefficient that is zero
at its default value counts as solvable under either rule (the actuator linkage works with
the default rule, not with the conservative one). Check the initialization of a new loop.
"""

from acausal.components.multibody.frames import (
    angular_velocity,
    axis_vector,
    planar_rotation,
    relative_rotation,
    resolve1,
    resolve2,
    unit_axis,
)
from acausal.components.multibody.joints import Prismatic, Revolute, Spherical, Universal
from acausal.components.multibody.parts import Body, Fixed, FixedTranslation, World, find_world

__all__ = [
    "World", "Fixed", "FixedTranslation", "Body", "find_world",
    "Revolute", "Prismatic", "Universal", "Spherical",
    "planar_rotation", "resolve1", "resolve2", "relative_rotation", "angular_velocity",
    "unit_axis", "axis_vector",
]
