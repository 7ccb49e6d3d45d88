"""The numpy clamped spline against scipy's ``CubicSpline(bc_type="clamped")``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from detumbler.planning.spline import ClampedSpline


@pytest.mark.parametrize("n", [2, 3, 4, 12, 161])
@pytest.mark.parametrize("spacing", ["equal", "uneven"])
def test_equals_scipy_clamped_cubic_spline(n: int, spacing: str) -> None:
    rng = np.random.default_rng(n)
    x = np.linspace(0.0, 600.0, n) if spacing == "equal" else np.cumsum(rng.uniform(0.1, 2, n))
    y = rng.normal(size=(n, 3))
    ref, ours = CubicSpline(x, y, bc_type="clamped"), ClampedSpline(x, y)
    # same piecewise layout, same coefficients to round-off (relative 1e-12)
    np.testing.assert_allclose(ours.x, ref.x, rtol=0, atol=0)
    np.testing.assert_allclose(ours.c, ref.c, rtol=0, atol=1e-12 * np.abs(ref.c).max())
    t = np.linspace(x[0] - 0.5, x[-1] + 0.5, 997)  # the end pieces extend outside
    for nu in (0, 1, 2):
        scale = np.abs(ref(t, nu)).max()
        np.testing.assert_allclose(ours(t, nu), ref(t, nu), rtol=0, atol=1e-12 * scale)


def test_clamped_and_c2_at_the_knots() -> None:
    x = np.linspace(0.0, 10.0, 7)
    y = np.random.default_rng(0).normal(size=(7, 2))
    s = ClampedSpline(x, y)
    np.testing.assert_allclose(s(x), y, atol=1e-12)
    np.testing.assert_allclose(s(x[[0, -1]], 1), 0.0, atol=1e-12)
    eps = 1e-7
    inner = x[1:-1]
    for nu in (1, 2):  # first and second derivatives continuous across the knots
        np.testing.assert_allclose(s(inner - eps, nu), s(inner + eps, nu), atol=1e-5)


def test_refuses_a_third_derivative() -> None:
    with pytest.raises(ValueError, match="nu must be 0, 1 or 2"):
        ClampedSpline([0.0, 1.0], [[0.0], [1.0]])(0.5, 3)
