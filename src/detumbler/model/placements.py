"""Compiled forward kinematics of the collision kernel: joint and object placements.

:func:`_place` writes the placements ``oMi = oMparent * jointPlacement *
exp(axis q)`` of every joint and ``oMg = oMi * placement`` of every object,
and each object's world-axis box, into the scratch space of a
:class:`~detumbler.model.kernel_arrays.PackedKernel` (:func:`_unpack` gives
its views), reusing the placements of joints whose angles did not change.
:func:`place_state` is its entry for tests.
"""

from __future__ import annotations

import math

from numba import njit

from detumbler.model.primitives import BOX, CAPSULE, SPHERE

#: SHA-256 of the sources this module's compiled code inlines: numba's cache
#: notices edits to a function's own file only, so an edit there must change
#: this file too (``tests/model/test_kernel.py`` checks the digests).
INLINES = {"primitives.py": "40a0bebc30b9622756c41e7c63f02ca71e6622909ecbec04cdb2f32127201c2a"}


@njit(cache=True, inline="always")
def _forward_cached(q, parent, idx_q, jR, jp, axis, last, L, changed, oR, op, fresh):  # type: ignore[no-untyped-def]
    """Joint placements ``oMi = oMparent * jointPlacement * exp(axis q)``, written out.

    Reuses what the previous call left in the scratch arrays:
    ``L[j] = jR[j] exp(axis_j q_j)`` is recomputed only when joint ``j``'s
    angle differs from ``last[j]``, and a joint whose angle and ancestors
    are unchanged keeps its placement (``changed[j]`` 0); ``fresh``
    recomputes everything. A reused value is the one the same arithmetic
    would give again, so the placements do not depend on the call history.
    """
    if fresh:
        for i in range(3):
            op[0, i] = 0.0
            for k in range(3):
                oR[0, i, k] = 1.0 if i == k else 0.0
    changed[0] = 1.0 if fresh else 0.0
    for j in range(1, parent.shape[0]):
        pa = parent[j]
        angle = q[idx_q[j]]
        moved = fresh or angle != last[j]
        if not moved and changed[pa] == 0.0:
            changed[j] = 0.0
            continue
        changed[j] = 1.0
        if moved:
            last[j] = angle
            c = math.cos(angle)
            s = math.sin(angle)
            x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
            v = 1.0 - c
            # Rodrigues: E = exp(axis angle).
            e00, e01, e02 = c + x * x * v, x * y * v - z * s, x * z * v + y * s
            e10, e11, e12 = y * x * v + z * s, c + y * y * v, y * z * v - x * s
            e20, e21, e22 = z * x * v - y * s, z * y * v + x * s, c + z * z * v
            for i in range(3):
                L[j, i, 0] = jR[j, i, 0] * e00 + jR[j, i, 1] * e10 + jR[j, i, 2] * e20
                L[j, i, 1] = jR[j, i, 0] * e01 + jR[j, i, 1] * e11 + jR[j, i, 2] * e21
                L[j, i, 2] = jR[j, i, 0] * e02 + jR[j, i, 1] * e12 + jR[j, i, 2] * e22
        for i in range(3):
            a0, a1, a2 = oR[pa, i, 0], oR[pa, i, 1], oR[pa, i, 2]
            op[j, i] = (a0 * jp[j, 0] + a1 * jp[j, 1] + a2 * jp[j, 2]) + op[pa, i]
            oR[j, i, 0] = a0 * L[j, 0, 0] + a1 * L[j, 1, 0] + a2 * L[j, 2, 0]
            oR[j, i, 1] = a0 * L[j, 0, 1] + a1 * L[j, 1, 1] + a2 * L[j, 2, 1]
            oR[j, i, 2] = a0 * L[j, 0, 2] + a1 * L[j, 1, 2] + a2 * L[j, 2, 2]


@njit(cache=True, inline="always")
def _extents(K, R, D, ext, g):  # type: ignore[no-untyped-def]
    """World half-extents of primitive ``g``'s bounding box into ``ext[g]`` [m].

    Each is :func:`_support` along a world axis, so a box test is three
    directions of the free proof, not an approximation.
    """
    k = K[g]
    for x in range(3):
        if k == SPHERE:
            ext[g, x] = D[g, 0]
        elif k == BOX:
            ext[g, x] = (
                D[g, 0] * abs(R[g, x, 0]) + D[g, 1] * abs(R[g, x, 1]) + D[g, 2] * abs(R[g, x, 2])
            )
        else:
            na = R[g, x, 2]
            if k == CAPSULE:
                ext[g, x] = D[g, 1] * abs(na) + D[g, 0]
            else:
                ext[g, x] = D[g, 1] * abs(na) + D[g, 0] * math.sqrt(max(0.0, 1.0 - na * na))


@njit(cache=True, inline="always")
def _unpack(ints, mats, vecs, scal):  # type: ignore[no-untyped-def]
    """Views of the packed model and scratch space (``PackedKernel``): slices, no reshapes."""
    nj = ints[0]
    ng = ints[1]
    npairs = ints[2]
    parent = ints[3 : 3 + nj]
    idx_q = ints[3 + nj : 3 + 2 * nj]
    kind = ints[3 + 2 * nj : 3 + 2 * nj + ng]
    gjoint = ints[3 + 2 * nj + ng : 3 + 2 * nj + 2 * ng]
    ident = ints[3 + 2 * nj + 2 * ng : 3 + 2 * nj + 3 * ng]
    o = 3 + 2 * nj + 3 * ng
    pa = ints[o : o + npairs]
    pb = ints[o + npairs : o + 2 * npairs]
    jR = mats[:nj]
    gR = mats[nj : nj + ng]
    oR = mats[nj + ng : 2 * nj + ng]
    R = mats[2 * nj + ng : 2 * nj + 2 * ng]
    L = mats[2 * nj + 2 * ng : 3 * nj + 2 * ng]
    jp = vecs[:nj]
    axis = vecs[nj : 2 * nj]
    gp = vecs[2 * nj : 2 * nj + ng]
    dims = vecs[2 * nj + ng : 2 * nj + 2 * ng]
    op = vecs[2 * nj + 2 * ng : 3 * nj + 2 * ng]
    p = vecs[3 * nj + 2 * ng : 3 * nj + 3 * ng]
    ext = vecs[3 * nj + 3 * ng : 3 * nj + 4 * ng]
    bound = scal[3 : 3 + ng]
    last = scal[3 + ng : 3 + ng + nj]
    changed = scal[3 + ng + nj : 3 + ng + 2 * nj]
    return (
        parent, idx_q, kind, gjoint, ident, pa, pb, jR, jp, axis, dims, bound, gR, gp,
        oR, op, R, p, ext, L, last, changed, scal[2:3]
    )  # fmt: skip


@njit(cache=True, inline="always")
def _place(q, model):  # type: ignore[no-untyped-def]
    """Joint and object placements and world boxes of ``q`` into the scratch arrays.

    Objects on the universe are placed on the first call only (the last
    scratch entry remembers it), objects on unchanged joints not at all. An
    object whose placement rotation is the identity copies its joint's.
    """
    (
        parent, idx_q, kind, gjoint, ident, pa, pb, jR, jp, axis, dims, bound, gR, gp,
        oR, op, R, p, ext, L, last, changed, flag
    ) = model  # fmt: skip
    fresh = flag[0] == 0.0
    _forward_cached(q, parent, idx_q, jR, jp, axis, last, L, changed, oR, op, fresh)
    flag[0] = 1.0
    for g in range(gjoint.shape[0]):
        j = gjoint[g]
        if changed[j] == 0.0:
            continue
        if ident[g] == 1:
            for i in range(3):
                R[g, i, 0] = oR[j, i, 0]
                R[g, i, 1] = oR[j, i, 1]
                R[g, i, 2] = oR[j, i, 2]
        else:
            for i in range(3):
                for k in range(3):
                    R[g, i, k] = (
                        oR[j, i, 0] * gR[g, 0, k]
                        + oR[j, i, 1] * gR[g, 1, k]
                        + oR[j, i, 2] * gR[g, 2, k]
                    )
        for i in range(3):
            p[g, i] = (
                oR[j, i, 0] * gp[g, 0] + oR[j, i, 1] * gp[g, 1] + oR[j, i, 2] * gp[g, 2] + op[j, i]
            )
        _extents(kind, R, dims, ext, g)


@njit(cache=True)
def place_state(q, ints, mats, vecs, scal):  # type: ignore[no-untyped-def]
    """Run :func:`_place` on ``q``; returns copies of the objects' ``(R, p)`` (for tests)."""
    model = _unpack(ints, mats, vecs, scal)
    _place(q, model)
    return model[16].copy(), model[17].copy()
