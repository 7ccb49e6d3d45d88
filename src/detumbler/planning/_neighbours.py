"""Compiled k-nearest-neighbour search on a uniform grid, for the FMT* wavefront.

FMT* only needs the neighbours of nodes the wavefront touches, so the
wavefront asks for them one node at a time (:func:`knn_row`). A query
gathers the points within a search radius ``R`` from the grid cells that
overlap the cube ``[x - R, x + R]``; if fewer than ``k`` lie within ``R``,
``R`` grows (to where ``k`` points are expected at the density just seen)
and the query repeats, so the answer is exact. ``R``
starts at ``R0``, a little above the expected k-nearest distance; cells
farther than ``R`` from the query are skipped. The cell side is ``R0 / 2``
(the side that measured fastest).

A row is ``k`` slots from offsets the caller chooses:
``indices[base:base+k]`` and Euclidean distances ``dist[dbase:dbase+k]``
(the wavefront hands out rows from a pool, in the order nodes are reached,
and keeps no distances; :func:`knn_all` fills row ``p`` at ``p*k``).
A grid is the tuple ``(m, h, order, start, R0, cand_d, cand_i)``: cells per
dimension, cell sizes, point indices sorted by cell, CSR offsets of each cell
into ``order``, the first search radius and two scratch buffers.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def build_grid(X, lower, upper, R0, side):  # type: ignore[no-untyped-def]
    """Bucket the rows of ``X`` into cells of side about ``side`` over ``[lower, upper]``."""
    n, d = X.shape
    m = np.empty(d, dtype=np.int64)
    h = np.empty(d)
    while True:  # at most about 4 cells per point, whatever the dimension
        ncell = 1
        for i in range(d):
            extent = upper[i] - lower[i]
            m[i] = max(1, int(extent / side))
            h[i] = extent / m[i]
            ncell *= m[i]
        if ncell <= 4 * n + 64:
            break
        side *= 1.25
    cell = np.empty(n, dtype=np.int64)
    for p in range(n):
        cell[p] = _cell_id(X[p], lower, m, h)
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for p in range(n):
        counts[cell[p] + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for p in range(n):
        order[fill[cell[p]]] = p
        fill[cell[p]] += 1
    R = np.array([R0])
    return m, h, order, start, R, np.empty(n), np.empty(n, dtype=np.int64)


@njit(cache=True)
def _coord(x, lo, m, h):  # type: ignore[no-untyped-def]
    c = int((x - lo) / h)
    return min(max(c, 0), m - 1)


@njit(cache=True)
def _cell_id(x, lower, m, h):  # type: ignore[no-untyped-def]
    cid = 0
    for i in range(x.shape[0]):
        cid = cid * m[i] + _coord(x[i], lower[i], m[i], h[i])
    return cid


@njit(cache=True)
def knn_row(p, k, X, lower, grid, indices, dist, base, dbase):  # type: ignore[no-untyped-def]
    """Write the ``k`` nearest neighbours of node ``p`` (itself excluded) from slot ``base``.

    Their distances go to ``dist`` from slot ``dbase``.

    Cells along the last dimension are contiguous in ``order``, so each
    "pencil" of cells (fixed cell index in the other dimensions) is scanned
    as one range, clipped to the ball of radius ``R`` around ``p``.
    """
    m, h, order, start, R0, cand_d, cand_i = grid
    d = X.shape[1]
    e = d - 1
    lo = np.empty(d, dtype=np.int64)
    hi = np.empty(d, dtype=np.int64)
    idx = np.empty(d, dtype=np.int64)
    R = R0[0]
    while True:
        R2 = R * R
        covers = True
        for i in range(d):
            lo[i] = _coord(X[p, i] - R, lower[i], m[i], h[i])
            hi[i] = _coord(X[p, i] + R, lower[i], m[i], h[i])
            idx[i] = lo[i]
            if lo[i] > 0 or hi[i] < m[i] - 1:
                covers = False
        cnt = 0
        while True:
            cid = 0
            md2 = 0.0  # squared distance from p to the pencil's cross-section
            for i in range(e):
                cid = cid * m[i] + idx[i]
                c_lo = lower[i] + idx[i] * h[i]
                g = max(c_lo - X[p, i], X[p, i] - c_lo - h[i])
                if g > 0.0:
                    md2 += g * g
            if md2 <= R2 or covers:
                half = np.sqrt(R2 - md2) if not covers else R
                a = _coord(X[p, e] - half, lower[e], m[e], h[e])
                b = _coord(X[p, e] + half, lower[e], m[e], h[e])
                for s in range(start[cid * m[e] + a], start[cid * m[e] + b + 1]):
                    q = order[s]
                    d2 = 0.0
                    for i in range(d):
                        t = X[q, i] - X[p, i]
                        d2 += t * t
                    # branch-free append: the test is unpredictable
                    cand_d[cnt] = d2
                    cand_i[cnt] = q
                    cnt += ((d2 <= R2) | covers) & (q != p)
            j = e - 1
            while j >= 0:
                idx[j] += 1
                if idx[j] <= hi[j]:
                    break
                idx[j] = lo[j]
                j -= 1
            if j < 0:
                break
        if cnt >= k or covers:
            break
        # grow R to where k points are expected at the density just seen
        R *= min(max(1.1 * (k / max(cnt, 1)) ** (1.0 / d), 1.1), 2.0)
    # keep the k smallest candidates: in-place selection, no allocation
    _select(cand_d, cand_i, cnt, k)
    for j in range(k):
        indices[base + j] = cand_i[j]
        dist[dbase + j] = np.sqrt(cand_d[j])


@njit(cache=True)
def _select(vd, vi, n, k):  # type: ignore[no-untyped-def]
    """Reorder ``vd[:n]`` (and ``vi`` alike) so its ``k`` smallest come first (Hoare)."""
    left = 0
    right = n - 1
    while right > left:
        a, b, c = vd[left], vd[(left + right) >> 1], vd[right]
        pivot = max(min(a, b), min(max(a, b), c))  # median of three
        i = left
        j = right
        while i <= j:
            while vd[i] < pivot:
                i += 1
            while vd[j] > pivot:
                j -= 1
            if i <= j:
                vd[i], vd[j] = vd[j], vd[i]
                vi[i], vi[j] = vi[j], vi[i]
                i += 1
                j -= 1
        if k - 1 <= j:
            right = j
        elif k - 1 >= i:
            left = i
        else:
            break


@njit(cache=True)
def knn_all(k, X, lower, grid, indices, dist):  # type: ignore[no-untyped-def]
    """Fill every row (for objectives that price all edges up front)."""
    for p in range(X.shape[0]):
        knn_row(p, k, X, lower, grid, indices, dist, p * k, p * k)


@njit(cache=True)
def distances_to(X, T):  # type: ignore[no-untyped-def]
    """Euclidean distances ``(len(T), n)`` from each row of ``T`` to each row of ``X``.

    Summed in coordinate order without temporaries (``(len(T), n, d)`` in numpy).
    """
    out = np.empty((T.shape[0], X.shape[0]))
    for t in range(T.shape[0]):
        for p in range(X.shape[0]):
            d2 = 0.0
            for i in range(X.shape[1]):
                diff = X[p, i] - T[t, i]
                d2 += diff * diff
            out[t, p] = np.sqrt(d2)
    return out
