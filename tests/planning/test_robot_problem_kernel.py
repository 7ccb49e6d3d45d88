"""RobotProblem on the compiled collision kernel: the same answers and plans as coal."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from detumbler import Box
from detumbler.errors import InvalidInputError
from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.robot_problem import RobotProblem

# Three revolute joints (z, y, y) carrying a cylinder, a box and a tilted
# cylinder, on a box base: every checked object a primitive, no link touching
# the next, so the kernel can check it.
ARM = """<?xml version="1.0"?>
<robot name="primitive_arm">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="turret">
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="upper">
    <collision><origin xyz="0.4 0 0"/><geometry><box size="0.6 0.06 0.06"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.3 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
  </link>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="turret"/><child link="upper"/>
    <origin xyz="0 0 0.25"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.8 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/></joint>
</robot>
"""

PILLAR = Box((0.1, 0.1, 1.0), (0.5, 0.5, 0.5))


@pytest.fixture(scope="module")
def arm(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("arm") / "primitive_arm.urdf"
    path.write_text(ARM)
    return path


def _problem(arm: Path, backend: str, **kwargs: object) -> RobotProblem:
    return RobotProblem.from_urdf(
        arm,
        obstacles=[PILLAR],
        start=[-0.3, 0.0, 0.0],
        goal=[1.9, 0.0, 0.0],
        collision_backend=backend,
        **kwargs,  # type: ignore[arg-type]
    )


def test_a_primitive_arm_gets_the_kernel_and_agrees_with_coal(arm: Path) -> None:
    kernel, coal = _problem(arm, "auto"), _problem(arm, "coal")
    assert kernel.collision_backend == "kernel" and coal.collision_backend == "coal"
    rng = np.random.default_rng(3)
    Q = rng.uniform(kernel.lower - 0.2, kernel.upper + 0.2, (3000, 3))
    want = coal.states_free(Q)
    assert 0.05 < want.mean() < 0.95
    np.testing.assert_array_equal(kernel.states_free(Q), want)
    np.testing.assert_array_equal([kernel.state_free(list(q)) for q in Q[:300]], want[:300])
    A = rng.uniform(kernel.lower, kernel.upper, (300, 3))
    B = A + rng.normal(0.0, 0.6, A.shape)
    segments = coal.segments_free(A, B)
    assert 0.05 < segments.mean() < 0.95
    np.testing.assert_array_equal(kernel.segments_free(A, B), segments)
    counts = rng.integers(1, 20, A.shape[0])
    for start in (True, False):
        for exact in (True, False):
            np.testing.assert_array_equal(
                kernel.segments_free_at(A, B, counts, start, exact),
                coal.segments_free_at(A, B, counts, start, exact),
            )
    assert not kernel.segment_free(kernel.start, kernel.goal)  # the pillar is in the way


def test_kernel_and_coal_give_the_same_plan(arm: Path) -> None:
    kernel, coal = _problem(arm, "auto"), _problem(arm, "coal")
    got = BiFMTStar(samples=300, seed=5).plan(kernel)
    want = BiFMTStar(samples=300, seed=5).plan(coal)
    assert got.status == want.status
    np.testing.assert_array_equal(got.path, want.path)
    assert got.cost == want.cost or (math.isinf(got.cost) and math.isinf(want.cost))


def test_padding_and_meshes_keep_coal(arm: Path) -> None:
    assert _problem(arm, "auto", padding=0.01).collision_backend == "coal"
    with pytest.raises(InvalidInputError, match="padding"):
        _problem(arm, "kernel", padding=0.01)
    ur5 = RobotProblem.from_robot_data("ur5_limited")
    assert ur5.collision_backend == "coal"  # mesh geometry
    with pytest.raises(InvalidInputError, match="not a primitive"):
        RobotProblem.from_robot_data("ur5_limited", collision_backend="kernel")
