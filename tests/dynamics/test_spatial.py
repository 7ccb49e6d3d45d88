"""Spatial-algebra helpers: cross products and cross-product matrices.

Tolerance: 1e-12 (absolute) on vectors of unit scale.
"""

import numpy as np

from detumbler.dynamics.spatial import cross, skew

TOL = 1e-12


def _vectors(shape: tuple[int, ...], seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(*shape, 3))


def test_skew_times_b_is_the_cross_product() -> None:
    a, b = _vectors((500,), 1), _vectors((500,), 2)
    np.testing.assert_allclose((skew(a) @ b[..., None])[..., 0], np.cross(a, b), atol=TOL)


def test_skew_is_antisymmetric_and_batches() -> None:
    w = _vectors((4, 5), 3)
    S = skew(w)
    assert S.shape == (4, 5, 3, 3)
    np.testing.assert_array_equal(S, -np.swapaxes(S, -1, -2))
    np.testing.assert_array_equal(np.diagonal(S, axis1=-2, axis2=-1), 0.0)
    np.testing.assert_array_equal(skew(w[1, 2]), S[1, 2])


def test_cross_matches_numpy_and_broadcasts() -> None:
    a, b = _vectors((6, 1), 4), _vectors((1, 7), 5)
    c = cross(a, b)
    assert c.shape == (6, 7, 3)
    np.testing.assert_allclose(c, np.cross(a, b), atol=TOL)
    np.testing.assert_allclose(cross(b, a), -c, atol=TOL)
    np.testing.assert_allclose(np.einsum("...i,...i->...", c, a), 0.0, atol=TOL)
