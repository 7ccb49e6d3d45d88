"""Free-floating base: momentum conservation and the heavy-platform limit."""

import numpy as np
import pinocchio as pin
import pytest

from detumbler.dynamics import freeflyer
from detumbler.dynamics.simulation import simulate
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot

ROBOT = load_robot("floating")
MODEL, DATA = ROBOT.model, ROBOT.data
Q0 = np.deg2rad([0.0, 0.0, 0.0, 90.0, 90.0, 0.0])
TAU = np.full(6, 0.1)


def _summed_body_momenta(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Independent reference: sum of each body's spatial momentum, moved to the world origin."""
    pin.forwardKinematics(MODEL, DATA, q, v)
    total = pin.Force.Zero()
    for i in range(1, MODEL.njoints):
        total += DATA.oMi[i].act(MODEL.inertias[i] * DATA.v[i])
    return np.concatenate([total.linear, total.angular])


def test_momentum_equals_sum_of_body_momenta() -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = pin.randomConfiguration(MODEL, -np.ones(MODEL.nq), np.ones(MODEL.nq))
        v = rng.normal(size=MODEL.nv)
        ours = freeflyer.momentum(MODEL, DATA, q, v)
        assert np.abs(ours - _summed_body_momenta(q, v)).max() < 1e-10


def test_zero_momentum_velocity_cancels_the_arm_momentum() -> None:
    rng = np.random.default_rng(6)
    q = pin.randomConfiguration(MODEL, -np.ones(MODEL.nq), np.ones(MODEL.nq))
    v = freeflyer.zero_momentum_velocity(MODEL, DATA, q, rng.normal(size=6))
    assert np.abs(v[6:]).max() > 0.1
    assert np.abs(freeflyer.momentum(MODEL, DATA, q, v)).max() < 1e-12


def test_configuration_rate_matches_pinocchio_integrate() -> None:
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(10):
        q = pin.randomConfiguration(MODEL, -np.ones(MODEL.nq), np.ones(MODEL.nq))
        v = rng.normal(size=MODEL.nv)
        fd = (pin.integrate(MODEL, q, h * v) - pin.integrate(MODEL, q, -h * v)) / (2 * h)
        assert np.abs(fd - freeflyer.configuration_rate(q, v)).max() < 1e-8


def test_momentum_stays_zero_for_10_s_under_joint_torques() -> None:
    # Paper section 4.1 torques on the free-flying robot; tolerance 1e-8 on every
    # component of [p (kg m/s); L_O (kg m^2/s)] at the 201 samples.
    res = simulate(Q0, np.zeros(6), TAU, 10.0, "pinocchio", "floating")
    assert res.base_q is not None and res.base_v is not None
    drift = 0.0
    for bq, bv, q, v in zip(res.base_q, res.base_v, res.q, res.v, strict=True):
        h = freeflyer.momentum(MODEL, DATA, np.r_[bq, q], np.r_[bv, v])
        drift = max(drift, float(np.abs(h).max()))
    assert drift < 1e-8
    # ... while the platform really moves (reaction to the arm).
    assert np.abs(res.base_q[-1, :3]).max() > 1e-4


def test_heavy_platform_converges_to_the_fixed_base() -> None:
    fixed = simulate(Q0, np.zeros(6), TAU, 2.0, "pinocchio", "fixed")
    errors = []
    for factor in (1.0, 1e2, 1e4, 1e8):
        res = simulate(Q0, np.zeros(6), TAU, 2.0, "pinocchio", "floating", platform_scale=factor)
        errors.append(float(np.abs(res.q - fixed.q).max()))
    assert errors == sorted(errors, reverse=True)
    # The platform's response scales with 1/factor ...
    assert 50.0 < errors[1] / errors[2] < 200.0
    # ... down to the integrator's tolerance.
    assert errors[3] < 1e-8


def test_with_heavier_platform_scales_only_the_platform() -> None:
    heavy = freeflyer.with_heavier_platform(MODEL, 1e3)
    assert np.isclose(heavy.inertias[1].mass, 1e3 * MODEL.inertias[1].mass)
    assert np.allclose(heavy.inertias[1].inertia, 1e3 * MODEL.inertias[1].inertia)
    assert heavy.inertias[2].mass == MODEL.inertias[2].mass
    assert MODEL.inertias[1].mass == pytest.approx(1040.0)  # original untouched


def test_bad_inputs() -> None:
    with pytest.raises(InvalidInputError, match="factor must be a finite number > 0"):
        freeflyer.with_heavier_platform(MODEL, 0.0)
    with pytest.raises(InvalidInputError, match="length 13"):
        freeflyer.momentum(MODEL, DATA, np.zeros(12), np.zeros(12))
    with pytest.raises(InvalidInputError, match="v_arm must be a vector of length 6"):
        freeflyer.zero_momentum_velocity(MODEL, DATA, pin.neutral(MODEL), np.zeros(5))
