"""Compiled FMT* wavefront loop shared by :class:`~detumbler.planning.bifmt.BiFMTStar` and FMTStar.

The graph is a CSR neighbour list (``indptr``, ``indices``, edge costs ``w``).
Per tree ``t`` (0: from the start, node 0; 1: to the goal, node 1) the arrays
``cost[t]``, ``parent[t]`` and ``state[t]`` hold the paper's sets: state 0 is
S_check (unvisited), 1 is S_tree (open), 2 is S_cut (closed). Open nodes sit
in a binary min-heap keyed on ``cost[t, x] + h[t, x]``: ``h`` is zero
(Dijkstra order) or a consistent estimate of the cost still to go from ``x``
to tree ``t``'s target (A* order, OMPL FMT/BFMT's ``heuristics``).

Rows not yet ``filled`` are computed on first use by the grid k-nearest
search of :mod:`detumbler.planning._neighbours`, with ``w`` the Euclidean distance
(only used with the path-length objective); other objectives fill all rows
and price them before the loop.

Edge validity is resolved lazily and speculatively: ``edge[s]`` is 0 unknown,
1 valid, -1 invalid, 2 assumed valid in this round. The loop never calls
back into Python; the caller checks every assumed edge in one batch after a
round and reruns from scratch when one of them was invalid (see
:mod:`detumbler.planning.bifmt`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from detumbler.planning._neighbours import knn_row

UNVISITED, OPEN, CLOSED = 0, 1, 2
PAUSED, SOLVED, EXHAUSTED = 0, 1, 2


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


@njit(cache=True)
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
    ictl,
    fctl,
    bidirectional,
    balanced,
    astar,
    max_iter,
):
    """Run up to ``max_iter`` expansions (table 3, steps 5-11).

    ``ictl`` = [next tree, iterations, meeting node, assumed count];
    ``fctl`` = [best meeting cost]; ``h`` ``(trees, n)`` the heap keys'
    cost-to-go part. Stops (SOLVED) when a meeting node exists and either
    (``astar`` False, ``h`` zero) the smallest open costs of the two trees sum
    to at least the best meeting cost, or (``astar`` True) the larger of the
    two trees' smallest keys reaches it: with a consistent ``h`` each tree's
    smallest key bounds any path through its open set from below. Single
    tree: the smallest key reaches the goal's cost. EXHAUSTED when no tree
    can grow.
    """
    inf = np.inf
    it = 0
    while it < max_iter:
        mu = fctl[0]
        m0 = hc[0, 0] if hsize[0] > 0 else inf
        if bidirectional:
            m1 = hc[1, 0] if hsize[1] > 0 else inf
        else:
            m1 = 0.0
        if mu < inf and (max(m0, m1) >= mu if astar else m0 + m1 >= mu):
            return SOLVED
        if hsize[0] == 0 and (not bidirectional or hsize[1] == 0):
            return EXHAUSTED
        t = 0
        if bidirectional:
            if hsize[0] == 0:
                t = 1
            elif hsize[1] == 0:
                t = 0
            elif balanced:
                t = 0 if m0 <= m1 else 1
            else:
                t = ictl[0]
                ictl[0] = 1 - t
        z = hn[t, 0]
        if not filled[z]:
            knn_row(z, grid_k, X, lower, grid, indices, w)
            filled[z] = 1
        nnew = 0
        for s in range(indptr[z], indptr[z + 1]):
            x = indices[s]
            if state[t, x] != UNVISITED:
                continue
            if not filled[x]:
                knn_row(x, grid_k, X, lower, grid, indices, w)
                filled[x] = 1
            best = inf
            bs = -1
            for s2 in range(indptr[x], indptr[x + 1]):
                y = indices[s2]
                if state[t, y] == OPEN:
                    c = cost[t, y] + w[s2]
                    if c < best:
                        best = c
                        bs = s2
            if bs < 0 or edge[bs] == -1:
                continue
            if edge[bs] == 0:
                edge[bs] = 2
                assumed[ictl[3]] = bs
                ictl[3] += 1
            parent[t, x] = indices[bs]
            cost[t, x] = best
            newbuf[nnew] = x
            nnew += 1
        _pop(hc, hn, hsize, t)
        state[t, z] = CLOSED
        for i in range(nnew):
            x = newbuf[i]
            state[t, x] = OPEN
            _push(hc, hn, hsize, t, cost[t, x] + h[t, x], x)
            if bidirectional:
                if state[1 - t, x] != UNVISITED:
                    total = cost[0, x] + cost[1, x]
                    if total < fctl[0]:
                        fctl[0] = total
                        ictl[2] = x
            elif x == 1:
                fctl[0] = cost[0, x]
                ictl[2] = x
        it += 1
        ictl[1] += 1
    return PAUSED
