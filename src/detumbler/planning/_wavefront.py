"""Compiled FMT* wavefront loop shared by :class:`~detumbler.planning.bifmt.BiFMTStar` and FMTStar.

The graph is a CSR neighbour list (``indptr``, ``indices``, edge costs ``w``).
Nodes are ``[start, goal_1 .. goal_g, samples...]``: node 0 is the start,
nodes ``1 .. ngoals`` are the goal states. Per tree ``t`` (0: from the start,
rooted at node 0; 1: to the goal, rooted at every goal node) the arrays
``cost[t]``, ``parent[t]`` and ``state[t]`` hold the paper's sets: state 0 is
S_check (unvisited), 1 is S_tree (open), 2 is S_cut (closed). Open nodes sit
in a binary min-heap keyed on ``cost[t, x] + h[t, x]``: ``h`` is zero
(Dijkstra order) or a consistent estimate of the cost still to go from ``x``
to tree ``t``'s target (A* order, OMPL FMT/BFMT's ``heuristics``).

Rows not yet ``filled`` are computed on first use by the grid k-nearest
search of :mod:`detumbler.planning._neighbours`, with ``w`` the Euclidean distance
(only used with the path-length objective); other objectives fill all rows
and price them before the loop.

Edge validity is resolved lazily and speculatively: ``edge[s]`` is
``EDGE_UNKNOWN``, ``EDGE_VALID``, ``EDGE_INVALID`` or ``EDGE_ASSUMED`` (valid
in this round, unchecked). The loop never calls back into Python; the caller
checks every assumed edge in one batch after a round and reruns from scratch
when one of them was invalid (see :mod:`detumbler.planning.bifmt`).

A round's own state lives in two small arrays that persist across calls of
:func:`expand`: ``run`` (int64) with the slots ``NEXT_TREE`` (the tree that
expands next when alternating), ``ITERATIONS`` (expansions so far),
``MEETING`` (the best meeting node, -1 before one exists), ``ASSUMED``
(how many edge slots ``assumed`` holds) and ``EXAMINED`` (neighbour edges
priced while choosing parents, the search's edge evaluations), and ``best_cost`` (one float: the
best meeting point's total cost, inf before one exists).

One expansion follows table 3 and OMPL's BFMT: choose the tree and its
cheapest open node z (:func:`_choose_tree_and_node`, step 11); expand the
tree from z (:func:`_expand_from_node`: connect each unvisited neighbour to
its locally best open neighbour, checking only that edge, lazily); close z
and open the new nodes, recording meeting points (:func:`_close_and_open`,
steps 5-8); stop when no later meeting point can be cheaper
(:func:`_terminated`).

The steps are inlined into :func:`expand` (``inline="always"``), so it
compiles to the one loop the steps describe. (numba's private ``_nrt=False``
option, which skips reference counting, cannot be used: the neighbour search
:func:`~detumbler.planning._neighbours.knn_row` allocates.)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from detumbler.planning._neighbours import knn_row

#: Node states, ``state[t, x]``: S_check, S_tree and S_cut of table 3.
UNVISITED, OPEN, CLOSED = 0, 1, 2
#: Return codes of :func:`expand`.
PAUSED, SOLVED, EXHAUSTED = 0, 1, 2
#: Edge states, ``edge[s]``.
EDGE_UNKNOWN, EDGE_VALID, EDGE_INVALID, EDGE_ASSUMED = 0, 1, -1, 2
#: Slots of the integer run state ``run``.
NEXT_TREE, ITERATIONS, MEETING, ASSUMED, EXAMINED = 0, 1, 2, 3, 4

# Decorators of the loop and of its steps (module docstring).
_loop = njit(cache=True)
_step = njit(cache=True, inline="always")


@njit(cache=True)
def _push(hc, hn, hsize, t, c, v):  # type: ignore[no-untyped-def]
    i = hsize[t]
    hsize[t] = i + 1
    while i > 0:
        p = (i - 1) >> 1
        if hc[t, p] <= c:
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
        if child + 1 < size and hc[t, child + 1] < hc[t, child]:
            child += 1
        if hc[t, child] >= c:
            break
        hc[t, i] = hc[t, child]
        hn[t, i] = hn[t, child]
        i = child
    hc[t, i] = c
    hn[t, i] = v


@_loop
def expand(  # type: ignore[no-untyped-def]
    indptr,
    indices,
    w,
    filled,
    grid_k,
    X,
    lower,
    grid,
    edge,
    cost,
    parent,
    state,
    hc,
    hn,
    hsize,
    h,
    assumed,
    newbuf,
    run,
    best_cost,
    bidirectional,
    balanced,
    astar,
    first_meeting,
    max_iter,
    ngoals,
):
    """Run up to ``max_iter`` expansions (table 3, steps 5-11).

    ``run`` and ``best_cost`` are the round's state (module docstring);
    ``h`` ``(trees, n)`` is the heap keys' cost-to-go part; ``newbuf`` is
    scratch of length n; ``first_meeting`` selects table 3's stop (see
    :func:`_terminated`); ``ngoals`` is the number of goal nodes (nodes
    ``1 .. ngoals``), FMT*'s targets. Returns SOLVED when :func:`_terminated` holds,
    EXHAUSTED when no tree can grow, PAUSED after ``max_iter`` expansions.
    """
    it = 0
    while it < max_iter:
        m0 = _smallest_key(hc, hsize, 0)
        m1 = _smallest_key(hc, hsize, 1) if bidirectional else 0.0
        if _terminated(m0, m1, best_cost[0], astar, first_meeting, run, hsize, bidirectional):
            return SOLVED
        if hsize[0] == 0 and (not bidirectional or hsize[1] == 0):
            return EXHAUSTED
        t, z = _choose_tree_and_node(hn, hsize, m0, m1, run, bidirectional, balanced)
        nnew = _expand_from_node(
            t, z, indptr, indices, w, filled, grid_k, X, lower, grid,
            edge, cost, parent, state, assumed, newbuf, run,
        )  # fmt: skip
        _close_and_open(
            t, z, nnew, newbuf, cost, state, hc, hn, hsize, h, run, best_cost, bidirectional,
            ngoals,
        )  # fmt: skip
        it += 1
        run[ITERATIONS] += 1
    return PAUSED


@_step
def _smallest_key(hc, hsize, t):  # type: ignore[no-untyped-def]
    """Smallest heap key of tree ``t``'s open set; inf when it is empty."""
    return hc[t, 0] if hsize[t] > 0 else np.inf


@_step
def _terminated(m0, m1, best, astar, first_meeting, run, hsize, bidirectional):  # type: ignore[no-untyped-def]
    """Termination rule: ``first_meeting`` (table 3) or no later meeting point can beat ``best``.

    Both need a meeting point (``best`` finite). ``first_meeting``: stop at
    the first iteration that made one; an iteration of alternating trees is
    one expansion of each (table 3, step 11 grows both), so the stop waits
    for tree 1's turn to end (``run[NEXT_TREE]`` back at 0) unless a tree
    can no longer grow; ``best`` is then the least total cost among that
    iteration's meeting nodes (steps 7-8). With ``balanced`` an iteration is
    one expansion. Otherwise, Dijkstra order (``astar`` False): the two
    trees' smallest open costs ``m0 + m1`` reach ``best`` (single tree:
    ``m1`` is 0 and ``best`` the goal's cost). A* order with a consistent
    heuristic: each tree's smallest key bounds any path through its open set
    from below, so the larger of ``m0``, ``m1`` reaching ``best`` suffices.
    """
    if not best < np.inf:
        return False
    if first_meeting:
        return run[NEXT_TREE] == 0 or not bidirectional or hsize[0] == 0 or hsize[1] == 0
    return max(m0, m1) >= best if astar else m0 + m1 >= best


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
    t, z, indptr, indices, w, filled, grid_k, X, lower, grid,
    edge, cost, parent, state, assumed, newbuf, run,
):  # fmt: skip
    """One FMT* step from open node ``z`` of tree ``t``; returns how many nodes it connected.

    Each unvisited neighbour x of z joins the tree through its locally best
    open neighbour, the only edge checked (lazily, :func:`_lazy_edge_valid`);
    an x whose best edge is invalid stays unvisited. The connected nodes go
    to ``newbuf[:count]``; they open only after the whole neighbourhood is
    done (:func:`_close_and_open`), as in FMT*.
    """
    _fill_row(z, filled, grid_k, X, lower, grid, indices, w)
    nnew = 0
    for s in range(indptr[z], indptr[z + 1]):
        x = indices[s]
        if state[t, x] != UNVISITED:
            continue
        _fill_row(x, filled, grid_k, X, lower, grid, indices, w)
        bs, c = _best_open_neighbour(t, x, indptr, indices, w, cost, state, run)
        if bs < 0 or not _lazy_edge_valid(bs, edge, assumed, run):
            continue
        parent[t, x] = indices[bs]
        cost[t, x] = c
        newbuf[nnew] = x
        nnew += 1
    return nnew


@_step
def _fill_row(p, filled, grid_k, X, lower, grid, indices, w):  # type: ignore[no-untyped-def]
    """Compute node ``p``'s neighbour row (k nearest on the grid) on its first use."""
    if not filled[p]:
        knn_row(p, grid_k, X, lower, grid, indices, w)
        filled[p] = 1


@_step
def _best_open_neighbour(t, x, indptr, indices, w, cost, state, run):  # type: ignore[no-untyped-def]
    """Edge slot from ``x``'s open neighbour of least cost-to-come in tree ``t``, and that cost.

    Returns ``(slot, cost[t, y] + w[slot])``; slot -1 when x has no open neighbour.
    """
    best = np.inf
    bs = -1
    run[EXAMINED] += indptr[x + 1] - indptr[x]
    for s2 in range(indptr[x], indptr[x + 1]):
        y = indices[s2]
        if state[t, y] == OPEN:
            c = cost[t, y] + w[s2]
            if c < best:
                best = c
                bs = s2
    return bs, best


@_step
def _lazy_edge_valid(s, edge, assumed, run):  # type: ignore[no-untyped-def]
    """Lazy edge check of slot ``s``: False if known invalid; an unknown edge is assumed valid.

    Assumed edges are listed in ``assumed[:run[ASSUMED]]`` for the caller to
    check after the round.
    """
    if edge[s] == EDGE_INVALID:
        return False
    if edge[s] == EDGE_UNKNOWN:
        edge[s] = EDGE_ASSUMED
        assumed[run[ASSUMED]] = s
        run[ASSUMED] += 1
    return True


@_step
def _close_and_open(  # type: ignore[no-untyped-def]
    t, z, nnew, newbuf, cost, state, hc, hn, hsize, h, run, best_cost, bidirectional, ngoals
):
    """Move ``z`` from S_tree to S_cut and the new nodes ``newbuf[:nnew]`` into S_tree.

    Each new node is pushed on tree ``t``'s heap with key ``cost + h`` and
    checked for a meeting point (:func:`_record_meeting`).
    """
    _pop(hc, hn, hsize, t)
    state[t, z] = CLOSED
    for i in range(nnew):
        x = newbuf[i]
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
    """
    if bidirectional:
        if state[1 - t, x] != UNVISITED:
            total = cost[0, x] + cost[1, x]
            if total < best_cost[0]:
                best_cost[0] = total
                run[MEETING] = x
    elif 0 < x <= ngoals and cost[0, x] < best_cost[0]:
        best_cost[0] = cost[0, x]
        run[MEETING] = x
