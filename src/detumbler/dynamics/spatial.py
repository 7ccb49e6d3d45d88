"""Small spatial-algebra helpers shared by the hand-derived dynamics.

Both :mod:`~detumbler.dynamics.lagrangian` (body Jacobians and their
derivatives, eqs. 12 and 19) and :mod:`~detumbler.dynamics.lagrangian_floating`
(the platform blocks of the mass matrix) need cross products of many small
vectors at once and their matrix form ``[w]x``. Both broadcast over leading
axes and work on arrays of any batch shape.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def cross(a: Array, b: Array) -> Array:
    """Cross product ``a x b`` over the last axis, broadcasting the others.

    Cheaper than :func:`numpy.cross` on the tiny arrays of the arm's chain.

    Args:
        a: ``(..., 3)`` vectors.
        b: ``(..., 3)`` vectors, broadcastable against ``a``.

    Returns:
        ``(..., 3)`` array of the broadcast shape.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def skew(w: Array) -> Array:
    """Cross-product matrices ``[w]x``, with ``[w]x @ b == w x b``.

    Args:
        w: ``(..., 3)`` vectors.

    Returns:
        ``(..., 3, 3)`` antisymmetric matrices.
    """
    S = np.zeros((*w.shape[:-1], 3, 3))
    S[..., 0, 1], S[..., 0, 2] = -w[..., 2], w[..., 1]
    S[..., 1, 0], S[..., 1, 2] = w[..., 2], -w[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -w[..., 1], w[..., 0]
    return S
