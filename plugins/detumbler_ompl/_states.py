"""Copying between OMPL ``RealVectorStateSpace`` states and numpy arrays.

OMPL 2.0.1's ``copyFromReals`` segfaults and ``copyToReals`` returns nothing
(DESIGN.md), so every copy here goes element by element.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray


def to_array(state: Any, dim: int) -> NDArray[np.float64]:
    """Return an OMPL real-vector state as a ``(dim,)`` float array."""
    return np.array([state[i] for i in range(dim)], dtype=float)


def fill_state(state: Any, x: NDArray[np.float64]) -> Any:
    """Write the ``(dim,)`` array ``x`` into an allocated OMPL state; returns the state."""
    for i, value in enumerate(x):
        state[i] = float(value)
    return state


def new_state(space: Any, x: NDArray[np.float64]) -> Any:
    """Allocate a state of ``space`` holding ``x``.

    The returned wrapper owns the state (Python frees it); OMPL functions that
    take it, such as ``setStartAndGoalStates``, copy it.
    """
    return fill_state(space.allocState(), x)


def path_to_array(path: Any, dim: int) -> NDArray[np.float64]:
    """Return the waypoints of an ``og.PathGeometric`` as a ``(k, dim)`` array."""
    count = path.getStateCount()
    out = np.empty((count, dim))
    for j in range(count):
        state = path.getState(j)
        for i in range(dim):
            out[j, i] = state[i]
    return out


def start_states(
    pdef: Any, read: Callable[[Any], NDArray[np.float64]]
) -> list[NDArray[np.float64]]:
    """The problem definition's valid start states, as rows made by ``read(state)``.

    Read through an ``ob.PlannerInputStates``, as OMPL's own planners do (it
    skips states that are out of bounds or invalid). Not through
    ``pdef.getStartState(i)`` or ``pdef.getInputStates()``: OMPL 2.0.1's
    bindings hand those out as wrappers that own the problem definition's
    states, so the state is freed twice, and a wrapper kept alive to prevent
    that dangles once the problem definition is gone (nanobind then hands it
    out again for a new state at the same address, and writing to it crashes).
    """
    pis = ob.PlannerInputStates()
    pis.use(pdef)
    out: list[NDArray[np.float64]] = []
    while True:
        state = pis.nextStart()
        if state is None:
            return out
        out.append(read(state))


#: Most goal samples read from a goal region with unbounded ``maxSampleCount``.
GOAL_SAMPLES = 100
#: Largest ``maxSampleCount`` read in full (an ``ob.GoalStates`` of that many).
_ALL_GOALS = 100_000


def goal_states(pdef: Any, read: Callable[[Any], NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """The valid goal states of the problem definition's sampleable goal, as rows ``read(state)``.

    Read through an ``ob.PlannerInputStates``, as OMPL's FMT does: one
    sampling attempt per call of ``nextGoal()``, which skips (and logs)
    states out of bounds or invalid, and hands out a state it reuses, so each
    is copied at once. Every state of an ``ob.GoalStates`` (up to
    ``_ALL_GOALS``); :data:`GOAL_SAMPLES` attempts on a region with unbounded
    samples (``ob.GoalSpace``).
    """
    goal = pdef.getGoal()
    attempts = int(goal.maxSampleCount())
    if attempts > _ALL_GOALS:
        attempts = GOAL_SAMPLES
    pis = ob.PlannerInputStates()
    pis.use(pdef)
    out: list[NDArray[np.float64]] = []
    for _ in range(attempts):
        if not pis.haveMoreGoalStates():
            break
        state = pis.nextGoal()
        if state is not None:
            out.append(read(state))
    return out
