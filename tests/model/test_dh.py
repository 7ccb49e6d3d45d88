"""Paper kinematics (eqs. 1-10): mirror equivalence, Jacobian vs finite differences."""

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.dh import (
    MIRROR,
    PAPER_ROWS,
    DHChain,
    dh_transform,
    dh_transform_standard,
)

RNG = np.random.default_rng(1)
QS = RNG.uniform(-np.pi, np.pi, (50, 6))


def test_eq1_is_the_mirror_of_standard_dh() -> None:
    for a, alpha, d, theta in RNG.uniform(-3, 3, (100, 4)):
        A = dh_transform(a, alpha, d, theta)
        assert np.allclose(
            A, MIRROR @ dh_transform_standard(a, alpha, d, theta) @ MIRROR, atol=1e-15
        )
        # ... which is standard DH with theta and alpha negated.
        assert np.allclose(A, dh_transform_standard(a, -alpha, d, -theta), atol=1e-15)


def _standard_frames(q: np.ndarray) -> list[np.ndarray]:
    T = [np.eye(4)]
    for row in PAPER_ROWS:
        theta = row.theta + (q[row.joint - 1] if row.joint else 0.0)
        T.append(T[-1] @ dh_transform_standard(row.a, row.alpha, row.d, theta))
    return T


def test_chain_is_mirror_of_standard_chain_and_keeps_distances() -> None:
    chain = DHChain.paper()
    for q in QS:
        frames = chain.frames(q)
        std = _standard_frames(q)
        for A, S in zip(frames, std, strict=True):
            assert np.allclose(A, MIRROR @ S @ MIRROR, atol=1e-12)
        p = np.array([f[:3, 3] for f in frames])
        s = np.array([f[:3, 3] for f in std])
        dist = np.linalg.norm(p[:, None] - p[None], axis=-1)
        assert np.allclose(dist, np.linalg.norm(s[:, None] - s[None], axis=-1), atol=1e-12)


def test_rotations_are_proper() -> None:
    for A in DHChain.paper().frames(QS[0]):
        R = A[:3, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(R), 1.0)


def _numeric_jacobian(chain: DHChain, q: np.ndarray, frame: int, h: float = 1e-6) -> np.ndarray:
    J = np.zeros((6, 6))
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        Tp, Tm = chain.frames(q + dq)[frame], chain.frames(q - dq)[frame]
        J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
        W = dR @ chain.frames(q)[frame][:3, :3].T  # [omega x], eq. (3)
        J[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


@pytest.mark.parametrize("frame", [2, 3, 4, 7, -1])
def test_jacobian_matches_finite_differences(frame: int) -> None:
    chain = DHChain.paper()
    for q in QS[:20]:
        assert np.allclose(chain.jacobian(q, frame), _numeric_jacobian(chain, q, frame), atol=1e-7)


def test_trace_JJT_is_convention_independent() -> None:
    chain = DHChain.paper()
    for q in QS[:20]:
        J = chain.jacobian(q)
        # Mirror the Jacobian: v -> F v, omega -> -F omega (a pseudo-vector).
        F = MIRROR[:3, :3]
        Jstd = np.vstack([F @ J[:3], -F @ J[3:]])
        assert np.isclose(np.trace(J @ J.T), np.trace(Jstd @ Jstd.T), rtol=1e-12)


def test_paper_poses() -> None:
    chain = DHChain.paper()
    goal = chain.frames([0, np.pi / 2, 0, 0, np.pi / 2, 0])
    assert np.allclose(goal[4][:3, 3], [0, 0, 2.95], atol=1e-12)  # arm straight up
    start = chain.frames([np.pi / 4, 0, np.pi, 0, np.pi / 2, 0])
    assert np.allclose(start[4][:3, 3], [0, 0, 0.95], atol=1e-12)  # L2 folded onto L1
    assert np.isclose(np.linalg.norm(start[-1][:3, 3] - start[7][:3, 3]), 0.75)


@pytest.mark.parametrize("q", [np.zeros(5), np.zeros(7), [0, 0, np.nan, 0, 0, 0], [np.inf] * 6])
def test_bad_q(q: object) -> None:
    with pytest.raises(InvalidInputError, match="q must"):
        DHChain.paper().frames(q)  # type: ignore[arg-type]
