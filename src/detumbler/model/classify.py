"""The collision kernel's compiled entries: states, one state, straight segments.

:func:`classify_batch` runs the forward kinematics
(:mod:`detumbler.model.placements`) and every pair test
(:func:`~detumbler.model.primitives.classify_pair`) for whole arrays of
configurations, :func:`classify_state` for one (the scalar entry) and
:func:`classify_segments` for the interpolated states of straight segments
(:class:`~detumbler.model.segments.Segments`), each stopping at its first
colliding state. Before the exact tests each pair meets two cheap directions
of the free proof: the centre line against the bounding spheres, then the
world axes against the objects' world-axis boxes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from detumbler.model.placements import _place, _unpack
from detumbler.model.primitives import classify_pair

#: SHA-256 of the sources this module's compiled code inlines: numba's cache
#: notices edits to a function's own file only, so an edit there must change
#: this file too (``tests/model/test_kernel.py`` checks the digests).
INLINES = {
    "primitives.py": "40a0bebc30b9622756c41e7c63f02ca71e6622909ecbec04cdb2f32127201c2a",
    "placements.py": "05250b636e49eac9e2d5a0cd9278884e6d57845f93b8a6e6743ab85bd3465ca4",
}


@njit(cache=True, inline="always")
def _state_code(q, hint, model, tol, margin):  # type: ignore[no-untyped-def]
    """Classify one configuration ``q``: ``(code, hint)``, code 0 free, 1 colliding, 2 neither.

    ``model`` is :func:`_unpack`'s tuple (:func:`_place` fills it in).
    ``hint`` is the pair that collided last, tried first (-1: none); the
    second value is the new one.
    """
    kind, pa, pb, dims, bound, R, p, ext = (
        model[2],
        model[5],
        model[6],
        model[10],
        model[11],
        model[16],
        model[17],
        model[18],
    )
    _place(q, model)
    thr = -(tol - margin)
    code = 0
    # The pair that collided last goes first: neighbouring states of a
    # motion check mostly collide on the same pair.
    for step in range(-1, pa.shape[0]):
        k = hint if step < 0 else step
        if k < 0 or (step >= 0 and step == hint):
            continue
        a = pa[k]
        b = pb[k]
        # Bounding spheres first, inline: most pairs end here.
        dx = p[b, 0] - p[a, 0]
        dy = p[b, 1] - p[a, 1]
        dz = p[b, 2] - p[a, 2]
        reach = bound[a] + bound[b] + thr
        if reach < 0.0 or dx * dx + dy * dy + dz * dz > reach * reach:
            continue
        # Then the world-axis boxes: the gaps along x, y and z.
        if abs(dx) - ext[a, 0] - ext[b, 0] > thr:
            continue
        if abs(dy) - ext[a, 1] - ext[b, 1] > thr:
            continue
        if abs(dz) - ext[a, 2] - ext[b, 2] > thr:
            continue
        c = classify_pair(kind, R, p, dims, a, b, tol, margin)
        if c == 1:
            return 1, k
        if c == 2:
            code = 2
    return code, hint


@njit(cache=True)
def classify_batch(Q, ints, mats, vecs, scal, out):  # type: ignore[no-untyped-def]
    """Classify each row of ``Q`` into ``out``: 0 free, 1 colliding, 2 undecided.

    ``out`` is an int8 array of ``len(Q)`` entries, the caller's, so that
    one-state calls allocate nothing. The model and the scratch space come
    packed in four arrays (:func:`~detumbler.model.kernel_arrays.pack`;
    they keep the placements between calls): numba's dispatch costs per
    argument, and the scalar entry pays it on every state. The last entry
    of ``ints`` keeps the last colliding pair.
    """
    model = _unpack(ints, mats, vecs, scal)
    tol = scal[0]
    margin = scal[1]
    hint_at = ints.shape[0] - 1
    hint = ints[hint_at]
    for s in range(Q.shape[0]):
        code, hint = _state_code(Q[s], hint, model, tol, margin)
        out[s] = code
    ints[hint_at] = hint


@njit(cache=True)
def classify_segments(A, B, counts, first, exact_end, lo, hi, ints, mats, vecs, scal, out):  # type: ignore[no-untyped-def]
    """Classify the states of straight segments into ``out``, stopping at a collision.

    Segment ``i`` holds the states ``A[i] + (j / n) (B[i] - A[i])`` for
    ``j = first .. n``, ``n = counts[i]`` (``exact_end``: ``B[i]`` itself at
    ``j = n``). They are classified the end first, then the start (when
    ``first`` is 0), then the interior coarse to fine (the multiples of the
    largest power of two below ``n``, then the odd multiples of each half),
    and the segment stops at its first state out of ``[lo, hi]`` or proven
    colliding. ``out[i]`` is 1 then, 0 when every state is proven free and 2
    otherwise (some state undecided, none colliding).

    Args:
        A: ``(m, nq)`` segment starts [rad].
        B: ``(m, nq)`` segment ends [rad].
        counts: ``(m,)`` steps per segment, >= 1.
        first: 0 to include the start states, 1 to leave them out.
        exact_end: the end state is ``B[i]``, not the interpolation at 1.
        lo: ``(nq,)`` lowest valid angles [rad].
        hi: ``(nq,)`` highest valid angles [rad].
        ints: ``PackedKernel``'s integers.
        mats: ``PackedKernel``'s matrices.
        vecs: ``PackedKernel``'s vectors.
        scal: ``PackedKernel``'s numbers.
        out: ``(m,)`` int8 output.

    Returns:
        The number of states classified.
    """
    model = _unpack(ints, mats, vecs, scal)
    tol = scal[0]
    margin = scal[1]
    hint_at = ints.shape[0] - 1
    hint = ints[hint_at]
    d = A.shape[1]
    q = np.empty(d)
    checked = 0
    for i in range(A.shape[0]):
        n = counts[i]
        top = 1
        while 2 * top < n:
            top *= 2
        code = 0
        phase = 0  # 0: the end, 1: the start, 2: the interior
        level = top
        j = n
        while True:
            for c in range(d):
                if exact_end and j == n:
                    q[c] = B[i, c]
                else:
                    q[c] = A[i, c] + (j / n) * (B[i, c] - A[i, c])
            inside = True
            for c in range(d):
                if not lo[c] <= q[c] <= hi[c]:
                    inside = False
            checked += 1
            if not inside:
                code = 1
                break
            found, hint = _state_code(q, hint, model, tol, margin)
            if found == 1:
                code = 1
                break
            if found == 2:
                code = 2
            # The next state: the start, then the odd multiples of each level.
            if phase == 0 and first == 0:
                phase = 1
                j = 0
                continue
            if phase < 2:
                phase = 2
                j = level
            else:
                j += 2 * level
            while level > 0 and j >= n:
                level //= 2
                j = level
            if level == 0:
                break
        out[i] = code
    ints[hint_at] = hint
    return checked


@njit(cache=True)
def classify_state(q, ints, mats, vecs, scal):  # type: ignore[no-untyped-def]
    """Classify one configuration, a tuple of ``nq`` floats: 0 free, 1 colliding, 2 undecided.

    The scalar entry: a tuple costs numba's dispatch less than filling an
    array row.
    """
    model = _unpack(ints, mats, vecs, scal)
    hint_at = ints.shape[0] - 1
    code, hint = _state_code(q, ints[hint_at], model, scal[0], scal[1])
    ints[hint_at] = hint
    return code
