"""load_robot: fixed and floating models."""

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
