"""Joint torques and platform loads along a timed trajectory (Pinocchio RNEA).

Three views of the same motion, no gravity (orbit):

* fixed platform (the paper's Lagrangian model): ``tau = rnea(q, v, a)`` on
  the 6-joint model;
* platform reaction: on the free-flyer model with the platform held still
  (base twist and acceleration zero), the first six RNEA entries are the
  wrench [N, N m] that must act on the platform to hold it, in the platform
  frame; the arm pushes on the platform with its opposite;
* free-floating platform, zero initial momentum: the base accelerates so that
  no wrench acts on it. In free-flyer coordinates (local frame, no gravity)
  the dynamics do not depend on the base pose, and zero momentum stays zero,
  so ``v_b = -M_bb^-1 M_ba v_a`` and
  ``a_b = -M_bb^-1 (M_ba a_a + b_b(q, v))``; the arm torques follow from the
  arm rows of ``M a + b``.

The locked wrist joints get zero velocity and acceleration; their torques are
those needed to hold them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.errors import InvalidInputError
from detumbler.planning.trajectory import Trajectory

if TYPE_CHECKING:
    from detumbler.model.robot import Robot

Lift = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class Loads:
    """Loads sampled along a trajectory.

    Attributes:
        t: sample times ``(m,)`` [s].
        tau: arm joint torques, platform fixed, ``(m, 6)`` [N m] (``(m, d)``
            for a ``RobotProblem``'s ``d`` active joints).
        platform_wrench: wrench holding the platform still, ``(m, 6)``
            ``[f; tau]`` [N, N m] in the platform frame.
        tau_floating: arm joint torques with a free-floating platform,
            ``(m, 6)`` [N m].
        base_velocity: free-floating platform twist ``(m, 6)`` [m/s, rad/s]
            (local frame).
    """

    t: NDArray[np.float64]
    tau: NDArray[np.float64]
    platform_wrench: NDArray[np.float64]
    tau_floating: NDArray[np.float64]
    base_velocity: NDArray[np.float64]


def _lift_derivative(lift: Lift | None, dim: int) -> NDArray[np.float64]:
    """Map ``(dim,)`` planning velocities to the six arm joints: a selection matrix."""
    if dim == 6:
        return np.eye(6)
    if lift is None:
        raise InvalidInputError(
            f"a {dim}-joint trajectory needs lift=, e.g. DeploymentProblem.to_full "
            "(which holds the wrist at (0, pi/2, 0)); a 6-joint one needs none"
        )
    S = np.zeros((6, dim))
    S[:dim, :dim] = np.eye(dim)
    return S


def trajectory_loads(
    traj: Trajectory,
    *,
    lift: Lift | None = None,
    times: ArrayLike | None = None,
    fixed_robot: Robot | None = None,
    floating_robot: Robot | None = None,
    problem: Any = None,
) -> Loads:
    """Torques and platform loads along ``traj``.

    With ``problem`` a :class:`~detumbler.planning.robot_problem.RobotProblem`
    the same three views are computed for that robot (its base link in place
    of the platform, the held joints at rest): ``tau`` with the model's
    gravity, the base wrench and the free-floating base without gravity
    (orbit: in uniform gravity a free-floating robot falls as a whole and its
    joint torques are those without it). Its arrays then have one column per
    active joint.

    Args:
        traj: the timed path (planning coordinates).
        lift: planning states ``(n, d)`` -> arm joints ``(n, 6)``, e.g.
            ``DeploymentProblem.to_full`` (the first ``d`` joints move, the
            rest are held); not needed when ``d = 6``.
        times: sample times [s]; default 20 per step.
        fixed_robot: the fixed-base :class:`~detumbler.model.robot.Robot`
            (``load_robot("fixed")`` when omitted).
        floating_robot: the free-flyer one (``load_robot("floating")`` when omitted).
        problem: a ``RobotProblem``: another robot's loads (then ``lift`` and
            the robots are not used).

    Returns:
        :class:`Loads`.

    Raises:
        InvalidInputError: a trajectory of fewer than six joints without ``lift``.
    """
    import pinocchio as pin

    from detumbler.model.robot import load_robot

    if problem is not None:
        return _robot_loads(traj, problem, times)
    fixed = fixed_robot if fixed_robot is not None else load_robot("fixed")
    floating = floating_robot if floating_robot is not None else load_robot("floating")
    t = traj.grid(20) if times is None else np.asarray(times, dtype=float)
    q, v, a = traj.sample(t)
    d = q.shape[1]
    S = _lift_derivative(lift, d)
    Q6 = lift(q) if lift is not None and d != 6 else q
    V6, A6 = v @ S.T, a @ S.T
    m = t.shape[0]
    tau = np.empty((m, 6))
    wrench = np.empty((m, 6))
    tau_ff = np.empty((m, 6))
    vb = np.empty((m, 6))
    fm, fd = fixed.model, fixed.data
    gm, gd = floating.model, floating.data
    qs, vs = floating.arm_q_slice, floating.arm_v_slice
    qf = np.asarray(pin.neutral(gm))
    for i in range(m):
        tau[i] = pin.rnea(fm, fd, Q6[i], V6[i], A6[i])
        qf[qs] = Q6[i]
        vf = np.zeros(gm.nv)
        af = np.zeros(gm.nv)
        vf[vs], af[vs] = V6[i], A6[i]
        wrench[i], tau_ff[i], vb[i] = _base_loads(gm, gd, qf, vf, af)
    return Loads(t, tau, wrench, tau_ff, vb)


def _base_loads(
    gm: Any, gd: Any, qf: NDArray[np.float64], vf: NDArray[np.float64], af: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The base's loads at one free-flyer state whose base is at rest in ``vf``, ``af``.

    Returns ``(wrench, tau_ff, vb)``: the wrench on the held base (RNEA's first
    six rows), the joint torques with the base floating free at zero momentum
    (base rates from the momentum balance of the mass matrix's first six
    rows, solved for the arm's ``vf[6:]``, ``af[6:]``) and that base velocity.
    ``vf``, ``af`` are overwritten with the free base's rates.
    """
    import pinocchio as pin

    wrench = pin.rnea(gm, gd, qf, vf, af)[:6]
    M = pin.crba(gm, gd, qf)
    M = np.triu(M) + np.triu(M, 1).T
    Mbb, Mba = M[:6, :6], M[:6, 6:]
    vf[:6] = -np.linalg.solve(Mbb, Mba @ vf[6:])
    b = pin.nonLinearEffects(gm, gd, qf, vf)
    af[:6] = -np.linalg.solve(Mbb, Mba @ af[6:] + b[:6])
    return wrench, (M @ af + b)[6:], vf[:6].copy()


def _sampled(
    traj: Trajectory, problem: Any, times: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(t, q, v, a)`` of ``traj`` at ``times`` (default: 20 per step).

    The trajectory must have the problem's joint count.

    Raises:
        InvalidInputError: the trajectory's dimension is not the problem's.
    """
    t = traj.grid(20) if times is None else np.asarray(times, dtype=float)
    q, v, a = traj.sample(t)
    if q.shape[1] != problem.dim:
        raise InvalidInputError(
            f"the trajectory has {q.shape[1]} joints, the problem {problem.dim}"
        )
    return t, q, v, a


def _robot_loads(traj: Trajectory, problem: Any, times: ArrayLike | None) -> Loads:
    """:func:`trajectory_loads` of a ``RobotProblem`` (same formulas, any joint count)."""
    import pinocchio as pin

    t, q, v, a = _sampled(traj, problem, times)
    fm = problem.model
    fd = fm.createData()
    gm = problem.floating_model()
    gd = gm.createData()
    cols = problem.v_indices
    Q, V, A = problem.to_full(q), problem.to_velocity(v), problem.to_velocity(a)
    m, d = t.shape[0], problem.dim
    tau, tau_ff = np.empty((m, d)), np.empty((m, d))
    wrench, vb = np.empty((m, 6)), np.empty((m, 6))
    qf = np.asarray(pin.neutral(gm))
    for i in range(m):
        tau[i] = pin.rnea(fm, fd, Q[i], V[i], A[i])[cols]
        qf[7:] = Q[i]
        vf, af = np.zeros(gm.nv), np.zeros(gm.nv)
        vf[6:], af[6:] = V[i], A[i]
        wrench[i], joints, vb[i] = _base_loads(gm, gd, qf, vf, af)
        tau_ff[i] = joints[cols]
    return Loads(t, tau, wrench, tau_ff, vb)


@dataclass(frozen=True)
class TorqueCheck:
    """Joint torques along a trajectory against the URDF's ``effort`` limits.

    Attributes:
        t: sample times ``(m,)`` [s].
        joints: names of the active joints.
        tau: RNEA torques (forces for prismatic joints) of the active joints,
            ``(m, d)`` [N m or N], with the model's gravity.
        effort_limits: ``(d,)`` the URDF's ``effort`` limits.
        peak: ``(d,)`` largest ``|tau|`` per joint.
        ratio: ``(d,)`` ``peak / effort_limits`` (``inf`` for a zero limit
            with a nonzero torque).
        within: True when every sample is within the limits.
    """

    t: NDArray[np.float64]
    joints: tuple[str, ...]
    tau: NDArray[np.float64]
    effort_limits: NDArray[np.float64]
    peak: NDArray[np.float64]
    ratio: NDArray[np.float64]
    within: bool

    def report(self) -> str:
        """One line per joint: peak torque, limit and their ratio."""
        rows = [
            f"{name}: peak {p:.4g} of {lim:.4g} ({100 * r:.1f} %)"
            for name, p, lim, r in zip(
                self.joints, self.peak, self.effort_limits, self.ratio, strict=True
            )
        ]
        verdict = "within the effort limits" if self.within else "EXCEEDS the effort limits"
        return "\n".join([f"joint torques {verdict}:", *rows])


def joint_torques(traj: Trajectory, problem: Any, *, times: ArrayLike | None = None) -> TorqueCheck:
    """RNEA torques of a :class:`~detumbler.planning.robot_problem.RobotProblem`'s trajectory.

    The held joints stay at rest; their torques (what holds them) are not
    reported. Gravity is the problem's model's (``RobotProblem(gravity=...)``).

    Args:
        traj: the timed path (the problem's active joints).
        problem: a ``RobotProblem`` (``model``, ``joints``, ``to_full``,
            ``to_velocity``, ``effort_limits``).
        times: sample times [s]; default 20 per step.

    Returns:
        :class:`TorqueCheck`.

    Raises:
        InvalidInputError: the trajectory's dimension is not the problem's.
    """
    import pinocchio as pin

    t, q, v, a = _sampled(traj, problem, times)
    model = problem.model
    data = model.createData()
    Q, V, A = problem.to_full(q), problem.to_velocity(v), problem.to_velocity(a)
    cols = problem.v_indices
    tau = np.empty((t.shape[0], problem.dim))
    for i in range(t.shape[0]):
        tau[i] = pin.rnea(model, data, Q[i], V[i], A[i])[cols]
    limits = np.asarray(problem.effort_limits, dtype=float)
    peak = np.abs(tau).max(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(limits > 0, peak / np.where(limits > 0, limits, 1.0), np.inf)
    ratio = np.where(peak == 0, 0.0, ratio)
    return TorqueCheck(t, tuple(problem.joints), tau, limits, peak, ratio, bool(np.all(ratio <= 1)))
