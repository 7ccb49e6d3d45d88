"""The numpy cubics against scipy's: ``CubicSpline(bc_type="clamped")``, ``CubicHermiteSpline``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from detumbler.planning.spline import ClampedSpline, LocalCubic, PiecewiseCubic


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


@pytest.mark.parametrize("n", [2, 3, 12])
@pytest.mark.parametrize("spacing", ["equal", "uneven"])
def test_local_cubic_is_the_hermite_spline_with_catmull_rom_slopes(n: int, spacing: str) -> None:
    rng = np.random.default_rng(n)
    x = np.linspace(0.0, 600.0, n) if spacing == "equal" else np.cumsum(rng.uniform(0.1, 2, n))
    y = rng.normal(size=(n, 3))
    h, delta = np.diff(x)[:, None], np.diff(y, axis=0) / np.diff(x)[:, None]
    m = np.zeros_like(y)  # at rest at both ends; inside, chord slopes weighted by the far step
    m[1:-1] = (h[1:] * delta[:-1] + h[:-1] * delta[1:]) / (h[:-1] + h[1:])
    if spacing == "equal" and n > 2:
        np.testing.assert_allclose(m[1:-1], (y[2:] - y[:-2]) / (x[2:] - x[:-2])[:, None])
    ref, ours = CubicHermiteSpline(x, y, m), LocalCubic(x, y)
    np.testing.assert_allclose(ours.c, ref.c, rtol=0, atol=1e-12 * np.abs(ref.c).max())
    np.testing.assert_allclose(ours(x), y, atol=1e-12)
    np.testing.assert_allclose(ours(x, 1), m, atol=1e-12 * np.abs(delta).max())


def test_the_base_class_has_no_slope_rule() -> None:
    with pytest.raises(NotImplementedError, match="ClampedSpline and LocalCubic"):
        PiecewiseCubic([0.0, 1.0], [[0.0], [1.0]])
