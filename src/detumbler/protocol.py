"""What a planner needs from a problem, and what it gives back.

The planner core (:mod:`detumbler.planning.bifmt`) works on anything that satisfies
:class:`PlanningProblem`: our own :class:`~detumbler.planning.problem.DeploymentProblem`
and :class:`~detumbler.planning.robot_problem.RobotProblem`, or the OMPL adapter in
``plugins/detumbler_ompl`` that wraps an OMPL ``SpaceInformation``. Validity is
batch-first: one call checks many states.

A problem may offer more, each declared by a small protocol below (checked by
``isinstance``, at run time, and by mypy at the call sites): several goal
states (:class:`HasGoals`), a metric (:class:`HasMetric`), motions checked
one at a time (:class:`ChecksMotionsOneAtATime`), the exact free volume
(:class:`HasFreeVolume`), a one-state check (:class:`ChecksOneState`),
segment checks at given step counts (:class:`ChecksSegmentsAt`), a
motion-check step (:class:`HasResolution`), an objective
(:class:`HasObjective`), full configurations (:class:`HasFullConfigurations`),
joint limits (:class:`HasJointLimits`), a free-floating model
(:class:`HasFloatingModel`) and obstacles (:class:`HasObstacles`).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from detumbler.planning.metric import SpaceMetric

BatchValidity = Callable[[NDArray[np.float64]], NDArray[np.bool_]]
"""Batch state validity: an ``(n, d)`` array of states in, ``(n,)`` bools out."""


@runtime_checkable
class PlanningProblem(Protocol):
    """A single-query planning problem on a box in R^d.

    Problems written for the old names (``is_valid`` and ``motions_valid``
    instead of :meth:`states_free` and :meth:`segments_free`) are taken by
    the planners through :func:`as_planning_problem`.

    Attributes:
        start: start configuration, ``(d,)`` array [rad].
        goal: goal configuration, ``(d,)`` array [rad].
        lower: lower box bounds, ``(d,)`` array [rad].
        upper: upper box bounds, ``(d,)`` array [rad].
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row of an ``(n, d)`` array; returns ``(n,)`` bools."""
        ...

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the straight segments ``A[i] -> B[i]``; returns ``(m,)`` bools."""
        ...


class MotionChecks(enum.Enum):
    """How the planner core checks a problem's motions."""

    #: In batches of :meth:`PlanningProblem.segments_free`, a window at a time.
    BATCHES = "batches"
    #: One edge at a time from the compiled loop, when lazy FMT* asks for it
    #: (:meth:`ChecksMotionsOneAtATime.check_motion`): for a Python checker
    #: per state, as OMPL's.
    ONE_AT_A_TIME = "one-at-a-time"


@runtime_checkable
class ChecksMotionsOneAtATime(Protocol):
    """A problem that says how its motions are checked, and checks one.

    Attributes:
        motion_checks: :attr:`MotionChecks.ONE_AT_A_TIME` to have the core
            call :meth:`check_motion` per edge; :attr:`MotionChecks.BATCHES`
            for ``segments_free`` in batches.
    """

    motion_checks: MotionChecks

    def check_motion(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        """Validity of one motion between two ``(d,)`` states."""
        ...


@runtime_checkable
class HasGoals(Protocol):
    """Several goal states: the planners plan to all (each a root of the goal tree).

    Attributes:
        goals: ``(g, d)`` goal states; ``goal`` stays required, one of them.
    """

    goals: NDArray[np.float64]


@runtime_checkable
class HasMetric(Protocol):
    """A non-Euclidean space (SO2, SO3, ... of the OMPL adapter).

    Attributes:
        metric: the space's metric, or ``None`` for the Euclidean fast path.
    """

    metric: SpaceMetric | None


@runtime_checkable
class HasFreeVolume(Protocol):
    """A problem that knows mu(X_free) of eq. (20)."""

    def free_volume(self) -> float | None:
        """The free volume [rad^d], or ``None`` when unknown."""
        ...


@runtime_checkable
class ChecksOneState(Protocol):
    """A plain-Python check of one state, for OMPL's per-state calls."""

    def state_free(self, q: Sequence[float]) -> bool:
        """Validity of one state of ``d`` floats."""
        ...


@runtime_checkable
class ChecksSegmentsAt(Protocol):
    """Segment checks at given step counts (:class:`~detumbler.model.segments.Segments`)."""

    def segments_free_at(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        counts: NDArray[np.int64],
        include_start: bool = True,
        exact_end: bool = False,
    ) -> NDArray[np.bool_]:
        """Validity of each segment's interpolated states, ``(m,)`` bools."""
        ...


@runtime_checkable
class HasResolution(Protocol):
    """A motion-check step.

    Attributes:
        resolution: largest step between states checked along a motion [rad].
    """

    resolution: float


@runtime_checkable
class HasObjective(Protocol):
    """An objective the benchmark's setup optimises on this problem.

    Attributes:
        objective: an objective name (:mod:`detumbler.planning.objectives`).
        objective_options: its keyword options.
    """

    objective: str
    objective_options: Mapping[str, Any]


@runtime_checkable
class HasFullConfigurations(Protocol):
    """States that are part of a robot's configuration."""

    def to_full(self, Q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Full configurations ``(n, nq)`` of states ``(n, d)``."""
        ...


@runtime_checkable
class HasJointLimits(Protocol):
    """Speed and acceleration bounds for the time parameterisation, eq. (25).

    Attributes:
        velocity_limits: ``(d,)`` speed bounds [rad/s].
        acceleration_limits: ``(d,)`` acceleration bounds [rad/s^2].
    """

    velocity_limits: NDArray[np.float64]
    acceleration_limits: NDArray[np.float64]


@runtime_checkable
class HasFloatingModel(Protocol):
    """A robot that can be put on a free-flyer root."""

    def floating_model(self) -> Any:
        """The ``pin.Model`` on a free-flyer root."""
        ...


@runtime_checkable
class HasObstacles(Protocol):
    """Obstacles a viewer can draw.

    Attributes:
        obstacles: the obstacles, a tuple.
    """

    obstacles: tuple[Any, ...]


class _OldNames:
    """A problem written for the old protocol names, seen through the new ones.

    Every attribute is the wrapped problem's; :meth:`states_free` and
    :meth:`segments_free` call its ``is_valid`` and ``motions_valid``.
    """

    def __init__(self, problem: Any) -> None:
        self._problem = problem

    def __getattr__(self, name: str) -> Any:
        return getattr(self._problem, name)

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """The wrapped problem's ``is_valid``."""
        out: NDArray[np.bool_] = self._problem.is_valid(Q)
        return out

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """The wrapped problem's ``motions_valid``."""
        out: NDArray[np.bool_] = self._problem.motions_valid(A, B)
        return out


def as_planning_problem(problem: Any) -> PlanningProblem:
    """``problem`` itself, or, written for the old names, a view with the new ones.

    A problem with ``is_valid`` (and ``motions_valid``) but no
    ``states_free`` (the protocol before they were renamed) is wrapped so
    that the planners see :class:`PlanningProblem`.

    Args:
        problem: a planning problem.

    Returns:
        A :class:`PlanningProblem`.
    """
    if hasattr(problem, "states_free") or not hasattr(problem, "is_valid"):
        return problem
    view: PlanningProblem = _OldNames(problem)
    return view


class PlanStatus(enum.Enum):
    """Outcome of a planning query (mirrors OMPL's ``PlannerStatus``)."""

    EXACT_SOLUTION = "exact_solution"
    TIMEOUT = "timeout"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    FAILURE = "failure"

    @property
    def solved(self) -> bool:
        """True when a path from start to goal was found."""
        return self is PlanStatus.EXACT_SOLUTION


@dataclass(frozen=True)
class PlanStats:
    """Counters of one planning run.

    Attributes:
        samples: number of samples drawn (start and goal excluded).
        collision_checks: number of edge (motion) checks.
        state_checks: number of state validity checks.
        iterations: wavefront expansions performed (for the FMT* family the
            expansions kept, those of lazy FMT*; see ``PlannerTrees.discarded``).
        seconds: wall time of the run [s].
        edge_evaluations: neighbour edges priced while choosing parents (the
            search's edge work, checked or not); 0 where a planner does not count.
    """

    samples: int = 0
    collision_checks: int = 0
    state_checks: int = 0
    iterations: int = 0
    seconds: float = 0.0
    edge_evaluations: int = 0


@dataclass(frozen=True, eq=False)
class PlannerTrees:
    """The graph a sampling-based planner grew, for viewers and tests.

    Attributes:
        samples: ``(n, d)`` graph nodes [rad]: start (node 0), the goal
            states (nodes ``1 .. goal_count``), then the samples.
        parents: ``(trees, n)`` parent of each node in each tree (tree 0 from
            the start, tree 1 to the goal states, each a root), -1 for none;
            ``None`` when the run was stopped (TIMEOUT) and its trees are not final.
        meeting: the node joining the start tree to the goal tree on the
            solution path (the goal node reached, for a single tree); ``None``
            when unsolved.
        tree_cost: cost of the solution path summed along the tree edges;
            ``None`` when unsolved.
        rounds: how many windows of edges assumed valid were checked (the
            FMT* family checks edges in windows, lazy FMT*'s order).
        discarded: expansions undone because an edge they assumed valid was
            not (work beyond lazy FMT*'s, which ``iterations`` counts).
        neighbours: neighbours per node (k-nearest graph), or ``None``.
        radius: neighbourhood radius of the ball graph, eq. (20) [rad], or ``None``.
        free_volume: mu(X_free) used in eq. (20) [rad^d], or ``None``.
        free_volume_source: where it came from: ``"exact"`` (the problem's
            ``free_volume()``), ``"estimate"`` (valid fraction of the samples)
            or ``"given"``; ``None`` with no volume.
        goal_count: how many goal nodes follow the start (the problem's valid
            goal states).
    """

    samples: NDArray[np.float64]
    parents: NDArray[np.int64] | None = None
    meeting: int | None = None
    tree_cost: float | None = None
    rounds: int = 0
    discarded: int = 0
    neighbours: int | None = None
    radius: float | None = None
    free_volume: float | None = None
    free_volume_source: str | None = None
    goal_count: int = 1


@dataclass(frozen=True)
class PlanResult:
    """Result of :meth:`BiFMTStar.plan`.

    Attributes:
        path: ``(k, d)`` array of waypoints from start to goal; ``(0, d)`` when
            no solution was found.
        cost: cost of ``path`` under the planner's objective; ``inf`` when
            unsolved.
        status: a :class:`PlanStatus`.
        stats: a :class:`PlanStats`.
        extra: planner-specific data (e.g. the OMPL planner's name and status).
        trees: the planner's graph (:class:`PlannerTrees`), or ``None`` when the
            planner gives none or failed before growing one.
    """

    path: NDArray[np.float64]
    cost: float
    status: PlanStatus
    stats: PlanStats
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    trees: PlannerTrees | None = field(default=None, compare=False, repr=False)

    @property
    def solved(self) -> bool:
        """True when ``path`` connects start and goal."""
        return self.status.solved
