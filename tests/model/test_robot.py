"""load_robot: fixed and floating models; Robot's forward kinematics vs the DH chain."""

import numpy as np
import pinocchio as pin
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.dh import DHChain
from detumbler.model.robot import TIP_FRAME, load_robot


def test_fixed_and_floating_models() -> None:
    fixed, floating = load_robot("fixed"), load_robot("floating")
    assert (fixed.model.nq, fixed.model.nv) == (6, 6)
    assert (floating.model.nq, floating.model.nv) == (13, 12)
    assert np.allclose(fixed.model.gravity.linear, 0.0)
    assert np.allclose(floating.model.gravity.linear, 0.0)
    # The free-flyer body carries platform and both panels.
    assert np.isclose(floating.model.inertias[1].mass, 1000.0 + 2 * 20.0)
    assert np.isclose(pin.computeTotalMass(floating.model), 1040.0 + 60.0)
    assert floating.arm_q_slice == slice(7, 13)
    assert floating.arm_v_slice == slice(6, 12)


def test_pinocchio_jacobian_equals_dh_jacobian() -> None:
    robot = load_robot()
    chain = DHChain.paper()
    fid = robot.model.getFrameId(TIP_FRAME)
    for q in np.random.default_rng(3).uniform(-np.pi, np.pi, (50, 6)):
        J = pin.computeFrameJacobian(
            robot.model, robot.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        assert np.allclose(J, chain.jacobian(q), atol=1e-12)


def test_unknown_base() -> None:
    with pytest.raises(InvalidInputError, match="valid: fixed, floating"):
        load_robot("wobbly")


# -- forward kinematics -------------------------------------------------------

FIXED = load_robot("fixed")
FLOATING = load_robot("floating")


def test_tip_positions_match_the_dh_chain() -> None:
    chain = DHChain.paper()
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, 6))
    expected = np.array([chain.tip(q) for q in Q])
    tips = FIXED.tip_positions(Q)
    assert tips.shape == (50, 3)
    np.testing.assert_allclose(tips, expected, rtol=0.0, atol=1e-12)
    # The free flyer at its neutral pose puts the platform frame at the origin.
    np.testing.assert_allclose(FLOATING.tip_positions(Q), expected, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(FIXED.tip_positions(Q[0]), expected[:1], rtol=0.0, atol=1e-12)


def test_locked_wrist_equals_the_explicit_six_angles() -> None:
    Q3 = np.random.default_rng(1).uniform(-np.pi, np.pi, (20, 3))
    Q6 = np.column_stack([Q3, np.zeros(20), np.full(20, np.pi / 2), np.zeros(20)])  # eq. (26)
    for robot in (FIXED, FLOATING):
        np.testing.assert_array_equal(robot.full_q(Q3[0]), robot.full_q(Q6[0]))
        np.testing.assert_array_equal(robot.tip_positions(Q3), robot.tip_positions(Q6))


def test_full_q_completes_the_floating_base_and_passes_full_configurations() -> None:
    q6 = np.linspace(-1.0, 1.0, 6)
    np.testing.assert_array_equal(FIXED.full_q(q6), q6)
    full = FLOATING.full_q(q6)
    assert full.shape == (13,)
    np.testing.assert_array_equal(full[FLOATING.arm_q_slice], q6)
    np.testing.assert_array_equal(full[:7], pin.neutral(FLOATING.model)[:7])
    np.testing.assert_array_equal(FLOATING.full_q(full), full)


@pytest.mark.parametrize("q", [np.zeros(5), np.zeros(7), np.zeros((2, 6))])
def test_full_q_rejects_other_lengths(q: np.ndarray) -> None:
    with pytest.raises(InvalidInputError, match="6 arm joint angles"):
        FIXED.full_q(q)


def test_full_q_rejects_non_finite_angles() -> None:
    with pytest.raises(InvalidInputError, match="finite"):
        FIXED.full_q([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="finite"):
        FIXED.tip_positions([[0.0, np.inf, 0.0]])


def test_geometry_placements_follow_the_dh_frames() -> None:
    """Each shape rides rigidly on the DH frame of its joint (eq. 2); base shapes stay put."""
    chain = DHChain.paper()
    objects = FIXED.visual_model.geometryObjects
    gdata = pin.GeometryData(FIXED.visual_model)
    relative = []
    for q in np.random.default_rng(2).uniform(-np.pi, np.pi, (10, 6)):
        F = chain.frames(q)
        oMg = FIXED.geometry_placements(q, FIXED.visual_model, gdata)
        assert len(oMg) == len(objects)
        rel = []
        for obj, M in zip(objects, oMg, strict=True):
            assert M.shape == (4, 4)
            j = obj.parentJoint
            body = F[chain.joint_rows[j - 1] + 1] if j > 0 else np.eye(4)
            rel.append(np.linalg.inv(body) @ M)
        relative.append(rel)
    for rel in relative[1:]:
        np.testing.assert_allclose(rel, relative[0], rtol=0.0, atol=1e-12)
    for obj, M in zip(objects, relative[0], strict=True):
        if obj.parentJoint == 0:
            np.testing.assert_allclose(M, obj.placement.homogeneous, rtol=0.0, atol=1e-12)


def test_geometry_placements_without_a_work_space() -> None:
    q = [0.3, 1.0, -0.4]
    reused = FIXED.geometry_placements(
        q, FIXED.collision_model, pin.GeometryData(FIXED.collision_model)
    )
    fresh = FIXED.geometry_placements(q, FIXED.collision_model)
    np.testing.assert_array_equal(fresh, reused)
