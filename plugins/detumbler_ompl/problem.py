"""An OMPL ``SpaceInformation`` + ``ProblemDefinition`` seen as a detumbler problem.

:class:`OMPLProblem` implements :class:`detumbler.protocol.PlanningProblem`, so
detumbler's planner core plans OMPL problems unchanged. Validity goes through
OMPL (``si.isValid``, ``si.checkMotion``) one state at a time, or, when the
``SpaceInformation`` carries a :class:`BatchStateValidityChecker`, through its
batch function on whole arrays: the same states are checked (OMPL's
``DiscreteMotionValidator`` discretisation is reproduced exactly), with one
Python call per batch instead of one C++ -> Python callback per state.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler._checks import as_states
from detumbler.errors import InvalidInputError, InvalidStartError, PlanningError
from detumbler_ompl._states import fill_state, start_states, to_array
from detumbler_ompl.validity import BatchStateValidityChecker

# States per batch call of the fast path, to bound memory on long edges.
_CHUNK = 65536


class OMPLProblem:
    """Single-query problem read from OMPL objects (PlanningProblem protocol).

    Args:
        si: a set-up ``ob.SpaceInformation`` on an ``ob.RealVectorStateSpace``.
        pdef: the ``ob.ProblemDefinition``: its first valid start state and its goal,
            an ``ob.GoalState`` (or any goal that can sample a state, whose
            first sample is used).
        batch: use the batch fast path when the validity checker offers it;
            ``False`` forces per-state OMPL calls (for comparisons).

    Attributes:
        start: ``(d,)`` start [rad].
        goal: ``(d,)`` goal [rad].
        lower: ``(d,)`` lower bounds [rad].
        upper: ``(d,)`` upper bounds [rad].
        resolution: longest segment OMPL's motion validator leaves unchecked
            [rad] (``getLongestValidSegmentLength``).
        fast: True when validity runs through the batch fast path.

    Raises:
        PlanningError: the space is not a real vector space, there is no start
            state, or the goal gives no state.
        InvalidStartError: no start state is valid and within the bounds.
    """

    def __init__(self, si: Any, pdef: Any, batch: bool = True) -> None:
        space = si.getStateSpace()
        if not hasattr(space, "getBounds"):
            raise PlanningError(
                f"detumbler planners need an ob.RealVectorStateSpace, got {type(space).__name__}"
            )
        if not si.isSetup():
            si.setup()
        self.si = si
        self.pdef = pdef
        self.space = space
        self.dim = int(space.getDimension())
        bounds = space.getBounds()
        self.lower = np.array(list(bounds.low), dtype=float)
        self.upper = np.array(list(bounds.high), dtype=float)
        if pdef.getStartStateCount() < 1:
            raise PlanningError("the problem definition has no start state; valid: one or more")
        starts = start_states(pdef, self.dim)
        if not starts:
            raise InvalidStartError(
                "no start state of the problem definition is valid and within the bounds"
            )
        self.start = starts[0]
        self.goal = _goal_array(si, pdef.getGoal(), self.dim)
        self.resolution = float(space.getLongestValidSegmentLength())
        self._segment_factor = int(space.getValidSegmentCountFactor())
        checker = si.getStateValidityChecker()
        self._batch = checker if isinstance(checker, BatchStateValidityChecker) else None
        if not batch:
            self._batch = None
        self.fast = self._batch is not None
        self._a = space.allocState()
        self._b = space.allocState()

    def is_valid(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each state; a state outside the bounds is invalid, as for OMPL's samplers.

        Args:
            Q: ``(n, d)`` array of states, or one ``(d,)`` state (then ``n = 1``).

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape (nothing is reshaped).
        """
        Q = as_states("Q", Q, self.dim, single=True)
        inside = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        out = np.zeros(Q.shape[0], dtype=bool)
        idx = np.flatnonzero(inside)
        if idx.size == 0:
            return out
        if self._batch is not None:
            out[idx] = self._batch.is_valid_batch(Q[idx])
            return out
        state, si = self._a, self.si
        for i in idx:
            out[i] = si.isValid(fill_state(state, Q[i]))
        return out

    def motions_valid(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the straight segments ``A[i] -> B[i]``; returns ``(m,)`` bools.

        Checks what ``ob.DiscreteMotionValidator`` checks: the end state and the
        ``nd - 1`` interior states ``A + j/nd (B - A)``, with
        ``nd = factor * ceil(|B - A| / resolution)``; not the start state.

        Args:
            A: ``(m, d)`` segment starts.
            B: ``(m, d)`` segment ends.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ.
        """
        A, B = self._segments(A, B)
        if self._batch is None:
            si, sa, sb = self.si, self._a, self._b
            pairs = zip(A, B, strict=True)
            return np.array(
                [si.checkMotion(fill_state(sa, a), fill_state(sb, b)) for a, b in pairs], dtype=bool
            )
        m = A.shape[0]
        if m == 0:
            return np.zeros(0, dtype=bool)
        counts = self.segment_counts(A, B)
        # Per edge: fractions j/nd for j = 1..nd (nd itself is the end state).
        edge = np.repeat(np.arange(m), counts)
        first = np.cumsum(counts) - counts
        j = np.arange(edge.size) - np.repeat(first, counts) + 1
        frac = j / np.repeat(counts, counts).astype(float)
        out = np.ones(m, dtype=bool)
        for lo in range(0, edge.size, _CHUNK):
            e = edge[lo : lo + _CHUNK]
            f = frac[lo : lo + _CHUNK, None]
            pts = A[e] + f * (B[e] - A[e])
            pts[f[:, 0] == 1.0] = B[e[f[:, 0] == 1.0]]
            # As OMPL's motion validator: the checker alone, no bounds check.
            ok = self._batch.is_valid_batch(pts)
            bad = np.unique(e[~ok])
            out[bad] = False
        return out

    def segment_counts(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.int64]:
        """OMPL's ``validSegmentCount`` for each segment, at least 1.

        Args:
            A: ``(m, d)`` segment starts.
            B: ``(m, d)`` segment ends.

        Returns:
            ``(m,)`` int array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ.
        """
        A, B = self._segments(A, B)
        dist = np.linalg.norm(B - A, axis=1)
        counts = self._segment_factor * np.ceil(dist / self.resolution).astype(np.int64)
        return np.maximum(counts, 1)

    def _segments(
        self, A: NDArray[np.float64], B: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        Am, Bm = as_states("A", A, self.dim), as_states("B", B, self.dim)
        if Am.shape != Bm.shape:
            raise InvalidInputError(
                f"A and B must have equal shapes (m, {self.dim}), got {Am.shape} and {Bm.shape}"
            )
        return Am, Bm


def _goal_array(si: Any, goal: Any, dim: int) -> NDArray[np.float64]:
    if goal is None:
        raise PlanningError("the problem definition has no goal; valid: an ob.GoalState")
    if hasattr(goal, "getState"):
        return to_array(goal.getState(), dim)
    if hasattr(goal, "sampleGoal") and goal.maxSampleCount() > 0:
        state = si.allocState()
        goal.sampleGoal(state)
        return to_array(state, dim)
    raise PlanningError(
        f"goal of type {type(goal).__name__} gives no state; valid: ob.GoalState, ob.GoalStates"
        " or another sampleable goal region"
    )
