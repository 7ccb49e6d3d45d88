"""Plan any detumbler problem with any planner OMPL can run, by name.

:func:`setup_for` wraps a :class:`~detumbler.protocol.PlanningProblem` in an
``og.SimpleSetup`` (real vector space with the problem's bounds, the
problem's batch validity as a :class:`BatchStateValidityChecker`, its start
and goal (an ``ob.GoalStates`` of its ``goals`` if it has them), an
objective); :func:`solve` runs one planner on it and returns detumbler's
:class:`~detumbler.protocol.PlanResult`. ``detumbler plan --planner NAME``
calls :func:`solve`.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
from numpy.typing import NDArray

from detumbler.checks import as_states, as_vector, positive
from detumbler.errors import InvalidInputError
from detumbler.planning.options import sample_count
from detumbler.protocol import (
    ChecksOneState,
    ChecksSegmentsAt,
    HasGoals,
    HasObjective,
    HasResolution,
    PlanningProblem,
    PlanResult,
    PlanStats,
    PlanStatus,
    as_planning_problem,
)
from detumbler_ompl._states import new_state, path_to_array
from detumbler_ompl._status import from_ompl
from detumbler_ompl.objectives import ompl_objective
from detumbler_ompl.registry import is_ompl_planner, make_planner, takes_samples
from detumbler_ompl.validity import BatchStateValidityChecker

log = logging.getLogger(__name__)


def setup_for(
    problem: PlanningProblem,
    objective: str | None = None,
    resolution: float | None = None,
    objective_options: dict[str, Any] | None = None,
) -> Any:
    """An ``og.SimpleSetup`` (set up) for ``problem``.

    Args:
        problem: any :class:`~detumbler.protocol.PlanningProblem`.
        objective: ``"length"``, ``"jacobian-trace"`` or ``"platform-disturbance"``
            (:func:`~detumbler_ompl.objectives.ompl_objective`); ``None``:
            the problem's ``objective`` attribute if it has one (benchmark
            queries that compare objectives), else ``"length"``.
        resolution: longest segment OMPL's motion validator leaves unchecked
            [rad]; ``None`` takes ``problem.resolution`` when the problem has
            one, else OMPL's default (1 % of the space's extent).
        objective_options: passed to the objective (``weight=``); ``None``:
            the problem's ``objective_options`` attribute if it has one.

    Returns:
        The ``og.SimpleSetup`` with its ``SpaceInformation`` set up (no planner:
        ``ss.setup()`` would build OMPL's default one, drawing from OMPL's RNG);
        its ``getStateValidityChecker()`` is a
        :class:`BatchStateValidityChecker` around ``problem.states_free`` (and
        ``problem.state_free(q) -> bool``, a scalar twin for OMPL's
        per-state calls, when the problem has one, and its
        ``segments_free_at(A, B, counts, include_start, exact_end)`` at OMPL's
        discretisation for the batch motion checks, when it has that). Its goal is an
        ``ob.GoalStates`` of ``problem.goals`` ``(g, d)`` when the problem
        has that attribute, else the ``ob.GoalState`` of ``problem.goal``.

    Raises:
        InvalidInputError: a start, goal or bounds of the wrong shape, or
            ``problem.goals`` not a non-empty ``(g, d)`` array.
    """
    lower = as_vector("problem.lower", problem.lower)
    upper = as_vector("problem.upper", problem.upper, lower.shape[0])
    dim = lower.shape[0]
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    problem = as_planning_problem(problem)
    state_valid = problem.state_free if isinstance(problem, ChecksOneState) else None
    at = problem.segments_free_at if isinstance(problem, ChecksSegmentsAt) else None
    segments = None if at is None else _ompl_segments(at)
    ss.setStateValidityChecker(
        BatchStateValidityChecker(si, problem.states_free, state_valid, segments)
    )
    if resolution is None and isinstance(problem, HasResolution):
        resolution = problem.resolution
    if resolution is not None:
        extent = float(np.linalg.norm(upper - lower))
        si.setStateValidityCheckingResolution(positive("resolution", resolution) / extent)
    start = new_state(space, as_vector("problem.start", problem.start, dim))
    goals = problem.goals if isinstance(problem, HasGoals) else None
    if goals is None:
        goal = new_state(space, as_vector("problem.goal", problem.goal, dim))
        ss.setStartAndGoalStates(start, goal)
        kept: tuple[Any, ...] = (goal,)
    else:
        rows = as_states("problem.goals", goals, dim)
        if rows.shape[0] == 0:
            raise InvalidInputError(f"problem.goals must hold at least one ({dim},) state")
        goal_set = ob.GoalStates(si)
        kept = tuple(new_state(space, row) for row in rows)
        for state in kept:
            goal_set.addState(state)
        ss.setStartState(start)
        ss.setGoal(goal_set)
        kept += (goal_set,)
    if objective is None:
        objective = str(problem.objective) if isinstance(problem, HasObjective) else "length"
        if objective_options is None and isinstance(problem, HasObjective):
            objective_options = dict(problem.objective_options)
    options = objective_options or {}
    ss.setOptimizationObjective(ompl_objective(si, objective, problem, **options))
    si.setup()
    # The space frees these states; keep them alive with the setup.
    ss._detumbler_keep = (space, start, *kept)
    return ss


def _ompl_segments(
    at: Callable[..., Any],
) -> Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]], Any]:
    """``segments_free_at`` at OMPL's motion discretisation: no start state, the exact end."""

    def segments(A: NDArray[np.float64], B: NDArray[np.float64], counts: NDArray[np.int64]) -> Any:
        return at(A, B, counts, include_start=False, exact_end=True)

    return segments


def solve(
    problem: PlanningProblem,
    planner: str = "BFMT",
    samples: int = 1000,
    seed: int | None = None,
    time_limit: float = 10.0,
    objective: str = "length",
    resolution: float | None = None,
    objective_options: dict[str, Any] | None = None,
    **settings: Any,
) -> PlanResult:
    """Plan ``problem`` with the planner called ``planner``.

    Args:
        problem: any :class:`~detumbler.protocol.PlanningProblem`.
        planner: a name from
            :func:`~detumbler_ompl.registry.available_planners` (OMPL's
            planners in :data:`~detumbler_ompl.registry.OMPL_PLANNERS` and
            the ``detumbler.planners`` entry points such as BiFMTstar).
        samples: sample count N for the FMT family, an integer in [2,
            :data:`~detumbler.planning.options.MAX_SAMPLES`]
            (:func:`~detumbler.planning.options.sample_count`).
        seed: seed for detumbler's planners. OMPL's planners have no seed of
            their own: for them a seed reseeds OMPL's process-wide RNG
            (``ompl.util.RNG.setSeed``), so that the same seed gives the same
            answer; ``None`` leaves OMPL's RNG alone.
        time_limit: planning time limit [s].
        objective: ``"length"``, ``"jacobian-trace"`` or ``"platform-disturbance"``.
        resolution: motion-check resolution [rad], see :func:`setup_for`.
        objective_options: the objective's options (``weight=``), see :func:`setup_for`.
        **settings: passed to :func:`~detumbler_ompl.registry.make_planner`.

    Returns:
        A :class:`~detumbler.protocol.PlanResult`: ``path`` ``(k, d)``,
        ``cost`` under the OMPL objective (the same for every planner),
        ``status``, ``stats`` (``samples``: the valid samples drawn, as
        :meth:`~detumbler.planning.bifmt.BiFMTStar.plan` reports them: the
        core's count for detumbler's planners, N for OMPL's FMT family, 0
        for the others) and ``extra`` with ``planner``,
        ``ompl_status`` and ``cpu_seconds`` (the calling thread's CPU time
        in the planner's ``solve``, which other processes' load does not
        inflate as it does the wall-clock ``stats.seconds``).

    Raises:
        InvalidInputError: unknown planner, objective or setting, or bad
            numbers (``samples`` not in [2, ``MAX_SAMPLES``], ``time_limit <= 0``).
    """
    positive("time_limit", time_limit)
    if is_ompl_planner(planner):  # detumbler's own planners check it in their options
        samples = sample_count(samples)
    ss = setup_for(problem, objective, resolution, objective_options)
    si = ss.getSpaceInformation()
    if seed is not None and is_ompl_planner(planner):
        _seed_ompl(int(seed))
    plan = make_planner(planner, si, samples=samples, seed=seed, **settings)
    plan.setProblemDefinition(ss.getProblemDefinition())
    checker = ss.getStateValidityChecker()
    with _ompl_logging():
        plan.setup()
        checker.state_checks = 0
        ptc = ob.timedPlannerTerminationCondition(float(time_limit))
        t0, c0 = time.perf_counter(), time.thread_time()
        status = plan.solve(ptc)
        seconds = time.perf_counter() - t0
        cpu_seconds = time.thread_time() - c0
    name = status.asString() if hasattr(status, "asString") else str(status)
    result_status = from_ompl(status)
    dim = si.getStateDimension()
    pdef = ss.getProblemDefinition()
    path = np.zeros((0, dim))
    cost = math.inf
    if result_status is PlanStatus.EXACT_SOLUTION and pdef.hasExactSolution():
        solution = pdef.getSolutionPath()
        path = path_to_array(solution, dim)
        cost = float(solution.cost(ss.getOptimizationObjective()).value())
    core = getattr(plan, "last_result", None)
    core_stats = core.stats if core is not None else None
    if hasattr(plan, "last_result"):  # detumbler's planners: the samples their core drew
        drawn = core_stats.samples if core_stats else 0
    else:  # OMPL's FMT family draws N valid samples (a stopped run may have drawn fewer)
        drawn = int(samples) if takes_samples(plan) else 0
    stats = PlanStats(
        samples=core_stats.samples if core_stats else drawn,
        collision_checks=(
            core_stats.collision_checks if core_stats else int(si.getCheckedMotionCount())
        ),
        state_checks=int(checker.state_checks),
        iterations=core_stats.iterations if core_stats else 0,
        seconds=seconds,
    )
    return PlanResult(
        path=path,
        cost=cost,
        status=result_status,
        stats=stats,
        extra={"planner": planner, "ompl_status": name, "cpu_seconds": cpu_seconds},
    )


@contextlib.contextmanager
def _ompl_logging() -> Iterator[None]:
    """OMPL's console messages follow this module's logger: shown at DEBUG, else warnings only.

    OMPL prints its Info/Debug lines to standard output, where they would
    break ``detumbler plan --json``; the library leaves output to its caller.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_DEBUG if log.isEnabledFor(logging.DEBUG) else ou.LOG_WARN)
    try:
        yield
    finally:
        ou.setLogLevel(level)


def _seed_ompl(seed: int) -> None:
    """Reseed OMPL's RNG seed generator: RNGs created from now on are deterministic.

    OMPL logs an error when seeds were generated before ("changing seed now
    will not lead to deterministic sampling"); that concerns RNGs that already
    exist, not the planner about to be built, so the message is silenced.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(seed + 1)  # OMPL reads 0 as "pick a seed"
    finally:
        ou.setLogLevel(level)
