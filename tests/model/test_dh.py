"""Paper kinematics (eqs. 1-10): mirror equivalence, Jacobian vs finite differences."""

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.dh import (
    MIRROR,
    PAPER_ROWS,
    DHChain,
    DHRow,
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


def _tip_pose(rows: tuple, q: np.ndarray) -> np.ndarray:
    return DHChain(rows).frames(q)[-1]


@pytest.mark.parametrize("row", [0, 7, 8])
def test_eq10_sliding_columns_are_finite_differences_of_their_displacement(row: int) -> None:
    # Rows 0, 7, 8 (d0, d7, a8) slide: perturbing the row's d (or a) in the DH
    # table moves the tip along the column's v part and turns nothing.
    chain = DHChain.paper()
    J = chain.eq10_jacobians(QS)
    assert J.shape == (50, 6, 9)
    h = 1e-6
    r = PAPER_ROWS[row]
    field = r.slides
    assert field in ("d", "a")
    for q, Jq in zip(QS[:10], J[:10], strict=True):
        bumped = list(PAPER_ROWS)
        bumped[row] = DHRow(r.a + h * (field == "a"), r.alpha, r.d + h * (field == "d"), r.theta)
        T0, T1 = _tip_pose(PAPER_ROWS, q), _tip_pose(tuple(bumped), q)
        np.testing.assert_allclose((T1[:3, 3] - T0[:3, 3]) / h, Jq[:3, row], atol=1e-7)
        np.testing.assert_allclose(T1[:3, :3], T0[:3, :3], atol=1e-12)
        np.testing.assert_allclose(Jq[3:, row], 0.0, atol=0)


def test_eq10_jacobian_adds_three_unit_columns_to_the_arms() -> None:
    chain = DHChain.paper()
    J9, J6 = chain.eq10_jacobians(QS), chain.jacobians(QS)
    np.testing.assert_array_equal(J9[:, :, list(chain.joint_rows)], J6)
    extra = np.einsum("nij,nij->n", J9, J9) - np.einsum("nij,nij->n", J6, J6)
    np.testing.assert_allclose(extra, 3.0, rtol=1e-12)
    # eq. (10)'s literal revolute form of row 0 would repeat joint 1's column:
    # the two rows' z axes lie on one line (row 0 has theta = alpha = 0).
    F = chain.frames_batch(QS)
    p = F[:, -1, :3, 3]
    literal0 = np.cross(-F[:, 0, :3, 2], p - F[:, 0, :3, 3])
    np.testing.assert_allclose(literal0, J6[:, :3, 0], atol=1e-12)


def test_only_fixed_rows_slide() -> None:
    with pytest.raises(InvalidInputError, match="slides must be None, 'd' or 'a'"):
        DHRow(0.0, 0.0, 1.0, 0.0, slides="x")
    with pytest.raises(InvalidInputError, match="only a fixed row may slide"):
        DHRow(0.0, 0.0, 1.0, 0.0, joint=1, slides="d")
    # a fixed row that does not slide gives a zero column
    rows = (*PAPER_ROWS[:7], DHRow(0.0, 0.0, 0.75, 0.0), PAPER_ROWS[8])
    np.testing.assert_array_equal(DHChain(rows).eq10_jacobians(QS[:3])[:, :, 7], 0.0)
