"""The committed URDF/SRDF are what the generator writes, and agree with the DH chain."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from detumbler.errors import ModelError
from detumbler.model.dh import DHChain, DHRow
from detumbler.model.robot import TIP_FRAME, load_robot, srdf_path, urdf_path
from detumbler.model.urdfgen import build_srdf, build_urdf

REPO_URDF = Path(__file__).resolve().parents[2] / "urdf"


def test_committed_files_equal_generator_output() -> None:
    urdf = build_urdf()
    assert (REPO_URDF / "detumbler.urdf").read_text() == urdf
    assert (REPO_URDF / "detumbler.srdf").read_text() == build_srdf(urdf)


def test_packaged_files_are_the_committed_ones() -> None:
    assert urdf_path().read_text() == (REPO_URDF / "detumbler.urdf").read_text()
    assert srdf_path().read_text() == (REPO_URDF / "detumbler.srdf").read_text()


def test_loads_in_yourdfpy_with_six_revolute_joints() -> None:
    robot = yourdfpy.URDF.load(str(urdf_path()), build_scene_graph=True, load_meshes=False)
    assert [j for j in robot.actuated_joint_names] == [f"joint_{i}" for i in range(1, 7)]
    # yourdfpy's forward kinematics agrees with the DH chain at the brush tip.
    q = np.array([0.3, 1.1, -0.4, 0.7, 1.2, -2.0])
    robot.update_cfg(q)
    T = robot.get_transform(TIP_FRAME, "platform")
    assert np.allclose(T, DHChain.paper().frames(q)[-1], atol=1e-12)


def test_pinocchio_frames_equal_dh_frames() -> None:
    robot = load_robot()
    chain = DHChain.paper()
    model, data = robot.model, robot.data
    rng = np.random.default_rng(7)
    for q in rng.uniform(-np.pi, np.pi, (200, 6)):
        pin.framesForwardKinematics(model, data, q)
        frames = chain.frames(q)
        for i in range(9):
            M = data.oMf[model.getFrameId(f"frame_{i}")]
            assert np.allclose(M.homogeneous, frames[i + 1], atol=1e-12, rtol=0)
        M = data.oMf[model.getFrameId(TIP_FRAME)]
        assert np.allclose(M.homogeneous, frames[-1], atol=1e-12, rtol=0)


def test_malformed_urdf_raises_model_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(ModelError, match="not well-formed XML: unclosed token"):
        load_robot(urdf=bad)
    missing = tmp_path / "other.urdf"
    missing.write_text("<robot name='x'><link name='a'/></robot>")
    with pytest.raises(ModelError, match="lacks arm joints"):
        load_robot(urdf=missing)
    with pytest.raises(ModelError, match="not found"):
        load_robot(urdf=tmp_path / "absent.urdf")


def test_brush_must_point_along_z() -> None:
    from detumbler.model.dh import PAPER_ROWS

    rows = PAPER_ROWS[:7] + (DHRow(0.3, 0.0, 0.75, 0.0), PAPER_ROWS[8])
    with pytest.raises(ModelError, match="brush"):
        build_urdf(rows=rows)
