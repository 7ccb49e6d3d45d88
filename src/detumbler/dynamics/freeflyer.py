"""Free-floating base: the robot in orbit, with the platform free to move.

The floating model is Pinocchio's free-flyer root carrying platform and panels
(:func:`detumbler.model.robot.load_robot` with ``base="floating"``). Its
configuration is ``q = [p, quat, q_arm]`` (``(13,)``: position [m] of the
platform frame in the world, unit quaternion ``(x, y, z, w)``, six joint angles
[rad]) and its velocity ``v = [v_b, omega_b, v_arm]`` (``(12,)``), where the
base twist ``(v_b, omega_b)`` is expressed in the *platform* frame, as
Pinocchio's free-flyer joint defines it.

With no gravity and no external force, total linear and angular momentum are
conserved; joint torques are internal. This module holds the helpers the
simulation and its tests need: momentum about the world origin, the base twist
that makes the total momentum zero, the configuration rate of the free-flyer,
and a copy of the model with a heavier platform (the fixed-base limit).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector, positive

Array = NDArray[np.float64]
NQ_BASE, NV_BASE = 7, 6
PLATFORM_JOINT = 1
"""Index of the free-flyer joint (the platform body) in the floating ``pin.Model``."""


def momentum(model: Any, data: Any, q: ArrayLike, v: ArrayLike) -> Array:
    """Total momentum of the robot about the world origin.

    Args:
        model: floating ``pin.Model``.
        data: its ``pin.Data``.
        q: configuration ``(13,)``.
        v: velocity ``(12,)``.

    Returns:
        ``(6,)`` array ``[p; L_O]``: linear momentum [kg m/s] and angular
        momentum about the world origin [kg m^2/s], both in world axes.
    """
    import pinocchio as pin

    qv = as_vector("q", q, model.nq)
    vv = as_vector("v", v, model.nv)
    hg = pin.computeCentroidalMomentum(model, data, qv, vv)  # at the CoM, world axes
    com = pin.centerOfMass(model, data, qv)
    p = np.asarray(hg.linear, dtype=float)
    return np.concatenate([p, np.asarray(hg.angular) + np.cross(com, p)])


def zero_momentum_velocity(model: Any, data: Any, q: ArrayLike, v_arm: ArrayLike) -> Array:
    """Full velocity whose base twist cancels the arm's momentum.

    Solves ``A_g(q) v = 0`` for the base twist, with ``A_g`` the centroidal
    momentum matrix (Pinocchio's ``ccrba``).

    Args:
        model: floating ``pin.Model``.
        data: its ``pin.Data``.
        q: configuration ``(13,)``.
        v_arm: joint velocities ``(nv - 6,)`` [rad/s].

    Returns:
        ``(nv,)`` velocity ``[v_b, omega_b, v_arm]`` with zero total momentum.
    """
    import pinocchio as pin

    qv = as_vector("q", q, model.nq)
    va = as_vector("v_arm", v_arm, model.nv - NV_BASE)
    Ag = np.asarray(pin.ccrba(model, data, qv, np.zeros(model.nv)))
    v_base = np.linalg.solve(Ag[:, :NV_BASE], -Ag[:, NV_BASE:] @ va)
    return np.concatenate([v_base, va])


def configuration_rate(q: Array, v: Array) -> Array:
    """Time derivative ``(13,)`` of the free-flyer configuration.

    ``dp/dt = R v_b`` and ``d quat/dt = quat * (omega_b, 0) / 2`` (quaternion
    product, body-frame angular velocity); joint angles change at ``v_arm``.

    Args:
        q: configuration ``(13,)``; the quaternion is used as given (normalise first).
        v: velocity ``(12,)``.
    """
    xyz, w = q[3:6], q[6]
    omega = v[3:6]
    R = _rotation(q[3:7])
    dquat = 0.5 * np.concatenate([w * omega + np.cross(xyz, omega), [-xyz @ omega]])
    return np.concatenate([R @ v[:3], dquat, v[NV_BASE:]])


def normalized(q: Array) -> Array:
    """Copy of ``q`` with its quaternion scaled to unit norm."""
    out = np.array(q, dtype=float)
    out[3:7] /= np.linalg.norm(out[3:7])
    return out


def with_heavier_platform(model: Any, factor: float) -> Any:
    """Copy of a floating model whose platform mass and inertia are ``factor`` times larger.

    The platform's centre of mass stays where it is, so as ``factor`` grows
    the platform stops moving and the arm's motion tends to the fixed-base one.

    Args:
        model: floating ``pin.Model`` (not modified).
        factor: scale of the platform body's mass and rotational inertia (> 0).

    Returns:
        A new ``pin.Model``.
    """
    import pinocchio as pin

    f = positive("factor", factor)
    heavy = pin.Model(model)
    Y = model.inertias[PLATFORM_JOINT]
    heavy.inertias[PLATFORM_JOINT] = pin.Inertia(f * Y.mass, Y.lever, f * Y.inertia)
    return heavy


def _rotation(quat: Array) -> Array:
    """Rotation matrix ``(3, 3)`` of a unit quaternion ``(x, y, z, w)``."""
    x, y, z, w = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
