"""The platform's attitude along a timed path against an independent free-flyer integration.

The reference integrates Pinocchio's free-flyer configuration on SE(3) with
``pinocchio.integrate`` (the exponential map), the base twist from the
centroidal momentum condition ``A_g v = 0`` (``ccrba``) at each step's middle
(second order), 6000 steps; ours is quaternion RK4 with the hand-derived
Jacobian. Tolerance: 1e-6 rad between the final attitudes (the reference's
O(h^2) error is about 1e-8 rad here), 1e-9 for timing invariance.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from detumbler.dynamics import freeflyer
from detumbler.dynamics.attitude import platform_attitude, quat_multiply, rotation_of
from detumbler.dynamics.loads import trajectory_loads
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.params import PAPER
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import time_path

PROBLEM = DeploymentProblem.paper()
PATH = np.array([PROBLEM.start, [0.5, 0.6, 2.0], [0.2, 1.4, 0.9], PROBLEM.goal])
TRAJ = time_path(PATH, T_plan=1200.0, problem=PROBLEM)


def _pinocchio_final_attitude(traj, steps: int = 6000, params=None) -> np.ndarray:
    robot = load_robot("floating", params=params)
    model, data = robot.model, robot.data
    t = np.linspace(0.0, traj.duration, steps + 1)
    mid = 0.5 * (t[:-1] + t[1:])
    q_mid, v_mid, _ = traj.sample(mid)
    Q6, V6 = PROBLEM.to_full(q_mid), PROBLEM.to_full(q_mid + v_mid) - PROBLEM.to_full(q_mid)
    q = robot.full_q(PROBLEM.to_full(traj.sample(t[:1])[0])[0])
    h = t[1] - t[0]
    for k in range(steps):
        qm = q.copy()
        qm[7:] = Q6[k]
        v = freeflyer.zero_momentum_velocity(model, data, qm, V6[k])
        q = pin.integrate(model, q, v * h)
    return q[3:7]


def test_final_attitude_equals_an_independent_pinocchio_integration() -> None:
    att = platform_attitude(TRAJ, lift=PROBLEM.to_full)
    reference = _pinocchio_final_attitude(TRAJ)
    # rotation between the two final attitudes
    conj = np.concatenate([-reference[:3], reference[3:]])
    error, _ = rotation_of(quat_multiply(conj, att.quaternion[-1]))
    assert error < 1e-6
    assert att.angle > math.radians(0.5)  # the platform does turn
    angle, axis = rotation_of(reference)
    assert att.angle == pytest.approx(angle, abs=1e-6)
    assert np.abs(att.axis - axis).max() < 1e-4


def test_other_panels_and_platform_inertia_match_their_generated_urdf() -> None:
    # the hand-derived attitude with other parameters against Pinocchio on the
    # URDF generated from the same parameters
    params = PAPER.with_platform(inertia_scale=0.8, panel_offset=2.6)
    att = platform_attitude(TRAJ, lift=PROBLEM.to_full, params=params)
    reference = _pinocchio_final_attitude(TRAJ, params=params)
    conj = np.concatenate([-reference[:3], reference[3:]])
    error, _ = rotation_of(quat_multiply(conj, att.quaternion[-1]))
    assert error < 1e-6
    paper = platform_attitude(TRAJ, lift=PROBLEM.to_full)
    assert abs(att.angle - paper.angle) > 1e-4  # the parameters matter
    same = platform_attitude(TRAJ, lift=PROBLEM.to_full, params=PAPER)
    np.testing.assert_array_equal(same.quaternion, paper.quaternion)
    with pytest.raises(InvalidInputError, match="params= or batch_jacobian="):
        platform_attitude(TRAJ, batch_jacobian=lambda Q: Q, params=params)


def test_attitude_depends_on_the_path_not_its_timing() -> None:
    slow = platform_attitude(TRAJ, lift=PROBLEM.to_full)
    fast = platform_attitude(time_path(PATH, T_plan=2400.0), lift=PROBLEM.to_full)
    assert fast.angle == pytest.approx(slow.angle, abs=1e-9)
    assert fast.peak_rate == pytest.approx(slow.peak_rate / 2, rel=1e-3)


def test_two_paths_between_the_same_ends_turn_the_platform_differently() -> None:
    straight = time_path(PATH[[0, -1]], T_plan=1200.0)
    a = platform_attitude(straight, lift=PROBLEM.to_full)
    b = platform_attitude(TRAJ, lift=PROBLEM.to_full)
    assert abs(a.angle - b.angle) > math.radians(0.1)


def test_report_fields_and_peak_torque() -> None:
    loads = trajectory_loads(TRAJ, lift=PROBLEM.to_full)
    att = platform_attitude(TRAJ, lift=PROBLEM.to_full, loads=loads)
    r = att.report()
    assert r["platform_attitude_change"]["angle_deg"] == pytest.approx(math.degrees(att.angle))
    assert np.linalg.norm(r["platform_attitude_change"]["axis"]) == pytest.approx(1.0)
    peak = np.linalg.norm(loads.platform_wrench[:, 3:], axis=1).max()
    assert r["platform_peak_torque"] == pytest.approx(peak) and peak > 0
    assert r["platform_peak_rate"] == pytest.approx(math.degrees(att.peak_rate))
    assert platform_attitude(TRAJ, lift=PROBLEM.to_full).report()["platform_peak_torque"] is None


def test_bad_steps_are_refused() -> None:
    with pytest.raises(InvalidInputError, match="steps"):
        platform_attitude(TRAJ, lift=PROBLEM.to_full, steps=0)
