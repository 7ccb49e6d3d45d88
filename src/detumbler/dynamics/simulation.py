"""Forward simulation of the arm under joint torques (paper section 4.1).

Two models: ``"hand"`` (the paper's Lagrangian model, eqs. 11-19:
:class:`~detumbler.dynamics.lagrangian.LagrangianArm`, and for the floating base its
zero-momentum reduction :class:`~detumbler.dynamics.lagrangian_floating.FloatingLagrangianArm`)
and ``"pinocchio"`` (Pinocchio's ABA on the URDF). Two bases: ``"fixed"``
(platform fixed in space) and ``"floating"`` (free-flying platform and panels,
zero total momentum; the platform starts at the world origin with its axes
aligned, moving just enough to cancel the arm's initial momentum).

The state is integrated with :func:`scipy.integrate.solve_ivp`, by default
with the explicit 8th-order Runge-Kutta method DOP853 at ``rtol = 1e-10``,
``atol = 1e-12`` on every state component ([rad], [rad/s]; for the floating
base also the platform position [m] and quaternion [1], and with Pinocchio
the platform twist [m/s], [rad/s], which the hand-derived model computes from
zero momentum instead of integrating). No gravity (orbit).

A run is bounded: it stops with :class:`~detumbler.errors.SimulationError`
after ``max_nfev`` right-hand-side evaluations (default
:data:`DEFAULT_MAX_NFEV`; the paper's 10 s run takes about 335) or, if given,
``time_limit`` seconds of wall time. Huge speeds, torques or durations make
the integrator take ever smaller steps, so they hit that budget instead of
running for hours. Long runs report progress through a callback and, every
few seconds, an INFO log line.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector, choice, positive
from detumbler.errors import InvalidInputError, SimulationError
from detumbler.model.robot import BASES

log = logging.getLogger(__name__)

Array = NDArray[np.float64]
TorqueFunction = Callable[[float, Array, Array], ArrayLike]
"""``tau(t, q, v) -> (6,)``: joint torques [N m] at time [s], joint angles [rad], rates [rad/s]."""

Unpacked = tuple[Array, Array, Array | None, Array | None]
"""``(q, v, base_q, base_v)`` sampled from the integrator's states."""

MODELS = ("hand", "pinocchio")
METHODS = ("DOP853", "RK45", "Radau", "LSODA")
NQ = 6
DEFAULT_SAMPLES = 201
#: Default budget of right-hand-side evaluations of one run. The paper's 10 s
#: run takes about 335 with either model and base; 100 s of it about 8 700.
#: An evaluation of the hand-derived floating model costs about forty of
#: Pinocchio's fixed-base ABA, so the budget bounds a run's wall time too.
DEFAULT_MAX_NFEV = 100_000
#: Right-hand-side evaluations between two calls of the progress callback.
PROGRESS_EVERY = 1000
#: Wall time between two progress log lines [s].
LOG_EVERY = 5.0

ProgressCallback = Callable[[float, int], None]
"""``progress(t, nfev)``: the furthest simulated time reached [s] and the evaluations so far."""


@dataclass(frozen=True)
class SimulationResult:
    """Sampled motion of the arm.

    Attributes:
        t: sample times ``(n,)`` [s].
        q: joint angles ``(n, 6)`` [rad].
        v: joint velocities ``(n, 6)`` [rad/s].
        base_q: floating base only: platform pose ``(n, 7)``, position [m]
            and unit quaternion ``(x, y, z, w)`` in the world; ``None`` for
            the fixed base.
        base_v: floating base only: platform twist ``(n, 6)``, linear [m/s]
            and angular [rad/s] velocity in the platform frame; else ``None``.
        model: ``"hand"`` or ``"pinocchio"``.
        base: ``"fixed"`` or ``"floating"``.
        method: the ``solve_ivp`` method.
        rtol: relative tolerance used.
        atol: absolute tolerance used.
        nfev: number of right-hand-side evaluations.
    """

    t: Array
    q: Array
    v: Array
    base_q: Array | None
    base_v: Array | None
    model: str
    base: str
    method: str
    rtol: float
    atol: float
    nfev: int


def simulate(
    q0: ArrayLike,
    v0: ArrayLike,
    tau: ArrayLike | TorqueFunction,
    duration: float,
    model: str = "hand",
    base: str = "fixed",
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    t_eval: ArrayLike | None = None,
    method: str = "DOP853",
    platform_scale: float = 1.0,
    max_nfev: int = DEFAULT_MAX_NFEV,
    time_limit: float | None = None,
    progress: ProgressCallback | None = None,
) -> SimulationResult:
    """Integrate the arm's motion from ``(q0, v0)`` under joint torques.

    Args:
        q0: initial joint angles ``(6,)`` [rad].
        v0: initial joint velocities ``(6,)`` [rad/s]. With ``base="floating"``
            the platform starts at the world origin, axes aligned, with the
            twist that makes the total momentum zero.
        tau: joint torques [N m]: a constant ``(6,)`` vector or a function
            ``tau(t, q, v) -> (6,)`` of time [s] and the arm's state.
        duration: simulated time [s], > 0.
        model: ``"hand"`` (eqs. 11-19) or ``"pinocchio"`` (ABA).
        base: ``"fixed"`` or ``"floating"``.
        rtol: relative tolerance of the integrator (> 0).
        atol: absolute tolerance of the integrator (> 0).
        t_eval: sample times ``(n,)`` [s], increasing, within ``[0, duration]``;
            default: 201 evenly spaced times from 0 to ``duration``.
        method: ``solve_ivp`` method, one of ``DOP853``, ``RK45``, ``Radau``, ``LSODA``.
        platform_scale: floating base only: multiply the platform's mass and
            inertia by this factor (> 0); as it grows the motion tends to the
            fixed-base one. Panels are scaled with the platform.
        max_nfev: budget of right-hand-side evaluations, an integer >= 1
            (default :data:`DEFAULT_MAX_NFEV`).
        time_limit: wall-time limit [s], > 0; ``None`` for none.
        progress: called as ``progress(t, nfev)`` every
            :data:`PROGRESS_EVERY` evaluations, with the furthest simulated
            time reached [s]; for a progress bar. Whatever it raises ends the
            run and propagates.

    Returns:
        A :class:`SimulationResult`.

    Raises:
        InvalidInputError: wrong length or non-finite ``q0``/``v0``/``tau``,
            non-positive ``duration`` or tolerances, bad ``t_eval``, unknown
            ``model``/``base``/``method``, ``platform_scale != 1`` with
            ``base="fixed"``, or a bad ``max_nfev``/``time_limit``/``progress``.
        SimulationError: the integrator failed, or the run used up
            ``max_nfev`` or ``time_limit`` (the message says how far it got
            and what to change).
    """
    from scipy.integrate import solve_ivp

    q0v, v0v = as_vector("q0", q0, NQ), as_vector("v0", v0, NQ)
    T = positive("duration", duration)
    choice("model", model, MODELS)
    choice("base", base, BASES)
    choice("method", method, METHODS)
    rtol, atol = positive("rtol", rtol), positive("atol", atol)
    scale = positive("platform_scale", platform_scale)
    if base == "fixed" and scale != 1.0:
        raise InvalidInputError("platform_scale applies to base='floating' only; use 1.0")
    torque = _torque_function(tau)
    times = _sample_times(t_eval, T)
    if progress is not None and not callable(progress):
        raise InvalidInputError(
            f"progress must be a callable progress(t, nfev) or None, got {progress!r}"
        )
    budget = _Budget(T, _max_nfev(max_nfev), _time_limit(time_limit), progress, (rtol, atol))

    unpack: Callable[[Array], Unpacked]
    if base == "fixed":
        rhs, x0, unpack = _fixed_rhs(model, torque), np.concatenate([q0v, v0v]), _unpack_fixed
    elif model == "hand":
        rhs, x0, unpack = _hand_floating_rhs(q0v, v0v, torque, scale)
    else:
        rhs, x0, unpack = _floating_rhs(q0v, v0v, torque, scale)
    log.info("simulate %s/%s for %g s with %s, rtol=%g atol=%g", model, base, T, method, rtol, atol)
    budget.start()
    try:
        sol = solve_ivp(
            budget.wrap(rhs), (0.0, T), x0, method=method, t_eval=times, rtol=rtol, atol=atol
        )
    except (np.linalg.LinAlgError, FloatingPointError) as exc:
        raise SimulationError(f"integration failed: {exc}") from exc
    if not sol.success:
        # With t_eval, sol.t holds only the output times reached, possibly none:
        # the integrator's own progress is the budget's clock.
        raise SimulationError(
            f"integration failed at t = {budget.t:.6g} s of {T:g} s: {sol.message} "
            f"(rtol = {rtol:g}, atol = {atol:g}; tolerances far below 1e-14 cannot be met "
            "in double precision)"
        )
    q, v, base_q, base_v = unpack(np.asarray(sol.y.T))
    return SimulationResult(
        t=np.asarray(sol.t),
        q=q,
        v=v,
        base_q=base_q,
        base_v=base_v,
        model=model,
        base=base,
        method=method,
        rtol=rtol,
        atol=atol,
        nfev=int(sol.nfev),
    )


class _Budget:
    """Counts right-hand-side evaluations, enforces the limits, reports progress.

    Over a limit, the right-hand side raises :class:`SimulationError`, which
    ends ``solve_ivp`` (with every method) and leaves :func:`simulate` as is.
    """

    def __init__(
        self,
        duration: float,
        max_nfev: int,
        time_limit: float | None,
        progress: ProgressCallback | None,
        tolerances: tuple[float, float],
    ) -> None:
        self.duration = duration
        self.tolerances = tolerances
        self.max_nfev = max_nfev
        self.time_limit = time_limit
        self.progress = progress
        self.nfev = 0
        self.t = 0.0
        self.t0 = self.last_log = 0.0

    def start(self) -> None:
        self.t0 = self.last_log = time.monotonic()

    def wrap(self, rhs: Callable[[float, Array], Array]) -> Callable[[float, Array], Array]:
        def counted(t: float, x: Array) -> Array:
            self.nfev += 1
            self.t = max(self.t, float(t))
            if self.nfev > self.max_nfev:
                raise SimulationError(self.message("max_nfev"))
            if self.time_limit is not None and time.monotonic() - self.t0 > self.time_limit:
                raise SimulationError(self.message("time_limit"))
            if self.nfev % PROGRESS_EVERY == 0:
                self.report()
                self.project()
            return rhs(t, x)

        return counted

    def report(self) -> None:
        if self.progress is not None:
            self.progress(self.t, self.nfev)
        now = time.monotonic()
        if now - self.last_log >= LOG_EVERY:
            self.last_log = now
            log.info(
                "simulating: t = %.6g of %g s after %d evaluations and %.0f s",
                self.t,
                self.duration,
                self.nfev,
                now - self.t0,
            )

    def project(self) -> None:
        """Refuse now a run that, at its pace so far, would run past a limit.

        The pace is the simulated time per evaluation (and per second of wall
        time) up to here. The integrator's steps shrink as the motion speeds up
        under constant torques, so the pace rarely improves: a run projected
        past its budget is stopped after :data:`PROGRESS_EVERY` evaluations,
        not at the end of the budget.
        """
        pace = self.t / self.nfev  # simulated seconds per evaluation
        need = math.inf if pace <= 0.0 else self.duration / pace
        if need > self.max_nfev:
            raise SimulationError(self.message("max_nfev", projected=need))
        if self.time_limit is not None and self.t > 0.0:
            wall = (time.monotonic() - self.t0) * self.duration / self.t
            if wall > self.time_limit:
                raise SimulationError(self.message("time_limit", projected=wall))

    def message(self, reason: str, projected: float | None = None) -> str:
        rtol, atol = self.tolerances
        where = f"at t = {self.t:.6g} s of duration = {self.duration:g} s"
        if reason == "max_nfev":
            spent = f"after max_nfev = {self.max_nfev} right-hand-side evaluations"
            raise_it = "raise max_nfev"
        else:
            spent = (
                f"after time_limit = {self.time_limit:g} s of wall time "
                f"({self.nfev - 1} right-hand-side evaluations)"
            )
            raise_it = "raise time_limit"
        if projected is not None:
            unit = "right-hand-side evaluations" if reason == "max_nfev" else "s of wall time"
            limit = self.max_nfev if reason == "max_nfev" else self.time_limit
            spent = (
                f"after {self.nfev} right-hand-side evaluations: at its pace so far the run "
                f"would need about {projected:.3g} {unit}, over {reason} = {limit:g}"
            )
        return (
            f"simulation stopped {spent}, {where}: the run needs more steps than that "
            f"at rtol = {rtol:g}, atol = {atol:g} (large v0 or tau make the motion fast, "
            f"a long duration makes it long); give smaller v0, tau or duration, looser "
            f"rtol/atol, or {raise_it}"
        )


def _max_nfev(value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInputError(f"max_nfev must be an integer >= 1, got {value!r}")
    return int(value)


def _time_limit(value: float | None) -> float | None:
    if value is None:
        return None
    try:
        limit = float(value)
    except (TypeError, ValueError):
        limit = math.nan
    if not limit > 0.0 or math.isnan(limit):
        raise InvalidInputError(f"time_limit must be a number > 0 [s] or None, got {value!r}")
    return limit


def _torque_function(tau: ArrayLike | TorqueFunction) -> Callable[[float, Array, Array], Array]:
    if callable(tau):
        fn = tau

        def checked(t: float, q: Array, v: Array) -> Array:
            return as_vector("tau(t, q, v)", fn(t, q, v), NQ)

        return checked
    constant = as_vector("tau", tau, NQ)
    return lambda t, q, v: constant


def _sample_times(t_eval: ArrayLike | None, T: float) -> Array:
    if t_eval is None:
        return np.linspace(0.0, T, DEFAULT_SAMPLES)
    times = as_vector("t_eval", t_eval)
    if times.size == 0 or np.any(np.diff(times) <= 0.0):
        raise InvalidInputError("t_eval must be a non-empty, strictly increasing vector")
    if times[0] < 0.0 or times[-1] > T:
        raise InvalidInputError(
            f"t_eval must lie within [0, duration] = [0, {T:g}] s, "
            f"got [{times[0]:g}, {times[-1]:g}]"
        )
    return times


def _fixed_rhs(model: str, torque: Callable[[float, Array, Array], Array]) -> Any:
    if model == "hand":
        from detumbler.dynamics.lagrangian import LagrangianArm

        arm = LagrangianArm()

        def accel(t: float, q: Array, v: Array) -> Array:
            return arm.forward_dynamics(q, v, torque(t, q, v))

    else:
        import pinocchio as pin

        from detumbler.model.robot import load_robot

        robot = load_robot("fixed")

        def accel(t: float, q: Array, v: Array) -> Array:
            return np.asarray(pin.aba(robot.model, robot.data, q, v, torque(t, q, v)))

    def rhs(t: float, x: Array) -> Array:
        q, v = x[:NQ], x[NQ:]
        return np.concatenate([v, accel(t, q, v)])

    return rhs


def _floating_rhs(
    q0: Array, v0: Array, torque: Callable[[float, Array, Array], Array], scale: float
) -> tuple[Any, Array, Callable[[Array], Unpacked]]:
    import pinocchio as pin

    from detumbler.dynamics import freeflyer
    from detumbler.model.robot import load_robot

    robot = load_robot("floating")
    m = robot.model if scale == 1.0 else freeflyer.with_heavier_platform(robot.model, scale)
    d = m.createData()
    q_init = np.concatenate([np.zeros(3), [0.0, 0.0, 0.0, 1.0], q0])
    v_init = freeflyer.zero_momentum_velocity(m, d, q_init, v0)
    zeros = np.zeros(freeflyer.NV_BASE)

    def rhs(t: float, x: Array) -> Array:
        q = freeflyer.normalized(x[: m.nq])
        v = x[m.nq :]
        tau_full = np.concatenate([zeros, torque(t, q[7:], v[6:])])
        return np.concatenate([freeflyer.configuration_rate(q, v), pin.aba(m, d, q, v, tau_full)])

    def unpack(X: Array) -> Unpacked:
        base_q = _unit_quaternions(X[:, :7])
        return X[:, 7:13].copy(), X[:, 19:].copy(), base_q, X[:, 13:19].copy()

    return rhs, np.concatenate([q_init, v_init]), unpack


def _hand_floating_rhs(
    q0: Array, v0: Array, torque: Callable[[float, Array, Array], Array], scale: float
) -> tuple[Any, Array, Callable[[Array], Unpacked]]:
    """State ``[base pose (7), q (6), v (6)]``; the platform twist follows from zero momentum."""
    from detumbler.dynamics import freeflyer
    from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm
    from detumbler.params import PAPER

    params = PAPER
    if scale != 1.0:
        params = dataclasses.replace(
            PAPER,
            platform_mass=scale * PAPER.platform_mass,
            platform_inertia=_scaled(PAPER.platform_inertia, scale),
            panel_mass=scale * PAPER.panel_mass,
            panel_inertia=_scaled(PAPER.panel_inertia, scale),
        )
    arm = FloatingLagrangianArm(params)

    def rhs(t: float, x: Array) -> Array:
        pose, q, v = freeflyer.normalized(x[:7]), x[7:13], x[13:]
        full_q, full_v = np.concatenate([pose, q]), np.concatenate([arm.base_twist(q, v), v])
        pose_rate = freeflyer.configuration_rate(full_q, full_v)[:7]
        return np.concatenate([pose_rate, v, arm.forward_dynamics(q, v, torque(t, q, v))])

    def unpack(X: Array) -> Unpacked:
        q, v = X[:, 7:13].copy(), X[:, 13:].copy()
        twists = np.array([arm.base_twist(qi, vi) for qi, vi in zip(q, v, strict=True)])
        return q, v, _unit_quaternions(X[:, :7]), twists

    x0 = np.concatenate([np.zeros(3), [0.0, 0.0, 0.0, 1.0], q0, v0])
    return rhs, x0, unpack


def _scaled(x: tuple[float, float, float], f: float) -> tuple[float, float, float]:
    return (f * x[0], f * x[1], f * x[2])


def _unpack_fixed(X: Array) -> Unpacked:
    return X[:, :NQ].copy(), X[:, NQ:].copy(), None, None


def _unit_quaternions(poses: Array) -> Array:
    out = poses.copy()
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    return out
