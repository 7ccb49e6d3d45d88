"""Named, seeded benchmark experiments.

Each experiment builds a list of single-query problems from its seed, so the
same name gives the same queries in every process (the runner rebuilds them
in each worker). Problems on our robot come from
:class:`detumbler.planning.problem.DeploymentProblem`; ``ur5`` and ``panda`` are
example-robot-data arms through the general
:class:`detumbler.planning.robot_problem.RobotProblem`, with a pillar in the
workspace and queries whose straight segment is blocked.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler.checks import choice
from detumbler.errors import InvalidInputError, PlanningError
from detumbler.protocol import (
    ChecksOneState,
    ChecksSegmentsAt,
    HasResolution,
    as_planning_problem,
)

#: OMPL FMT/BFMT radius multiplier matching our default ``eta = 0.2`` (``eta = 2 (rm - 1)``).
OMPL_RADIUS_MULTIPLIER = 1.1

#: Planner configurations run by default: (name in logs, registry name, settings).
#: FMT runs with BFMT's default heuristics on, so the two differ only by the
#: second tree; our planners run with their cost-to-go heuristic on to match
#: (the core's default too) and otherwise the core's defaults (reported in logs).
#: ``BiFMTstar-paper`` is table 3's ingredients on the experiment's objective (path
#: length, as every planner here): the eq. (20) ball, cost order and the first-meeting
#: stop; its ``free_volume="exact"`` falls back to the estimate, as the OMPL problem
#: adapter knows no exact volume.
#: OMPL's FMT and BFMT run at radius multiplier 1.1 (BFMT's default is 1.0), which
#: gives the k of our planners' default ``eta = 0.2 = 2 (rm - 1)``: every k-nearest
#: FMT-family planner here sees the same neighbour count
#: (:func:`detumbler_bench.settings.neighbour_count`). Every planner checks
#: motions at the query's ``resolution`` (set on the space by ``setup_for``).
PLANNERS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("BiFMTstar", "BiFMTstar", {"heuristic": True}),
    (
        "BiFMTstar-paper",
        "BiFMTstar",
        {"k_nearest": False, "heuristic": False, "termination": "first-meeting"},
    ),
    ("FMTstar", "FMTstar", {"heuristic": True}),
    ("FMT", "FMT", {"heuristics": True, "radius_multiplier": OMPL_RADIUS_MULTIPLIER}),
    ("BFMT", "BFMT", {"radius_multiplier": OMPL_RADIUS_MULTIPLIER}),
    ("RRTstar", "RRTstar", {}),
    ("RRTConnect", "RRTConnect", {}),
    ("BITstar", "BITstar", {}),
    ("PRMstar", "PRMstar", {}),
    ("InformedRRTstar", "InformedRRTstar", {}),
)


class Query:
    """A problem with another start and goal (PlanningProblem).

    Args:
        base: the problem giving validity, bounds and resolution (its
            ``resolution`` [rad] is required: every planner of the
            benchmark checks motions at it).
        start, goal: ``(d,)`` configurations [rad].
        optimum: best known cost of this query (``None`` if unknown).
        state_valid: one-state check for OMPL's per-state calls
            (``state_free``); by default the base problem's ``state_free``
            if it has one.

    Raises:
        InvalidInputError: ``base`` has no ``resolution``.
    """

    def __init__(
        self,
        base: Any,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        optimum: float | None = None,
        state_valid: Callable[[list[float]], bool] | None = None,
    ) -> None:
        self.base = as_planning_problem(base)
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.lower = np.asarray(base.lower, dtype=float)
        self.upper = np.asarray(base.upper, dtype=float)
        self.optimum = optimum
        #: ``"kernel"`` or ``"coal"`` for collision validity, else ``None``.
        self.collision_backend: str | None = getattr(base, "collision_backend", None)
        if not isinstance(base, HasResolution) or base.resolution is None:
            raise InvalidInputError(
                f"benchmark query base {type(base).__name__} has no motion-check resolution;"
                " give a problem with a positive `resolution` [rad], so every planner checks"
                " motions at the same, explicit step"
            )
        #: motion-check step [rad], set on every planner's space by ``setup_for``.
        self.resolution = float(base.resolution)
        if state_valid is None and isinstance(base, ChecksOneState):
            state_valid = base.state_free
        if state_valid is not None:
            self.state_free = state_valid
        if isinstance(base, ChecksSegmentsAt):
            #: the base problem's motion check at given step counts (OMPL's fast path).
            self.segments_free_at = base.segments_free_at

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row of an ``(n, d)`` array (the base problem's)."""
        return np.asarray(self.base.states_free(np.atleast_2d(Q)), dtype=bool)

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the segments ``A[i] -> B[i]`` (the base problem's)."""
        return np.asarray(self.base.segments_free(A, B), dtype=bool)


@dataclass(frozen=True)
class Experiment:
    """A benchmark experiment definition.

    Attributes:
        name: the experiment's name (``detumbler benchmark NAME``).
        description: one line for tables.
        build: ``build(queries, seed) -> list[Query]``.
        queries: number of queries.
        seed: seed of the query generator.
        runs: runs per planner and query.
        time_limit: per run [s].
        samples: N for the FMT family.
        quick: overrides for ``--quick`` (queries, runs, time_limit, samples).
    """

    name: str
    description: str
    build: Callable[[int, int], list[Query]]
    queries: int = 1
    seed: int = 0
    runs: int = 10
    time_limit: float = 1.0
    samples: int = 1000
    quick: dict[str, Any] = field(default_factory=dict)


def _deployment(**kwargs: Any) -> Any:
    try:
        module = importlib.import_module("detumbler.planning.problem")
    except ModuleNotFoundError as exc:
        raise PlanningError(
            "this experiment needs detumbler.planning.problem.DeploymentProblem (planner core), "
            "which is not installed"
        ) from exc
    return module.DeploymentProblem.paper(**kwargs)


def random_queries(
    base: Any,
    n: int,
    seed: int,
    blocked: bool = False,
    min_dist: float = 1.0,
    state_valid: Callable[[list[float]], bool] | None = None,
) -> list[Query]:
    """``n`` seeded random valid start/goal pairs of ``base``.

    Args:
        base: a PlanningProblem.
        n: number of queries.
        seed: generator seed.
        blocked: keep only pairs whose straight segment is invalid.
        min_dist: smallest start-goal distance [rad].
        state_valid: scalar validity twin handed to every :class:`Query`.

    Raises:
        PlanningError: not enough pairs found in 200 000 draws.
    """
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(base.lower), np.asarray(base.upper)
    out: list[Query] = []
    for _ in range(2000):
        X = rng.uniform(lower, upper, (100, lower.shape[0]))
        X = X[base.states_free(X)]
        for a, b in zip(X[0::2], X[1::2], strict=False):
            if np.linalg.norm(b - a) < min_dist:
                continue
            straight = bool(base.segments_free(a[None], b[None])[0])
            if blocked and straight:
                continue
            # Without obstacles in the way the straight segment is optimal.
            opt = float(np.linalg.norm(b - a)) if straight else None
            out.append(Query(base, a, b, opt, state_valid))
            if len(out) == n:
                return out
    raise PlanningError(f"found only {len(out)} of {n} random queries")


def deck_obstacles() -> tuple[Any, ...]:
    """An antenna mast on the platform deck that blocks the paper's straight path.

    The mast (a cylinder, 0.12 m radius) stands on the deck under the
    elbow's position at the middle of the straight start-goal segment.
    """
    from detumbler.model.collision import Cylinder

    base = _deployment(validity="analytic")
    mid_q = base.to_full(0.5 * (base.start + base.goal)[None])[0]
    import pinocchio as pin

    from detumbler.model.robot import load_robot

    robot = load_robot()
    q = robot.neutral().copy()
    q[robot.arm_q_slice] = mid_q
    pin.forwardKinematics(robot.model, robot.data, q)
    elbow = robot.data.oMi[3].translation
    top = float(elbow[2])
    return (Cylinder(radius=0.12, length=top, position=(elbow[0], elbow[1], top / 2)),)


def _paper(n: int, seed: int) -> list[Query]:
    p = _deployment(validity="analytic")
    return [Query(p, p.start, p.goal, float(np.linalg.norm(p.goal - p.start)))]


def _paper_random(n: int, seed: int) -> list[Query]:
    return random_queries(_deployment(validity="analytic"), n, seed)


def _deck(n: int, seed: int, backend: str = "auto") -> list[Query]:
    p = _deployment(validity="collision", obstacles=deck_obstacles(), collision_backend=backend)
    return [Query(p, p.start, p.goal)]


def _deck_random(n: int, seed: int, backend: str = "auto") -> list[Query]:
    p = _deployment(validity="collision", obstacles=deck_obstacles(), collision_backend=backend)
    return random_queries(p, n, seed, blocked=True)


def _deck_coal(n: int, seed: int) -> list[Query]:
    return _deck(n, seed, "coal")


def _deck_random_coal(n: int, seed: int) -> list[Query]:
    return _deck_random(n, seed, "coal")


def _arm6(n: int, seed: int) -> list[Query]:
    base = _deployment(validity="collision", wrist="free")
    return random_queries(base, n, seed)


#: Pillars [m] (size, centre) in each arm's base frame, in front of the arm.
PILLARS = {
    "ur5": ((0.1, 0.1, 0.8), (0.45, 0.0, 0.4)),
    "panda": ((0.1, 0.1, 1.0), (0.45, 0.0, 0.5)),
}


def arm_problem(name: str) -> Any:
    """The ``ur5`` (joint-limited UR5, [-pi, pi]^6) or ``panda`` base problem with its pillar.

    Self-collision through the robot's SRDF, the pillar as a box; motion
    checks at the core's default resolution, 0.05 rad.
    """
    from detumbler.model.collision import Box
    from detumbler.planning.robot_problem import RobotProblem

    size, centre = PILLARS[name]
    pillar = Box(size=size, position=centre)
    if name == "ur5":
        start = [-0.8, -1.2, 1.2, 0.0, 0.0, 0.0]  # clear of the pillar
        return RobotProblem.from_robot_data("ur5_limited", obstacles=[pillar], start=start)
    return RobotProblem.from_robot_data("panda", obstacles=[pillar])


def _ur5(n: int, seed: int) -> list[Query]:
    return random_queries(arm_problem("ur5"), n, seed, blocked=True, min_dist=2.0)


def _panda(n: int, seed: int) -> list[Query]:
    return random_queries(arm_problem("panda"), n, seed, blocked=True, min_dist=2.0)


def _ball6(n: int, seed: int) -> list[Query]:
    from detumbler_bench.ball import BallProblem

    p = BallProblem()
    return [Query(p, p.start, p.goal, p.optimum)]


#: Objectives compared by the ``*-disturbance`` experiments, in query order.
DISTURBANCE_OBJECTIVES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("length", {}),
    ("jacobian-trace", {}),
    ("platform-disturbance", {}),  # the default weight, as ``detumbler plan``
)


def with_objective(query: Query, objective: str, options: dict[str, Any]) -> Query:
    """A copy of ``query`` whose ``objective`` the benchmark's setup optimises.

    ``detumbler_ompl.solver.setup_for`` reads ``objective`` and
    ``objective_options`` from the problem, so every planner of the
    experiment minimises that objective on this query. The known optimum is
    kept for the length objective only.
    """
    state_valid = getattr(query, "state_free", None)
    optimum = query.optimum if objective == "length" else None
    out = Query(query.base, query.start, query.goal, optimum, state_valid)
    out.objective = objective  # type: ignore[attr-defined]
    out.objective_options = dict(options)  # type: ignore[attr-defined]
    out.to_full = query.base.to_full  # type: ignore[attr-defined]
    return out


def _objectives_on(bases: list[Query], n: int) -> list[Query]:
    """Each base query under each of :data:`DISTURBANCE_OBJECTIVES`; the first ``n``."""
    out = [with_objective(q, name, opts) for q in bases for name, opts in DISTURBANCE_OBJECTIVES]
    return out[:n]


def _paper_disturbance(n: int, seed: int) -> list[Query]:
    k = -(-n // len(DISTURBANCE_OBJECTIVES))
    p = _deployment(validity="analytic")
    bases = [Query(p, p.start, p.goal, float(np.linalg.norm(p.goal - p.start)))]
    if k > 1:
        bases += random_queries(p, k - 1, seed)
    return _objectives_on(bases, n)


def _arm6_disturbance(n: int, seed: int) -> list[Query]:
    k = -(-n // len(DISTURBANCE_OBJECTIVES))
    base = _deployment(validity="collision", wrist="free")
    return _objectives_on(random_queries(base, k, seed), n)


_QUICK = {"queries": 1, "runs": 2, "time_limit": 0.05, "samples": 200}

EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment("paper", "paper query, analytic validity (eqs. 27-29)", _paper, 1, 0, 50, 0.5),
        Experiment(
            "paper-random",
            "20 random queries, analytic validity",
            _paper_random,
            20,
            1,
            10,
            0.25,
            quick={"queries": 3},
        ),
        Experiment(
            "deck-obstacle", "paper query, collision kernel + deck mast", _deck, 1, 2, 20, 2.0
        ),
        Experiment(
            "deck-random",
            "20 blocked queries, collision kernel + deck mast",
            _deck_random,
            20,
            3,
            5,
            1.0,
        ),
        Experiment(
            "deck-obstacle-coal", "deck-obstacle with coal alone", _deck_coal, 1, 2, 20, 2.0
        ),
        Experiment(
            "deck-random-coal", "deck-random with coal alone", _deck_random_coal, 20, 3, 5, 1.0
        ),
        Experiment("arm6", "6-DoF arm, wrist free, coal", _arm6, 5, 4, 2, 10.0),
        Experiment(
            "ur5", "example-robot-data UR5, SRDF pairs + pillar, blocked", _ur5, 5, 5, 2, 10.0
        ),
        Experiment(
            "panda",
            "example-robot-data Panda (7-DoF), SRDF pairs + pillar, blocked",
            _panda,
            5,
            7,
            2,
            10.0,
        ),
        Experiment("ball6", "[0, 1]^6 minus a ball, corner to corner (the N sweep's)", _ball6),
        Experiment(
            "paper-disturbance",
            "paper query + 20 random, analytic; query 3k+m: objective m of length, "
            "tr(J J^T), platform disturbance",
            _paper_disturbance,
            63,
            1,
            5,
            10.0,
            quick={"queries": 3},
        ),
        Experiment(
            "arm6-disturbance",
            "6-DoF arm, wrist free, coal; query 3k+m: objective m of length, tr(J J^T), "
            "platform disturbance",
            _arm6_disturbance,
            15,
            4,
            2,
            20.0,
            quick={"queries": 3},
        ),
    )
}


def get(name: str, quick: bool = False) -> Experiment:
    """The experiment called ``name``; ``quick`` applies its quick overrides.

    Raises:
        InvalidInputError: unknown name; the message lists the valid ones.
    """
    choice("experiment", name, EXPERIMENTS)
    exp = EXPERIMENTS[name]
    if not quick:
        return exp
    from dataclasses import replace

    return replace(exp, **{**_QUICK, **exp.quick})
