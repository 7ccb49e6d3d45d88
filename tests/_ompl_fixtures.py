"""Shared helpers of the OMPL plugin tests: a toy problem and, until the
planner core lands, a stand-in core (tests only, never shipped)."""

from __future__ import annotations

import importlib
import sys
import time
import types
from collections.abc import Callable

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from detumbler.protocol import PlanningProblem, PlanResult, PlanStats, PlanStatus


class DiscProblem:
    """[-1, 1]^d minus a ball of radius ``r`` at the origin; start and goal on
    either side, so the straight segment is blocked."""

    def __init__(self, d: int = 2, r: float = 0.3) -> None:
        self.lower = -np.ones(d)
        self.upper = np.ones(d)
        self.start = np.zeros(d)
        self.goal = np.zeros(d)
        self.start[0], self.goal[0] = -0.8, 0.8
        self.r = r

    def is_valid(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        Q = np.atleast_2d(Q)
        return np.linalg.norm(Q, axis=1) > self.r

    def motions_valid(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        t = np.linspace(0.0, 1.0, 50)[None, :, None]
        pts = A[:, None, :] + t * (B - A)[:, None, :]
        return self.is_valid(pts.reshape(-1, A.shape[1])).reshape(A.shape[0], -1).all(axis=1)


class _StandInFMT:
    """Sampled roadmap + Dijkstra behind the core's interface (tests only)."""

    def __init__(
        self, samples: int = 1000, eta: float = 0.5, seed: int | None = None, objective=None
    ) -> None:
        self.samples, self.eta, self.seed, self.objective = samples, eta, seed, objective

    def plan(
        self, problem: PlanningProblem, should_stop: Callable[[], bool] | None = None
    ) -> PlanResult:
        t0 = time.perf_counter()
        d = problem.start.shape[0]
        if not problem.is_valid(problem.start[None])[0]:
            return PlanResult(np.zeros((0, d)), np.inf, PlanStatus.INVALID_START, PlanStats())
        if should_stop is not None and should_stop():
            return PlanResult(np.zeros((0, d)), np.inf, PlanStatus.TIMEOUT, PlanStats())
        rng = np.random.default_rng(self.seed)
        X = rng.uniform(problem.lower, problem.upper, (self.samples, d))
        X = np.vstack([problem.start, problem.goal, X[problem.is_valid(X)]])
        pairs = cKDTree(X).query_pairs(0.5, output_type="ndarray")
        ok = problem.motions_valid(X[pairs[:, 0]], X[pairs[:, 1]])
        pairs = pairs[ok]
        if self.objective is None:
            w = np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1)
        else:
            w = self.objective.edge_costs(X[pairs[:, 0]], X[pairs[:, 1]])
        n = X.shape[0]
        G = sp.coo_matrix((w, (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        dist, pred = csgraph.dijkstra(G, directed=False, indices=0, return_predecessors=True)
        stats = PlanStats(
            samples=self.samples,
            collision_checks=len(ok),
            seconds=time.perf_counter() - t0,
        )
        if not np.isfinite(dist[1]):
            return PlanResult(np.zeros((0, d)), np.inf, PlanStatus.FAILURE, stats)
        idx = [1]
        while idx[-1] != 0:
            idx.append(pred[idx[-1]])
        return PlanResult(X[idx[::-1]], float(dist[1]), PlanStatus.EXACT_SOLUTION, stats)


def ensure_core() -> None:
    """Use the real ``detumbler.bifmt`` when it exists, else the stand-in."""
    try:
        importlib.import_module("detumbler.bifmt")
    except ModuleNotFoundError:
        module = types.ModuleType("detumbler.bifmt")
        module.BiFMTStar = type("BiFMTStar", (_StandInFMT,), {})
        module.FMTStar = type("FMTStar", (_StandInFMT,), {})
        sys.modules["detumbler.bifmt"] = module


def simple_setup(problem: DiscProblem, checker: str = "batch") -> og.SimpleSetup:
    """``og.SimpleSetup`` for ``problem`` with a batch or a plain callback checker."""
    from detumbler_ompl import BatchStateValidityChecker

    d = problem.start.shape[0]
    space = ob.RealVectorStateSpace(d)
    bounds = ob.RealVectorBounds(d)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    if checker == "batch":
        ss.setStateValidityChecker(BatchStateValidityChecker(si, problem.is_valid))
    else:
        ss.setStateValidityChecker(
            lambda s: bool(problem.is_valid(np.array([[s[i] for i in range(d)]]))[0])
        )
    start, goal = space.allocState(), space.allocState()
    for i in range(d):
        start[i], goal[i] = problem.start[i], problem.goal[i]
    ss.setStartAndGoalStates(start, goal)
    ss._keep = (space, start, goal)
    return ss
