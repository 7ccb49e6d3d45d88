"""Fixtures of the OMPL plugin tests: a toy problem with a blocked straight segment
and an ``og.SimpleSetup`` around it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from numpy.typing import NDArray


class DiscProblem:
    """[-1, 1]^d minus a ball of radius ``r`` at the origin; start and goal on
    either side, so the straight segment is blocked.
    """

    def __init__(self, d: int = 2, r: float = 0.3) -> None:
        self.lower = -np.ones(d)
        self.upper = np.ones(d)
        self.start = np.zeros(d)
        self.goal = np.zeros(d)
        self.start[0], self.goal[0] = -0.8, 0.8
        self.r = r

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        Q = np.atleast_2d(Q)
        return np.linalg.norm(Q, axis=1) > self.r

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        t = np.linspace(0.0, 1.0, 50)[None, :, None]
        pts = A[:, None, :] + t * (B - A)[:, None, :]
        return self.states_free(pts.reshape(-1, A.shape[1])).reshape(A.shape[0], -1).all(axis=1)


def _simple_setup(problem: DiscProblem, checker: str = "batch") -> og.SimpleSetup:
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
        ss.setStateValidityChecker(BatchStateValidityChecker(si, problem.states_free))
    else:
        ss.setStateValidityChecker(
            lambda s: bool(problem.states_free(np.array([[s[i] for i in range(d)]]))[0])
        )
    start, goal = space.allocState(), space.allocState()
    for i in range(d):
        start[i], goal[i] = problem.start[i], problem.goal[i]
    ss.setStartAndGoalStates(start, goal)
    ss._keep = (space, start, goal)
    return ss


@pytest.fixture
def disc_problem() -> type[DiscProblem]:
    """The :class:`DiscProblem` class, to build problems of any dimension."""
    return DiscProblem


@pytest.fixture
def simple_setup() -> Callable[..., og.SimpleSetup]:
    """``simple_setup(problem, checker="batch")``: an ``og.SimpleSetup`` around a problem."""
    return _simple_setup
