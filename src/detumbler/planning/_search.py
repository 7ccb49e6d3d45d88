"""The search over the neighbour graph: :class:`Graph` and :class:`Wavefront`.

:class:`Graph` holds the neighbour rows in a pool; :class:`Wavefront` holds
the trees and drives the compiled loop over them. This module is the one
that explains lazy FMT* in windows (the planners point here):
:mod:`detumbler.planning._wavefront` runs expansions compiled and assumes the
edges it needs valid; :class:`Wavefront` checks them. After
each window of expansions the edges assumed are checked in the order lazy
FMT* would have checked them, up to the first invalid one
(:meth:`Wavefront.check_window`), in chunks of ``segments_free`` that double
while they pass, each ending with the last edge of an expansion. The
expansions from the one that assumed the invalid edge are undone
(:func:`~detumbler.planning._wavefront.rollback`) and the wavefront
resumes there. So the expansions kept and the edges checked are
lazy FMT*'s; what speculation costs is the undone expansions (compiled,
cheap) and the motions of a failing chunk's expansions after the one with
the first invalid edge.

A problem with ``check_motion(a, b) -> bool`` checks motions one at a time
(OMPL's per-state path: a Python checker per state); batches gain it
nothing, so the loop calls it for each edge when lazy FMT* needs it
(the immediate mode of :func:`~detumbler.planning._wavefront.expand`): no
windows, no undone expansions, exactly lazy FMT*'s edge checks.

The window (how many edges are assumed before a check) adapts: it doubles
after a window whose edges all passed and shrinks to twice the run of
valid edges before a failure, so open problems check in few large batches
and cluttered ones waste few expansions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import PlanningInterrupted
from detumbler.planning import _wavefront as wf
from detumbler.protocol import ChecksMotionsOneAtATime, MotionChecks, PlanningProblem

#: Expansions between two polls of ``should_stop``.
CHUNK = 1024
#: Window sizes (assumed edges before a check): first, smallest, largest.
WINDOW_FIRST, WINDOW_MIN, WINDOW_MAX = 64, 16, 1 << 15
#: First chunk of an in-order check with ``segments_free``.
CHECK_CHUNK_FIRST = 1
#: Rows of the expansion log, and entries of its list of new nodes.
LOG_ROWS, LOG_NEW_ENTRIES = 1 << 14, 1 << 17


@dataclass
class Graph:
    """Neighbour rows in a pool: node ``p``'s row is slots ``row_lo[p] .. row_hi[p]``.

    Attributes:
        row_lo, row_hi: ``(n,)`` row bounds; ``row_lo[p] == -1`` for a row not
            yet computed (only when ``lazy_k > 0``).
        indices: pool of neighbour nodes (int32).
        w: pool of edge costs; with ``recompute_w``, scratch of length ``k``
            (the costs are the Euclidean distances, computed when needed).
        edge: pool of edge states (``wf.EDGE_*``).
        k: neighbours per row of the k-nearest graph (0 for the ball graph).
        lazy_k: ``k`` when rows are computed on first use, else 0.
        grid: the neighbour grid (:func:`~detumbler.planning._neighbours.build_grid`).
        radius: the ball graph's eq. (20) radius (``None`` for k nearest).
        max_row: the longest row.
        recompute_w: the edge costs are not stored (pooled path-length rows).
    """

    row_lo: NDArray[np.int64]
    row_hi: NDArray[np.int64]
    indices: NDArray[np.int32]
    w: NDArray[np.float64]
    edge: NDArray[np.int8]
    k: int
    lazy_k: int
    grid: tuple[NDArray[Any], ...]
    radius: float | None
    max_row: int
    recompute_w: bool = False

    @classmethod
    def from_csr(
        cls,
        indptr: NDArray[np.int64],
        indices: NDArray[np.int64],
        w: NDArray[np.float64],
        k: int,
        grid: tuple[NDArray[Any], ...],
        radius: float | None,
    ) -> Graph:
        """Every row given, CSR style (row ``p`` is ``indptr[p] .. indptr[p + 1]``)."""
        lengths = np.diff(indptr)
        return cls(
            np.ascontiguousarray(indptr[:-1]), np.ascontiguousarray(indptr[1:]),
            np.ascontiguousarray(indices, dtype=np.int32), np.ascontiguousarray(w),
            np.zeros(indices.shape[0], dtype=np.int8), k, 0, grid, radius,
            int(lengths.max()) if lengths.size else 0,
        )  # fmt: skip

    @classmethod
    def lazy(cls, n: int, k: int, grid: tuple[NDArray[Any], ...]) -> Graph:
        """k-nearest rows under path length, computed on first use, pooled (n / 32 rows first).

        A slot holds the neighbour (int32) and the edge state (int8), 5 bytes;
        the edge cost, the Euclidean distance, is computed when needed.
        """
        slots = max(64, n // 32 + 1) * k
        return cls(
            np.full(n, -1, dtype=np.int64), np.full(n, -1, dtype=np.int64),
            np.empty(slots, dtype=np.int32), np.empty(k), np.zeros(slots, dtype=np.int8),
            k, k, grid, None, k, recompute_w=True,
        )  # fmt: skip

    def row(self, p: int) -> NDArray[np.int32]:
        """Node ``p``'s neighbours (empty while its row is not computed)."""
        lo = int(self.row_lo[p])
        return self.indices[lo : int(self.row_hi[p])] if lo >= 0 else self.indices[:0]

    def enlarge_pool(self, used: int) -> None:
        """Double the pool (at least room for one more expansion), keeping ``used`` slots."""
        size = max(2 * self.indices.shape[0], used + (self.max_row + 1) * self.lazy_k)
        indices = np.empty(size, dtype=np.int32)
        edge = np.zeros(size, dtype=np.int8)
        indices[:used] = self.indices[:used]
        edge[:used] = self.edge[:used]
        if not self.recompute_w:
            w = np.empty(size)
            w[:used] = self.w[:used]
            self.w = w
        self.indices, self.edge = indices, edge


class Wavefront:
    """The trees and the loop's state (table 3, step 4), grown by :meth:`grow`.

    Attributes:
        cost: ``(trees, n)`` cost-to-come in each tree; inf off the tree.
        parent: ``(trees, n)`` parent node in each tree; -1 for none.
        state: ``(trees, n)`` UNVISITED (S_check), OPEN (S_tree), CLOSED (S_cut).
        hc, hn: keys and nodes of each tree's open-set heap (lazy deletion).
        hsize: ``(trees,)`` heap sizes.
        run: the wavefront's integer state (:mod:`~detumbler.planning._wavefront`).
        best_cost: ``(1,)`` total cost of the best meeting point; inf for none.
        checks: motions checked so far.
        windows: windows of assumed edges checked so far.
    """

    def __init__(
        self,
        graph: Graph,
        X: NDArray[np.float64],
        lower: NDArray[np.float64],
        h: NDArray[np.float64],
        ngoals: int,
    ) -> None:
        """Empty trees: start (node 0) open in tree 0, the goal nodes (``1 .. ngoals``) in tree 1.

        Args:
            graph: the neighbour rows.
            X: ``(n, d)`` nodes.
            lower: ``(d,)`` lower corner of the grid's box.
            h: ``(trees, n)`` the cost-to-go part of the heap keys.
            ngoals: goal nodes.
        """
        trees, n = h.shape
        self.graph, self.X, self.lower, self.h, self.ngoals = graph, X, lower, h, ngoals
        self.cost = np.full((trees, n), np.inf)
        self.parent = np.full((trees, n), -1, dtype=np.int64)
        self.state = np.zeros((trees, n), dtype=np.int8)
        cap = n + n // 4 + 2 * graph.max_row + 64
        self.hc = np.empty((trees, cap))
        self.hn = np.empty((trees, cap), dtype=np.int64)
        self.hsize = np.ones(trees, dtype=np.int64)
        for t in range(trees):
            self.cost[t, t] = 0.0
            self.state[t, t] = wf.OPEN
            self.hc[t, 0] = h[t, t]
            self.hn[t, 0] = t
        if trees > 1 and ngoals > 1:
            # all goal nodes by (key, node): a sorted array is a valid binary min-heap
            goals = np.arange(1, ngoals + 1)
            nodes = goals[np.lexsort((goals, h[1, goals]))]
            self.cost[1, nodes] = 0.0
            self.state[1, nodes] = wf.OPEN
            self.hc[1, :ngoals] = h[1, nodes]
            self.hn[1, :ngoals] = nodes
            self.hsize[1] = ngoals
        self.run = np.zeros(wf.RUN_SLOTS, dtype=np.int64)
        self.run[wf.MEETING] = -1
        self.run[wf.HORIZON] = WINDOW_FIRST
        self.best_cost = np.array([np.inf])
        self.assumed = np.empty((WINDOW_MAX + graph.max_row + 1, 3), dtype=np.int64)
        self.log = np.empty((LOG_ROWS, 7), dtype=np.int64)
        self.log_best = np.empty(LOG_ROWS)
        self.log_new = np.empty(max(LOG_NEW_ENTRIES, 4 * (graph.max_row + 1)), dtype=np.int64)
        self.checks = 0
        self.windows = 0

    def grow(
        self,
        problem: PlanningProblem,
        stop: Callable[[], bool],
        *,
        bidirectional: bool,
        balanced: bool,
        astar: bool,
        termination: int,
        epsilon: float = 0.0,
    ) -> tuple[int, bool]:
        """Expand until solved, exhausted or stopped, every edge of the trees checked.

        Args:
            problem: its ``segments_free`` checks edges (``check_motion`` one
                at a time, when its ``motion_checks`` says so).
            stop: polled every :data:`CHUNK` expansions and after each window.
            bidirectional: two trees (Bi-FMT*) or one (FMT*).
            balanced: expand the tree of smaller key instead of alternating.
            astar: the keys hold a cost-to-go (A* order and its stop rule).
            termination: the stop rule, ``wf.OPTIMAL``, ``FIRST_MEETING`` or ``STAREK``.
            epsilon: OPTIMAL's tolerance: stop when no later path can be
                cheaper by more than a factor ``1 + epsilon``.

        Returns:
            ``(code, timed_out)``: the loop's last code (SOLVED, EXHAUSTED or
            PAUSED) and whether ``stop`` ended it (or the problem raised
            :class:`~detumbler.errors.PlanningInterrupted` while checking).
        """
        immediate = (
            isinstance(problem, ChecksMotionsOneAtATime)
            and problem.motion_checks is MotionChecks.ONE_AT_A_TIME
        )
        if immediate:
            X, check = self.X, problem.check_motion  # type: ignore[attr-defined]
            wf.EDGE_CHECK.check = lambda x, y: check(X[x], X[y])
        try:
            return self._grow(problem, stop, immediate, bidirectional, balanced, astar,
                              termination, epsilon)  # fmt: skip
        except PlanningInterrupted:
            return wf.PAUSED, True
        finally:
            self.checks += int(self.run[wf.CHECKED])
            self.run[wf.CHECKED] = 0
            if immediate:
                del wf.EDGE_CHECK.check

    def _grow(
        self,
        problem: PlanningProblem,
        stop: Callable[[], bool],
        immediate: bool,
        bidirectional: bool,
        balanced: bool,
        astar: bool,
        termination: int,
        epsilon: float,
    ) -> tuple[int, bool]:
        """:meth:`grow`'s loop."""
        g = self.graph
        rules = wf.Rules(bidirectional, balanced, astar, termination, epsilon, self.ngoals,
                         immediate)  # fmt: skip
        while True:
            arrays = wf.GraphArrays(
                g.row_lo, g.row_hi, g.indices, g.w, g.edge, g.lazy_k, self.X, self.lower,
                g.grid, g.max_row, g.recompute_w,
            )  # fmt: skip
            code = wf.expand(arrays, self._trees(), self._window(), rules, CHUNK)
            if code == wf.ROOM:
                g.enlarge_pool(int(self.run[wf.POOL]))
                continue
            if code == wf.PAUSED:
                if stop():
                    return code, True
                continue
            if not self.check_window(problem):
                if stop():
                    return wf.PAUSED, True
                continue
            if code in (wf.SOLVED, wf.EXHAUSTED):
                return code, False
            if stop():
                return wf.PAUSED, True

    def _trees(self) -> wf.TreeArrays:
        """The trees and heaps, as the compiled loop reads them."""
        return wf.TreeArrays(self.cost, self.parent, self.state, self.hc, self.hn, self.hsize,
                             self.h)  # fmt: skip

    def _window(self) -> wf.WindowArrays:
        """The window's arrays and the run state, as the compiled loop reads them."""
        return wf.WindowArrays(self.assumed, self.log, self.log_best, self.log_new, self.run,
                               self.best_cost)  # fmt: skip

    def check_window(self, problem: PlanningProblem) -> bool:
        """Check the window's assumed edges in order up to the first invalid one.

        All valid: the window is kept (its log emptied) and the next one is
        twice as long. Otherwise the edges checked keep their answers, the
        rest become unknown again, the expansions from the one that assumed
        the invalid edge are undone, and the next window is twice the run
        of valid edges before it.

        Returns:
            True when every assumed edge was valid.
        """
        run = self.run
        count = int(run[wf.ASSUMED])
        self.windows += count > 0
        bad = self._first_invalid(problem, count)
        if bad < 0:
            run[wf.LOG] = run[wf.NEWUSED] = run[wf.ASSUMED] = 0
            run[wf.HORIZON] = min(2 * int(run[wf.HORIZON]), WINDOW_MAX)
            return True
        wf.rollback(int(self.assumed[bad, wf.AS_EXPANSION]), self._trees(), self._window())
        run[wf.HORIZON] = min(max(2 * (bad + 1), WINDOW_MIN), WINDOW_MAX)
        return False

    def _first_invalid(self, problem: PlanningProblem, m: int) -> int:
        """Index of the first invalid one of the ``m`` assumed edges (-1: none), answers stored.

        Edges checked get VALID or INVALID in ``edge``; those after the
        checked ones become unknown again.
        """
        g = self.graph
        slots = self.assumed[:m, wf.AS_SLOT]
        A = self.X[self.assumed[:m, wf.AS_NODE]]
        B = self.X[g.indices[slots]]
        edge = g.edge
        expansion = self.assumed[:m, wf.AS_EXPANSION]
        lo, size = 0, CHECK_CHUNK_FIRST
        while lo < m:
            # a chunk ends with an expansion: its edges are all checked by lazy FMT*
            # if the edges before them are valid (one expansion's edges are independent)
            hi = int(np.searchsorted(expansion, expansion[min(m, lo + size) - 1], side="right"))
            ok = np.asarray(problem.segments_free(A[lo:hi], B[lo:hi]), dtype=bool)
            edge[slots[lo:hi]] = np.where(ok, wf.EDGE_VALID, wf.EDGE_INVALID)
            self.checks += hi - lo
            if not ok.all():
                edge[slots[hi:]] = wf.EDGE_UNKNOWN
                return lo + int(np.argmin(ok))
            lo, size = hi, 2 * size
        return -1
