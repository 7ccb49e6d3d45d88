"""An OMPL ``SpaceInformation`` + ``ProblemDefinition`` seen as a detumbler problem.

:class:`OMPLProblem` implements :class:`detumbler.protocol.PlanningProblem`, so
detumbler's planner core plans OMPL problems unchanged. Validity goes through
OMPL (the validity checker's ``isValid``, ``si.checkMotion``) one state at a time, or, when the
``SpaceInformation`` carries a :class:`BatchStateValidityChecker`, through its
batch function on whole arrays: the same states are checked (OMPL's
``DiscreteMotionValidator`` discretisation is reproduced exactly), with one
Python call per batch instead of one C++ -> Python callback per state.

Per-state mode checks no state twice: states found valid (the start and goals,
checked by OMPL's ``PlannerInputStates``, and every valid sample) are
remembered, so a motion's known end state is not checked again, and a motion
checked once (either direction) is answered from memory.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray

from detumbler.checks import as_states
from detumbler.errors import (
    InvalidGoalError,
    InvalidInputError,
    InvalidStartError,
    PlanningError,
    PlanningInterrupted,
    UnrecognizedGoalError,
)
from detumbler.model.segments import Segments, bisection_order
from detumbler.planning.metric import SpaceMetric
from detumbler.protocol import MotionChecks
from detumbler_ompl._spaces import SpaceLayout
from detumbler_ompl._states import goal_states, start_states
from detumbler_ompl.validity import BatchMotionValidator, BatchStateValidityChecker

# States per batch call of the fast path, to bound memory on long edges.
_CHUNK = 65536
# Motions per call of a checker's segments_valid (it allocates no states).
_MOTION_CHUNK = 4096
#: Wall time between two polls of ``should_stop`` inside a batch of checks [s].
POLL_INTERVAL = 0.001


class OMPLProblem:
    """Single-query problem read from OMPL objects (PlanningProblem protocol).

    Args:
        si: an ``ob.SpaceInformation`` on a supported space
            (:data:`~detumbler_ompl._spaces.SUPPORTED`): a real vector space,
            SO2, SO3, SE2, SE3 or a compound of these.
        pdef: the ``ob.ProblemDefinition``: its first valid start state and its
            goal, an ``ob.GoalSampleableRegion`` (``ob.GoalState``,
            ``ob.GoalStates``, ``ob.GoalSpace`` or a user's subclass). Its
            valid goal states are read up front, as OMPL's FMT does: all of a
            ``GoalStates``, up to :data:`~detumbler_ompl._states.GOAL_SAMPLES`
            samples of an unbounded region.
        batch: use the batch fast path when the validity checker offers it
            (or the motion validator is a :class:`BatchMotionValidator`);
            ``False`` forces per-state OMPL calls (for comparisons).
        should_stop: polled (at most every :data:`POLL_INTERVAL`) between the
            states and edges of a batch of checks; when it returns True the
            batch raises :class:`~detumbler.errors.PlanningInterrupted`. ``None``: never stop.
        layout: a :class:`~detumbler_ompl._spaces.SpaceLayout` made before
            for this space, used when it still describes it
            (:meth:`~detumbler_ompl._spaces.SpaceLayout.describes`), else
            ignored; ``None``: read the space's layout now.

    Attributes:
        layout: the :class:`~detumbler_ompl._spaces.SpaceLayout` (states as rows).
        metric: the space's :class:`~detumbler.planning.metric.SpaceMetric`
            (``None`` for a real vector space: the core's Euclidean fast path).
        start: ``(d,)`` start [rad].
        goals: ``(g, d)`` the goal's valid states [rad], in sampling order:
            the planner core's goal nodes, every one a root of the goal tree
            (FMT*: a target), so the path ends at the best of them.
        goal: ``(d,)`` one goal state [rad], for code that reads one (the
            protocol's ``goal``): the row of ``goals`` nearest ``start`` under
            the space's metric. The core plans to all of ``goals``.
        lower: ``(d,)`` lower bounds of the rows [rad].
        upper: ``(d,)`` upper bounds of the rows [rad].
        resolution: longest segment OMPL's motion validator leaves unchecked
            [rad] (``getLongestValidSegmentLength``).
        fast: True when state validity runs through the batch fast path.
        fast_motions: True when motions are checked in batches (a batch
            state checker and OMPL's own motion validator, or a
            :class:`BatchMotionValidator`); False when every motion goes
            through ``si.checkMotion`` (a user's ``ob.MotionValidator``).
        motion_checks: how the planner core checks motions:
            :attr:`~detumbler.protocol.MotionChecks.BATCHES` of
            :meth:`segments_free` with ``fast_motions``, else
            :attr:`~detumbler.protocol.MotionChecks.ONE_AT_A_TIME` through
            :meth:`check_motion`, when lazy FMT* asks for an edge.
        should_stop: as above, settable.

    Raises:
        UnsupportedSpaceError: the space is not supported (a
            :class:`~detumbler.errors.PlanningError`).
        PlanningError: there is no start state.
        InvalidStartError: no start state is valid and within the bounds.
        UnrecognizedGoalError: no goal, or one that cannot be sampled.
        InvalidGoalError: the goal gave no valid state within the bounds.
    """

    def __init__(
        self,
        si: Any,
        pdef: Any,
        batch: bool = True,
        should_stop: Callable[[], bool] | None = None,
        layout: SpaceLayout | None = None,
    ) -> None:
        space = si.getStateSpace()
        if layout is None or not layout.describes(space):
            layout = SpaceLayout(space)
        if not si.isSetup():
            si.setup()
        self.si = si
        self.pdef = pdef
        self.space = space
        self.layout = layout
        self.metric: SpaceMetric | None = layout.metric
        self.dim = layout.columns
        self.lower, self.upper = layout.lower.copy(), layout.upper.copy()
        if pdef.getStartStateCount() < 1:
            raise PlanningError("the problem definition has no start state; valid: one or more")
        starts = start_states(pdef, layout.to_array)
        if not starts:
            raise InvalidStartError(
                "no start state of the problem definition is valid and within the bounds"
            )
        self.start = starts[0]
        self.goals = _goal_arrays(pdef, layout.to_array)
        if self.goals.shape[0] == 1:
            self.goal = self.goals[0]
        else:
            self.goal = self.goals[np.argmin(self._distances(self.goals, self.start[None, :]))]
        self.should_stop = should_stop
        self._next_poll = 0.0
        self.resolution = float(space.getLongestValidSegmentLength())
        self._segment_factor = int(space.getValidSegmentCountFactor())
        checker = si.getStateValidityChecker()
        self._batch = checker if isinstance(checker, BatchStateValidityChecker) else None
        # what si.isValid(state) calls (OMPL: stateValidityChecker_->isValid), called
        # directly: for a Python checker (a subclass) no C++ round trip per state
        self._is_valid_state: Callable[[Any], bool] = (
            si.isValid if checker is None else checker.isValid
        )
        motions = si.getMotionValidator()
        self._batch_motions = motions if isinstance(motions, BatchMotionValidator) else None
        if not batch:
            self._batch = self._batch_motions = None
        self.fast = self._batch is not None
        # a user's own ob.MotionValidator (a Python subclass; OMPL's default
        # DiscreteMotionValidator comes back as the base class) sees every motion
        own_validator = type(motions) is not ob.MotionValidator
        self._own_validator = own_validator
        self.fast_motions = self._batch_motions is not None or (self.fast and not own_validator)
        # motions one at a time: the core checks each when needed
        self.motion_checks = (
            MotionChecks.BATCHES if self.fast_motions else MotionChecks.ONE_AT_A_TIME
        )
        self._a = space.allocState()
        self._b = space.allocState()
        self._c = space.allocState()
        # Per-state mode: states known valid (the start and goals were checked
        # by OMPL's PlannerInputStates) and motions already checked (either
        # direction), so no state or edge goes to OMPL twice.
        # Keys are the rows' bytes: not tracked by Python's garbage collector
        # (tuples of floats are, and made full collections slow at N = 1e4).
        self._known: set[bytes] = {_row_keys(self.start[None, :])[0]}
        self._known.update(_row_keys(self.goals))
        self._edges: dict[bytes, bool] = {}

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each state; a state outside the bounds is invalid, as for OMPL's samplers.

        Args:
            Q: ``(n, d)`` array of states, or one ``(d,)`` state (then ``n = 1``).

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape (nothing is reshaped).
            PlanningInterrupted: ``should_stop`` fired before all states were checked.
        """
        Q = as_states("Q", Q, self.dim, single=True)
        if self.metric is None:
            inside = ((Q >= self.lower) & (Q <= self.upper)).all(axis=1)
        else:
            inside = self.metric.inside(Q)
        every = bool(inside.all())
        if not every and not inside.any():
            return np.zeros(Q.shape[0], dtype=bool)
        rows = Q if every else Q[inside]
        if self._batch is not None:
            if every:
                return self._batch.states_free(rows)
            out = np.zeros(Q.shape[0], dtype=bool)
            out[inside] = self._batch.states_free(rows)
            return out
        state, valid, known = self._a, self._is_valid_state, self._known
        fill = None if self.layout.euclidean else self.layout.fill_list
        poll = self.should_stop is not None
        clock = time.perf_counter
        result: list[bool] = []
        # one flat list, not a list per row: many live lists slow Python's GC
        flat, w = rows.ravel().tolist(), self.dim
        for j, key in enumerate(_row_keys(rows)):
            if key in known:
                result.append(True)
                continue
            if poll and clock() >= self._next_poll:
                self._poll()
            base = j * w
            if fill is None:
                for i in range(w):
                    state[i] = flat[base + i]
            else:
                fill(state, flat[base : base + w])
            ok = bool(valid(state))
            if ok:
                known.add(key)
            result.append(ok)
        if every:
            return np.array(result, dtype=bool)
        out = np.zeros(Q.shape[0], dtype=bool)
        out[inside] = result
        return out

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of the motions ``A[i] -> B[i]``; returns ``(m,)`` bools.

        Per-state mode with OMPL's default motion validator: the states
        ``si.checkMotion`` would check, one ``si.isValid`` each, less those
        already known (:meth:`_motions_per_state`). A user's own
        ``ob.MotionValidator``: one ``si.checkMotion`` per motion. A
        :class:`BatchMotionValidator`: its batch function. Otherwise, what
        ``ob.DiscreteMotionValidator`` checks:
        the end state and the ``nd - 1`` interior states at ``j/nd`` along the
        motion (the space's ``interpolate``: straight in a real vector space,
        the shorter arc for SO2, slerp for SO3), with
        ``nd = factor * ceil(distance(A, B) / resolution)``; not the start state.
        In a real vector space these are the states of
        :class:`~detumbler.model.segments.Segments` without the start and
        with the exact end, and a batch checker with a ``segments_valid``
        twin checks them itself, stopping each motion at its first invalid
        state.

        Args:
            A: ``(m, d)`` segment starts.
            B: ``(m, d)`` segment ends.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ.
            PlanningInterrupted: ``should_stop`` fired before all segments were checked.
        """
        A, B = self._segments(A, B)
        if self._batch_motions is not None:
            return self._batch_motions.segments_free(A, B, self._poll)
        if self._batch is None and not self._own_validator:
            return self._motions_per_state(A, B)
        if self._batch is None or not self.fast_motions:
            si, sa, sb, fill = self.si, self._a, self._b, self.layout.fill
            valid = np.zeros(A.shape[0], dtype=bool)
            for i in range(A.shape[0]):
                self._poll()
                valid[i] = si.checkMotion(fill(sa, A[i]), fill(sb, B[i]))
            return valid
        m = A.shape[0]
        if m == 0:
            return np.zeros(0, dtype=bool)
        counts = self._segment_counts(A, B)
        if self.metric is None and self._batch.segments_valid is not None:
            # The checker's motion twin: the same states, each motion
            # stopping at its first invalid one.
            out = np.empty(m, dtype=bool)
            for lo in range(0, m, _MOTION_CHUNK):
                if lo > 0:
                    self._poll()
                hi = lo + _MOTION_CHUNK
                out[lo:hi] = self._batch.segments_free(A[lo:hi], B[lo:hi], counts[lo:hi])
            return out
        if self.metric is None:
            return self._segments_by_states(Segments(A, B, counts, False, True))
        # Per edge: fractions j/nd for j = 1..nd (nd itself is the end state).
        edge = np.repeat(np.arange(m), counts)
        first = np.cumsum(counts) - counts
        j = np.arange(edge.size) - np.repeat(first, counts) + 1
        frac = j / np.repeat(counts, counts).astype(float)
        out = np.ones(m, dtype=bool)
        for lo in range(0, edge.size, _CHUNK):
            if lo > 0:
                self._poll()
            e = edge[lo : lo + _CHUNK]
            f = frac[lo : lo + _CHUNK, None]
            pts = self.metric.interpolate(A[e], B[e], f[:, 0])
            pts[f[:, 0] == 1.0] = B[e[f[:, 0] == 1.0]]
            # As OMPL's motion validator: the checker alone, no bounds check.
            ok = self._batch.states_free(pts)
            bad = np.unique(e[~ok])
            out[bad] = False
        return out

    #: Old name of :meth:`states_free`.
    is_valid = states_free
    #: Old name of :meth:`segments_free`.
    motions_valid = segments_free

    def _segments_by_states(self, segments: Segments) -> NDArray[np.bool_]:
        """Real vector space: the segments' states through the batch checker, in chunks.

        As OMPL's motion validator: the checker alone, no bounds check.
        """
        assert self._batch is not None
        m = len(segments)
        ends = np.cumsum(segments.counts)
        out = np.empty(m, dtype=bool)
        lo = 0
        while lo < m:
            if lo > 0:
                self._poll()
            before = int(ends[lo - 1]) if lo else 0
            hi = max(lo + 1, int(np.searchsorted(ends, before + _CHUNK, side="right")))
            part = Segments(
                segments.A[lo:hi], segments.B[lo:hi], segments.counts[lo:hi], False, True
            )
            ok = self._batch.states_free(part.states())
            out[lo:hi] = np.logical_and.reduceat(ok, part.offsets()[:-1])
            lo = hi
        return out

    def check_motion(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        """Validity of one motion ``a -> b``, as ``si.checkMotion`` with OMPL's validator.

        The planner core's per-edge check (lazy FMT*'s, from its compiled
        loop) when :attr:`motion_checks` says motions go to OMPL one at a time:
        one ``si.checkMotion`` (a user's ``ob.MotionValidator``, or OMPL's
        ``DiscreteMotionValidator``: the end state, then the interior states
        in bisection order, in C++, the checker called per state). The core
        asks for each motion once (either direction); as OMPL's planners, the
        end state is checked again although it is a sample. (Checking the
        interior states from Python would skip it, but costs two binding
        calls per state, more than the check it saves.)

        Args:
            a: ``(d,)`` motion start (a row of the core's nodes, not validated).
            b: ``(d,)`` motion end.

        Raises:
            PlanningInterrupted: ``should_stop`` fired.
        """
        if self.should_stop is not None and time.perf_counter() >= self._next_poll:
            self._poll()
        fill = self.layout.fill_list
        return bool(self.si.checkMotion(fill(self._a, a.tolist()), fill(self._b, b.tolist())))

    def _motions_per_state(
        self, A: NDArray[np.float64], B: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Per-state motion checks as OMPL's ``DiscreteMotionValidator``, without repeats.

        The same states as ``si.checkMotion`` with OMPL's default motion
        validator: the end state, then the ``nd - 1`` interior states
        (``space.interpolate`` at ``j / nd``, ``nd`` as OMPL's
        ``validSegmentCount``: :meth:`segment_counts`) in its bisection
        order, each through ``si.isValid``; but an end state already known
        valid (a sample, the start, a goal) is not checked again, and a motion
        already checked (in either direction) is answered from memory. A
        motion of one segment between known states needs no OMPL call.
        """
        valid, space, fill = self._is_valid_state, self.space, self.layout.fill_list
        sa, sb, st = self._a, self._b, self._c
        known, memo = self._known, self._edges
        poll = self.should_stop is not None
        clock = time.perf_counter
        out: list[bool] = []
        filled_a: bytes | None = None
        counts = self.segment_counts(A, B).tolist()
        flat_a, flat_b, w = A.ravel().tolist(), B.ravel().tolist(), self.dim
        rows = zip(_row_keys(A), _row_keys(B), counts, strict=True)
        for e, (ka, kb, nd) in enumerate(rows):
            key = ka + kb if ka <= kb else kb + ka
            ok = memo.get(key)
            if ok is None:
                if poll and clock() >= self._next_poll:
                    self._poll()
                ok = True
                if kb not in known:
                    ok = bool(valid(fill(sb, flat_b[e * w : e * w + w])))
                    if ok:
                        known.add(kb)
                elif nd > 1:
                    fill(sb, flat_b[e * w : e * w + w])
                if ok and nd > 1:
                    if ka != filled_a:
                        fill(sa, flat_a[e * w : e * w + w])
                        filled_a = ka
                    for j in bisection_order(nd):
                        space.interpolate(sa, sb, j / nd, st)
                        if not valid(st):
                            ok = False
                            break
                memo[key] = ok
            out.append(ok)
        return np.array(out, dtype=bool)

    def segment_counts(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.int64]:
        """OMPL's ``validSegmentCount`` for each segment, at least 1.

        ``factor * ceil(|B - A| / resolution)`` in a real vector space; in a
        compound space the largest of its subspaces' counts
        (:meth:`~detumbler_ompl._spaces.SpaceLayout.segment_counts`).

        Args:
            A: ``(m, d)`` segment starts.
            B: ``(m, d)`` segment ends.

        Returns:
            ``(m,)`` int array.

        Raises:
            InvalidInputError: the ends are not two ``(m, d)`` arrays of one shape.
        """
        A, B = self._segments(A, B)
        return self._segment_counts(A, B)

    def _segment_counts(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.int64]:
        """:meth:`segment_counts` of checked ``(m, d)`` arrays."""
        if self.metric is not None:
            return self.layout.segment_counts(A, B)
        dist = np.linalg.norm(B - A, axis=1)
        counts = self._segment_factor * np.ceil(dist / self.resolution).astype(np.int64)
        return np.maximum(counts, 1)

    def _distances(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """The space's distances of the row pairs (``B`` may be one broadcast row)."""
        B = np.broadcast_to(B, A.shape)
        if self.metric is None:
            return np.linalg.norm(B - A, axis=1)
        return self.metric.distances(A, B)

    def _poll(self) -> None:
        """Raise PlanningInterrupted when ``should_stop`` fires (polled every POLL_INTERVAL)."""
        if self.should_stop is None:
            return
        now = time.perf_counter()
        if now < self._next_poll:
            return
        self._next_poll = now + POLL_INTERVAL
        if self.should_stop():
            raise PlanningInterrupted("the termination condition fired during a batch of checks")

    def _segments(
        self, A: NDArray[np.float64], B: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        Am, Bm = as_states("A", A, self.dim), as_states("B", B, self.dim)
        if Am.shape != Bm.shape:
            raise InvalidInputError(
                f"A and B must have equal shapes (m, {self.dim}), got {Am.shape} and {Bm.shape}"
            )
        return Am, Bm


def _row_keys(Q: NDArray[np.float64]) -> list[bytes]:
    """Each row's 8-byte floats as one ``bytes`` key (equal rows, equal keys)."""
    raw = np.ascontiguousarray(Q, dtype=np.float64).tobytes()
    width = 8 * Q.shape[1]
    return [raw[i : i + width] for i in range(0, len(raw), width)]


def _goal_arrays(pdef: Any, read: Callable[[Any], NDArray[np.float64]]) -> NDArray[np.float64]:
    """The goal's valid states as a ``(g, dim)`` array, g >= 1."""
    goal = pdef.getGoal()
    if goal is None:
        raise UnrecognizedGoalError("the problem definition has no goal; valid: " + _GOALS)
    if not isinstance(goal, ob.GoalSampleableRegion):
        raise UnrecognizedGoalError(
            f"goal of type {type(goal).__name__} cannot be sampled; valid: " + _GOALS
        )
    if not goal.couldSample():
        raise InvalidGoalError(f"goal of type {type(goal).__name__} has no states to sample")
    states = goal_states(pdef, read)
    if not states:
        raise InvalidGoalError(
            f"no state sampled from the goal ({type(goal).__name__}) is valid and within the bounds"
        )
    return np.array(states, dtype=float)


_GOALS = (
    "an ob.GoalState, ob.GoalStates, ob.GoalSpace or another ob.GoalSampleableRegion"
    " (OMPL's FMT and BFMT take the same)"
)
