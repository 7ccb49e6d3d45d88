"""The hand-derived generalized Jacobian, batched: a numba kernel and the same in numpy.

The planners price tens of thousands of edges with
:class:`~detumbler.planning.objectives.PlatformDisturbance`, a few Jacobians
each; numpy's overhead on the 6 x 6 blocks dominates there, so
:meth:`~detumbler.dynamics.lagrangian_floating.FloatingLagrangianArm.base_jacobians`
runs the scalar loop :func:`base_jacobians_kernel` (no allocation per
configuration). Its first call compiles it (seconds on a fresh install), so
one-off batches (the attitude report of every ``detumbler plan``) take
:func:`base_jacobians_numpy`, the same formulas over the whole batch at once
(see that method; a test holds the two equal to 1e-12).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def base_jacobians_kernel(  # type: ignore[no-untyped-def]
    Q, rows, joint, axis_frames, body_frames, masses, inertias, moves, I0, total_mass, out
):
    """Fill ``out[b]`` (6, n) with ``-H_b^-1 H_bm`` at ``Q[b]``.

    Args:
        Q: ``(B, n)`` joint angles [rad].
        rows: ``(r, 4)`` DH rows ``(a, alpha, d, theta offset)``, eq. (1).
        joint: ``(r,)`` 0-based joint index of each row, -1 for a fixed row.
        axis_frames: ``(n,)`` frame index of each joint's axis.
        body_frames: ``(n,)`` frame index of each body.
        masses: ``(n,)`` body masses [kg].
        inertias: ``(n, 3, 3)`` body inertias in each body's frame [kg m^2].
        moves: ``(n, n)`` 1.0 where joint j moves body i (``[j, i]``).
        I0: ``(3, 3)`` platform inertia [kg m^2].
        total_mass: mass of the whole robot [kg].
        out: ``(B, 6, n)`` result.
    """
    B, n = Q.shape
    r = rows.shape[0]
    T = np.empty((r + 1, 3, 4))
    p = np.empty((n, 3))
    Ib = np.empty((n, 3, 3))
    Hb = np.empty((6, 6))
    X = np.empty((6, n))
    A = np.empty((3, 4))
    for b in range(B):
        # frames, eq. (2): T[k + 1] = T[k] A_k (rotation and translation rows only)
        for x in range(3):
            for y in range(4):
                T[0, x, y] = 1.0 if x == y else 0.0
        for k in range(r):
            a, alpha, d, th = rows[k, 0], rows[k, 1], rows[k, 2], rows[k, 3]
            if joint[k] >= 0:
                th += Q[b, joint[k]]
            ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
            A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, st * ca, st * sa, a * ct
            A[1, 0], A[1, 1], A[1, 2], A[1, 3] = -st, ct * ca, ct * sa, -a * st
            A[2, 0], A[2, 1], A[2, 2], A[2, 3] = 0.0, -sa, ca, d
            for x in range(3):
                for y in range(4):
                    acc = T[k, x, 3] if y == 3 else 0.0
                    for m in range(3):
                        acc += T[k, x, m] * A[m, y]
                    T[k + 1, x, y] = acc
        for i in range(n):
            f = body_frames[i]
            for x in range(3):
                p[i, x] = T[f, x, 3]
            for x in range(3):
                for y in range(3):
                    acc = 0.0
                    for u in range(3):
                        for v in range(3):
                            acc += T[f, x, u] * inertias[i, u, v] * T[f, y, v]
                    Ib[i, x, y] = acc
        # locked inertia H_b (rows [linear; angular], about the platform origin)
        s0x = s0y = s0z = 0.0
        for x in range(6):
            for y in range(6):
                Hb[x, y] = 0.0
        for x in range(3):
            Hb[x, x] = total_mass
            for y in range(3):
                Hb[3 + x, 3 + y] = I0[x, y]
        for i in range(n):
            m = masses[i]
            s0x += m * p[i, 0]
            s0y += m * p[i, 1]
            s0z += m * p[i, 2]
            pp = p[i, 0] ** 2 + p[i, 1] ** 2 + p[i, 2] ** 2
            for x in range(3):
                for y in range(3):
                    Hb[3 + x, 3 + y] += Ib[i, x, y] - m * p[i, x] * p[i, y]
                Hb[3 + x, 3 + x] += m * pp
        Hb[0, 4], Hb[0, 5], Hb[1, 3] = s0z, -s0y, -s0z
        Hb[1, 5], Hb[2, 3], Hb[2, 4] = s0x, s0y, -s0x
        for x in range(3):
            for y in range(3):
                Hb[3 + x, y] = -Hb[x, 3 + y]
        # coupling H_bm, column j: momentum of the bodies joint j moves at unit rate
        for j in range(n):
            f = axis_frames[j]
            zx, zy, zz = -T[f, 0, 2], -T[f, 1, 2], -T[f, 2, 2]
            ox, oy, oz = T[f, 0, 3], T[f, 1, 3], T[f, 2, 3]
            lx = ly = lz = 0.0
            hx = hy = hz = 0.0
            for i in range(n):
                w = moves[j, i] * masses[i]
                if moves[j, i] == 0.0:
                    continue
                rx, ry, rz = p[i, 0] - ox, p[i, 1] - oy, p[i, 2] - oz
                vx, vy, vz = zy * rz - zz * ry, zz * rx - zx * rz, zx * ry - zy * rx
                lx += w * vx
                ly += w * vy
                lz += w * vz
                hx += w * (p[i, 1] * vz - p[i, 2] * vy)
                hy += w * (p[i, 2] * vx - p[i, 0] * vz)
                hz += w * (p[i, 0] * vy - p[i, 1] * vx)
                c = moves[j, i]
                hx += c * (Ib[i, 0, 0] * zx + Ib[i, 0, 1] * zy + Ib[i, 0, 2] * zz)
                hy += c * (Ib[i, 1, 0] * zx + Ib[i, 1, 1] * zy + Ib[i, 1, 2] * zz)
                hz += c * (Ib[i, 2, 0] * zx + Ib[i, 2, 1] * zy + Ib[i, 2, 2] * zz)
            X[0, j], X[1, j], X[2, j] = -lx, -ly, -lz
            X[3, j], X[4, j], X[5, j] = -hx, -hy, -hz
        # solve H_b J = -H_bm in place (H_b is symmetric positive definite: no pivoting)
        for c in range(6):
            piv = Hb[c, c]
            for rr in range(c + 1, 6):
                factor = Hb[rr, c] / piv
                if factor != 0.0:
                    for cc in range(c, 6):
                        Hb[rr, cc] -= factor * Hb[c, cc]
                    for j in range(n):
                        X[rr, j] -= factor * X[c, j]
        for c in range(5, -1, -1):
            for j in range(n):
                acc = X[c, j]
                for cc in range(c + 1, 6):
                    acc -= Hb[c, cc] * out[b, cc, j]
                out[b, c, j] = acc / Hb[c, c]


def base_jacobians_numpy(  # type: ignore[no-untyped-def]
    Q, rows, joint, axis_frames, body_frames, masses, inertias, moves, I0, total_mass
):
    """:func:`base_jacobians_kernel` in numpy over the batch: returns ``out`` ``(B, 6, n)``."""
    B = Q.shape[0]
    T = np.zeros((B, rows.shape[0] + 1, 3, 4))
    T[:, 0, :, :3] = np.eye(3)
    for k, (a, alpha, d, th0) in enumerate(rows):  # frames, eq. (2): T[k + 1] = T[k] A_k
        th = th0 + (Q[:, joint[k]] if joint[k] >= 0 else np.zeros(B))
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        A = np.zeros((B, 3, 4))
        A[:, 0] = np.stack([ct, st * ca, st * sa, a * ct], axis=1)
        A[:, 1] = np.stack([-st, ct * ca, ct * sa, -a * st], axis=1)
        A[:, 2] = (0.0, -sa, ca, d)
        T[:, k + 1] = T[:, k, :, :3] @ A
        T[:, k + 1, :, 3] += T[:, k, :, 3]
    Tb = T[:, body_frames]
    R, p = Tb[..., :3], Tb[..., 3]  # (B, n, 3, 3), (B, n, 3)
    Ib = R @ inertias @ np.swapaxes(R, -1, -2)
    # locked inertia H_b (rows [linear; angular], about the platform origin)
    s0 = np.einsum("i,bix->bx", masses, p)
    pp = np.einsum("bix,bix->bi", p, p)
    Hb = np.zeros((B, 6, 6))
    Hb[:, :3, :3] = total_mass * np.eye(3)
    Hb[:, 3:, 3:] = (
        I0
        + Ib.sum(axis=1)
        - np.einsum("i,bix,biy->bxy", masses, p, p)
        + np.einsum("i,bi->b", masses, pp)[:, None, None] * np.eye(3)
    )
    sx, sy, sz = s0[:, 0], s0[:, 1], s0[:, 2]
    zero = np.zeros(B)
    skew = np.stack(
        [np.stack([zero, -sz, sy], 1), np.stack([sz, zero, -sx], 1), np.stack([-sy, sx, zero], 1)],
        axis=1,
    )
    Hb[:, :3, 3:], Hb[:, 3:, :3] = -skew, skew
    # coupling H_bm, column j: momentum of the bodies joint j moves at unit rate
    Ta = T[:, axis_frames]
    z, o = -Ta[..., 2], Ta[..., 3]  # (B, n, 3)
    v = np.cross(z[:, :, None, :], p[:, None, :, :] - o[:, :, None, :])  # [b, j, i]
    W = moves * masses[None, :]
    X = np.empty((B, 6, Q.shape[1]))
    X[:, :3] = -np.einsum("ji,bjix->bxj", W, v)
    X[:, 3:] = -(
        np.einsum("ji,bjix->bxj", W, np.cross(p[:, None, :, :], v))
        + np.einsum("ji,bixy,bjy->bxj", moves, Ib, z)
    )
    return np.linalg.solve(Hb, X)
