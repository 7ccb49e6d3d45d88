"""Compiled exact k-nearest search under a :class:`~detumbler.planning.metric.SpaceMetric`.

A metric is passed as three arrays: part kind codes (0 real, 1 SO2, 2 SO3),
the first column of each part (and one past the last), and the weights.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: OMPL's MAX_QUATERNION_NORM_ERROR: |<q1, q2>| above 1 - this counts as distance 0.
QUAT_EPS = 1e-9


@njit(cache=True)
def _pair(X, p, q, kinds, starts, weights, bound):  # type: ignore[no-untyped-def]
    """Metric distance of rows ``p`` and ``q`` (the formulas of :meth:`SpaceMetric.distances`).

    Stops once the partial sum reaches ``bound`` (every part adds >= 0) and
    returns that partial sum, a value >= ``bound``.
    """
    total = 0.0
    for j in range(kinds.shape[0]):
        a, b = starts[j], starts[j + 1]
        if kinds[j] == 0:  # real
            s = 0.0
            for c in range(a, b):
                t = X[p, c] - X[q, c]
                s += t * t
            d = np.sqrt(s)
        elif kinds[j] == 1:  # so2
            d = abs(X[p, a] - X[q, a])
            if d > np.pi:
                d = 2.0 * np.pi - d
        else:  # so3
            dot = 0.0
            for c in range(a, b):
                dot += X[p, c] * X[q, c]
            dot = abs(dot)
            d = 0.0 if dot > 1.0 - QUAT_EPS else np.arccos(min(dot, 1.0))
        total += weights[j] * d
        if total >= bound:
            return total
    return total


@njit(cache=True)
def candidate_distances(X, kinds, starts, weights, cand, out):  # type: ignore[no-untyped-def]
    """``out[p, j]``: distance from row ``p`` to row ``cand[p, j]``; inf for ``p`` itself."""
    for p in range(cand.shape[0]):
        for j in range(cand.shape[1]):
            q = cand[p, j]
            out[p, j] = np.inf if q == p else _pair(X, p, q, kinds, starts, weights, np.inf)


@njit(cache=True)
def _sift_down(hd, hi, i, k):  # type: ignore[no-untyped-def]
    """Restore the max-heap ``hd[:k]`` (with ``hi`` alike) below slot ``i``."""
    while True:
        c = 2 * i + 1
        if c >= k:
            return
        if c + 1 < k and hd[c + 1] > hd[c]:
            c += 1
        if hd[c] <= hd[i]:
            return
        hd[i], hd[c] = hd[c], hd[i]
        hi[i], hi[c] = hi[c], hi[i]
        i = c


@njit(cache=True)
def knn_rows(X, kinds, starts, weights, k, first, last, indices, dist):  # type: ignore[no-untyped-def]
    """Rows ``first .. last-1``: the ``k`` nearest by a bounded max-heap (not sorted).

    A candidate's distance is summed part by part only until it reaches the
    heap's largest distance, so far rows cost one or two parts.
    """
    n = X.shape[0]
    hd = np.empty(k)
    hi = np.empty(k, dtype=np.int64)
    for p in range(first, last):
        m = 0
        q = 0
        while m < k:  # the first k other rows fill the heap
            if q != p:
                hd[m] = _pair(X, p, q, kinds, starts, weights, np.inf)
                hi[m] = q
                m += 1
            q += 1
        for i in range(k // 2 - 1, -1, -1):
            _sift_down(hd, hi, i, k)
        for r in range(q, n):
            if r == p:
                continue
            d = _pair(X, p, r, kinds, starts, weights, hd[0])
            if d < hd[0]:
                hd[0] = d
                hi[0] = r
                _sift_down(hd, hi, 0, k)
        for j in range(k):
            indices[p * k + j] = hi[j]
            dist[p * k + j] = hd[j]
