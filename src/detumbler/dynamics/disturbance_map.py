"""Disturbance map of the (q2, q3) plane, after Dubowsky and Torres (beyond the paper).

With q1 and the wrist fixed, a joint motion ``dq = (dq2, dq3)`` turns the
free-floating platform by ``J_omega(q)[:, (2, 3)] dq`` (the angular rows of
the generalized Jacobian, zero momentum). The platform rotation per radian
of joint motion in direction ``u`` (``|u| = 1``) is ``|J u|``; over all
directions it ranges between the singular values ``sigma_min <= |J u| <=
sigma_max`` of the ``3 x 2`` block, and the least-turning direction is the
right singular vector of ``sigma_min``. A path that follows that direction
field turns the platform least, point by point.

For detumbler's arm the block has rank one: q2 and q3 turn about parallel
axes, so the arm's angular momentum from (q2, q3) motion always lies along
that axis, and so does the platform's response. ``sigma_min`` is zero (to
rounding) everywhere: the least-turning direction is a reaction null space,
a motion of (q2, q3) that does not turn the platform at all, and the map's
content is ``sigma_max`` (the rotation per radian in any other direction is
``sigma_max |sin(angle to the null direction)|``) with the null field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import InvalidInputError
from detumbler.params import lock_wrist

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DisturbanceMap:
    """The map on a grid of the (q2, q3) plane.

    Attributes:
        q1: the fixed q1 [rad].
        q2: ``(n2,)`` grid of q2 [rad].
        q3: ``(n3,)`` grid of q3 [rad].
        valid: ``(n3, n2)`` mask of eqs. (27)-(29) (``0 <= q2 + q3 <= pi``).
        sigma_min: ``(n3, n2)`` least platform rotation per radian of joint
            motion [rad/rad] (``nan`` outside the valid set).
        sigma_max: ``(n3, n2)`` largest one [rad/rad].
        direction: ``(n3, n2, 2)`` unit least-turning direction ``(dq2, dq3)``
            (sign arbitrary).
    """

    q1: float
    q2: Array
    q3: Array
    valid: NDArray[np.bool_]
    sigma_min: Array
    sigma_max: Array
    direction: Array


def disturbance_map(q1: float = 0.0, resolution: int = 61) -> DisturbanceMap:
    """Compute the map over ``q2 in [0, pi]``, ``q3 in [-pi, pi]``, wrist at (0, pi/2, 0).

    Args:
        q1: the fixed first joint angle [rad].
        resolution: grid points per axis, in [3, 1001].

    Returns:
        :class:`DisturbanceMap`.

    Raises:
        InvalidInputError: a non-finite ``q1`` or a resolution out of range.
    """
    from detumbler.dynamics.generalized_jacobian import paper_base_jacobians

    if not math.isfinite(q1):
        raise InvalidInputError(f"q1 must be finite [rad], got {q1}")
    is_int = isinstance(resolution, int | np.integer) and not isinstance(resolution, bool)
    if not is_int or not 3 <= resolution <= 1001:
        raise InvalidInputError(f"resolution must be an integer in [3, 1001], got {resolution!r}")
    n = int(resolution)
    q2 = np.linspace(0.0, math.pi, n)
    q3 = np.linspace(-math.pi, math.pi, 2 * n - 1)
    G2, G3 = np.meshgrid(q2, q3)
    valid = (G2 + G3 >= -1e-12) & (G2 + G3 <= math.pi + 1e-12)
    Q = np.column_stack([np.full(G2.size, q1), G2.ravel(), G3.ravel()])
    J = paper_base_jacobians(lock_wrist(Q))[:, 3:, 1:3]  # (m, 3, 2): omega per (dq2, dq3)
    _, s, Vt = np.linalg.svd(J)
    shape = G2.shape
    smin = np.where(valid, s[:, 1].reshape(shape), np.nan)
    smax = np.where(valid, s[:, 0].reshape(shape), np.nan)
    direction = Vt[:, 1, :].reshape(*shape, 2)
    return DisturbanceMap(float(q1), q2, q3, valid, smin, smax, direction)
