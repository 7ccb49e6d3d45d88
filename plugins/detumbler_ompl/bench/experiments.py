"""Named, seeded benchmark experiments.

Each experiment builds a list of single-query problems from its seed, so the
same name gives the same queries in every process (the runner rebuilds them
in each worker). Problems on our robot come from
:class:`detumbler.problem.DeploymentProblem`; ``ur5`` is a robot we did not
design (:mod:`detumbler_ompl.bench.ur5`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler._checks import choice
from detumbler.errors import PlanningError

#: Planner configurations run by default: (name in logs, registry name, settings).
#: FMT runs with BFMT's default heuristics on, so the two differ only by the
#: second tree; our planners run with the core's defaults (reported in logs).
PLANNERS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("BiFMTstar", "BiFMTstar", {}),
    ("FMTstar", "FMTstar", {}),
    ("FMT", "FMT", {"heuristics": True}),
    ("BFMT", "BFMT", {}),
    ("RRTstar", "RRTstar", {}),
    ("RRTConnect", "RRTConnect", {}),
    ("BITstar", "BITstar", {}),
    ("PRMstar", "PRMstar", {}),
    ("InformedRRTstar", "InformedRRTstar", {}),
)


class Query:
    """A problem with another start and goal (PlanningProblem).

    Args:
        base: the problem giving validity, bounds and resolution.
        start, goal: ``(d,)`` configurations [rad].
        optimum: best known cost of this query (``None`` if unknown).
    """

    def __init__(
        self,
        base: Any,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        optimum: float | None = None,
    ) -> None:
        self.base = base
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.lower = np.asarray(base.lower, dtype=float)
        self.upper = np.asarray(base.upper, dtype=float)
        self.optimum = optimum
        if hasattr(base, "resolution"):
            self.resolution = float(base.resolution)

    def is_valid(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row of an ``(n, d)`` array (the base problem's)."""
        return np.asarray(self.base.is_valid(np.atleast_2d(Q)), dtype=bool)

    def motions_valid(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the segments ``A[i] -> B[i]`` (the base problem's)."""
        return np.asarray(self.base.motions_valid(A, B), dtype=bool)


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
        module = importlib.import_module("detumbler.problem")
    except ModuleNotFoundError as exc:
        raise PlanningError(
            "this experiment needs detumbler.problem.DeploymentProblem (planner core), "
            "which is not installed"
        ) from exc
    return module.DeploymentProblem.paper(**kwargs)


def random_queries(
    base: Any, n: int, seed: int, blocked: bool = False, min_dist: float = 1.0
) -> list[Query]:
    """``n`` seeded random valid start/goal pairs of ``base``.

    Args:
        base: a PlanningProblem.
        n: number of queries.
        seed: generator seed.
        blocked: keep only pairs whose straight segment is invalid.
        min_dist: smallest start-goal distance [rad].

    Raises:
        PlanningError: not enough pairs found in 200 000 draws.
    """
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(base.lower), np.asarray(base.upper)
    out: list[Query] = []
    for _ in range(2000):
        X = rng.uniform(lower, upper, (100, lower.shape[0]))
        X = X[base.is_valid(X)]
        for a, b in zip(X[0::2], X[1::2], strict=False):
            if np.linalg.norm(b - a) < min_dist:
                continue
            straight = bool(base.motions_valid(a[None], b[None])[0])
            if blocked and straight:
                continue
            # Without obstacles in the way the straight segment is optimal.
            opt = float(np.linalg.norm(b - a)) if straight else None
            out.append(Query(base, a, b, opt))
            if len(out) == n:
                return out
    raise PlanningError(f"found only {len(out)} of {n} random queries")


def deck_obstacles() -> tuple[Any, ...]:
    """An antenna mast on the platform deck that blocks the paper's straight path.

    The mast (a cylinder, 0.12 m radius) stands on the deck under the
    elbow's position at the middle of the straight start-goal segment.
    """
    from detumbler.collision import Cylinder

    base = _deployment(validity="analytic")
    mid_q = base.to_full(0.5 * (base.start + base.goal)[None])[0]
    import pinocchio as pin

    from detumbler.robot import load_robot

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


def _deck(n: int, seed: int) -> list[Query]:
    p = _deployment(validity="collision", obstacles=deck_obstacles())
    return [Query(p, p.start, p.goal)]


def _deck_random(n: int, seed: int) -> list[Query]:
    p = _deployment(validity="collision", obstacles=deck_obstacles())
    return random_queries(p, n, seed, blocked=True)


def _arm6(n: int, seed: int) -> list[Query]:
    return random_queries(_deployment(validity="collision", wrist="free"), n, seed)


def _ur5(n: int, seed: int) -> list[Query]:
    from detumbler_ompl.bench.ur5 import UR5Problem

    return random_queries(UR5Problem(), n, seed, min_dist=2.0)


_QUICK = {"queries": 1, "runs": 2, "time_limit": 0.05, "samples": 200}

EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment("paper", "paper query, analytic validity (eqs. 27-29)", _paper, 1, 0, 50),
        Experiment(
            "paper-random", "20 random queries, analytic validity", _paper_random, 20, 1, 10, 0.25
        ),
        Experiment("deck-obstacle", "paper query, coal + deck mast", _deck, 1, 2, 20),
        Experiment("deck-random", "20 blocked queries, coal + deck mast", _deck_random, 20, 3, 5),
        Experiment("arm6", "6-DoF arm, wrist free, coal", _arm6, 10, 4, 5, 2.0),
        Experiment("ur5", "example-robot-data UR5, SRDF pairs + pillar", _ur5, 10, 5, 5, 2.0),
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
