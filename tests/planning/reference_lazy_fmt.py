"""A straightforward lazy FMT* / Bi-FMT* in plain Python, the reference for the compiled one.

Janson et al. 2015 (FMT*, lazy edge checks) and table 3 of the paper
(two trees): per tree, take the open node z of least key; every unvisited
neighbour x of z joins through its locally best open neighbour y, the only
edge checked (once per pair, either direction); z closes and the new nodes
open. Equal costs go to the smaller node index (parent and meeting node).
Heap keys are ``(cost + h, node)`` tuples (Python's ``heapq``), the stop
rules those of :mod:`detumbler.planning._wavefront`. No speculation,
no windows, no compiled code: one ``motion_valid`` call per edge, when the
algorithm asks for it.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

UNVISITED, OPEN, CLOSED = 0, 1, 2


@dataclass
class Reference:
    """What the reference did: trees, answer and work."""

    parent: list[list[int]]
    meeting: int
    best: float
    expansions: int = 0
    examined: int = 0
    checked: list[frozenset[int]] = field(default_factory=list)


def knn_rows(X: np.ndarray, k: int) -> tuple[list[list[int]], list[list[float]]]:
    """Brute-force k nearest neighbours of every node and their Euclidean distances."""
    n, d = X.shape
    D2 = np.zeros((n, n))
    for i in range(d):  # summed in coordinate order, as the grid search sums
        diff = X[None, :, i] - X[:, None, i]
        D2 += diff * diff
    np.fill_diagonal(D2, np.inf)
    rows = [np.argsort(D2[p], kind="stable")[:k] for p in range(n)]
    return [r.tolist() for r in rows], [np.sqrt(D2[p, r]).tolist() for p, r in enumerate(rows)]


def lazy_fmt(
    rows: list[list[int]],
    wrows: list[list[float]],
    h: np.ndarray,
    ngoals: int,
    motion_valid: Callable[[int, int], bool],
    *,
    bidirectional: bool,
    astar: bool,
    termination: str = "optimal",
    epsilon: float = 0.0,
    balanced: bool = False,
) -> Reference:
    """Run lazy FMT* (one tree) or Bi-FMT* (two) on a given neighbour graph.

    Args:
        rows: each node's neighbours.
        wrows: the edge costs to them, row by row.
        h: ``(trees, n)`` cost-to-go part of the keys (zeros: Dijkstra order).
        ngoals: goal nodes ``1 .. ngoals`` (node 0 is the start).
        motion_valid: ``(x, y) -> bool``, the edge check.
        bidirectional: two trees (Bi-FMT*) or one (FMT*).
        astar: the keys hold a cost-to-go (its stop rule).
        termination: ``"optimal"`` (within ``1 + epsilon``), ``"first-meeting"``
            or ``"starek"`` (stop after expanding a node the other tree closed).
        epsilon: the optimal stop's tolerance.
        balanced: the tree of smaller key expands instead of alternating.

    Returns:
        The trees, the meeting node (-1 when unsolved) and the work done.
    """
    n = len(rows)
    trees = 2 if bidirectional else 1
    cost = [[math.inf] * n for _ in range(trees)]
    parent = [[-1] * n for _ in range(trees)]
    state = [[UNVISITED] * n for _ in range(trees)]
    heaps: list[list[tuple[float, int]]] = [[] for _ in range(trees)]
    roots = [[0], list(range(1, ngoals + 1))][:trees]
    for t in range(trees):
        for r in roots[t]:
            cost[t][r], state[t][r] = 0.0, OPEN
            heapq.heappush(heaps[t], (float(h[t, r]), r))
    known: dict[frozenset[int], bool] = {}
    out = Reference(parent, -1, math.inf)
    next_tree = 0
    closed_in_both = False
    while True:
        m0 = heaps[0][0][0] if heaps[0] else math.inf
        m1 = (heaps[1][0][0] if heaps[1] else math.inf) if bidirectional else 0.0
        if out.best < math.inf:
            if termination == "first-meeting":
                if next_tree == 0 or not bidirectional or not heaps[0] or not heaps[1]:
                    return out
            elif termination == "starek" and bidirectional:
                if closed_in_both:
                    return out
            elif (1.0 + epsilon) * (max(m0, m1) if astar else m0 + m1) >= out.best:
                return out
        if not heaps[0] and (not bidirectional or not heaps[1]):
            out.meeting, out.best = -1, math.inf
            return out
        t = 0
        if bidirectional:
            if not heaps[0]:
                t = 1
            elif not heaps[1]:
                t = 0
            elif balanced:
                t = 0 if m0 <= m1 else 1
            else:
                t, next_tree = next_tree, 1 - next_tree
        _, z = heapq.heappop(heaps[t])
        new = []
        for x in rows[z]:
            if state[t][x] != UNVISITED:
                continue
            best_y, best_c = -1, math.inf
            out.examined += len(rows[x])
            for y, wy in zip(rows[x], wrows[x], strict=True):
                c = cost[t][y] + wy
                if state[t][y] == OPEN and (c, y) < (best_c, best_y if best_y >= 0 else n):
                    best_y, best_c = y, c
            if best_y < 0:
                continue
            pair = frozenset((x, best_y))
            if pair not in known:
                known[pair] = motion_valid(x, best_y)
                out.checked.append(pair)
            if known[pair]:
                parent[t][x], cost[t][x] = best_y, best_c
                new.append(x)
        state[t][z] = CLOSED
        for x in new:
            state[t][x] = OPEN
            heapq.heappush(heaps[t], (cost[t][x] + float(h[t, x]), x))
            total = cost[0][x] + cost[1][x] if bidirectional else cost[0][x]
            meets = state[1 - t][x] != UNVISITED if bidirectional else 0 < x <= ngoals
            if meets and (total, x) < (out.best, out.meeting if out.meeting >= 0 else n):
                out.best, out.meeting = total, x
        out.expansions += 1
        closed_in_both = bidirectional and state[1 - t][z] == CLOSED
