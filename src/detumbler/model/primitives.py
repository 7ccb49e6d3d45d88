"""Numba tests between convex primitives: spheres, capsules, cylinders and boxes.

A primitive is a kind (:data:`SPHERE`, :data:`CAPSULE`, :data:`CYLINDER`,
:data:`BOX`), a world rotation ``R`` whose columns are its axes (capsules and
cylinders lie along the third), a centre ``c`` and ``dims``: ``(r, 0, 0)``
for a sphere, ``(r, h, 0)`` (radius, half-length) for a capsule or cylinder,
half edge lengths for a box, as coal stores them.

:func:`classify_pair` proves one of two things about a pair, or neither:

* **free**: a unit direction ``n`` whose gap ``|n . (c_B - c_A)| - s_A(n) -
  s_B(n)`` (``s`` the support half-widths, all four kinds being centrally
  symmetric) exceeds ``-(tol - margin)``. Every direction's gap is a lower
  bound on the signed distance (the negative penetration depth when the two
  overlap), so the pair penetrates by less than ``tol - margin``;
* **colliding**: a point ``x`` of the first shape eroded by ``e = (tol +
  margin + CONTACT_GAP) / 2`` within ``CONTACT_GAP`` of the second one
  eroded by ``e``. Erosion by ``e`` lowers every support half-width by at
  least ``e`` (for these four kinds, the sum of ``|n . axis|`` over the
  eroded radii and half-lengths is at least 1), so the pair penetrates by at
  least ``2 e - CONTACT_GAP = tol + margin`` along every direction. The
  candidate points are the point dividing the closest points of the cores in
  the ratio of the radii, each shape's deepest point towards the other along
  the best direction found, and the iterates of alternating projections
  between the eroded shapes.

Candidate directions are the closest points of the core segments (axes of
capsules and cylinders, centres otherwise), the centre line, every face
normal and axis, their cross products (the 15 axes of the box-box
separating-axis test among them), the alternating projections' differences
and a local search around the best. A pair proven neither way is left to
coal. Everything is written out in scalars over index arrays: numba array
views and calls cost more than the arithmetic here.

:mod:`detumbler.model.placements` places the primitives of a configuration
(the compiled forward kinematics) and :mod:`detumbler.model.classify` runs
the pair tests for whole arrays of configurations, one configuration and
straight segments. Everything is numba-compiled; numba's on-disk cache
notices edits to a function's own file only, so the modules that compile
this one's functions into theirs name its digest
(:data:`detumbler.model.classify.INLINES`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SPHERE = 0
CAPSULE = 1
CYLINDER = 2
BOX = 3

#: Alternating-projection steps per pair.
PROJECTION_STEPS = 24

#: Largest distance [m] between the eroded shapes' projections that proves a
#: collision: the erosion is ``(tol + margin + CONTACT_GAP) / 2`` to pay for it.
CONTACT_GAP = 2e-4

#: Over-relaxation of the alternating projections (0: plain).
RELAXATION = 0.5


@njit(cache=True, inline="always")
def _support(K, R, D, i, n0, n1, n2):  # type: ignore[no-untyped-def]
    """Half-width of primitive ``i`` along the unit direction ``n`` [m]."""
    k = K[i]
    if k == SPHERE:
        return D[i, 0]
    if k == BOX:
        return (
            D[i, 0] * abs(R[i, 0, 0] * n0 + R[i, 1, 0] * n1 + R[i, 2, 0] * n2)
            + D[i, 1] * abs(R[i, 0, 1] * n0 + R[i, 1, 1] * n1 + R[i, 2, 1] * n2)
            + D[i, 2] * abs(R[i, 0, 2] * n0 + R[i, 1, 2] * n1 + R[i, 2, 2] * n2)
        )
    na = R[i, 0, 2] * n0 + R[i, 1, 2] * n1 + R[i, 2, 2] * n2
    if k == CAPSULE:
        return D[i, 1] * abs(na) + D[i, 0]
    return D[i, 1] * abs(na) + D[i, 0] * math.sqrt(max(0.0, 1.0 - na * na))


@njit(cache=True, inline="always")
def _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2):  # type: ignore[no-untyped-def]
    """Gap of the pair along ``n`` (normalised here) [m]; -inf for a zero vector."""
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    if nn < 1e-12:
        return -np.inf
    n0 /= nn
    n1 /= nn
    n2 /= nn
    return (
        abs(n0 * d0 + n1 * d1 + n2 * d2)
        - _support(K, R, D, a, n0, n1, n2)
        - _support(K, R, D, b, n0, n1, n2)
    )


@njit(cache=True, inline="always")
def _project(K, R, C, D, i, erode, x0, x1, x2):  # type: ignore[no-untyped-def]
    """Closest point to ``x`` in primitive ``i`` eroded by ``erode`` [m]."""
    y0, y1, y2 = x0 - C[i, 0], x1 - C[i, 1], x2 - C[i, 2]
    lx = y0 * R[i, 0, 0] + y1 * R[i, 1, 0] + y2 * R[i, 2, 0]
    ly = y0 * R[i, 0, 1] + y1 * R[i, 1, 1] + y2 * R[i, 2, 1]
    lz = y0 * R[i, 0, 2] + y1 * R[i, 1, 2] + y2 * R[i, 2, 2]
    k = K[i]
    r = D[i, 0] - erode
    if k == BOX:
        lx = min(max(lx, -r), r)
        ey = D[i, 1] - erode
        ly = min(max(ly, -ey), ey)
        ez = D[i, 2] - erode
        lz = min(max(lz, -ez), ez)
    elif k == SPHERE:
        dd = math.sqrt(lx * lx + ly * ly + lz * lz)
        if dd > r:
            f = r / dd
            lx, ly, lz = lx * f, ly * f, lz * f
    else:
        h = D[i, 1] if k == CAPSULE else D[i, 1] - erode
        z0 = min(max(lz, -h), h)
        if k == CAPSULE:
            dz = lz - z0
            dd = math.sqrt(lx * lx + ly * ly + dz * dz)
            if dd > r:
                f = r / dd
                lx, ly, dz = lx * f, ly * f, dz * f
            lz = z0 + dz
        else:
            dd = math.sqrt(lx * lx + ly * ly)
            if dd > r:
                f = r / dd
                lx, ly = lx * f, ly * f
            lz = z0
    return (
        C[i, 0] + R[i, 0, 0] * lx + R[i, 0, 1] * ly + R[i, 0, 2] * lz,
        C[i, 1] + R[i, 1, 0] * lx + R[i, 1, 1] * ly + R[i, 1, 2] * lz,
        C[i, 2] + R[i, 2, 0] * lx + R[i, 2, 1] * ly + R[i, 2, 2] * lz,
    )


@njit(cache=True, inline="always")
def _segment_points(K, R, C, D, a, b):  # type: ignore[no-untyped-def]
    """Closest points of the core segments (a centre for boxes and spheres)."""
    ha = D[a, 1] if K[a] == CAPSULE or K[a] == CYLINDER else 0.0
    hb = D[b, 1] if K[b] == CAPSULE or K[b] == CYLINDER else 0.0
    u0, u1, u2 = R[a, 0, 2] * ha, R[a, 1, 2] * ha, R[a, 2, 2] * ha
    v0, v1, v2 = R[b, 0, 2] * hb, R[b, 1, 2] * hb, R[b, 2, 2] * hb
    # Segments C[a] + (2s - 1) u and C[b] + (2t - 1) v, s and t in [0, 1].
    w0 = C[a, 0] - u0 - C[b, 0] + v0
    w1 = C[a, 1] - u1 - C[b, 1] + v1
    w2 = C[a, 2] - u2 - C[b, 2] + v2
    aa = 4.0 * (u0 * u0 + u1 * u1 + u2 * u2)
    bb = 4.0 * (u0 * v0 + u1 * v1 + u2 * v2)
    ee = 4.0 * (v0 * v0 + v1 * v1 + v2 * v2)
    dd = 2.0 * (u0 * w0 + u1 * w1 + u2 * w2)
    ff = 2.0 * (v0 * w0 + v1 * w1 + v2 * w2)
    s = 0.0
    t = 0.0
    if aa > 1e-18 and ee > 1e-18:
        den = aa * ee - bb * bb
        s = min(max((bb * ff - dd * ee) / den, 0.0), 1.0) if den > 1e-18 else 0.0
        t = (bb * s + ff) / ee
        if t < 0.0:
            t, s = 0.0, min(max(-dd / aa, 0.0), 1.0)
        elif t > 1.0:
            t, s = 1.0, min(max((bb - dd) / aa, 0.0), 1.0)
    elif aa > 1e-18:
        s = min(max(-dd / aa, 0.0), 1.0)
    elif ee > 1e-18:
        t = min(max(ff / ee, 0.0), 1.0)
    fs = 2.0 * s - 1.0
    ft = 2.0 * t - 1.0
    return (
        C[a, 0] + fs * u0,
        C[a, 1] + fs * u1,
        C[a, 2] + fs * u2,
        C[b, 0] + ft * v0,
        C[b, 1] + ft * v1,
        C[b, 2] + ft * v2,
    )


@njit(cache=True, inline="always")
def _support_point(K, R, C, D, i, erode, n0, n1, n2):  # type: ignore[no-untyped-def]
    """Farthest point along ``n`` of primitive ``i`` eroded by ``erode`` [m]."""
    k = K[i]
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    y0, y1, y2 = C[i, 0], C[i, 1], C[i, 2]
    r = D[i, 0] - erode
    if k == BOX:
        for j in range(3):
            e = D[i, j] - erode
            sgn = 1.0 if R[i, 0, j] * n0 + R[i, 1, j] * n1 + R[i, 2, j] * n2 >= 0.0 else -1.0
            y0 += sgn * e * R[i, 0, j]
            y1 += sgn * e * R[i, 1, j]
            y2 += sgn * e * R[i, 2, j]
        return y0, y1, y2
    if k == SPHERE:
        return y0 + r * n0, y1 + r * n1, y2 + r * n2
    a0, a1, a2 = R[i, 0, 2], R[i, 1, 2], R[i, 2, 2]
    na = a0 * n0 + a1 * n1 + a2 * n2
    h = D[i, 1] if k == CAPSULE else D[i, 1] - erode
    sgn = 1.0 if na >= 0.0 else -1.0
    y0, y1, y2 = y0 + sgn * h * a0, y1 + sgn * h * a1, y2 + sgn * h * a2
    if k == CAPSULE:
        return y0 + r * n0, y1 + r * n1, y2 + r * n2
    t0, t1, t2 = n0 - na * a0, n1 - na * a1, n2 - na * a2
    tt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if tt < 1e-12:
        return y0, y1, y2
    return y0 + r * t0 / tt, y1 + r * t1 / tt, y2 + r * t2 / tt


@njit(cache=True, inline="always")
def _inner_radius(K, D, i):  # type: ignore[no-untyped-def]
    """Radius of a ball about the core held by primitive ``i`` [m]."""
    if K[i] == BOX:
        return min(D[i, 0], min(D[i, 1], D[i, 2]))
    return D[i, 0]


@njit(cache=True)
def classify_pair(K, R, C, D, a, b, tol, margin):  # type: ignore[no-untyped-def]
    """Classify the pair ``(a, b)``: 0 proven free, 1 proven colliding, 2 neither.

    Args:
        K: ``(ng,)`` kinds of the primitives.
        R: ``(ng, 3, 3)`` their world rotations.
        C: ``(ng, 3)`` their centres [m].
        D: ``(ng, 3)`` their dims [m].
        a: index of the first primitive.
        b: index of the second.
        tol: contact tolerance [m]: penetration up to it is contact, not collision.
        margin: proof margin [m] on either side of ``tol``, for coal's own
            numerical error.

    Returns:
        0, 1 or 2 (see the module docstring).
    """
    d0, d1, d2 = C[b, 0] - C[a, 0], C[b, 1] - C[a, 1], C[b, 2] - C[a, 2]
    thr = -(tol - margin)
    # Closest points of the cores: a first guess at a common point (dividing
    # the core distance in the ratio of the radii), and a direction.
    p0, p1, p2, q0, q1, q2 = _segment_points(K, R, C, D, a, b)
    n0, n1, n2 = q0 - p0, q1 - p1, q2 - p2
    # The cores' common normal first: for capsules and cylinders apart, the
    # gap along it is at least their distance less the radii.
    best = _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2)
    m0, m1, m2 = n0, n1, n2
    if best > thr:
        return 0
    w = _inner_radius(K, D, a) / (_inner_radius(K, D, a) + _inner_radius(K, D, b))
    x0, x1, x2 = p0 + w * n0, p1 + w * n1, p2 + w * n2
    erode = 0.5 * (tol + margin + CONTACT_GAP)
    gap2 = CONTACT_GAP * CONTACT_GAP
    p0, p1, p2 = _project(K, R, C, D, a, erode, x0, x1, x2)
    q0, q1, q2 = _project(K, R, C, D, b, erode, p0, p1, p2)
    if (q0 - p0) ** 2 + (q1 - p1) ** 2 + (q2 - p2) ** 2 < gap2:
        return 1
    # Centre line, face normals and axes, their cross products (for two
    # boxes, the 15 axes of the separating-axis test).
    g = _gap(K, R, D, a, b, d0, d1, d2, d0, d1, d2)
    if g > thr:
        return 0
    if g > best:
        best, m0, m1, m2 = g, d0, d1, d2
    na = 3 if K[a] == BOX else (1 if K[a] != SPHERE else 0)
    nb = 3 if K[b] == BOX else (1 if K[b] != SPHERE else 0)
    fa = 0 if K[a] == BOX else 2
    fb = 0 if K[b] == BOX else 2
    for i in range(na + nb):
        if i < na:
            n0, n1, n2 = R[a, 0, fa + i], R[a, 1, fa + i], R[a, 2, fa + i]
        else:
            n0, n1, n2 = R[b, 0, fb + i - na], R[b, 1, fb + i - na], R[b, 2, fb + i - na]
        g = _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2)
        if g > thr:
            return 0
        if g > best:
            best, m0, m1, m2 = g, n0, n1, n2
    for i in range(na):
        a0, a1, a2 = R[a, 0, fa + i], R[a, 1, fa + i], R[a, 2, fa + i]
        for j in range(nb):
            b0, b1, b2 = R[b, 0, fb + j], R[b, 1, fb + j], R[b, 2, fb + j]
            n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            g = _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2)
            if g > thr:
                return 0
            if g > best:
                best, m0, m1, m2 = g, n0, n1, n2
    # The deepest point of each eroded shape towards the other along the
    # best direction: inside the other one in shallow face contacts.
    if m0 * d0 + m1 * d1 + m2 * d2 < 0.0:
        m0, m1, m2 = -m0, -m1, -m2
    y0, y1, y2 = _support_point(K, R, C, D, b, erode, -m0, -m1, -m2)
    z0, z1, z2 = _project(K, R, C, D, a, erode, y0, y1, y2)
    if (z0 - y0) ** 2 + (z1 - y1) ** 2 + (z2 - y2) ** 2 < gap2:
        return 1
    y0, y1, y2 = _support_point(K, R, C, D, a, erode, m0, m1, m2)
    z0, z1, z2 = _project(K, R, C, D, b, erode, y0, y1, y2)
    if (z0 - y0) ** 2 + (z1 - y1) ** 2 + (z2 - y2) ** 2 < gap2:
        return 1
    # Alternating projections between the eroded shapes, over-relaxed so
    # that overlapping shapes reach a common point in finitely many steps.
    x0, x1, x2 = q0, q1, q2
    for _ in range(PROJECTION_STEPS):
        p0, p1, p2 = _project(K, R, C, D, a, erode, x0, x1, x2)
        q0, q1, q2 = _project(K, R, C, D, b, erode, p0, p1, p2)
        n0, n1, n2 = q0 - p0, q1 - p1, q2 - p2
        if n0 * n0 + n1 * n1 + n2 * n2 < gap2:
            return 1
        x0, x1, x2 = q0 + RELAXATION * n0, q1 + RELAXATION * n1, q2 + RELAXATION * n2
        g = _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2)
        if g > thr:
            return 0
        if g > best:
            best, m0, m1, m2 = g, n0, n1, n2
    if best == -np.inf:
        return 2
    return _local_search(K, R, D, a, b, d0, d1, d2, thr, best, m0, m1, m2)


@njit(cache=True)
def _local_search(K, R, D, a, b, d0, d1, d2, thr, best, m0, m1, m2):  # type: ignore[no-untyped-def]
    """Pattern search on the unit sphere from ``m``: 0 if a gap exceeds ``thr``, else 2."""
    mm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    m0, m1, m2 = m0 / mm, m1 / mm, m2 / mm
    # Two directions tangent to the sphere at the start.
    if abs(m0) < 0.9:
        t0, t1, t2 = 0.0, m2, -m1
    else:
        t0, t1, t2 = -m2, 0.0, m0
    s = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    t0, t1, t2 = t0 / s, t1 / s, t2 / s
    u0, u1, u2 = m1 * t2 - m2 * t1, m2 * t0 - m0 * t2, m0 * t1 - m1 * t0
    step = 0.1
    for _ in range(40):
        improved = False
        for k in range(4):
            sa = step if k == 0 else (-step if k == 1 else 0.0)
            sb = step if k == 2 else (-step if k == 3 else 0.0)
            n0, n1, n2 = m0 + sa * t0 + sb * u0, m1 + sa * t1 + sb * u1, m2 + sa * t2 + sb * u2
            g = _gap(K, R, D, a, b, d0, d1, d2, n0, n1, n2)
            if g > thr:
                return 0
            if g > best:
                nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                best, m0, m1, m2 = g, n0 / nn, n1 / nn, n2 / nn
                improved = True
        if not improved:
            step *= 0.3
            if step < 1e-5:
                break
    return 2
