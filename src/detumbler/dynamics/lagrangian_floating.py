"""Hand-derived free-floating dynamics at zero total momentum (beyond the paper).

The paper's Lagrangian model (eqs. 11-19) holds the platform fixed. In orbit
the platform floats; with no external force and zero total momentum the
platform's twist is fixed by the arm's motion, and the arm moves as a
Lagrangian system of its own. Writing the kinetic energy of the whole robot
with the platform twist ``V = [v_b; omega_b]`` (platform frame, at the platform
frame's origin, which is the platform's centre of mass) as::

    T = 1/2 [V; qd]^T [[H_b, H_bm], [H_bm^T, M]] [V; qd]

the momentum about that point is ``h = H_b V + H_bm qd``. Setting ``h = 0``
gives ``V = -H_b^-1 H_bm qd``, and (Routh reduction at zero momentum) the arm
obeys eqs. (17)-(19) with ``M`` replaced by the reduced mass matrix::

    H*(q) = M - H_bm^T H_b^-1 H_bm

whose derivatives follow analytically from those of the body Jacobians of
:class:`~detumbler.dynamics.lagrangian.LagrangianArm`. Here, with ``s = sum m_i p_i``::

    H_b  = [[m I, -[s]x], [[s]x, I_0 + sum_i (R_i I_i R_i^T - m_i [p_i]x^2)]]
    H_bm = [sum_i m_i J_v^i ; sum_i (m_i [p_i]x J_v^i + R_i I_i R_i^T J_omega^i)]

``m`` is the total mass and ``I_0`` the inertia of platform and panels about
the platform's centre. Everything is expressed in the platform frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector
from detumbler.dynamics.lagrangian import ArmKinematics, LagrangianArm, christoffel_coriolis
from detumbler.dynamics.spatial import skew
from detumbler.model.dh import DHChain
from detumbler.params import PAPER, RobotParameters

Array = NDArray[np.float64]


def platform_inertia(params: RobotParameters) -> tuple[float, Array]:
    """Mass [kg] and ``(3, 3)`` inertia [kg m^2] of platform plus panels about the platform CM."""
    m_panel = float(params.panel_mass)
    mass = float(params.platform_mass) + 2.0 * m_panel
    inertia = np.diag(params.platform_inertia) + 2.0 * np.diag(params.panel_inertia)
    # Parallel axis for the panels at (0, +-offset, 0): adds m d^2 about x and z.
    inertia += 2.0 * m_panel * params.panel_offset**2 * np.diag([1.0, 0.0, 1.0])
    return mass, inertia


class FloatingLagrangianArm:
    """Free-floating arm at zero total momentum, hand-derived.

    Args:
        params: masses and inertias of platform, panels and arm bodies.
        chain: the DH chain (default: table 5).

    Attributes:
        fixed: the fixed-base :class:`~detumbler.dynamics.lagrangian.LagrangianArm` it builds on.
        nq: number of joints.
    """

    def __init__(self, params: RobotParameters = PAPER, chain: DHChain | None = None) -> None:
        self.fixed = LagrangianArm(params, chain)
        self.nq = self.fixed.nq
        self._m0, self._I0 = platform_inertia(params)
        self.total_mass = self._m0 + float(self.fixed.masses.sum())
        chain = self.fixed.chain
        self._kernel_args = (
            np.array([(r.a, r.alpha, r.d, r.theta) for r in chain.rows], dtype=float),
            np.array([-1 if r.joint is None else r.joint - 1 for r in chain.rows], dtype=np.int64),
            np.array(self.fixed._axis_frames, dtype=np.int64),
            np.array(self.fixed._body_frames, dtype=np.int64),
            np.ascontiguousarray(self.fixed.masses, dtype=float),
            np.ascontiguousarray(self.fixed.inertias, dtype=float),
            np.ascontiguousarray(self.fixed._moves, dtype=float),
        )

    def base_inertias(self, q: ArrayLike) -> tuple[Array, Array]:
        """The platform blocks of the full mass matrix.

        Args:
            q: joint angles ``(nq,)`` [rad].

        Returns:
            ``(H_b, H_bm)``: ``(6, 6)`` locked inertia of the whole robot and
            ``(6, nq)`` coupling, rows ``[linear; angular]`` about the platform CM.
        """
        return self._blocks(self.fixed.kinematics(q))

    def mass_matrix(self, q: ArrayLike) -> Array:
        """Reduced mass matrix ``H*(q) = M - H_bm^T H_b^-1 H_bm``, ``(nq, nq)`` [kg m^2]."""
        kin = self.fixed.kinematics(q)
        Hb, Hbm = self._blocks(kin)
        H = self.fixed.mass_matrix_at(kin) - Hbm.T @ np.linalg.solve(Hb, Hbm)
        return 0.5 * (H + H.T)

    def mass_matrix_derivatives(self, q: ArrayLike) -> Array:
        """Analytic ``dH*/dq_k``, ``(nq, nq, nq)`` [kg m^2/rad], indexed ``[k]``."""
        return self._terms(q)[1]

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> Array:
        """Christoffel-form Coriolis matrix of ``H*``, eq. (19), ``(nq, nq)``."""
        vv = as_vector("v", v, self.nq)
        return christoffel_coriolis(self._terms(q)[1], vv)

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Array:
        """Joint torques ``H* a + C* v``, ``(nq,)`` [N m], at zero total momentum."""
        vv, av = as_vector("v", v, self.nq), as_vector("a", a, self.nq)
        H, dH = self._terms(q)
        return H @ av + christoffel_coriolis(dH, vv) @ vv

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Array:
        """Joint accelerations ``H*^-1 (tau - C* v)``, ``(nq,)`` [rad/s^2], at zero momentum."""
        vv, tv = as_vector("v", v, self.nq), as_vector("tau", tau, self.nq)
        H, dH = self._terms(q)
        a: Array = np.asarray(np.linalg.solve(H, tv - christoffel_coriolis(dH, vv) @ vv))
        return a

    def base_twist(self, q: ArrayLike, v: ArrayLike) -> Array:
        """Platform twist ``[v_b; omega_b]`` ``(6,)`` [m/s, rad/s] for zero momentum.

        Expressed in the platform frame, at its origin, as Pinocchio's
        free-flyer velocity.
        """
        Hb, Hbm = self.base_inertias(q)
        twist: Array = np.asarray(-np.linalg.solve(Hb, Hbm @ as_vector("v", v, self.nq)))
        return twist

    def base_jacobian(self, q: ArrayLike) -> Array:
        """Generalized Jacobian ``J_b = -H_b^-1 H_bm``, ``(6, nq)``, at one configuration.

        ``[v_b; omega_b] = J_b qd`` at zero momentum, in the platform frame
        (see :meth:`base_twist`).
        """
        Hb, Hbm = self.base_inertias(q)
        J: Array = np.asarray(-np.linalg.solve(Hb, Hbm), dtype=float)
        return J

    def base_jacobians(self, Q: ArrayLike, *, compiled: bool = True) -> Array:
        """Generalized Jacobians at many configurations, vectorised over the batch.

        Compiled (numba), with the blocks in moment form: column ``j`` of
        ``H_bm`` is the momentum about the platform origin of the bodies joint
        ``j`` moves, turning at unit rate about ``z_j`` through ``o_j``. With
        ``M_j``, ``s_j = sum m_i p_i``, ``G_j = sum m_i p_i p_i^T`` and
        ``K_j = sum R_i I_i R_i^T`` over those bodies: linear part
        ``z_j x (s_j - M_j o_j)``, angular part
        ``z_j (tr G_j - o_j . s_j) - (G_j - K_j) z_j + o_j (s_j . z_j)``.
        Cross-checked against :meth:`base_jacobian` and Pinocchio in the tests.

        Args:
            Q: ``(n, nq)`` joint angles [rad].
            compiled: the numba kernel (fast per configuration; its first
                call in a fresh install compiles it, seconds), or ``False``
                for the same formulas in numpy over the whole batch (no
                compiling: for one-off batches).

        Returns:
            ``(n, 6, nq)`` array, rows ``[v; omega]`` in the platform frame.

        Raises:
            InvalidInputError: ``Q`` is not a finite ``(n, nq)`` array.
        """
        from detumbler.dynamics import _base_jacobian_kernel as kernel

        A = np.ascontiguousarray(self.fixed.chain._Q(Q))
        if not compiled:
            J: Array = kernel.base_jacobians_numpy(A, *self._kernel_args, self._I0, self.total_mass)
            return J
        out = np.empty((A.shape[0], 6, self.nq))
        kernel.base_jacobians_kernel(A, *self._kernel_args, self._I0, self.total_mass, out)
        return out

    # -- internals ----------------------------------------------------------

    def _blocks(self, kin: ArmKinematics) -> tuple[Array, Array]:
        """``(H_b, H_bm)`` of the module docstring from the arm's kinematics."""
        m, p, Ib, Jv, Jw = self.fixed.masses, kin.p, kin.Ib, kin.Jv, kin.Jw
        P = skew(p)  # (n, 3, 3)
        S = skew(m @ p)
        Hb = np.zeros((6, 6))
        Hb[:3, :3] = self.total_mass * np.eye(3)
        Hb[:3, 3:], Hb[3:, :3] = -S, S
        Hb[3:, 3:] = self._I0 + (Ib - m[:, None, None] * (P @ P)).sum(axis=0)
        mJv = m[:, None, None] * Jv
        Hbm = np.vstack([mJv.sum(axis=0), (P @ mJv + Ib @ Jw).sum(axis=0)])
        return Hb, Hbm

    def _terms(self, q: ArrayLike) -> tuple[Array, Array]:
        """``H*`` and its analytic derivatives ``dH*[k]``."""
        arm = self.fixed
        kin = arm.kinematics(q)
        m, p, Ib, Jv, Jw = arm.masses, kin.p, kin.Ib, kin.Jv, kin.Jw
        dkin = arm.kinematics_derivatives(kin)
        dJv, dJw, dIb = dkin  # [k, i, ...]
        dM = arm.mass_matrix_derivatives_at(kin, dkin)
        Hb, Hbm = self._blocks(kin)
        n = self.nq
        # dp[k, i] = d p_i / d q_k is column k of body i's J_v.
        dp = Jv.transpose(2, 0, 1)
        P, dP = skew(p), skew(dp)  # (n, 3, 3), (k, n, 3, 3)
        mm = m[None, :, None, None]
        dHb = np.zeros((n, 6, 6))
        dS = skew(np.einsum("i,kix->kx", m, dp))
        dHb[:, :3, 3:], dHb[:, 3:, :3] = -dS, dS
        dHb[:, 3:, 3:] = (dIb - mm * (dP @ P[None] + P[None] @ dP)).sum(axis=1)
        mJv, mdJv = m[:, None, None] * Jv, mm * dJv
        lower = dP @ mJv[None] + P[None] @ mdJv + dIb @ Jw[None] + Ib[None] @ dJw
        dHbm = np.concatenate([mdJv.sum(axis=1), lower.sum(axis=1)], axis=1)  # (k, 6, n)
        X = np.linalg.solve(Hb, Hbm)  # H_b^-1 H_bm
        H = arm.mass_matrix_at(kin) - Hbm.T @ X
        cross = dHbm.transpose(0, 2, 1) @ X[None]
        dH = dM - cross - cross.transpose(0, 2, 1) + X.T[None] @ dHb @ X[None]
        return 0.5 * (H + H.T), dH
