"""What a planner needs from a problem, and what it gives back.

The planner core (:mod:`detumbler.planning.bifmt`) works on anything that satisfies
:class:`PlanningProblem`: our own :class:`~detumbler.planning.problem.DeploymentProblem`,
or the OMPL adapter in ``plugins/detumbler_ompl`` that wraps an OMPL
``SpaceInformation``. Validity is batch-first: one call checks many states.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

BatchValidity = Callable[[NDArray[np.float64]], NDArray[np.bool_]]
"""Batch state validity: an ``(n, d)`` array of states in, ``(n,)`` bools out."""


@runtime_checkable
class PlanningProblem(Protocol):
    """A single-query planning problem on a box in R^d.

    A problem may also have ``goals``, a ``(g, d)`` array of several goal
    states (not part of the protocol: ``goal`` stays required, one of them).
    :class:`~detumbler.planning.bifmt.BiFMTStar` and ``FMTStar`` then plan
    to all of them (each a root of the goal tree) and end at the best.

    A problem whose motions are checked one at a time (a Python checker per
    state, as OMPL's) may have ``check_motion(a, b) -> bool`` for two
    ``(d,)`` states: the FMT* family then checks each edge from its compiled
    loop when lazy FMT* asks for it, instead of in batches of
    ``motions_valid`` (which stays required).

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

    def is_valid(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row of an ``(n, d)`` array; returns ``(n,)`` bools."""
        ...

    def motions_valid(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the straight segments ``A[i] -> B[i]``; returns ``(m,)`` bools."""
        ...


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
