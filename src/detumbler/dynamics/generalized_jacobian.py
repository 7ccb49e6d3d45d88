"""The generalized Jacobian of a free-floating robot: platform twist per joint rate.

With no external force and zero total momentum, the free-flyer's momentum
condition ``M_bb v_b + M_ba qd = 0`` (the base rows of the floating mass
matrix, Pinocchio's ``crba``) makes the platform twist linear in the joint
rates::

    v_b = J_b(q) qd,    J_b(q) = -M_bb(q)^-1 M_ba(q)

``J_b`` is ``(6, n)``, rows ``[v; omega]``: the linear velocity [m/s] of the
platform frame's origin and the platform's angular velocity [rad/s], both in
the *platform* frame (Pinocchio's free-flyer velocity is local), per joint
rate [rad/s]. It depends on the joint angles only, not on the platform's pose,
so the platform's rotation along a path depends on the path's geometry and
not on its timing (and is path-dependent: the momentum condition is not
integrable).

Two independent routes, cross-checked in the tests:

* :func:`pinocchio_base_jacobian` for any Pinocchio model with a free-flyer
  root (from ``crba``), and :func:`centroidal_base_jacobian` from the
  centroidal momentum matrix (``ccrba``, ``A_g v = 0``);
* :meth:`detumbler.dynamics.lagrangian_floating.FloatingLagrangianArm.base_jacobians`
  for detumbler's arm, hand-derived and batched (:func:`paper_base_jacobians`).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_states, as_vector
from detumbler.errors import ModelError
from detumbler.params import PAPER, RobotParameters

Array = NDArray[np.float64]
BatchJacobian = Callable[[Array], Array]
"""``(n, nj) -> (n, 6, nj)``: platform twist per joint rate at many joint configurations."""

NV_BASE = 6


def check_free_flyer(model: Any) -> int:
    """Number of joint velocities after a free-flyer root; raises if there is no such root.

    Raises:
        ModelError: the model's first joint is not a free flyer (``nq`` 7, ``nv`` 6).
    """
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        first = model.joints[1].shortname() if model.njoints > 1 else "none"
        raise ModelError(
            "the generalized Jacobian needs a model whose first joint is a free flyer "
            f"(load_robot('floating'), or pin.JointModelFreeFlyer() as root), got {first}"
        )
    return int(model.nv) - NV_BASE


def pinocchio_base_jacobian(model: Any, data: Any, q: ArrayLike) -> Array:
    """Generalized Jacobian ``J_b = -M_bb^-1 M_ba`` of any free-flyer model (``crba``).

    Args:
        model: ``pin.Model`` whose first joint is a free flyer.
        data: its ``pin.Data``.
        q: configuration ``(nq,)`` (free-flyer pose then joint angles); the
            result does not depend on the pose.

    Returns:
        ``(6, nv - 6)`` array, rows ``[v; omega]`` in the platform frame.

    Raises:
        ModelError: no free-flyer root.
        InvalidInputError: ``q`` is not a finite ``(nq,)`` vector.
    """
    import pinocchio as pin

    check_free_flyer(model)
    qv = as_vector("q", q, model.nq)
    M = np.asarray(pin.crba(model, data, qv))
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    J: Array = -np.linalg.solve(M[:NV_BASE, :NV_BASE], M[:NV_BASE, NV_BASE:])
    return J


def centroidal_base_jacobian(model: Any, data: Any, q: ArrayLike) -> Array:
    """Generalized Jacobian from the centroidal momentum matrix: ``A_g [v_b; qd] = 0``.

    The same quantity as :func:`pinocchio_base_jacobian` by another route
    (Pinocchio's ``ccrba``), for cross-checks.

    Returns:
        ``(6, nv - 6)`` array, rows ``[v; omega]`` in the platform frame.
    """
    import pinocchio as pin

    check_free_flyer(model)
    qv = as_vector("q", q, model.nq)
    Ag = np.asarray(pin.ccrba(model, data, qv, np.zeros(model.nv)))
    J: Array = -np.linalg.solve(Ag[:, :NV_BASE], Ag[:, NV_BASE:])
    return J


def pinocchio_base_jacobians(model: Any, data: Any | None = None) -> BatchJacobian:
    """Batch function ``(n, nv - 6) -> (n, 6, nv - 6)`` of :func:`pinocchio_base_jacobian`.

    For robots other than detumbler's arm (any free-flyer URDF); one ``crba``
    per configuration. The pose entries of ``q`` are set to the neutral pose
    (the Jacobian does not depend on them). Joints after the root must have
    one angle per rate (no continuous joints, whose ``nq`` is 2).

    Raises:
        ModelError: no free-flyer root, or joints with ``nq != nv``.
    """
    import pinocchio as pin

    nj = check_free_flyer(model)
    if model.nq - 7 != nj:
        raise ModelError(
            f"pinocchio_base_jacobians needs one angle per joint rate after the free flyer; "
            f"the model has nq = {model.nq}, nv = {model.nv}"
        )
    d = model.createData() if data is None else data
    neutral = np.asarray(pin.neutral(model))

    def jacobians(Q: Array) -> Array:
        A = as_states("Q", Q, nj)
        out = np.empty((A.shape[0], NV_BASE, nj))
        q = neutral.copy()
        for i, row in enumerate(A):
            q[7:] = row
            out[i] = pinocchio_base_jacobian(model, d, q)
        return out

    return jacobians


@cache
def _paper_arm(params: RobotParameters) -> Any:
    from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm

    return FloatingLagrangianArm(params)


def paper_base_jacobians(
    Q6: Array, *, compiled: bool = True, params: RobotParameters = PAPER
) -> Array:
    """Hand-derived generalized Jacobians of detumbler's arm, batched.

    Args:
        Q6: ``(n, 6)`` joint angles [rad].
        compiled: numba (for many calls) or numpy (for a one-off batch, no
            compiling); see :meth:`FloatingLagrangianArm.base_jacobians
            <detumbler.dynamics.lagrangian_floating.FloatingLagrangianArm.base_jacobians>`.
        params: the robot's masses, inertias and panel placement (default:
            the paper's, panels at +-1.8 m), e.g.
            ``PAPER.with_platform(inertia_scale=1.2)``.

    Returns:
        ``(n, 6, 6)`` array, rows ``[v; omega]`` in the platform frame.
    """
    J: Array = _paper_arm(params).base_jacobians(Q6, compiled=compiled)
    return J
