"""Copying between OMPL ``RealVectorStateSpace`` states and numpy arrays.

OMPL 2.0.1's ``copyFromReals`` segfaults and ``copyToReals`` returns nothing
(DESIGN.md), so every copy here goes element by element.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np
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

    The state is owned by the returned ``ob.State`` wrapper's space; OMPL frees
    it with the space, so callers keep a reference to ``space`` alive.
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


def start_state(pdef: Any, index: int = 0) -> Any:
    """``pdef.getStartState(index)``, pinned so that Python never frees it.

    OMPL 2.0.1's binding hands out a wrapper that owns the state the problem
    definition also owns: when Python collects the wrapper (even at
    interpreter exit) the state is freed twice and the process dies. One extra
    reference, never released, keeps the wrapper (a few bytes) alive for good.
    """
    state = pdef.getStartState(index)
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(state))
    return state
