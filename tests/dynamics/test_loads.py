"""Loads along a trajectory: RNEA torques, platform reaction, free-floating limit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from detumbler.dynamics.freeflyer import with_heavier_platform
from detumbler.dynamics.loads import trajectory_loads
from detumbler.model.robot import load_robot
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import time_path

PATH = np.array([[np.pi / 4, 0.0, np.pi], [0.3, 1.0, 0.6], [0.0, np.pi / 2, 0.0]])


@pytest.fixture(scope="module")
def setup() -> tuple[DeploymentProblem, object]:
    problem = DeploymentProblem.paper()
    return problem, time_path(PATH, timing="min-time")


def test_shapes_and_rest(setup: tuple[DeploymentProblem, object]) -> None:
    problem, traj = setup
    L = trajectory_loads(traj, lift=problem.to_full, times=[0.0, 100.0, traj.duration])  # type: ignore[attr-defined]
    assert L.tau.shape == (3, 6) and L.platform_wrench.shape == (3, 6)
    assert np.abs(L.base_velocity[[0, -1]]).max() < 1e-15  # at rest at both ends


def test_platform_reaction_about_joint_1_equals_tau_1(
    setup: tuple[DeploymentProblem, object],
) -> None:
    # joint 1 turns about the platform's z axis: the torque the platform must
    # supply about that axis is joint 1's torque
    problem, traj = setup
    L = trajectory_loads(traj, lift=problem.to_full)  # type: ignore[arg-type]
    np.testing.assert_allclose(np.abs(L.platform_wrench[:, 5]), np.abs(L.tau[:, 0]), atol=1e-12)


def test_heavy_platform_limit_matches_fixed_base(
    setup: tuple[DeploymentProblem, object],
) -> None:
    problem, traj = setup
    floating = load_robot("floating")
    model = with_heavier_platform(floating.model, 1e8)
    heavy = dataclasses.replace(floating, model=model, data=model.createData())
    L = trajectory_loads(traj, lift=problem.to_full, floating_robot=heavy)  # type: ignore[arg-type]
    scale = np.abs(L.tau).max()
    np.testing.assert_allclose(L.tau_floating, L.tau, atol=1e-6 * scale)
    light = trajectory_loads(traj, lift=problem.to_full)  # type: ignore[arg-type]
    # with the real 1040 kg platform the floating torques differ measurably
    assert np.abs(light.tau_floating - light.tau).max() > 1e-4 * scale
