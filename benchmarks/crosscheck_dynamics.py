"""Measure how closely the hand-derived dynamics agree with Pinocchio.

Run: ``python benchmarks/crosscheck_dynamics.py``. Prints Markdown tables: the
largest errors over 200 seeded random (q, v, a, tau), the momentum drift of the
free-floating robot over the paper's 10 s run, and the heavy-platform limit.
The tests assert the same quantities with stated tolerances; this script
reports the measured values.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from detumbler.dynamics import freeflyer
from detumbler.dynamics.lagrangian import LagrangianArm
from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm
from detumbler.dynamics.simulation import simulate
from detumbler.model.robot import load_robot

Q0 = np.deg2rad([0.0, 0.0, 0.0, 90.0, 90.0, 0.0])
TAU = np.full(6, 0.1)


def sym(M: np.ndarray) -> np.ndarray:
    """Symmetric matrix from the upper triangle of ``M`` (``pin.crba`` fills only that).

    Args:
        M: square matrix ``(n, n)``.

    Returns:
        ``(n, n)`` matrix with the upper triangle of ``M`` mirrored below the diagonal.
    """
    return np.triu(M) + np.triu(M, 1).T


def fixed_base_errors(n: int = 200) -> dict[str, float]:
    """Largest errors of the fixed-base hand-derived dynamics against Pinocchio.

    Over ``n`` seeded random states (q in [-pi, pi] [rad], v in [-2, 2] [rad/s],
    a in [-2, 2] [rad/s^2], tau in [-1, 1] [N m]) compares the mass matrix,
    inverse and forward dynamics, the Coriolis matrix and the mass-matrix
    derivatives with ``pin.crba``, ``pin.rnea``, ``pin.nonLinearEffects``,
    ``pin.aba``, ``pin.computeRNEADerivatives``, ``pin.computeCoriolisMatrix``
    and central differences, and checks that ``dM/dt - 2C`` is skew-symmetric.

    Args:
        n: number of random states.

    Returns:
        Per comparison (its label) the largest absolute entrywise error.
    """
    arm, robot = LagrangianArm(), load_robot("fixed")
    m, d = robot.model, robot.data
    rng = np.random.default_rng(20240611)
    err: dict[str, float] = {}

    def put(key: str, value: float) -> None:
        err[key] = max(err.get(key, 0.0), float(value))

    for _ in range(n):
        q = rng.uniform(-np.pi, np.pi, 6)
        v, a = rng.uniform(-2.0, 2.0, (2, 6))
        tau = rng.uniform(-1.0, 1.0, 6)
        C, dM = arm.coriolis_matrix(q, v), arm.mass_matrix_derivatives(q)
        put("M vs pin.crba", np.abs(arm.mass_matrix(q) - sym(pin.crba(m, d, q))).max())
        put(
            "M a + C v vs pin.rnea",
            np.abs(arm.inverse_dynamics(q, v, a) - pin.rnea(m, d, q, v, a)).max(),
        )
        put("C v vs pin.nonLinearEffects", np.abs(C @ v - pin.nonLinearEffects(m, d, q, v)).max())
        put(
            "forward_dynamics vs pin.aba",
            np.abs(arm.forward_dynamics(q, v, tau) - pin.aba(m, d, q, v, tau)).max(),
        )
        dq, _, _ = pin.computeRNEADerivatives(m, d, q, np.zeros(6), a)
        put("dM/dq a vs RNEA d/dq (v = 0)", np.abs(np.einsum("kab,b->ak", dM, a) - dq).max())
        _, dv, _ = pin.computeRNEADerivatives(m, d, q, v, np.zeros(6))
        put("2 C vs RNEA d/dv (a = 0)", np.abs(2 * C - dv).max())
        C_pin = pin.computeCoriolisMatrix(m, d, q, v)
        put("C vs pin.computeCoriolisMatrix (entrywise)", np.abs(C - C_pin).max())
        N = np.einsum("kab,k->ab", dM, v) - 2 * C
        put("dM/dt - 2C: max |N + N^T|", np.abs(N + N.T).max())
        h = 1e-6
        fd = np.array(
            [(arm.mass_matrix(q + h * e) - arm.mass_matrix(q - h * e)) / (2 * h) for e in np.eye(6)]
        )
        put("dM/dq vs central differences (h = 1e-6)", np.abs(fd - dM).max())
    return err


def floating_errors(n: int = 200) -> dict[str, float]:
    """Largest errors of the free-floating hand-derived dynamics against Pinocchio.

    Over ``n`` seeded random states (base position from a normal draw, a random
    unit quaternion, arm q, v and tau in [-pi, pi]) compares the platform
    inertia blocks ``H_b``, ``H_bm`` with the free-flyer ``pin.crba``, the
    zero-momentum base twist with :func:`freeflyer.zero_momentum_velocity`
    (``ccrba``) and the joint accelerations with the free-flyer ``pin.aba``
    under zero base wrench.

    Args:
        n: number of random states.

    Returns:
        Per comparison (its label) the largest absolute entrywise error.
    """
    arm, robot = FloatingLagrangianArm(), load_robot("floating")
    m, d = robot.model, robot.data
    rng = np.random.default_rng(99)
    err: dict[str, float] = {}
    for _ in range(n):
        q_arm, v_arm, tau = rng.uniform(-np.pi, np.pi, (3, 6))
        quat = rng.normal(size=4)
        q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat), q_arm])
        M = sym(pin.crba(m, d, q))
        Hb, Hbm = arm.base_inertias(q_arm)
        v = freeflyer.zero_momentum_velocity(m, d, q, v_arm)
        a = pin.aba(m, d, q, v, np.concatenate([np.zeros(6), tau]))
        for key, value in (
            (
                "H_b, H_bm vs free-flyer pin.crba blocks",
                max(np.abs(Hb - M[:6, :6]).max(), np.abs(Hbm - M[:6, 6:]).max()),
            ),
            (
                "base twist vs ccrba zero momentum",
                np.abs(arm.base_twist(q_arm, v_arm) - v[:6]).max(),
            ),
            (
                "H*^-1 (tau - C* v) vs free-flyer pin.aba",
                np.abs(arm.forward_dynamics(q_arm, v_arm, tau) - a[6:]).max(),
            ),
        ):
            err[key] = max(err.get(key, 0.0), float(value))
    return err


def momentum_drift(model: str) -> float:
    """Momentum drift of the free-floating robot over the paper's 10 s run.

    Simulates 10 s from ``Q0`` at rest under ``TAU`` (0.1 N m per joint) with
    the integrator's defaults (DOP853, rtol 1e-10, atol 1e-12) and evaluates the
    total momentum about the world origin at 1001 evenly spaced times. It starts
    at zero, so any nonzero value is drift.

    Args:
        model: ``"hand"`` or ``"pinocchio"`` dynamics.

    Returns:
        The largest absolute momentum component (linear or angular) over the samples.
    """
    robot = load_robot("floating")
    res = simulate(Q0, np.zeros(6), TAU, 10.0, model, "floating", t_eval=np.linspace(0, 10, 1001))
    assert res.base_q is not None and res.base_v is not None
    return max(
        float(np.abs(freeflyer.momentum(robot.model, robot.data, np.r_[bq, q], np.r_[bv, v])).max())
        for bq, bv, q, v in zip(res.base_q, res.base_v, res.q, res.v, strict=True)
    )


def main() -> None:
    """Print the four Markdown tables of measured errors.

    Fixed-base errors, floating-base errors, momentum drift of both models and,
    for platform scales 1 to 1e8 and durations 2 s and 10 s, the largest
    differences in q [rad] and v [rad/s] between the floating-base and the
    fixed-base simulation (Pinocchio dynamics).
    """
    print("| fixed base, 200 random (q, v, a, tau) | max abs error |\n|---|---:|")
    for key, value in fixed_base_errors().items():
        print(f"| {key} | {value:.2e} |")
    print("\n| floating base, 200 random states | max abs error |\n|---|---:|")
    for key, value in floating_errors().items():
        print(f"| {key} | {value:.2e} |")
    print("\n| 10 s, 0.1 N m per joint, 1001 samples | max momentum component |\n|---|---:|")
    for model in ("pinocchio", "hand"):
        print(f"| {model}, floating (DOP853 rtol 1e-10 atol 1e-12) | {momentum_drift(model):.2e} |")
    print(
        "\n| platform scale | duration [s] | max abs(q_float - q_fixed) [rad]"
        " | max abs(v_float - v_fixed) [rad/s] |"
    )
    print("|---:|---:|---:|---:|")
    for duration in (2.0, 10.0):
        fixed = simulate(Q0, np.zeros(6), TAU, duration, "pinocchio")
        for f in (1.0, 1e2, 1e4, 1e6, 1e8):
            res = simulate(
                Q0, np.zeros(6), TAU, duration, "pinocchio", "floating", platform_scale=f
            )
            dq, dv = np.abs(res.q - fixed.q).max(), np.abs(res.v - fixed.v).max()
            print(f"| {f:.0e} | {duration:g} | {dq:.2e} | {dv:.2e} |")


if __name__ == "__main__":
    main()
