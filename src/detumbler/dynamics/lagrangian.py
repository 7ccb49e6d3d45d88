"""The paper's hand-derived arm dynamics, eqs. (11)-(19), in pure numpy.

The platform is fixed (the paper's model). Body ``i`` (``i = 1..6``, moved by
``q_i``) is a point mass ``m_i`` at the origin ``O_i`` of DH frame ``i`` (the
frame after row ``i``) with rotational inertia ``I_i`` about that point,
expressed in frame ``i`` (DESIGN.md). The brush and the links are massless.
Everything is expressed in the platform frame P.

With the body Jacobians of eq. (12), ``v_i = J_v^i qd`` and
``omega_i = J_omega^i qd``, the kinetic energy (13)-(14) gives the mass matrix::

    M(q) = sum_i m_i J_v^i.T J_v^i + J_omega^i.T R_i I_i R_i.T J_omega^i

and Lagrange's equations (15)-(19) give ``M(q) a + C(q, v) v = tau`` with the
Christoffel-form Coriolis matrix ``C[k, j] = c_kj / 2`` of eq. (19). The
derivatives ``dM/dq_k`` that eq. (19) needs are computed analytically from the
chain: for revolute joints ``d z_j / d q_k = z_k x z_j`` when joint ``k``
precedes joint ``j``, and a point ``p`` moved by joint ``k`` has
``d p / d q_k = z_k x (p - o_k)``, where ``z_k`` is joint ``k``'s unit axis and
``o_k`` a point on it. No finite differences are involved.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector
from detumbler.dynamics.spatial import cross, skew
from detumbler.model.dh import DHChain
from detumbler.params import PAPER, RobotParameters

Array = NDArray[np.float64]


class ArmKinematics(NamedTuple):
    """What the dynamics need of the chain at one configuration, eq. (12).

    Everything is expressed in the platform frame; ``n = nq``, body ``i`` is
    moved by joint ``i``.

    Attributes:
        p: ``(n, 3)`` mass points ``p_i`` of the bodies [m].
        z: ``(n, 3)`` unit joint axes ``z_j`` [1].
        r: ``(n, n, 3)`` offsets ``r[i, j] = p_i - o_j`` from a point ``o_j``
            on joint ``j``'s axis to body ``i``'s mass point [m].
        Ib: ``(n, 3, 3)`` rotational inertias ``R_i I_i R_i^T`` about each mass
            point [kg m^2].
        Jv: ``(n, 3, n)`` linear body Jacobians, ``Jv[i] @ qd`` the velocity of
            body ``i``'s mass point [m/rad].
        Jw: ``(n, 3, n)`` angular body Jacobians, ``Jw[i] @ qd`` the angular
            velocity of body ``i`` [1].
    """

    p: Array
    z: Array
    r: Array
    Ib: Array
    Jv: Array
    Jw: Array


class ArmKinematicsDerivatives(NamedTuple):
    """Analytic partial derivatives ``d/dq_k`` of :class:`ArmKinematics`, for eq. (19).

    Indexed ``[k, i]`` for ``d/dq_k`` of body ``i``; ``n = nq``.

    Attributes:
        dJv: ``(n, n, 3, n)`` derivatives of the linear body Jacobians [m/rad^2].
        dJw: ``(n, n, 3, n)`` derivatives of the angular body Jacobians [1/rad].
        dIb: ``(n, n, 3, 3)`` derivatives of the rotated inertias [kg m^2/rad].
    """

    dJv: Array
    dJw: Array
    dIb: Array


def christoffel_coriolis(dM: Array, v: Array) -> Array:
    """Christoffel-form Coriolis matrix of a mass matrix from its derivatives, eq. (19).

    ``C[k, j] = 1/2 sum_i (dm_kj/dq_i + dm_ki/dq_j - dm_ij/dq_k) v_i``, so that
    ``C @ v`` is the Coriolis and centrifugal torque and ``dM/dt - 2 C`` is
    skew-symmetric. Serves any symmetric mass matrix (``M`` here, the reduced
    ``H*`` of :mod:`~detumbler.dynamics.lagrangian_floating`).

    Args:
        dM: ``(n, n, n)`` derivatives, ``dM[k] = dM/dq_k`` [kg m^2/rad], each
            symmetric.
        v: joint velocities ``(n,)`` [rad/s].

    Returns:
        ``(n, n)`` matrix ``C`` [kg m^2/s].
    """
    # dM[k] is symmetric, so sum_i dM[k, i, j] v_i = (dM @ v)[k, j].
    t1 = np.tensordot(v, dM, axes=1)  # sum_i dM[i, k, j] v_i
    t3 = dM @ v
    t2 = t3.T  # sum_i dM[j, k, i] v_i
    C: Array = 0.5 * (t1 + t2 - t3)
    return C


class LagrangianArm:
    """Hand-derived fixed-base dynamics of the arm (paper section 2.2).

    Args:
        params: masses and inertias; ``body_mass`` and ``body_inertia`` are
            used for every arm body.
        chain: the DH chain (default: table 5, eq. (1) transforms). Body ``j``
            sits at the origin of the frame after joint ``j``'s row.

    Attributes:
        nq: number of joints (6 for the paper's arm).
        masses: ``(nq,)`` body masses [kg].
        inertias: ``(nq, 3, 3)`` rotational inertias about each body's mass
            point, in its own DH frame [kg m^2].
    """

    def __init__(self, params: RobotParameters = PAPER, chain: DHChain | None = None) -> None:
        self.params = params
        self.chain = chain if chain is not None else DHChain.paper()
        n = self.nq = self.chain.nq
        self.masses: Array = np.full(n, float(params.body_mass))
        self.inertias: Array = np.tile(float(params.body_inertia) * np.eye(3), (n, 1, 1))
        rows = np.array(self.chain.joint_rows)
        # Index into frames(q): joint j's axis lies in frame rows[j]; body j in rows[j] + 1.
        self._axis_frames = tuple(int(r) for r in rows)
        self._body_frames = tuple(int(r) + 1 for r in rows)
        # moves[k, i]: joint k moves body i. before[k, j]: joint k moves joint j's axis.
        self._moves = (rows[:, None] <= rows[None, :]).astype(float)
        self._before = (rows[:, None] < rows[None, :]).astype(float)

    # -- kinematics ---------------------------------------------------------

    def frames(self, q: ArrayLike) -> list[Array]:
        """All DH frames in the platform frame, eq. (2): platform first, ``(4, 4)`` each."""
        return self.chain.frames(self._q(q))

    def jacobian(self, q: ArrayLike) -> Array:
        """Geometric Jacobian ``(6, nq)`` of the brush tip, eq. (10).

        Rows ``[v; omega]`` in the platform frame [m/rad, 1]; joint axes are
        ``-z`` of the frame before each joint row (see :mod:`detumbler.model.dh`).
        """
        return self.chain.jacobian(self._q(q), -1)

    def body_jacobians(self, q: ArrayLike) -> tuple[Array, Array]:
        """Jacobians of the bodies' mass points, eq. (12).

        Args:
            q: joint angles ``(nq,)`` [rad].

        Returns:
            ``(J_v, J_omega)``, each ``(nq, 3, nq)``: ``J_v[i] @ qd`` is the
            velocity [m/s] of body ``i``'s mass point and ``J_omega[i] @ qd`` its
            angular velocity [rad/s], both in the platform frame.
        """
        kin = self.kinematics(q)
        return kin.Jv, kin.Jw

    def kinematics(self, q: ArrayLike) -> ArmKinematics:
        """Joint axes, mass points, body Jacobians (eq. 12) and rotated inertias at ``q``.

        Computed once, it serves :meth:`mass_matrix_at`,
        :meth:`kinematics_derivatives` and :meth:`mass_matrix_derivatives_at`.

        Args:
            q: joint angles ``(nq,)`` [rad].

        Returns:
            An :class:`ArmKinematics`, in the platform frame.

        Raises:
            InvalidInputError: ``q`` is not a finite ``(nq,)`` vector.
        """
        frames = self.chain.frames(self._q(q))
        z = np.array([-frames[f][:3, 2] for f in self._axis_frames])  # (n, 3) joint axes
        o = np.array([frames[f][:3, 3] for f in self._axis_frames])  # (n, 3) points on them
        p = np.array([frames[f][:3, 3] for f in self._body_frames])  # (n, 3) mass points
        R = np.array([frames[f][:3, :3] for f in self._body_frames])  # (n, 3, 3)
        moves = self._moves  # [j, i]: joint j moves body i
        r = p[:, None, :] - o[None, :, :]  # r[i, j] = p_i - o_j
        Jv = cross(z[None, :, :], r) * moves.T[:, :, None]  # [i, j, :]
        Jw = np.broadcast_to(z[None, :, :], r.shape) * moves.T[:, :, None]
        Ib = R @ self.inertias @ R.transpose(0, 2, 1)  # inertia in the platform frame
        return ArmKinematics(
            p=p,
            z=z,
            r=r,
            Ib=Ib,
            Jv=Jv.transpose(0, 2, 1).copy(),
            Jw=Jw.transpose(0, 2, 1).copy(),
        )

    def kinematics_derivatives(self, kin: ArmKinematics) -> ArmKinematicsDerivatives:
        """Analytic ``d/dq_k`` of eq. (12)'s Jacobians and of the rotated inertias.

        Revolute joints give ``d z_j / d q_k = z_k x z_j`` when joint ``k``
        precedes joint ``j``, and ``d p / d q_k = z_k x (p - o_k)`` for a point
        moved by joint ``k``; no finite differences.

        Args:
            kin: :meth:`kinematics` at the configuration.

        Returns:
            An :class:`ArmKinematicsDerivatives`, indexed ``[k, i]``.
        """
        z, r, Ib = kin.z, kin.r, kin.Ib
        moves, before = self._moves, self._before
        # dz[k, j] = d z_j / d q_k = z_k x z_j if joint k precedes joint j.
        dz = cross(z[:, None, :], z[None, :, :]) * before[:, :, None]
        # dr[k, i, j] = d (p_i - o_j) / d q_k: a rigid rotation of both points when
        # joint k precedes joint j, else only p_i moves (about o_k), if at all.
        zk = z[:, None, None, :]
        rigid = cross(zk, r[None, :, :, :])  # z_k x (p_i - o_j)
        about_k = cross(zk, r.transpose(1, 0, 2)[:, :, None, :])  # z_k x (p_i - o_k)
        dr = np.where(before[:, None, :, None] > 0, rigid, about_k) * moves[:, :, None, None]
        mask = moves.T[None, :, :, None]  # joint j moves body i
        dJv = (cross(dz[:, None, :, :], r[None]) + cross(z[None, None], dr)) * mask
        dJw = np.broadcast_to(dz[:, None, :, :], dJv.shape) * mask
        dJv, dJw = dJv.transpose(0, 1, 3, 2), dJw.transpose(0, 1, 3, 2)  # [k, i, :, j]
        # d(R_i I_i R_i^T)/dq_k = [z_k]x Ib_i - Ib_i [z_k]x when joint k moves body i.
        Sz = skew(z)[:, None]
        dIb = (Sz @ Ib[None] - Ib[None] @ Sz) * moves[:, :, None, None]
        return ArmKinematicsDerivatives(dJv=dJv, dJw=dJw, dIb=dIb)

    # -- dynamics -----------------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> Array:
        """Generalised mass matrix ``M(q)``, ``(nq, nq)`` [kg m^2], eqs. (13)-(14)."""
        return self.mass_matrix_at(self.kinematics(q))

    def mass_matrix_at(self, kin: ArmKinematics) -> Array:
        """Mass matrix of eqs. (13)-(14) from precomputed kinematics.

        ``M = sum_i m_i J_v^i.T J_v^i + J_omega^i.T R_i I_i R_i.T J_omega^i``.

        Args:
            kin: :meth:`kinematics` at the configuration.

        Returns:
            ``(nq, nq)`` symmetric matrix [kg m^2].
        """
        Jv, Jw, Ib = kin.Jv, kin.Jw, kin.Ib
        n = self.nq
        mJv = Jv * self.masses[:, None, None]
        M = Jv.reshape(-1, n).T @ mJv.reshape(-1, n)
        M += Jw.reshape(-1, n).T @ (Ib @ Jw).reshape(-1, n)
        return 0.5 * (M + M.T)

    def mass_matrix_derivatives(self, q: ArrayLike) -> Array:
        """Analytic partial derivatives of the mass matrix.

        Args:
            q: joint angles ``(nq,)`` [rad].

        Returns:
            ``(nq, nq, nq)`` array ``dM`` with ``dM[k] = dM/dq_k`` [kg m^2/rad].
        """
        return self.mass_matrix_derivatives_at(self.kinematics(q))

    def mass_matrix_derivatives_at(
        self, kin: ArmKinematics, dkin: ArmKinematicsDerivatives | None = None
    ) -> Array:
        """``dM[k] = dM/dq_k`` from precomputed kinematics, for eq. (19).

        Args:
            kin: :meth:`kinematics` at the configuration.
            dkin: :meth:`kinematics_derivatives` of ``kin``; computed when
                ``None``.

        Returns:
            ``(nq, nq, nq)`` array [kg m^2/rad], each ``dM[k]`` symmetric.
        """
        Ib, Jv, Jw = kin.Ib, kin.Jv, kin.Jw
        dJv, dJw, dIb = dkin if dkin is not None else self.kinematics_derivatives(kin)
        n = self.nq
        mJv = (Jv * self.masses[:, None, None]).reshape(-1, n)  # stacked over bodies
        IJw = (Ib @ Jw).reshape(-1, n)
        half = dJv.reshape(n, -1, n).transpose(0, 2, 1) @ mJv
        half += dJw.reshape(n, -1, n).transpose(0, 2, 1) @ IJw
        dM: Array = half + half.transpose(0, 2, 1)
        dM += Jw.reshape(-1, n).T @ (dIb @ Jw[None]).reshape(n, -1, n)
        return dM

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> Array:
        """Christoffel-form Coriolis matrix, eqs. (17)-(19).

        Args:
            q: joint angles ``(nq,)`` [rad].
            v: joint velocities ``(nq,)`` [rad/s].

        Returns:
            ``(nq, nq)`` matrix ``C`` with ``C[k, j] = c_kj / 2`` of eq. (19), so
            that ``C @ v`` is the Coriolis and centrifugal torque [N m] and
            ``dM/dt - 2 C`` is skew-symmetric.
        """
        kin = self.kinematics(q)
        vv = as_vector("v", v, self.nq)
        return christoffel_coriolis(self.mass_matrix_derivatives_at(kin), vv)

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> Array:
        """Coriolis and centrifugal torque ``C(q, v) v``, ``(nq,)`` [N m] (no gravity in orbit)."""
        vv = as_vector("v", v, self.nq)
        return self.coriolis_matrix(q, vv) @ vv

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Array:
        """Joint torques ``tau = M(q) a + C(q, v) v``, eq. (18), ``(nq,)`` [N m].

        Args:
            q: joint angles ``(nq,)`` [rad].
            v: joint velocities ``(nq,)`` [rad/s].
            a: joint accelerations ``(nq,)`` [rad/s^2].
        """
        kin = self.kinematics(q)
        vv, av = as_vector("v", v, self.nq), as_vector("a", a, self.nq)
        C = christoffel_coriolis(self.mass_matrix_derivatives_at(kin), vv)
        return self.mass_matrix_at(kin) @ av + C @ vv

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Array:
        """Joint accelerations ``a = M(q)^-1 (tau - C(q, v) v)``, ``(nq,)`` [rad/s^2].

        Solves the linear system of eq. (18) (no explicit inverse).

        Args:
            q: joint angles ``(nq,)`` [rad].
            v: joint velocities ``(nq,)`` [rad/s].
            tau: joint torques ``(nq,)`` [N m].
        """
        kin = self.kinematics(q)
        vv, tv = as_vector("v", v, self.nq), as_vector("tau", tau, self.nq)
        C = christoffel_coriolis(self.mass_matrix_derivatives_at(kin), vv)
        a: Array = np.asarray(
            np.linalg.solve(self.mass_matrix_at(kin), tv - C @ vv), dtype=np.float64
        )
        return a

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """Kinetic energy ``T = v^T M v / 2`` [J], eq. (14)."""
        vv = as_vector("v", v, self.nq)
        return float(0.5 * vv @ self.mass_matrix(q) @ vv)

    # -- internals ----------------------------------------------------------

    def _q(self, q: ArrayLike) -> Array:
        return as_vector("q", q, self.nq)
