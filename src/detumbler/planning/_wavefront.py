"""Compiled FMT* wavefront loop shared by :class:`~detumbler.planning.bifmt.BiFMTStar` and FMTStar.

Nodes are ``[start, goal_1 .. goal_g, samples...]``: node 0 is the start,
nodes ``1 .. ngoals`` are the goal states. Per tree ``t`` (0: from the start,
rooted at node 0; 1: to the goal, rooted at every goal node) the arrays
``cost[t]``, ``parent[t]`` and ``state[t]`` hold the paper's sets: state 0 is
S_check (unvisited), 1 is S_tree (open), 2 is S_cut (closed). Open nodes sit
in a binary min-heap keyed on ``cost[t, x] + h[t, x]``, ties broken by the
node index, so the order of expansions depends on the keys alone: ``h`` is
zero (Dijkstra order) or a consistent estimate of the cost still to go from
``x`` to tree ``t``'s target (A* order, OMPL FMT/BFMT's ``heuristics``). The
heap deletes lazily: an entry whose node is no longer open at that key is
skipped when it comes to the top.

Graph. Node ``p``'s neighbour row is the slots ``row_lo[p] .. row_hi[p]`` of
the pool arrays ``indices`` (neighbour node, int32), ``w`` (edge cost) and
``edge`` (edge state, int8); a pooled k-nearest graph under path length
keeps no ``w`` and computes each distance when it prices an edge. Rows are
either all given (a CSR graph) or, for the k-nearest graph under path
length, computed on first use by the grid search of
:mod:`detumbler.planning._neighbours` (``row_lo[p] == -1`` until then) and
appended to the pool at ``run[POOL]``: memory grows with the nodes the
wavefront reaches, not with n k. The loop returns ROOM before an expansion
that might not fit; the caller enlarges the pool and calls again.

Edge validity is lazy FMT*'s (Janson et al. 2015): only the edge from a node's
locally best open neighbour is checked, once (``edge[s]`` is ``EDGE_UNKNOWN``,
``EDGE_VALID``, ``EDGE_INVALID`` or ``EDGE_ASSUMED``; a slot whose reverse
slot is known takes its answer). The loop never calls back into Python: it
assumes unknown edges valid and lists them in ``assumed`` (slot, node,
expansion) in the order lazy FMT* would check them, logs each expansion in
``log``/``log_best``/``log_new`` (what it changed), and returns CHECK when a
window is full; :func:`rollback` undoes the expansions from a given one.
How the windows are checked and why the result is lazy FMT*'s is explained
in :mod:`detumbler.planning._search`. In the immediate mode the loop leaves
compiled code for each edge when lazy FMT* needs it (numba's ``objmode``,
:data:`EDGE_CHECK`), with no window at all.

The integer state ``run`` has the slots ``NEXT_TREE`` (the tree that expands
next when alternating), ``ITERATIONS`` (expansions kept), ``MEETING`` (the
best meeting node, -1 before one exists), ``ASSUMED`` (entries in
``assumed``), ``EXAMINED`` (neighbour edges priced while choosing parents),
``LOG`` (expansions in the window's log), ``NEWUSED`` (entries in
``log_new``), ``POOL`` (pool slots in use), ``DISCARDED`` (expansions undone)
``HORIZON`` (assumed edges after which the loop returns CHECK),
``CHECKED`` (edges checked in the immediate mode) and ``CLOSED_IN_BOTH``
(1 after an expansion of a node the other tree had closed);
``best_cost`` (one float) is the best meeting point's total cost, inf before
one exists.

One expansion follows table 3 and OMPL's BFMT: choose the tree and its
cheapest open node z (:func:`_choose_tree_and_node`, step 11); expand the
tree from z (:func:`_expand_from_node`: connect each unvisited neighbour to
its locally best open neighbour, checking only that edge, lazily); close z
and open the new nodes, recording meeting points (:func:`_close_and_open`,
steps 5-8); stop when no later meeting point can be cheaper
(:func:`_terminated`). The steps are inlined into :func:`expand`
(``inline="always"``), so it compiles to the one loop the steps describe.
"""

from __future__ import annotations

import threading
from collections import namedtuple

import numpy as np
from numba import njit, objmode

from detumbler.planning._neighbours import knn_row

#: Node states, ``state[t, x]``: S_check, S_tree and S_cut of table 3.
UNVISITED, OPEN, CLOSED = 0, 1, 2
#: Return codes of :func:`expand`: stopped after ``max_iter`` expansions, solved,
#: no tree can grow, the window is full (check ``assumed``), the pool needs room.
PAUSED, SOLVED, EXHAUSTED, CHECK, ROOM = 0, 1, 2, 3, 4
#: Edge states, ``edge[s]``.
EDGE_UNKNOWN, EDGE_VALID, EDGE_INVALID, EDGE_ASSUMED = 0, 1, -1, 2
#: Slots of the integer run state ``run``.
(NEXT_TREE, ITERATIONS, MEETING, ASSUMED, EXAMINED, LOG, NEWUSED, POOL, DISCARDED, HORIZON,
 CHECKED, CLOSED_IN_BOTH) = range(12)  # fmt: skip
#: Length of ``run``.
RUN_SLOTS = 12
#: Stop rules, the ``termination`` argument of :func:`expand` (:func:`_terminated`).
OPTIMAL, FIRST_MEETING, STAREK = 0, 1, 2
#: Columns of ``log``: tree, node, first entry in ``log_new``, nodes connected,
#: and ``run[NEXT_TREE]``, ``run[MEETING]``, ``run[EXAMINED]`` before the expansion.
LOG_TREE, LOG_NODE, LOG_NEW, LOG_COUNT, LOG_NEXT, LOG_MEETING, LOG_EXAMINED = range(7)
#: Columns of ``assumed``: edge slot, the node it connects, the expansion (log row).
AS_SLOT, AS_NODE, AS_EXPANSION = range(3)


#: :func:`expand`'s arguments, named tuples of arrays so that call sites read by name.
#: The nodes and neighbour rows (module docstring, "Graph"): row bounds ``(n,)`` in the
#: pool, the pools of neighbours (int32), edge costs and edge states (``EDGE_*``);
#: ``grid_k``, k when rows are computed on first use (else 0); the nodes ``X``
#: ``(n, d)``, the grid's ``lower`` corner and the ``grid``
#: (:func:`~detumbler.planning._neighbours.build_grid`); the longest row; whether
#: the edge costs are Euclidean distances computed when needed (``w`` is then scratch).
GraphArrays = namedtuple(
    "GraphArrays", "row_lo row_hi indices w edge grid_k X lower grid max_row recompute_w"
)
#: The trees: ``(trees, n)`` cost-to-come, parent and node state; the open-set heaps
#: (keys ``hc``, nodes ``hn``, sizes ``hsize``); ``h``, the keys' cost-to-go part.
TreeArrays = namedtuple("TreeArrays", "cost parent state hc hn hsize h")
#: The window: the assumed edges (``AS_*`` columns), the expansion log (``LOG_*``
#: columns, the best cost before each expansion, the nodes each connected), the run
#: state ``run`` and ``best_cost``, the best meeting point's total cost ``(1,)``.
WindowArrays = namedtuple("WindowArrays", "assumed log log_best log_new run best_cost")
#: How the loop grows and stops: two trees or one, balanced or alternating, A* keys,
#: the stop rule (OPTIMAL, FIRST_MEETING, STAREK) and its epsilon, the goal nodes
#: (``1 .. ngoals``), and whether each edge is checked when needed (:data:`EDGE_CHECK`).
Rules = namedtuple("Rules", "bidirectional balanced astar termination epsilon ngoals immediate")

#: The edge check of the immediate mode: ``EDGE_CHECK.check(x, y) -> bool`` for
#: the nodes ``x``, ``y``, set by the caller for the thread that runs the loop.
EDGE_CHECK = threading.local()


def _edge_check(x: int, y: int) -> bool:
    """Check the edge between nodes ``x`` and ``y`` with this thread's ``EDGE_CHECK``."""
    return bool(EDGE_CHECK.check(x, y))


@njit(cache=True)
def _check_now(x, y):  # type: ignore[no-untyped-def]
    """Leave the compiled loop to check one edge (numba's ``objmode``)."""
    with objmode(ok="boolean"):
        ok = _edge_check(x, y)
    return ok


# Decorators of the loop and of its steps (module docstring).
_loop = njit(cache=True)
_step = njit(cache=True, inline="always")


@_step
def _before(c1, v1, c2, v2):  # type: ignore[no-untyped-def]
    """Heap order: key, then node index."""
    return c1 < c2 or (c1 == c2 and v1 < v2)


@njit(cache=True)
def _push(hc, hn, hsize, t, c, v):  # type: ignore[no-untyped-def]
    i = hsize[t]
    hsize[t] = i + 1
    while i > 0:
        p = (i - 1) >> 1
        if not _before(c, v, hc[t, p], hn[t, p]):
            break
        hc[t, i] = hc[t, p]
        hn[t, i] = hn[t, p]
        i = p
    hc[t, i] = c
    hn[t, i] = v


@njit(cache=True)
def _pop(hc, hn, hsize, t):  # type: ignore[no-untyped-def]
    size = hsize[t] - 1
    hsize[t] = size
    c = hc[t, size]
    v = hn[t, size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        right = child + 1
        if right < size and _before(hc[t, right], hn[t, right], hc[t, child], hn[t, child]):
            child = right
        if not _before(hc[t, child], hn[t, child], c, v):
            break
        hc[t, i] = hc[t, child]
        hn[t, i] = hn[t, child]
        i = child
    hc[t, i] = c
    hn[t, i] = v


@njit(cache=True)
def _compact(hc, hn, hsize, t, cost, h, state):  # type: ignore[no-untyped-def]
    """Rebuild tree ``t``'s heap from its live entries (each open node once)."""
    m = hsize[t]
    live_c = np.empty(m)
    live_n = np.empty(m, dtype=np.int64)
    count = 0
    for i in range(m):
        v = hn[t, i]
        if state[t, v] == OPEN and hc[t, i] == cost[t, v] + h[t, v]:
            state[t, v] = -1  # marks v as kept, restored below
            live_c[count] = hc[t, i]
            live_n[count] = v
            count += 1
    hsize[t] = 0
    for i in range(count):
        state[t, live_n[i]] = OPEN
        _push(hc, hn, hsize, t, live_c[i], live_n[i])


@_step
def _clean_top(hc, hn, hsize, t, cost, h, state):  # type: ignore[no-untyped-def]
    """Drop stale entries (node not open at that key) from the top of tree ``t``'s heap."""
    while hsize[t] > 0:
        v = hn[t, 0]
        if state[t, v] == OPEN and hc[t, 0] == cost[t, v] + h[t, v]:
            return
        _pop(hc, hn, hsize, t)


@_loop
def expand(graph, trees, window, rules, max_iter):  # type: ignore[no-untyped-def]
    """Run up to ``max_iter`` expansions (table 3, steps 5-11).

    ``graph`` (:class:`GraphArrays`) is the nodes and neighbour rows,
    ``trees`` (:class:`TreeArrays`) the trees and heaps, ``window``
    (:class:`WindowArrays`) the assumed edges, the log and the run state,
    ``rules`` (:class:`Rules`) how to grow and stop. Returns SOLVED when
    :func:`_terminated` holds, EXHAUSTED when no tree can grow, CHECK when
    the window is full (at least ``run[HORIZON]`` edges assumed, or the log
    full), ROOM when the next expansion might not fit in the pool, PAUSED
    after ``max_iter`` expansions. Before SOLVED or EXHAUSTED is final, the
    assumed edges must be checked.
    """
    row_lo, row_hi, indices, w, edge, grid_k, X, lower, grid, max_row, recompute_w = graph
    cost, parent, state, hc, hn, hsize, h = trees
    assumed, log, log_best, log_new, run, best_cost = window
    bidirectional, balanced, astar, termination, epsilon, ngoals, immediate = rules
    ntrees = hsize.shape[0]
    lazy_rows = grid_k > 0
    it = 0
    while it < max_iter:
        if run[ASSUMED] + max_row > assumed.shape[0] or run[ASSUMED] >= run[HORIZON]:
            return CHECK
        if run[LOG] >= log.shape[0] or run[NEWUSED] + max_row > log_new.shape[0]:
            return CHECK
        if lazy_rows and run[POOL] + (max_row + 1) * grid_k > indices.shape[0]:
            return ROOM
        for t in range(ntrees):
            if hsize[t] + max_row + 1 > hc.shape[1]:
                _compact(hc, hn, hsize, t, cost, h, state)
            _clean_top(hc, hn, hsize, t, cost, h, state)
        m0 = _smallest_key(hc, hsize, 0)
        m1 = _smallest_key(hc, hsize, 1) if bidirectional else 0.0
        best = best_cost[0]
        if _terminated(m0, m1, best, astar, termination, epsilon, run, hsize, bidirectional):
            return SOLVED
        if hsize[0] == 0 and (not bidirectional or hsize[1] == 0):
            return EXHAUSTED
        e = run[LOG]
        log[e, LOG_NEXT] = run[NEXT_TREE]
        log[e, LOG_MEETING] = run[MEETING]
        log[e, LOG_EXAMINED] = run[EXAMINED]
        log_best[e] = best_cost[0]
        t, z = _choose_tree_and_node(hn, hsize, m0, m1, run, bidirectional, balanced)
        nnew = _expand_from_node(
            t, z, e, row_lo, row_hi, indices, w, edge, grid_k, X, lower, grid,
            cost, parent, state, assumed, log_new, run, immediate, recompute_w,
        )  # fmt: skip
        log[e, LOG_TREE] = t
        log[e, LOG_NODE] = z
        log[e, LOG_NEW] = run[NEWUSED]
        log[e, LOG_COUNT] = nnew
        _close_and_open(
            t, z, nnew, log_new, cost, state, hc, hn, hsize, h, run, best_cost, bidirectional,
            ngoals,
        )  # fmt: skip
        run[NEWUSED] += nnew
        if bidirectional and state[1 - t, z] == CLOSED:
            run[CLOSED_IN_BOTH] = 1
        run[LOG] += 1
        it += 1
        run[ITERATIONS] += 1
    return PAUSED


@njit(cache=True)
def rollback(e0, trees, window):  # type: ignore[no-untyped-def]
    """Undo the logged expansions ``e0 ..`` (newest first) and empty the log.

    Each undone expansion's new nodes become unvisited again and its node
    open again (pushed back on its heap); the run's counters and best
    meeting point return to their values before expansion ``e0``. The
    expansions before ``e0`` stay: the caller has checked their edges.
    ``trees`` and ``window`` are :class:`TreeArrays` and :class:`WindowArrays`.
    """
    cost, parent, state, hc, hn, hsize, h = trees
    _, log, log_best, log_new, run, best_cost = window
    for e in range(run[LOG] - 1, e0 - 1, -1):
        t = log[e, LOG_TREE]
        z = log[e, LOG_NODE]
        lo = log[e, LOG_NEW]
        for i in range(lo, lo + log[e, LOG_COUNT]):
            x = log_new[i]
            state[t, x] = UNVISITED
            cost[t, x] = np.inf
            parent[t, x] = -1
        state[t, z] = OPEN
        if hsize[t] + 1 > hc.shape[1]:
            _compact(hc, hn, hsize, t, cost, h, state)
        _push(hc, hn, hsize, t, cost[t, z] + h[t, z], z)
    undone = run[LOG] - e0
    if undone > 0:
        run[NEXT_TREE] = log[e0, LOG_NEXT]
        run[MEETING] = log[e0, LOG_MEETING]
        run[EXAMINED] = log[e0, LOG_EXAMINED]
        best_cost[0] = log_best[e0]
    run[ITERATIONS] -= undone
    run[DISCARDED] += undone
    run[CLOSED_IN_BOTH] = 0  # an expansion before e0 that set it would have ended the loop
    run[LOG] = 0
    run[NEWUSED] = 0
    run[ASSUMED] = 0


@_step
def _smallest_key(hc, hsize, t):  # type: ignore[no-untyped-def]
    """Smallest heap key of tree ``t``'s open set; inf when it is empty."""
    return hc[t, 0] if hsize[t] > 0 else np.inf


@_step
def _terminated(m0, m1, best, astar, termination, epsilon, run, hsize, bidirectional):  # type: ignore[no-untyped-def]
    """The stop rule; all need a meeting point (``best`` finite).

    OPTIMAL: no later meeting point can beat ``best`` by more than a factor
    ``1 + epsilon``. In Dijkstra order (``astar`` False) the two trees'
    smallest open costs ``m0 + m1`` bound every later meeting point from
    below (single tree: ``m1`` is 0 and ``best`` the goal's cost); in A*
    order with a consistent heuristic each tree's smallest key bounds any
    path through its open set, so the larger of ``m0``, ``m1`` does. With
    ``epsilon`` 0 the answer is the best path through the trees lazy FMT*
    grows; otherwise it costs at most ``1 + epsilon`` times that.

    FIRST_MEETING (table 3): stop at the first iteration that made one; an
    iteration of alternating trees is one expansion of each (table 3, step
    11 grows both), so the stop waits for tree 1's turn to end
    (``run[NEXT_TREE]`` back at 0) unless a tree can no longer grow;
    ``best`` is then the least total cost among that iteration's meeting
    nodes (steps 7-8). With ``balanced`` an iteration is one expansion.

    STAREK (Starek et al. 2015, OMPL BFMT's ``OPTIMALITY``): stop after
    expanding a node the other tree has closed; the best meeting point so
    far is the answer (asymptotically optimal, not the best through the
    trees). A single tree stops as OPTIMAL.
    """
    if not best < np.inf:
        return False
    if termination == FIRST_MEETING:
        return run[NEXT_TREE] == 0 or not bidirectional or hsize[0] == 0 or hsize[1] == 0
    if termination == STAREK and bidirectional:
        return run[CLOSED_IN_BOTH] == 1
    bound = max(m0, m1) if astar else m0 + m1
    return (1.0 + epsilon) * bound >= best


@_step
def _choose_tree_and_node(hn, hsize, m0, m1, run, bidirectional, balanced):  # type: ignore[no-untyped-def]
    """The tree ``t`` to expand and its open node of least key ``z`` (table 3, step 11).

    A tree with an empty open set yields to the other; otherwise the trees
    alternate (``run[NEXT_TREE]``), or with ``balanced`` the one of smaller
    key expands. A single tree always expands.
    """
    t = 0
    if bidirectional:
        if hsize[0] == 0:
            t = 1
        elif hsize[1] == 0:
            t = 0
        elif balanced:
            t = 0 if m0 <= m1 else 1
        else:
            t = run[NEXT_TREE]
            run[NEXT_TREE] = 1 - t
    return t, hn[t, 0]


@_step
def _expand_from_node(  # type: ignore[no-untyped-def]
    t, z, e, row_lo, row_hi, indices, w, edge, grid_k, X, lower, grid,
    cost, parent, state, assumed, log_new, run, immediate, recompute_w,
):  # fmt: skip
    """One FMT* step from open node ``z`` of tree ``t`` (expansion ``e``); returns the count.

    Each unvisited neighbour x of z joins the tree through its locally best
    open neighbour, the only edge checked (lazily, :func:`_lazy_edge_valid`);
    an x whose best edge is invalid stays unvisited. The connected nodes go
    to ``log_new`` from ``run[NEWUSED]``; they open only after the whole
    neighbourhood is done (:func:`_close_and_open`), as in FMT*.
    """
    _fill_row(z, row_lo, row_hi, indices, w, grid_k, X, lower, grid, run, recompute_w)
    base = run[NEWUSED]
    nnew = 0
    for s in range(row_lo[z], row_hi[z]):
        x = indices[s]
        if state[t, x] != UNVISITED:
            continue
        _fill_row(x, row_lo, row_hi, indices, w, grid_k, X, lower, grid, run, recompute_w)
        bs, c = _best_open_neighbour(
            t, x, row_lo, row_hi, indices, w, cost, state, run, X, recompute_w
        )
        if bs < 0:
            continue
        if not _lazy_edge_valid(bs, x, e, row_lo, row_hi, indices, edge, assumed, run, immediate):
            continue
        parent[t, x] = indices[bs]
        cost[t, x] = c
        log_new[base + nnew] = x
        nnew += 1
    return nnew


@_step
def _fill_row(p, row_lo, row_hi, indices, w, grid_k, X, lower, grid, run, recompute_w):  # type: ignore[no-untyped-def]
    """Compute node ``p``'s neighbour row (k nearest on the grid) on its first use, in the pool.

    With ``recompute_w`` the distances go to scratch (``w`` of length k).
    """
    if row_lo[p] < 0:
        base = run[POOL]
        knn_row(p, grid_k, X, lower, grid, indices, w, base, 0 if recompute_w else base)
        row_lo[p] = base
        row_hi[p] = base + grid_k
        run[POOL] = base + grid_k


@_step
def _best_open_neighbour(t, x, row_lo, row_hi, indices, w, cost, state, run, X, recompute_w):  # type: ignore[no-untyped-def]
    """Edge slot from ``x``'s open neighbour of least cost-to-come in tree ``t``, and that cost.

    Returns ``(slot, cost[t, y] + w[slot])``; slot -1 when x has no open
    neighbour. With ``recompute_w`` the edge cost is the Euclidean distance,
    summed in coordinate order as the neighbour search sums it (same float).
    Of equal costs the smaller node index wins, so the choice does
    not depend on the order of the row.
    """
    best = np.inf
    bs = -1
    by = -1
    run[EXAMINED] += row_hi[x] - row_lo[x]
    for s2 in range(row_lo[x], row_hi[x]):
        y = indices[s2]
        if state[t, y] == OPEN:
            if recompute_w:
                d2 = 0.0
                for i in range(X.shape[1]):
                    diff = X[y, i] - X[x, i]
                    d2 += diff * diff
                c = cost[t, y] + np.sqrt(d2)
            else:
                c = cost[t, y] + w[s2]
            if c < best or (c == best and y < by):
                best = c
                bs = s2
                by = y
    return bs, best


@_step
def _lazy_edge_valid(s, x, e, row_lo, row_hi, indices, edge, assumed, run, immediate):  # type: ignore[no-untyped-def]
    """Lazy edge check of slot ``s`` (``x`` to ``indices[s]``), in expansion ``e``.

    False if the edge is known invalid. An unknown edge takes the answer of
    its reverse slot (in the other node's row) when that is known or
    assumed; otherwise it is checked now (``immediate``, :func:`_check_now`)
    or assumed valid and listed in ``assumed`` for the caller to check.
    """
    state = edge[s]
    if state == EDGE_INVALID:
        return False
    if state != EDGE_UNKNOWN:
        return True
    y = indices[s]
    if row_lo[y] >= 0:
        for r in range(row_lo[y], row_hi[y]):
            if indices[r] == x:
                other = edge[r]
                if other == EDGE_ASSUMED:
                    return True  # listed already, in an earlier expansion
                if other != EDGE_UNKNOWN:
                    edge[s] = other
                    return other == EDGE_VALID
                break
    if immediate:
        ok = _check_now(x, y)
        edge[s] = EDGE_VALID if ok else EDGE_INVALID
        run[CHECKED] += 1
        return ok
    edge[s] = EDGE_ASSUMED
    i = run[ASSUMED]
    assumed[i, AS_SLOT] = s
    assumed[i, AS_NODE] = x
    assumed[i, AS_EXPANSION] = e
    run[ASSUMED] = i + 1
    return True


@_step
def _close_and_open(  # type: ignore[no-untyped-def]
    t, z, nnew, log_new, cost, state, hc, hn, hsize, h, run, best_cost, bidirectional, ngoals
):
    """Move ``z`` from S_tree to S_cut and the new nodes into S_tree.

    The new nodes are ``log_new[run[NEWUSED]:][:nnew]``. Each is pushed on
    tree ``t``'s heap with key ``cost + h`` and checked for a meeting point
    (:func:`_record_meeting`).
    """
    _pop(hc, hn, hsize, t)
    state[t, z] = CLOSED
    base = run[NEWUSED]
    for i in range(nnew):
        x = log_new[base + i]
        state[t, x] = OPEN
        _push(hc, hn, hsize, t, cost[t, x] + h[t, x], x)
        _record_meeting(t, x, cost, state, run, best_cost, bidirectional, ngoals)


@_step
def _record_meeting(t, x, cost, state, run, best_cost, bidirectional, ngoals):  # type: ignore[no-untyped-def]
    """Keep ``x`` as the meeting point if it is the cheapest so far (table 3, steps 5-8).

    Bi-FMT*: x, just joined to tree ``t``, is a meeting point when the other
    tree has reached it too; its total cost J is ``cost[0, x] + cost[1, x]``.
    (Every goal node is a root of tree 1, open from the start, so a goal
    reached by tree 0 is a meeting point of total cost ``cost[0, x]``.)
    FMT*: the goal nodes (``1 .. ngoals``) are the meeting points; the
    cheapest reached so far is kept, and the stop rule (:func:`_terminated`)
    waits until no open node is cheaper, so the one kept is the best goal.
    Of equal costs the smaller node index is kept.
    """
    if bidirectional:
        if state[1 - t, x] != UNVISITED:
            total = cost[0, x] + cost[1, x]
            if total < best_cost[0] or (total == best_cost[0] and x < run[MEETING]):
                best_cost[0] = total
                run[MEETING] = x
    elif 0 < x <= ngoals:
        if cost[0, x] < best_cost[0] or (cost[0, x] == best_cost[0] and x < run[MEETING]):
            best_cost[0] = cost[0, x]
            run[MEETING] = x
