"""Timing a planned path: equal steps, cubic interpolation, bounded speed (eqs. 21-25).

The paper's two-step strategy (section 4.2): the planner runs on all samples,
then "a small sample" of the path's points is kept and timed. Here:

1. Knots (``points``): ``"resample"`` (default) resamples the path at equal
   arc length (joint-space length) into ``waypoints`` intermediate points,
   plus start and goal; ``"path"`` keeps at most ``waypoints + 2`` of the
   path's own vertices, the paper's selection (:func:`path_points`). The knots are
   ``t_0 .. t_{N+1}``, ``N`` intermediate ones.
2. Equal steps, eqs. (21)-(23): ``dt = T / (N + 1)``; ``"paper"`` timing takes
   ``T = T_plan`` (``dt = dt_max``, eq. 23), ``"min-time"`` the shortest ``T``
   that keeps the bounds (25).
3. Interpolation (``interpolation``), at rest (zero velocity) at both ends:
   ``"spline"`` (default) is the cubic spline of eq. (24), C2 (position,
   velocity and acceleration continuous at every knot); ``"local-cubic"`` is
   table 3 step 12's "local cubic polynomial interpolation", a cubic Hermite
   piece per step with Catmull-Rom knot velocities, C1
   (:class:`~detumbler.planning.spline.LocalCubic`).
4. Bounds, eq. (25): ``|v_j(t)| <= omega_max_j`` and ``|a_j(t)| <= domega_max_j``
   per joint. The bounds come from the problem by default (its
   ``velocity_limits`` and ``acceleration_limits``: the paper's 0.5 deg/s and
   5 deg/s^2 for :class:`~detumbler.planning.problem.DeploymentProblem`, the
   URDF's ``velocity`` limits for a
   :class:`~detumbler.planning.robot_problem.RobotProblem`); without a problem,
   the paper's values. On each cubic piece velocity is quadratic and acceleration
   linear, so their maxima are found exactly (piece ends and the velocity
   vertex) rather than on a grid. Uniform time scaling by ``s`` scales
   velocity by ``1/s`` and acceleration by ``1/s^2`` (both interpolants: the
   local cubic's knot velocities scale as the spline's do), which gives the
   minimum time in closed form.
5. When a problem is given, the interpolant is checked against its validity
   on a dense time grid (it may overshoot the path). Remedy: the number of
   waypoints is doubled (the curve then hugs the path closer) up to
   ``max_waypoints``, or, with ``points="path"``, until every vertex is a knot;
   if it is still invalid, :class:`TrajectoryError`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_flags, as_states, as_times, choice, positive
from detumbler.errors import InvalidInputError, TrajectoryError
from detumbler.params import PAPER_DOMEGA_MAX, PAPER_OMEGA_MAX
from detumbler.planning.spline import ClampedSpline, LocalCubic, PiecewiseCubic
from detumbler.protocol import HasJointLimits, PlanningProblem, as_planning_problem

logger = logging.getLogger(__name__)

#: Relative slack on the bounds (25), for round-off at the tight min-time solution.
BOUND_RTOL = 1e-9

#: ``time_path``'s knot selections: equal arc length, or the path's own vertices.
POINTS = ("resample", "path")

#: ``time_path``'s interpolants, by name: eq. (24)'s C2 spline, table 3 step 12's local cubics.
INTERPOLATIONS: dict[str, type[PiecewiseCubic]] = {
    "spline": ClampedSpline,
    "local-cubic": LocalCubic,
}


@dataclass(frozen=True)
class Trajectory:
    """A timed path: piecewise cubic through equally spaced knots.

    Attributes:
        t: knot times ``(N + 2,)`` [s], ``t[0] = 0``.
        knots: knot configurations ``(N + 2, d)`` [rad].
        dt: time step between knots [s], eq. (21).
        duration: total time ``t_f - t_0`` [s], eq. (22).
        max_velocity: peak joint speed over joints and time [rad/s].
        max_acceleration: peak joint acceleration [rad/s^2].
        timing: ``"paper"`` or ``"min-time"``.
        T_plan: the time budget [s].
        omega_max: the largest per-joint speed bound [rad/s], eq. (25) (all
            joints share one in the paper's problem).
        domega_max: the largest per-joint acceleration bound [rad/s^2].
        velocity_limits: ``(d,)`` per-joint speed bounds [rad/s].
        acceleration_limits: ``(d,)`` per-joint acceleration bounds [rad/s^2].
        spline: the interpolant (``x`` the times ``t``, ``c`` its cubics).
        points: how the knots were chosen, one of :data:`POINTS`.
        interpolation: the interpolant's name, a key of :data:`INTERPOLATIONS`.
    """

    t: NDArray[np.float64]
    knots: NDArray[np.float64]
    dt: float
    duration: float
    max_velocity: float
    max_acceleration: float
    timing: str
    T_plan: float
    omega_max: float
    domega_max: float
    spline: PiecewiseCubic = field(repr=False, compare=False)
    velocity_limits: NDArray[np.float64] = field(
        default_factory=lambda: np.zeros(0), repr=False, compare=False
    )
    acceleration_limits: NDArray[np.float64] = field(
        default_factory=lambda: np.zeros(0), repr=False, compare=False
    )
    points: str = "resample"
    interpolation: str = "spline"

    def sample(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Position, velocity and acceleration at times ``t``.

        Args:
            t: times ``(m,)`` [s], or one time (then ``m = 1``), clipped to
                ``[0, duration]``.

        Returns:
            ``(q, v, a)``, each ``(m, d)`` [rad, rad/s, rad/s^2].

        Raises:
            InvalidInputError: ``t`` is not a time or an ``(m,)`` array of times.
        """
        tt = np.clip(as_times("t", t), 0.0, self.duration)
        s = self.spline
        return s(tt), s(tt, 1), s(tt, 2)

    def grid(self, per_step: int = 50) -> NDArray[np.float64]:
        """Dense times ``((N + 1) per_step + 1,)`` [s] over the whole trajectory."""
        return np.linspace(0.0, self.duration, (len(self.t) - 1) * per_step + 1)


def resample(path: ArrayLike, count: int) -> NDArray[np.float64]:
    """``count`` points at equal arc length along a polyline, ends included.

    Args:
        path: ``(k, d)`` polyline [rad], ``k >= 2``.
        count: number of points, >= 2.

    Returns:
        ``(count, d)`` array.

    Raises:
        InvalidInputError: ``path`` is not a ``(k >= 2, d)`` array.
    """
    P = as_states("path", path)
    if P.shape[0] < 2:
        raise InvalidInputError(f"path must be a (k >= 2, d) array, got shape {P.shape}")
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    target = np.linspace(0.0, s[-1], count)
    return np.column_stack([np.interp(target, s, P[:, j]) for j in range(P.shape[1])])


def path_points(path: ArrayLike, count: int) -> NDArray[np.float64]:
    """``count`` of a polyline's own vertices, ends included (section 4.2's "small sample").

    All vertices when there are at most ``count``; else start, goal and, for
    each of the ``count - 2`` inner equal arc-length marks, the vertex nearest
    it, kept in order and without repeats (a mark whose nearest vertex is
    taken gets the next one; one too near the goal to leave a vertex for each
    later mark gets the last that does). The paper gives no rule; equal arc
    length because eq. (21) gives every step the same time, so vertices spread
    evenly along the path give the steps similar speeds.

    Args:
        path: ``(k, d)`` polyline [rad], ``k >= 2``.
        count: most vertices to keep, >= 2.

    Returns:
        ``(min(k, count), d)`` array of rows of ``path``.

    Raises:
        InvalidInputError: ``path`` is not a ``(k >= 2, d)`` array.
    """
    P = as_states("path", path)
    if P.shape[0] < 2:
        raise InvalidInputError(f"path must be a (k >= 2, d) array, got shape {P.shape}")
    k = P.shape[0]
    if k <= count:
        return P.copy()
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    marks = np.linspace(0.0, s[-1], count)
    nearest = np.abs(s[None, :] - marks[:, None]).argmin(axis=1)
    index = [0]
    for j in range(1, count - 1):
        # strictly after the last one, and room left for the marks still to come
        index.append(int(np.clip(nearest[j], index[-1] + 1, k - count + j)))
    return P[[*index, k - 1]]


def _peaks(spline: PiecewiseCubic) -> tuple[float, float]:
    """Exact peak |v| and |a| of a cubic spline over its knot range."""
    v, a = _joint_peaks(spline)
    return float(v.max()), float(a.max())


def _joint_peaks(spline: PiecewiseCubic) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact peak |v_j| and |a_j| per joint, ``(d,)`` each."""
    c = spline.c  # (4, pieces, d): c0 (t-ti)^3 + c1 (t-ti)^2 + c2 (t-ti) + c3
    h = np.diff(spline.x)[:, None]
    v0 = c[2]
    v1 = 3 * c[0] * h**2 + 2 * c[1] * h + c[2]
    a0 = 2 * c[1]
    a1 = 6 * c[0] * h + 2 * c[1]
    vmax = np.maximum(np.abs(v0), np.abs(v1))
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = -c[1] / (3 * c[0])  # velocity vertex, where a = 0
    inside = np.isfinite(tv) & (tv > 0) & (tv < h)
    vv = np.where(inside, np.abs(c[2] - c[1] ** 2 / np.where(c[0] != 0, 3 * c[0], 1.0)), 0.0)
    vmax = np.maximum(vmax, vv)
    amax = np.maximum(np.abs(a0), np.abs(a1))
    return vmax.max(axis=0), amax.max(axis=0)


def _spline(knots: NDArray[np.float64], T: float, interpolation: str) -> PiecewiseCubic:
    t = np.linspace(0.0, T, knots.shape[0])
    return INTERPOLATIONS[interpolation](t, knots)


MIN_T_PLAN, MAX_T_PLAN = 1e-3, 1e9
"""Shortest and longest total time accepted [s]: outside them the spline's
coefficients under- or overflow."""
MIN_RATE, MAX_RATE = 1e-9, 1e6
"""Range accepted for ``omega_max`` [rad/s] and ``domega_max`` [rad/s^2]."""
MAX_WAYPOINTS = 100_000
"""Most intermediate waypoints N accepted, eq. (23)."""


def time_path(
    path: ArrayLike,
    T_plan: float = 600.0,
    omega_max: float | ArrayLike | None = None,
    domega_max: float | ArrayLike | None = None,
    *,
    waypoints: int = 10,
    timing: str = "paper",
    problem: PlanningProblem | None = None,
    max_waypoints: int = 160,
    check_per_step: int = 50,
    points: str = "resample",
    interpolation: str = "spline",
) -> Trajectory:
    """Time a path with equal steps and cubic interpolation (table 3 step 12, eqs. 21-25).

    Args:
        path: ``(k, d)`` path from start to goal [rad], ``k >= 2``.
        T_plan: time budget [s], eq. (22).
        omega_max: joint speed bound [rad/s], eq. (25): one for all joints
            or ``(d,)`` per joint (``inf`` for a joint without one); default
            ``problem.velocity_limits`` when the problem has them, else the
            paper's 0.5 deg/s.
        domega_max: joint acceleration bound [rad/s^2], eq. (25), likewise;
            default ``problem.acceleration_limits``, else 5 deg/s^2.
        waypoints: intermediate waypoints ``N`` of eqs. (21)-(23), >= 0 (with
            ``points="path"``, at most: a path of fewer vertices gives fewer).
        timing: ``"paper"`` (total time ``T_plan``, eq. 23) or ``"min-time"``.
        problem: if given, the dense trajectory must be valid in it.
        max_waypoints: cap for the overshoot remedy (see the module docstring).
        check_per_step: validity checks per time step.
        points: the knots: ``"resample"`` = ``N`` points at equal arc length
            along the path (:func:`resample`); ``"path"`` = ``N + 2`` of the
            path's own vertices, section 4.2's "small sample" of the path's
            points (:func:`path_points`).
        interpolation: ``"spline"`` = the C2 clamped cubic spline of eq. (24);
            ``"local-cubic"`` = table 3 step 12's local cubic polynomials (C1,
            Catmull-Rom knot velocities, at rest at both ends;
            :class:`~detumbler.planning.spline.LocalCubic`).

    Returns:
        A :class:`Trajectory`.

    Raises:
        InvalidInputError: a path that is not a finite ``(k >= 2, d)`` array
            (``d`` the problem's dimension when a problem is given), NaN or
            non-positive limits, ``T_plan`` outside [:data:`MIN_T_PLAN`,
            :data:`MAX_T_PLAN`], a rate outside [:data:`MIN_RATE`, :data:`MAX_RATE`],
            ``waypoints`` outside [0, :data:`MAX_WAYPOINTS`], unknown timing,
            points or interpolation.
        TrajectoryError: the bounds need more than ``T_plan`` (``min_T_plan``
            says how much), or the interpolant leaves the valid set.
    """
    P = as_states("path", path)
    if P.shape[0] < 2 or not np.all(np.isfinite(P)):
        raise InvalidInputError(f"path must be a finite (k >= 2, d) array, got shape {P.shape}")
    if problem is not None:
        d = np.shape(problem.lower)[0]
        if P.shape[1] != d:
            raise InvalidInputError(
                f"path must be a (k, {d}) array for this {d}-D problem, got shape {P.shape}"
            )
    T_plan = _within("T_plan", positive("T_plan", T_plan), MIN_T_PLAN, MAX_T_PLAN, "s")
    d = P.shape[1]
    if omega_max is None:
        omega_max = PAPER_OMEGA_MAX
        if isinstance(problem, HasJointLimits):
            omega_max = problem.velocity_limits
    if domega_max is None:
        domega_max = PAPER_DOMEGA_MAX
        if isinstance(problem, HasJointLimits):
            domega_max = problem.acceleration_limits
    omegas = _rates("omega_max", omega_max, d, "rad/s")
    domegas = _rates("domega_max", domega_max, d, "rad/s^2")
    choice("timing", timing, ("paper", "min-time"))
    choice("points", points, POINTS)
    choice("interpolation", interpolation, tuple(INTERPOLATIONS))
    if (
        isinstance(waypoints, bool)
        or not isinstance(waypoints, int | np.integer | float)
        or int(waypoints) != waypoints
        or not 0 <= waypoints <= MAX_WAYPOINTS
    ):
        raise InvalidInputError(
            f"waypoints must be an integer in [0, {MAX_WAYPOINTS}], got {waypoints!r}"
        )
    n_way = int(waypoints)
    select = resample if points == "resample" else path_points
    while True:
        knots = select(P, n_way + 2)
        traj = _time(knots, T_plan, omegas, domegas, timing, points, interpolation)
        bad = _first_invalid(traj, problem, check_per_step)
        if bad is None:
            return traj
        every_vertex = points == "path" and knots.shape[0] == P.shape[0]
        if every_vertex or 2 * max(n_way, 1) > max_waypoints:
            q, tb = bad
            remedy = "every vertex of the path is a knot" if every_vertex else "raise max_waypoints"
            raise TrajectoryError(
                f"the timed {interpolation} leaves the valid set at t = {tb:.6g} s, q = "
                f"{np.round(q, 6).tolist()}, even with {knots.shape[0] - 2} waypoints; "
                f"{remedy}, or plan a path with more clearance"
            )
        logger.info("%s leaves the valid set with %d waypoints; doubling", interpolation, n_way)
        n_way = 2 * max(n_way, 1)


def _rates(name: str, value: float | ArrayLike, d: int, unit: str) -> NDArray[np.float64]:
    """Per-joint bounds ``(d,)`` from one bound or ``d`` of them, each checked."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(d, float(arr))
    if arr.shape != (d,):
        raise InvalidInputError(
            f"{name} must be one bound or {d} (one per joint) [{unit}], got shape {arr.shape}"
        )
    for x in arr:
        if x != math.inf:  # +inf: that joint has no bound (a URDF without one)
            _within(name, positive(name, float(x)), MIN_RATE, MAX_RATE, unit)
    return arr


def _within(name: str, value: float, lo: float, hi: float, unit: str) -> float:
    """``value`` if it lies in ``[lo, hi]``; else an error naming the range."""
    if not lo <= value <= hi:
        raise InvalidInputError(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value:.6g}")
    return value


def _time(
    knots: NDArray[np.float64],
    T_plan: float,
    omegas: NDArray[np.float64],
    domegas: NDArray[np.float64],
    timing: str,
    points: str,
    interpolation: str,
) -> Trajectory:
    n_way = knots.shape[0] - 2
    ref = _spline(knots, T_plan, interpolation)
    v_ref, a_ref = _joint_peaks(ref)
    # uniform time scaling: T = s T_plan gives v / s and a / s^2
    T_min = T_plan * max(float(np.max(v_ref / omegas)), math.sqrt(float(np.max(a_ref / domegas))))
    if T_min > T_plan * (1.0 + BOUND_RTOL):
        raise TrajectoryError(
            f"the bounds omega_max = {_degrees(omegas)} deg/s and domega_max = "
            f"{_degrees(domegas)} deg/s^2 need T_plan >= {T_min:.6g} s "
            f"with {n_way} waypoints; got T_plan = {T_plan:.6g} s",
            min_T_plan=T_min,
        )
    T = T_plan if timing == "paper" or T_min == 0.0 else T_min
    spline = ref if T == T_plan else _spline(knots, T, interpolation)
    v, a = _peaks(spline)
    return Trajectory(
        t=spline.x.copy(),
        knots=knots,
        dt=T / (n_way + 1),
        duration=T,
        max_velocity=v,
        max_acceleration=a,
        timing=timing,
        T_plan=T_plan,
        omega_max=float(omegas.max()),
        domega_max=float(domegas.max()),
        spline=spline,
        velocity_limits=omegas.copy(),
        acceleration_limits=domegas.copy(),
        points=points,
        interpolation=interpolation,
    )


def _degrees(rates: NDArray[np.float64]) -> str:
    """Bounds in degrees: one number when all joints share it, else a list."""
    deg = np.degrees(rates)
    if np.all(deg == deg[0]):
        return f"{deg[0]:.6g}"
    return str([float(f"{x:.6g}") for x in deg])


def _first_invalid(
    traj: Trajectory, problem: PlanningProblem | None, per_step: int
) -> tuple[NDArray[np.float64], float] | None:
    if problem is None:
        return None
    problem = as_planning_problem(problem)
    t = traj.grid(per_step)
    q = traj.spline(t)
    ok = as_flags("problem.states_free", problem.states_free(q), q.shape[0])
    if ok.all():
        return None
    i = int(np.flatnonzero(~ok)[0])
    return q[i], float(t[i])


def summary(traj: Trajectory) -> dict[str, Any]:
    """Plain numbers of a trajectory (for JSON output), radians and seconds."""
    return {
        "duration": traj.duration,
        "dt": traj.dt,
        "waypoints": int(len(traj.t) - 2),
        "max_velocity": traj.max_velocity,
        "max_acceleration": traj.max_acceleration,
        "timing": traj.timing,
        "points": traj.points,
        "interpolation": traj.interpolation,
    }
