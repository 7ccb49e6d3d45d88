"""The platform's attitude along a timed deployment (beyond the paper).

A free-floating platform at zero momentum turns at ``omega_b = J_omega(q) qd``
(:mod:`detumbler.dynamics.generalized_jacobian`; platform frame). Its
attitude, the unit quaternion ``quat`` (``(x, y, z, w)``, platform frame in
the world, identity at the start), obeys ``d quat/dt = quat * (omega_b, 0) / 2``.
:func:`platform_attitude` integrates that equation along a trajectory with
the classical fourth-order Runge-Kutta method on the trajectory's grid (the
rates sampled at each step's ends and middle), renormalising after each step:
no small-angle approximation. The attitude depends on the path only, not on
its timing, so the same path timed faster ends in the same attitude.

It also reports the peak platform rate and the peak torque the arm exerts on
the platform when the platform is held still (what an attitude controller
that holds the platform must absorb; :func:`detumbler.dynamics.loads.trajectory_loads`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.errors import InvalidInputError

if TYPE_CHECKING:
    from detumbler.dynamics.loads import Loads
    from detumbler.params import RobotParameters
    from detumbler.planning.trajectory import Trajectory

Array = NDArray[np.float64]
Lift = Callable[[Array], Array]

#: Runge-Kutta steps per trajectory step (eq. 21) by default.
DEFAULT_STEPS = 50


@dataclass(frozen=True)
class PlatformAttitude:
    """The platform's attitude along a trajectory.

    Attributes:
        t: times ``(m,)`` [s].
        quaternion: platform attitude ``(m, 4)`` ``(x, y, z, w)`` in the world
            (the platform's initial frame), identity at ``t[0]``.
        omega: platform angular velocity ``(m, 3)`` [rad/s], platform frame.
        angle: final rotation angle [rad], in ``[0, pi]``.
        axis: ``(3,)`` unit axis of the final rotation (initial platform
            frame); ``(0, 0, 0)`` when the platform ends where it started.
        peak_rate: largest ``|omega|`` [rad/s].
        peak_torque: largest torque magnitude on the held platform [N m]
            (``nan`` when no loads were given).
    """

    t: Array
    quaternion: Array
    omega: Array
    angle: float
    axis: Array
    peak_rate: float
    peak_torque: float

    def angles(self) -> Array:
        """Rotation angle from the start at each time ``(m,)`` [rad]."""
        return 2.0 * np.arctan2(
            np.linalg.norm(self.quaternion[:, :3], axis=1), np.abs(self.quaternion[:, 3])
        )

    def sample(self, times: ArrayLike) -> Array:
        """Attitude quaternions ``(m, 4)`` at times ``(m,)`` [s], interpolated (normalised lerp).

        Times outside ``[t[0], t[-1]]`` take the end attitudes.
        """
        ts = np.clip(np.asarray(times, dtype=float).reshape(-1), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, ts, side="right") - 1, 0, max(len(self.t) - 2, 0))
        if len(self.t) < 2:
            return np.repeat(self.quaternion[:1], ts.shape[0], axis=0)
        span = self.t[k + 1] - self.t[k]
        w = np.where(span > 0, (ts - self.t[k]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
        a, b = self.quaternion[k], self.quaternion[k + 1]
        b = np.where(np.sum(a * b, axis=1, keepdims=True) < 0, -b, b)
        q = (1 - w) * a + w * b
        out: Array = q / np.linalg.norm(q, axis=1, keepdims=True)
        return out

    def report(self) -> dict[str, Any]:
        """The JSON fields of ``detumbler plan``: angle [deg] and axis, peak rate [deg/s], torque.

        Returns:
            ``platform_attitude_change`` (``{"angle_deg", "axis"}``),
            ``platform_peak_rate`` [deg/s] and ``platform_peak_torque`` [N m]
            (``None`` when unknown).
        """
        torque = None if math.isnan(self.peak_torque) else self.peak_torque
        return {
            "platform_attitude_change": {
                "angle_deg": math.degrees(self.angle),
                "axis": [float(x) for x in self.axis],
            },
            "platform_peak_rate": math.degrees(self.peak_rate),
            "platform_peak_torque": torque,
        }


def quat_multiply(a: Array, b: Array) -> Array:
    """Hamilton products ``a * b`` of ``(..., 4)`` quaternions ``(x, y, z, w)``."""
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    vec = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([vec, aw * bw - np.sum(av * bv, axis=-1, keepdims=True)], axis=-1)


def rotation_of(quat: Array) -> tuple[float, Array]:
    """Angle [rad] in ``[0, pi]`` and unit axis ``(3,)`` of a unit quaternion ``(x, y, z, w)``."""
    q = np.asarray(quat, dtype=float)
    q = q if q[3] >= 0 else -q
    s = float(np.linalg.norm(q[:3]))
    angle = 2.0 * math.atan2(s, float(q[3]))
    axis = q[:3] / s if s > 0 else np.zeros(3)
    return angle, axis


def platform_attitude(
    traj: Trajectory,
    *,
    lift: Lift | None = None,
    batch_jacobian: Callable[[Array], Array] | None = None,
    steps: int = DEFAULT_STEPS,
    loads: Loads | None = None,
    params: RobotParameters | None = None,
) -> PlatformAttitude:
    """Integrate the platform's attitude along ``traj`` (zero momentum, quaternion RK4).

    Args:
        traj: the timed path (planning coordinates).
        lift: planning states ``(n, d)`` -> joint angles ``(n, j)``, affine
            (e.g. ``DeploymentProblem.to_full``); identity when omitted.
        batch_jacobian: ``(n, j) -> (n, 6, j)`` generalized Jacobians
            (default: detumbler's arm, hand-derived, in numpy).
        steps: Runge-Kutta steps per trajectory step, >= 1.
        loads: :func:`~detumbler.dynamics.loads.trajectory_loads` of ``traj``
            for the peak torque; ``None`` leaves it ``nan``.
        params: the robot's parameters for the default Jacobian (platform
            inertia, panel placement; default: the paper's,
            :data:`~detumbler.params.PAPER`); only without ``batch_jacobian``.

    Returns:
        :class:`PlatformAttitude` on the trajectory's grid of ``steps`` points per step.

    Raises:
        InvalidInputError: ``steps < 1``, a lift or Jacobian of the wrong
            shape, or ``params`` given with a ``batch_jacobian``.
    """
    if int(steps) < 1:
        raise InvalidInputError(f"steps must be an integer >= 1, got {steps!r}")
    if params is not None and batch_jacobian is not None:
        raise InvalidInputError("give params= or batch_jacobian=, not both")
    if batch_jacobian is None:
        from detumbler.dynamics.generalized_jacobian import paper_base_jacobians
        from detumbler.params import PAPER

        # one batch per call: numpy's, so no report waits for a kernel to compile
        batch_jacobian = functools.partial(
            paper_base_jacobians, compiled=False, params=PAPER if params is None else params
        )
    n = int(steps)
    fine = traj.grid(2 * n)  # even entries: step ends; odd: midpoints
    q, v, _ = traj.sample(fine)
    if lift is not None:
        q6 = np.asarray(lift(q), dtype=float)
        v6 = np.asarray(lift(q + v), dtype=float) - q6  # the lift is affine
    else:
        q6, v6 = q, v
    J = np.asarray(batch_jacobian(q6), dtype=float)
    if J.shape != (q6.shape[0], 6, q6.shape[1]):
        raise InvalidInputError(
            f"the generalized Jacobian must be (6, {q6.shape[1]}) per state, got {J.shape}"
        )
    omega = np.einsum("nij,nj->ni", J[:, 3:], v6)
    quats = _rk4(omega, fine)
    t, om = fine[::2], omega[::2]
    angle, axis = rotation_of(quats[-1])
    torque = math.nan
    if loads is not None:
        torque = float(np.linalg.norm(loads.platform_wrench[:, 3:], axis=1).max(initial=0.0))
    peak = float(np.linalg.norm(omega, axis=1).max(initial=0.0))
    return PlatformAttitude(t, quats, om, angle, axis, peak, torque)


def _rk4(omega: Array, fine: Array) -> Array:
    """RK4 of ``d quat/dt = quat * (omega, 0) / 2`` with rates at step ends and middles.

    The equation is linear in the quaternion, ``dx/dt = B(t) x`` with
    ``B = N(omega) / 2``, so each RK4 step is one matrix, built for all steps
    at once: ``x_{k+1} = S_k x_k``, ``S = I + h/6 (B_0 + 2 Q_2 + 2 Q_3 + Q_4)``,
    ``Q_2 = B_m (I + h/2 B_0)``, ``Q_3 = B_m (I + h/2 Q_2)``, ``Q_4 = B_1 (I + h Q_3)``
    (the stages k_1 .. k_4 of the textbook step are ``B_0 x``, ``Q_2 x``, ...).
    Each step is renormalised.
    """
    count = (fine.shape[0] - 1) // 2
    h = (fine[2::2] - fine[:-1:2])[:, None, None]
    B = 0.5 * _right_product(omega)  # (2 count + 1, 4, 4)
    B0, Bm, B1 = B[:-1:2], B[1::2], B[2::2]
    eye = np.eye(4)
    Q2 = Bm @ (eye + 0.5 * h * B0)
    Q3 = Bm @ (eye + 0.5 * h * Q2)
    Q4 = B1 @ (eye + h * Q3)
    S = eye + h / 6.0 * (B0 + 2.0 * Q2 + 2.0 * Q3 + Q4)
    out = np.empty((count + 1, 4))
    x = np.array([0.0, 0.0, 0.0, 1.0])
    out[0] = x
    for k in range(count):
        x = S[k] @ x
        x = x / np.linalg.norm(x)
        out[k + 1] = x
    return out


def _right_product(omega: Array) -> Array:
    """``N(w)`` ``(n, 4, 4)`` with ``x * (w, 0) = N(w) x`` for quaternions ``(x, y, z, w)``."""
    wx, wy, wz = omega[:, 0], omega[:, 1], omega[:, 2]
    zero = np.zeros_like(wx)
    return np.stack(
        [
            np.stack([zero, wz, -wy, wx], axis=1),
            np.stack([-wz, zero, wx, wy], axis=1),
            np.stack([wy, -wx, zero, wz], axis=1),
            np.stack([-wx, -wy, -wz, zero], axis=1),
        ],
        axis=1,
    )
