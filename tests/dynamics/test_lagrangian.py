"""Hand-derived dynamics (eqs. 11-19) against Pinocchio on the URDF.

Tolerances: 1e-9 (absolute, N m / kg m^2 / rad s^-2) for every comparison with
Pinocchio; 1e-6 for central finite differences of M (step 1e-6 rad).
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from detumbler.dynamics.lagrangian import ArmKinematics, LagrangianArm, christoffel_coriolis
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.params import RobotParameters

TOL = 1e-9
N_SAMPLES = 200
ARM = LagrangianArm()
ROBOT = load_robot("fixed")
MODEL, DATA = ROBOT.model, ROBOT.data


def _samples() -> np.ndarray:
    rng = np.random.default_rng(20240611)
    q = rng.uniform(-np.pi, np.pi, (N_SAMPLES, 6))
    v = rng.uniform(-2.0, 2.0, (N_SAMPLES, 6))
    a = rng.uniform(-2.0, 2.0, (N_SAMPLES, 6))
    tau = rng.uniform(-1.0, 1.0, (N_SAMPLES, 6))
    return np.stack([q, v, a, tau], axis=1)


SAMPLES = _samples()


def _crba(q: np.ndarray) -> np.ndarray:
    M = pin.crba(MODEL, DATA, q)
    return np.triu(M) + np.triu(M, 1).T  # Pinocchio fills the upper triangle only


def test_mass_matrix_equals_crba() -> None:
    err = max(np.abs(ARM.mass_matrix(q) - _crba(q)).max() for q, _, _, _ in SAMPLES)
    assert err < TOL


def test_inverse_dynamics_equals_rnea() -> None:
    err = max(
        np.abs(ARM.inverse_dynamics(q, v, a) - pin.rnea(MODEL, DATA, q, v, a)).max()
        for q, v, a, _ in SAMPLES
    )
    assert err < TOL


def test_coriolis_torque_equals_nonlinear_effects() -> None:
    err = max(
        np.abs(ARM.coriolis_matrix(q, v) @ v - pin.nonLinearEffects(MODEL, DATA, q, v)).max()
        for q, v, _, _ in SAMPLES
    )
    assert err < TOL


def test_forward_dynamics_equals_aba() -> None:
    err = max(
        np.abs(ARM.forward_dynamics(q, v, tau) - pin.aba(MODEL, DATA, q, v, tau)).max()
        for q, v, _, tau in SAMPLES
    )
    assert err < TOL


def test_mass_matrix_derivatives_equal_rnea_derivatives() -> None:
    # At v = 0, d tau / d q = d(M(q) a)/d q, whose column k is dM/dq_k @ a.
    for q, _, a, _ in SAMPLES:
        dtau_dq, _, _ = pin.computeRNEADerivatives(MODEL, DATA, q, np.zeros(6), a)
        ours = np.einsum("kab,b->ak", ARM.mass_matrix_derivatives(q), a)
        assert np.abs(ours - dtau_dq).max() < TOL


def test_christoffel_matrix_is_half_the_velocity_derivative_of_rnea() -> None:
    # C(q, v) v is quadratic in v with symmetric Christoffel symbols, so
    # d(C v)/dv = 2 C exactly in the Christoffel form of eq. (19).
    for q, v, _, _ in SAMPLES:
        _, dtau_dv, _ = pin.computeRNEADerivatives(MODEL, DATA, q, v, np.zeros(6))
        assert np.abs(2.0 * ARM.coriolis_matrix(q, v) - dtau_dv).max() < TOL


def test_pinocchio_coriolis_matrix_gives_the_same_torque_and_is_skew_consistent() -> None:
    for q, v, _, _ in SAMPLES[:50]:
        C_pin = pin.computeCoriolisMatrix(MODEL, DATA, q, v)
        C = ARM.coriolis_matrix(q, v)
        assert np.abs(C_pin @ v - C @ v).max() < TOL
        dM_dt = np.einsum("kab,k->ab", ARM.mass_matrix_derivatives(q), v)
        N_pin = dM_dt - 2.0 * C_pin
        assert np.abs(N_pin + N_pin.T).max() < TOL


def test_mass_matrix_derivatives_match_finite_differences() -> None:
    h = 1e-6
    for q, _, _, _ in SAMPLES[:50]:
        fd = np.array(
            [(ARM.mass_matrix(q + h * e) - ARM.mass_matrix(q - h * e)) / (2 * h) for e in np.eye(6)]
        )
        assert np.abs(fd - ARM.mass_matrix_derivatives(q)).max() < 1e-6


angles = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6)
rates = st.lists(st.floats(-5.0, 5.0), min_size=6, max_size=6)


@settings(max_examples=100, deadline=None)
@given(q=angles, v=rates)
def test_dM_dt_minus_2C_is_skew_symmetric(q: list[float], v: list[float]) -> None:
    vv = np.array(v)
    dM_dt = np.einsum("kab,k->ab", ARM.mass_matrix_derivatives(q), vv)
    N = dM_dt - 2.0 * ARM.coriolis_matrix(q, vv)
    assert np.abs(N + N.T).max() < TOL


@settings(max_examples=100, deadline=None)
@given(q=angles)
def test_mass_matrix_is_symmetric_positive_definite(q: list[float]) -> None:
    M = ARM.mass_matrix(q)
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_body_jacobians_shape_and_tip_jacobian() -> None:
    q = SAMPLES[0, 0]
    Jv, Jw = ARM.body_jacobians(q)
    assert Jv.shape == Jw.shape == (6, 3, 6)
    # Body i does not move with later joints.
    for i in range(6):
        assert np.all(Jv[i][:, i + 1 :] == 0.0) and np.all(Jw[i][:, i + 1 :] == 0.0)
    fid = MODEL.getFrameId("brush_tip")
    J = pin.computeFrameJacobian(MODEL, DATA, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    assert np.abs(ARM.jacobian(q) - J).max() < 1e-12
    assert len(ARM.frames(q)) == 10


def test_public_kinematics_serve_the_mass_matrix_and_its_derivatives() -> None:
    q, v = SAMPLES[3, 0], SAMPLES[3, 1]
    kin = ARM.kinematics(q)
    assert isinstance(kin, ArmKinematics)
    assert kin.p.shape == kin.z.shape == (6, 3) and kin.r.shape == (6, 6, 3)
    assert kin.Ib.shape == (6, 3, 3) and kin.Jv.shape == kin.Jw.shape == (6, 3, 6)
    np.testing.assert_allclose(np.linalg.norm(kin.z, axis=1), 1.0, atol=1e-12)
    Jv, Jw = ARM.body_jacobians(q)
    np.testing.assert_array_equal(kin.Jv, Jv)
    np.testing.assert_array_equal(kin.Jw, Jw)
    np.testing.assert_array_equal(ARM.mass_matrix_at(kin), ARM.mass_matrix(q))
    dkin = ARM.kinematics_derivatives(kin)
    assert dkin.dJv.shape == dkin.dJw.shape == (6, 6, 3, 6) and dkin.dIb.shape == (6, 6, 3, 3)
    dM = ARM.mass_matrix_derivatives(q)
    np.testing.assert_array_equal(ARM.mass_matrix_derivatives_at(kin, dkin), dM)
    np.testing.assert_array_equal(christoffel_coriolis(dM, v), ARM.coriolis_matrix(q, v))
    with pytest.raises(InvalidInputError, match="q must be"):
        ARM.kinematics([0.0] * 5)


def test_kinetic_energy_matches_pinocchio() -> None:
    q, v = SAMPLES[1, 0], SAMPLES[1, 1]
    assert abs(ARM.kinetic_energy(q, v) - pin.computeKineticEnergy(MODEL, DATA, q, v)) < TOL


def test_other_parameters_scale_the_mass_matrix() -> None:
    heavy = LagrangianArm(RobotParameters(body_mass=20.0, body_inertia=2.0))
    q = SAMPLES[2, 0]
    assert np.allclose(heavy.mass_matrix(q), 2.0 * ARM.mass_matrix(q), rtol=1e-14, atol=0.0)


@pytest.mark.parametrize(
    ("method", "args"),
    [
        ("mass_matrix", ([0.0] * 5,)),
        ("mass_matrix", ([0.0] * 5 + [np.nan],)),
        ("mass_matrix_derivatives", ([0.0] * 7,)),
        ("jacobian", ([0.0] * 5 + [np.inf],)),
        ("body_jacobians", ("abcdef",)),
        ("coriolis_matrix", ([0.0] * 6, [0.0] * 5)),
        ("inverse_dynamics", ([0.0] * 6, [0.0] * 6, [np.nan] * 6)),
        ("forward_dynamics", ([0.0] * 6, [0.0] * 6, [0.0] * 3)),
        ("nonlinear_effects", ([0.0] * 6, [[0.0] * 6])),
    ],
)
def test_bad_input_names_what_is_valid(method: str, args: tuple[object, ...]) -> None:
    with pytest.raises(InvalidInputError, match=r"length 6|finite|sequence of numbers"):
        getattr(ARM, method)(*args)
