"""Orientation helpers for the multibody library (after Modelica.Mechanics.MultiBody.Frames).

Conventions (as in Modelica MultiBody): a frame's orientation is the 3×3 rotation matrix
``R`` that maps a vector resolved in the world frame to the same vector resolved in the frame,
``v_frame = R @ v_world``; relative orientations ``R_rel`` map frame_a coordinates to frame_b
coordinates, ``R_b = R_rel @ R_a``.

Every function accepts CasADi SX expressions (and, where it makes sense, plain numbers or
NumPy arrays) and returns SX, so they can be used inside ``equations()``. The joints pass
their axes as parameters (symbols), so the rotation matrices are full 3×3 expressions, as in
Modelica MultiBody; a numeric axis gives exact structural zeros instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

__all__ = [
    "unit_axis",
    "axis_vector",
    "planar_rotation",
    "resolve1",
    "resolve2",
    "relative_rotation",
    "angular_velocity",
]


def unit_axis(n: Sequence[float] | np.ndarray, what: str = "axis") -> np.ndarray:
    """Normalise a numeric 3-vector, rejecting zero or non-finite vectors.

    Parameters
    ----------
    n : sequence of 3 floats
        Axis direction (any non-zero length).
    what : str
        Name used in the error message.

    Returns
    -------
    numpy.ndarray
        The unit vector ``n / |n|`` (shape ``(3,)``), with entries that are zero up to
        rounding set exactly to zero (so that the rotation matrices keep structural zeros).
    """
    try:
        arr = np.asarray(n, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {n!r} must be a numeric 3-vector") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} {n!r} must be a finite 3-vector")
    length = float(np.linalg.norm(arr))
    if length < 1e-12:
        raise ValueError(f"{what} {n!r} must not be the zero vector")
    e = arr / length
    e[np.abs(e) < 1e-15] = 0.0
    return e


def _sx_matrix(a: np.ndarray) -> ca.SX:
    """A numeric matrix as SX (CasADi folds its zero entries away in products)."""
    return ca.SX(ca.DM(a))


def axis_vector(n: Any) -> ca.SX | np.ndarray:
    """Unit vector along ``n``: numeric (``unit_axis``) or symbolic ``n / |n|`` for SX."""
    if isinstance(n, (ca.SX, ca.MX)):
        n = ca.SX(n)
        return n / ca.norm_2(n)
    return unit_axis(n)


def planar_rotation(n: Any, phi: Any) -> ca.SX:
    """Relative orientation of a rotation by ``phi`` about the axis ``n``.

    ``R_rel = e eᵀ + (I − e eᵀ) cos φ − skew(e) sin φ`` with ``e = n/|n|``: frame_b is
    frame_a turned by the angle ``φ`` (right-handed) about ``e``, and ``v_b = R_rel v_a``.
    For ``n = e_z``, ``R_rel = [[c, s, 0], [−s, c, 0], [0, 0, 1]]``.

    Parameters
    ----------
    n : casadi.SX or sequence of 3 floats
        Rotation axis, resolved in frame_a (equal in frame_b); normalised here. A numeric
        axis gives a matrix with exact structural zeros; a symbolic one (a joint's
        ``Parameter``) a full matrix, as in Modelica MultiBody.
    phi : casadi.SX or float
        Rotation angle [rad].

    Returns
    -------
    casadi.SX
        The 3×3 relative rotation matrix.
    """
    e = axis_vector(n)
    c, s = ca.cos(phi), ca.sin(phi)
    if isinstance(e, np.ndarray):
        ee = np.outer(e, e)
        sk = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
        return _sx_matrix(ee) + _sx_matrix(np.eye(3) - ee) * c - _sx_matrix(sk) * s
    ee = ca.mtimes(e, e.T)
    sk = ca.vertcat(ca.horzcat(0, -e[2], e[1]), ca.horzcat(e[2], 0, -e[0]),
                    ca.horzcat(-e[1], e[0], 0))
    return ee + (ca.SX.eye(3) - ee) * c - sk * s


def resolve1(R_rel: Any, v2: Any) -> ca.SX:  # noqa: N803 - matrix name
    """Transform a vector from frame 2 to frame 1: ``v1 = R_relᵀ v2`` (with ``v2 = R_rel v1``)."""
    return ca.mtimes(ca.SX(R_rel).T, ca.SX(v2))


def resolve2(R_rel: Any, v1: Any) -> ca.SX:  # noqa: N803 - matrix name
    """Transform a vector from frame 1 to frame 2: ``v2 = R_rel v1``."""
    return ca.mtimes(ca.SX(R_rel), ca.SX(v1))


def relative_rotation(R_a: Any, R_b: Any) -> ca.SX:  # noqa: N803 - matrix names
    """Relative orientation ``R_rel = R_b R_aᵀ`` of frame_b with respect to frame_a."""
    return ca.mtimes(ca.SX(R_b), ca.SX(R_a).T)


def angular_velocity(R: Any, dR: Any) -> ca.SX:  # noqa: N803 - matrix names
    """Angular velocity of a frame, resolved in that frame, from ``R`` and ``der(R)``.

    With ``v_frame = R v_world``, a vector fixed in the frame satisfies
    ``der(Rᵀ) = skew(ω_world) Rᵀ``, hence ``skew(w) = R der(R)ᵀ`` with ``w = R ω_world``:
    ``w = (R[2,:]·dR[1,:], R[0,:]·dR[2,:], R[1,:]·dR[0,:])`` (Modelica's
    ``Frames.angularVelocity2``).

    Parameters
    ----------
    R : casadi.SX
        3×3 orientation (world → frame).
    dR : casadi.SX
        Its time derivative ``der(R)``.

    Returns
    -------
    casadi.SX
        ``w`` [rad/s], a 3-vector resolved in the frame.
    """
    R, dR = ca.SX(R), ca.SX(dR)
    return ca.vertcat(
        ca.dot(R[2, :], dR[1, :]),
        ca.dot(R[0, :], dR[2, :]),
        ca.dot(R[1, :], dR[0, :]),
    )
