"""The cubic interpolants of the timing step (table 3 step 12, eq. (24)), in numpy.

Two piecewise cubics through the knots, both at rest at the ends, both in
scipy's ``PPoly`` layout (``x``, ``c``):

- :class:`ClampedSpline`, detumbler's default: the global C2 spline of eq. (24)
  (velocity and acceleration continuous at every knot). Equal to
  ``scipy.interpolate.CubicSpline(t, y, bc_type="clamped")`` to round-off (a
  test compares them), but without importing ``scipy.interpolate``, whose
  import costs more than a whole warm ``detumbler plan``
  (``benchmarks/bench_first_plan.py`` measures it).
- :class:`LocalCubic`, table 3 step 12 as written ("local cubic polynomial
  interpolation"): each piece is the cubic Hermite polynomial of its two knots,
  with knot velocities from the neighbouring knots only (Catmull-Rom), so it is
  C1 and its accelerations jump at the knots.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


class PiecewiseCubic:
    """Cubic Hermite pieces through ``(x[i], y[i])``, with a subclass's knot slopes.

    Args:
        x: increasing knot times ``(n,)``, ``n >= 2``.
        y: knot values ``(n, d)``.

    Attributes:
        x: the knots ``(n,)``.
        c: coefficients ``(4, n - 1, d)``: piece ``i`` is
            ``c[0, i] s^3 + c[1, i] s^2 + c[2, i] s + c[3, i]`` with
            ``s = t - x[i]`` (scipy's ``PPoly`` layout).
    """

    def __init__(self, x: ArrayLike, y: ArrayLike) -> None:
        self.x = np.asarray(x, dtype=float)
        Y = np.asarray(y, dtype=float)
        h = np.diff(self.x)[:, None]
        delta = np.diff(Y, axis=0) / h
        m = self.knot_slopes(h[:, 0], delta)
        self.c = np.stack(
            [
                (m[:-1] + m[1:] - 2.0 * delta) / h**2,
                (3.0 * delta - 2.0 * m[:-1] - m[1:]) / h,
                m[:-1],
                Y[:-1],
            ]
        )

    @staticmethod
    def knot_slopes(h: NDArray[np.float64], delta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Knot slopes ``(n, d)`` from the steps ``h`` ``(n - 1,)`` and chord slopes ``delta``."""
        raise NotImplementedError("ClampedSpline and LocalCubic choose the knot slopes")

    def __call__(self, t: ArrayLike, nu: int = 0) -> NDArray[np.float64]:
        """The spline's ``nu``-th derivative (0, 1 or 2) at times ``t`` ``(m,)``: ``(m, d)``.

        Times outside the knots extend the first or last piece.
        """
        tt = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.x, tt, side="right") - 1, 0, self.x.shape[0] - 2)
        s = (tt - self.x[i])[..., None]
        c0, c1, c2, c3 = self.c[:, i]
        if nu == 0:
            out: NDArray[np.float64] = ((c0 * s + c1) * s + c2) * s + c3
        elif nu == 1:
            out = (3.0 * c0 * s + 2.0 * c1) * s + c2
        elif nu == 2:
            out = 6.0 * c0 * s + 2.0 * c1
        else:
            raise ValueError(f"nu must be 0, 1 or 2, got {nu!r}")
        return out


class ClampedSpline(PiecewiseCubic):
    """C2 cubic spline through ``(x[i], y[i])`` with zero slope at both ends, eq. (24).

    Args:
        x: increasing knot times ``(n,)``, ``n >= 2``.
        y: knot values ``(n, d)``.
    """

    @staticmethod
    def knot_slopes(h: NDArray[np.float64], delta: NDArray[np.float64]) -> NDArray[np.float64]:
        """The C2 spline's knot slopes ``(n, d)``, zero at both ends (:func:`_slopes`)."""
        return _slopes(h, delta)


class LocalCubic(PiecewiseCubic):
    """Local cubic interpolation through ``(x[i], y[i])``, at rest at both ends (table 3, step 12).

    Piece ``i`` is the cubic Hermite polynomial with the knots' values and
    slopes; an interior knot's slope is the Catmull-Rom (finite-difference)
    one, ``m_i = (h_i delta_{i-1} + h_{i-1} delta_i) / (h_{i-1} + h_i)``, which
    for equal steps (eq. 21) is the central difference
    ``(y_{i+1} - y_{i-1}) / (x_{i+1} - x_{i-1})``; the end slopes are zero,
    the rest conditions of eq. (24)'s clamped spline. Each piece depends on
    four knots only. The result is C1 (position and velocity continuous);
    the acceleration jumps at the knots, where eq. (24) asks it to be continuous.

    Args:
        x: increasing knot times ``(n,)``, ``n >= 2``.
        y: knot values ``(n, d)``.
    """

    @staticmethod
    def knot_slopes(h: NDArray[np.float64], delta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Catmull-Rom slopes ``(n, d)`` at the interior knots, zero at both ends."""
        m = np.zeros((delta.shape[0] + 1, delta.shape[1]))
        w0, w1 = h[:-1, None], h[1:, None]
        m[1:-1] = (w1 * delta[:-1] + w0 * delta[1:]) / (w0 + w1)
        return m


def _slopes(h: NDArray[np.float64], delta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Knot slopes ``(n, d)`` of the C2 spline with zero end slopes (tridiagonal, Thomas).

    Row ``i`` (interior knots): ``h[i] m[i-1] + 2 (h[i-1] + h[i]) m[i] + h[i-1] m[i+1]
    = 3 (h[i] delta[i-1] + h[i-1] delta[i])``; the matrix is diagonally dominant,
    so elimination needs no pivoting.
    """
    pieces, d = delta.shape
    m = np.zeros((pieces + 1, d))
    inner = pieces - 1
    if inner == 0:
        return m
    lower, upper = h[1:], h[:-1]  # coefficients of m[i-1] and m[i+1], rows i = 1 .. n-2
    diag = 2.0 * (h[:-1] + h[1:])
    rhs = 3.0 * (h[1:, None] * delta[:-1] + h[:-1, None] * delta[1:])
    cp = np.empty(inner)
    dp = np.empty((inner, d))
    cp[0], dp[0] = upper[0] / diag[0], rhs[0] / diag[0]
    for r in range(1, inner):
        den = diag[r] - lower[r] * cp[r - 1]
        cp[r] = upper[r] / den
        dp[r] = (rhs[r] - lower[r] * dp[r - 1]) / den
    m[inner] = dp[inner - 1]
    for r in range(inner - 2, -1, -1):
        m[r + 1] = dp[r] - cp[r] * m[r + 2]
    return m
