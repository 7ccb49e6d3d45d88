"""Hand-derived zero-momentum free-floating model against Pinocchio's free-flyer.

Tolerances: 1e-9 against Pinocchio (CRBA blocks, ABA at zero momentum), 1e-6
for central finite differences of H* (step 1e-6 rad).
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from detumbler.dynamics import freeflyer
from detumbler.dynamics.lagrangian import LagrangianArm
from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm, platform_inertia
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.params import PAPER, RobotParameters

TOL = 1e-9
ARM = FloatingLagrangianArm()
ROBOT = load_robot("floating")
MODEL, DATA = ROBOT.model, ROBOT.data


def _samples(n: int = 200) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(99)
    out = []
    for _ in range(n):
        q_arm, v_arm, tau = rng.uniform(-np.pi, np.pi, (3, 6))
        quat = rng.normal(size=4)
        q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat), q_arm])
        out.append((q, v_arm, tau))
    return out


SAMPLES = _samples()


def test_platform_inertia_equals_the_urdf_root_body() -> None:
    mass, inertia = platform_inertia(PAPER)
    assert mass == pytest.approx(MODEL.inertias[1].mass, abs=1e-12)
    assert np.abs(inertia - MODEL.inertias[1].inertia).max() < 1e-12


def test_base_blocks_equal_crba_of_the_free_flyer() -> None:
    for q, _, _ in SAMPLES:
        M = pin.crba(MODEL, DATA, q)
        M = np.triu(M) + np.triu(M, 1).T
        Hb, Hbm = ARM.base_inertias(q[7:])
        assert np.abs(Hb - M[:6, :6]).max() < TOL
        assert np.abs(Hbm - M[:6, 6:]).max() < TOL


def test_forward_dynamics_equals_aba_at_zero_momentum() -> None:
    for q, v_arm, tau in SAMPLES:
        v = freeflyer.zero_momentum_velocity(MODEL, DATA, q, v_arm)
        assert np.abs(ARM.base_twist(q[7:], v_arm) - v[:6]).max() < TOL
        a = pin.aba(MODEL, DATA, q, v, np.concatenate([np.zeros(6), tau]))
        assert np.abs(ARM.forward_dynamics(q[7:], v_arm, tau) - a[6:]).max() < TOL


def test_inverse_dynamics_inverts_forward_dynamics() -> None:
    for q, v, tau in SAMPLES[:50]:
        a = ARM.forward_dynamics(q[7:], v, tau)
        assert np.abs(ARM.inverse_dynamics(q[7:], v, a) - tau).max() < TOL


def test_reduced_mass_derivatives_match_finite_differences() -> None:
    h = 1e-6
    for q, _, _ in SAMPLES[:30]:
        qa = q[7:]
        fd = np.array(
            [
                (ARM.mass_matrix(qa + h * e) - ARM.mass_matrix(qa - h * e)) / (2 * h)
                for e in np.eye(6)
            ]
        )
        assert np.abs(fd - ARM.mass_matrix_derivatives(qa)).max() < 1e-6


def test_heavy_platform_tends_to_the_fixed_base_mass_matrix() -> None:
    q = SAMPLES[0][0][7:]
    M = LagrangianArm().mass_matrix(q)
    errors = []
    for f in (1e2, 1e4, 1e8):
        heavy = RobotParameters(
            platform_mass=f * 1000.0,
            platform_inertia=(f * 400.0, f * 400.0, f * 400.0),
            panel_mass=f * 20.0,
            panel_inertia=(f * 20.0, f * 1.0, f * 20.0),
        )
        errors.append(float(np.abs(FloatingLagrangianArm(heavy).mass_matrix(q) - M).max()))
    # H* - M = -H_bm^T H_b^-1 H_bm shrinks as 1/f.
    assert 50.0 < errors[0] / errors[1] < 200.0
    assert 5e3 < errors[1] / errors[2] < 2e4


angles = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6)
rates = st.lists(st.floats(-5.0, 5.0), min_size=6, max_size=6)


@settings(max_examples=50, deadline=None)
@given(q=angles, v=rates)
def test_dH_dt_minus_2C_is_skew_symmetric(q: list[float], v: list[float]) -> None:
    vv = np.array(v)
    dH_dt = np.einsum("kab,k->ab", ARM.mass_matrix_derivatives(q), vv)
    N = dH_dt - 2.0 * ARM.coriolis_matrix(q, vv)
    assert np.abs(N + N.T).max() < TOL


def test_reduced_mass_matrix_is_lighter_than_the_fixed_one() -> None:
    # A floating platform gives way, so the arm feels less inertia: M - H* is PSD.
    q = SAMPLES[1][0][7:]
    gap = LagrangianArm().mass_matrix(q) - ARM.mass_matrix(q)
    assert np.linalg.eigvalsh(gap).min() > -1e-12


@pytest.mark.parametrize(
    ("method", "args"),
    [
        ("mass_matrix", ([0.0] * 5,)),
        ("base_inertias", ([np.nan] * 6,)),
        ("base_twist", ([0.0] * 6, [0.0] * 7)),
        ("forward_dynamics", ([0.0] * 6, [0.0] * 6, [np.inf] * 6)),
        ("inverse_dynamics", ([0.0] * 6, [0.0] * 6, [0.0] * 2)),
        ("coriolis_matrix", ([0.0] * 6, None)),
    ],
)
def test_bad_input_names_what_is_valid(method: str, args: tuple[object, ...]) -> None:
    with pytest.raises(InvalidInputError, match=r"length 6|finite|sequence of numbers"):
        getattr(ARM, method)(*args)
