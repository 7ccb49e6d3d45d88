"""Denavit-Hartenberg kinematics of the paper's arm (eqs. 1-10, tables 2 and 5).

The paper's row transform, eq. (1), is ``A = R(z, theta) T(z, d) T(x, a) R(x, alpha)``
with its elementary rotations written as the *transposes* of the usual ones.
It therefore equals standard DH with ``theta`` and ``alpha`` negated, which is
the mirror image of the standard chain::

    A_eq1(theta, alpha) = F @ A_std(theta, alpha) @ F,   F = diag(1, -1, 1, 1)

Products of mirrored transforms are mirrored products, so positions and
Jacobians of the eq. (1) chain are those of the standard chain reflected in
the x-z plane, while distances, the joint-space mass matrix and tr(J J^T) are
the same. We implement eq. (1) exactly. A consequence: a positive joint angle
rotates the child frame about ``-z`` of the frame before the row, so the
geometric Jacobian's joint axes are ``-z_{i-1}`` (the paper's eq. (10) writes
``R_i k``, dropping that sign; here the Jacobian is the true derivative).

Frames are numbered as in table 5: the platform frame P (at the platform's
centre of mass) comes first, then frame ``i`` is the frame after DH row ``i``
(``i = 0..8``). Joint ``j`` (``q_j``, ``j = 1..6``) sits in row ``j``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector
from detumbler.errors import InvalidInputError

MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])
"""F in ``A_eq1 = F A_std F``: the reflection that maps the standard DH chain to eq. (1)."""


@dataclass(frozen=True)
class DHRow:
    """One row of the DH table.

    Attributes:
        a: link length [m].
        alpha: link twist [rad].
        d: link offset [m].
        theta: joint angle offset [rad]; the row's angle is ``q_j + theta``.
        joint: index ``j`` (1-based) of the joint variable in this row, or
            ``None`` for a fixed row.
        slides: for a fixed row, the displacement eq. (10) counts as a
            translational joint: ``"d"`` (along ``z`` of the frame before the
            row) or ``"a"`` (along ``x`` of the frame after it); ``None``: none.
    """

    a: float
    alpha: float
    d: float
    theta: float
    joint: int | None = None
    slides: str | None = None

    def __post_init__(self) -> None:
        if self.slides not in (None, "d", "a"):
            raise InvalidInputError(f"slides must be None, 'd' or 'a', got {self.slides!r}")
        if self.slides is not None and self.joint is not None:
            raise InvalidInputError("a joint row rotates; only a fixed row may slide")


def dh_transforms(a: float, alpha: float, d: float, theta: ArrayLike) -> NDArray[np.float64]:
    """Row transforms of the paper, eq. (1), for many joint angles at once.

    Args:
        a: link length [m].
        alpha: link twist [rad].
        d: link offset [m].
        theta: ``(n,)`` joint angles of the row, offset included [rad].

    Returns:
        ``(n, 4, 4)`` homogeneous transforms from the frame before the row to
        the frame after it.
    """
    th = np.asarray(theta, dtype=float).reshape(-1)
    ct, st = np.cos(th), np.sin(th)
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros((th.shape[0], 4, 4))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, st * ca, st * sa, a * ct
    A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = -st, ct * ca, ct * sa, -a * st
    A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = -sa, ca, d
    A[:, 3, 3] = 1.0
    return A


def dh_transform(a: float, alpha: float, d: float, theta: float) -> NDArray[np.float64]:
    """Row transform of the paper, eq. (1) (one angle of :func:`dh_transforms`).

    Returns:
        ``(4, 4)`` homogeneous transform from the frame before the row to the
        frame after it.
    """
    return dh_transforms(a, alpha, d, [theta])[0]


def dh_transform_standard(a: float, alpha: float, d: float, theta: float) -> NDArray[np.float64]:
    """Standard (distal) DH transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Returns:
        ``(4, 4)`` homogeneous transform; ``MIRROR @ it @ MIRROR`` equals
        :func:`dh_transform` with the same arguments.
    """
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


PAPER_ROWS: tuple[DHRow, ...] = (
    DHRow(0.0, 0.0, 0.95, 0.0, slides="d"),  # platform CM -> joint 1 (d0)
    DHRow(0.0, np.pi / 2, 0.0, np.pi / 2, joint=1),
    DHRow(1.0, 0.0, 0.0, 0.0, joint=2),  # L1
    DHRow(1.0, 0.0, 0.0, 0.0, joint=3),  # L2
    DHRow(0.0, np.pi / 2, 0.0, np.pi / 2, joint=4),
    DHRow(0.0, np.pi / 2, 0.0, np.pi / 2, joint=5),
    DHRow(0.0, 0.0, 0.0, 0.0, joint=6),  # d6 = 0
    DHRow(0.0, 0.0, 0.75, 0.0, slides="d"),  # brush length d7
    DHRow(0.0, 0.0, 0.0, 0.0, slides="a"),  # a8
)
"""Table 5 of the paper, rows 0..8. Rows 0, 7 and 8 are the "three translational
joints" of the paper's abstract (d0, d7, a8; table 2 stars d7 and a8), which
eq. (10)'s nine columns (i = 0..8) include; they move nothing in the model."""


class DHChain:
    """Serial chain of DH rows using the paper's transform, eq. (1).

    Args:
        rows: the DH rows, base first. Joint rows must number their joints
            1..nq in order.
    """

    def __init__(self, rows: Sequence[DHRow]) -> None:
        self.rows = tuple(rows)
        joints = [r.joint for r in self.rows if r.joint is not None]
        if joints != list(range(1, len(joints) + 1)):
            raise InvalidInputError(f"joint rows must be numbered 1..n in order, got {joints}")
        self.nq = len(joints)
        self.joint_rows = tuple(i for i, r in enumerate(self.rows) if r.joint is not None)

    @classmethod
    def paper(cls) -> DHChain:
        """The chain of table 5."""
        return cls(PAPER_ROWS)

    def _q(self, q: ArrayLike) -> NDArray[np.float64]:
        return as_vector("q", q, self.nq)

    def _Q(self, Q: ArrayLike) -> NDArray[np.float64]:
        A = np.asarray(Q, dtype=float)
        if A.ndim != 2 or A.shape[1] != self.nq:
            raise InvalidInputError(f"Q must have shape (n, {self.nq}), got {A.shape}")
        if not np.all(np.isfinite(A)):
            raise InvalidInputError("Q must be finite (no NaN or inf)")
        return A

    def frames_batch(self, Q: ArrayLike) -> NDArray[np.float64]:
        """Poses of all DH frames in the platform frame, eq. (2), for many configurations.

        Args:
            Q: ``(n, nq)`` joint angles [rad].

        Returns:
            ``(n, len(rows) + 1, 4, 4)`` transforms: the platform frame
            (identity) first, then the frame after each row.
        """
        A = self._Q(Q)
        n = A.shape[0]
        out = np.empty((n, len(self.rows) + 1, 4, 4))
        out[:, 0] = np.eye(4)
        for i, row in enumerate(self.rows):
            theta = row.theta + (A[:, row.joint - 1] if row.joint is not None else np.zeros(n))
            out[:, i + 1] = out[:, i] @ dh_transforms(row.a, row.alpha, row.d, theta)
        return out

    def frames(self, q: ArrayLike) -> list[NDArray[np.float64]]:
        """Poses of all DH frames in the platform frame, eq. (2).

        Args:
            q: joint angles ``(nq,)`` [rad].

        Returns:
            ``len(rows) + 1`` transforms ``(4, 4)``: the platform frame
            (identity) first, then the frame after each row.
        """
        return list(self.frames_batch(self._q(q)[None, :])[0])

    def joint_axes(self, frames: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
        """Unit rotation axes of the joints in the platform frame.

        Args:
            frames: the output of :meth:`frames`.

        Returns:
            ``(nq, 3)`` array; joint ``j``'s axis is ``-z`` of the frame before
            its row (the sign comes from eq. (1), see the module docstring).
        """
        return np.array([-frames[i][:3, 2] for i in self.joint_rows])

    def jacobians(self, Q: ArrayLike, frame: int = -1) -> NDArray[np.float64]:
        """Geometric Jacobians of a DH frame's origin, eqs. (8) and (10), batched.

        Args:
            Q: ``(n, nq)`` joint angles [rad].
            frame: index into :meth:`frames` (``-1``: the brush tip).

        Returns:
            ``(n, 6, nq)`` array, rows ``[v; omega]`` in the platform frame, such
            that ``[v; omega] = J @ qd``. Joints after the frame give zero columns.
        """
        return self._jacobians(self.frames_batch(Q), frame)

    def _jacobians(self, F: NDArray[np.float64], frame: int) -> NDArray[np.float64]:
        k = frame % F.shape[1]
        p = F[:, k, :3, 3]
        J = np.zeros((F.shape[0], 6, self.nq))
        for j, row_index in enumerate(self.joint_rows):
            # Joint j moves the frames after its row: indices > row_index in F
            # (the platform frame is index 0).
            if row_index + 1 > k:
                continue
            axis = -F[:, row_index, :3, 2]
            J[:, :3, j] = np.cross(axis, p - F[:, row_index, :3, 3])
            J[:, 3:, j] = axis
        return J

    def eq10_jacobians(self, Q: ArrayLike) -> NDArray[np.float64]:
        """The brush-tip Jacobians with one column per DH row, eq. (10) (i = 0..8), batched.

        Eq. (10) sums over all nine rows of table 2: the six revolute joints
        and the translational ones (rows with ``slides``: d0, d7, a8). A joint
        row's column is that of :meth:`jacobians`. A sliding row's column is
        eq. (8)'s translational term ``[R_i u; 0]`` (``omega_i = 0``, eq. (8)'s
        text), ``u`` the unit direction its ``d`` or ``a`` moves the frames
        after it: ``z`` of the frame before the row for ``d``, ``x`` of the
        frame after it for ``a`` (eq. 1). Eq. (10) writes every column in the
        revolute form of eq. (9); read literally for rows 0, 7 and 8 that
        would make row 0 a second copy of joint 1's column (the two share
        their axis line). A fixed row that does not slide gives a zero column.

        Args:
            Q: ``(n, nq)`` joint angles [rad].

        Returns:
            ``(n, 6, len(rows))`` array, rows ``[v; omega]`` in the platform
            frame; column ``i`` belongs to DH row ``i``. Each sliding column is
            a unit vector, so tr(J J^T) exceeds that of :meth:`jacobians` by
            the number of sliding rows.
        """
        F = self.frames_batch(Q)
        J = np.zeros((F.shape[0], 6, len(self.rows)))
        J[:, :, list(self.joint_rows)] = self._jacobians(F, -1)
        for i, row in enumerate(self.rows):
            if row.slides == "d":
                J[:, :3, i] = F[:, i, :3, 2]
            elif row.slides == "a":
                J[:, :3, i] = F[:, i + 1, :3, 0]
        return J

    def jacobian(self, q: ArrayLike, frame: int = -1) -> NDArray[np.float64]:
        """Geometric Jacobian of a DH frame's origin, eqs. (8) and (10).

        Args:
            q: joint angles ``(nq,)`` [rad].
            frame: index into :meth:`frames` (``-1``: the brush tip).

        Returns:
            ``(6, nq)`` array, rows ``[v; omega]`` in the platform frame, such
            that ``[v; omega] = J @ qd``. Joints after the frame give zero columns.
        """
        return self.jacobians(self._q(q)[None, :], frame)[0]

    def jacobian_from_frames(
        self, frames: Sequence[NDArray[np.float64]], frame: int = -1
    ) -> NDArray[np.float64]:
        """Same as :meth:`jacobian`, reusing already computed ``frames``."""
        return self._jacobians(np.asarray(frames)[None], frame)[0]

    def tip(self, q: ArrayLike) -> NDArray[np.float64]:
        """Position ``(3,)`` [m] of the last frame (the brush tip) in the platform frame."""
        return self.frames(q)[-1][:3, 3]
