"""Load the robot into Pinocchio: kinematics, dynamics, collision and visual models.

:class:`Robot` also completes arm angles to a full configuration and runs the
forward kinematics the viewer and tests need (brush-tip positions, geometry
placements). pinocchio ships no type stubs, so its objects are typed ``Any``.

The URDF and SRDF ship in the data package ``detumbler_urdf`` (``urdf/`` in the
repository) and are found through :mod:`importlib.resources`, never relative to
the working directory.
"""

from __future__ import annotations

import logging
import os
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import choice
from detumbler.errors import InvalidInputError, ModelError
from detumbler.model.urdfgen import ARM_JOINTS, TIP_FRAME
from detumbler.params import RobotParameters, lock_wrist

__all__ = ["ARM_JOINTS", "BASES", "TIP_FRAME", "Robot", "load_robot", "srdf_path", "urdf_path"]

log = logging.getLogger(__name__)

BASES = ("fixed", "floating")
"""Base models :func:`load_robot` builds: the paper's fixed platform or a free flyer."""


def urdf_path() -> Path:
    """Path of the packaged ``detumbler.urdf``."""
    return Path(str(resources.files("detumbler_urdf").joinpath("detumbler.urdf")))


def srdf_path() -> Path:
    """Path of the packaged ``detumbler.srdf`` (disabled collision pairs, stowed pose)."""
    return Path(str(resources.files("detumbler_urdf").joinpath("detumbler.srdf")))


@dataclass(frozen=True)
class Robot:
    """The robot as Pinocchio models.

    The dataclass is frozen; ``data`` is Pinocchio's mutable work space, which
    the kinematics methods below overwrite (as every Pinocchio algorithm does).

    Attributes:
        model: kinematic and dynamic model (``pin.Model``).
        data: its work space (``pin.Data``).
        collision_model: collision geometry (``pin.GeometryModel``) with the
            SRDF's disabled pairs removed.
        visual_model: visual geometry (``pin.GeometryModel``).
        base: ``"fixed"`` or ``"floating"``.
        urdf: path of the URDF the models came from.
    """

    model: Any
    data: Any
    collision_model: Any
    visual_model: Any
    base: str
    urdf: Path

    @property
    def arm_q_slice(self) -> slice:
        """Slice of the arm's six joint angles in ``q`` (after the free-flyer, if any)."""
        start = 7 if self.base == "floating" else 0
        return slice(start, start + 6)

    @property
    def arm_v_slice(self) -> slice:
        """Slice of the arm's six joint velocities in ``v``."""
        start = 6 if self.base == "floating" else 0
        return slice(start, start + 6)

    def neutral(self) -> np.ndarray:
        """Neutral configuration ``q`` (``(nq,)``; unit quaternion for the floating base)."""
        import pinocchio as pin

        return np.asarray(pin.neutral(self.model))

    def full_q(self, q: ArrayLike) -> NDArray[np.float64]:
        """Complete arm angles to a full configuration of the model.

        Args:
            q: the six arm angles ``(6,)`` [rad]; or ``(3,)`` (q1, q2, q3) with
                the wrist locked at (q4, q5, q6) = (0, pi/2, 0), eq. (26); or all
                ``nq`` entries of the model. The rest of ``q`` (a floating base)
                is taken from :meth:`neutral`.

        Returns:
            ``(nq,)`` array [rad] (a free flyer's entries in [m] and a unit quaternion).

        Raises:
            InvalidInputError: ``q`` has another length or non-finite entries.
        """
        arr = np.asarray(q, dtype=float).reshape(-1)
        nq = self.model.nq
        if arr.shape[0] == nq and nq != 6:
            full = arr
        elif arr.shape[0] in (3, 6):
            arm = lock_wrist(arr) if arr.shape[0] == 3 else arr
            full = self.neutral()
            full[self.arm_q_slice] = arm
        else:
            raise InvalidInputError(
                f"q must hold the 6 arm joint angles [rad] (or q1, q2, q3 with the wrist "
                f"locked, or all {nq} entries of the model), got {arr.shape[0]} values"
            )
        if not np.all(np.isfinite(full)):
            raise InvalidInputError(f"q must be finite, got {arr.tolist()}")
        return full

    def tip_positions(self, Q: ArrayLike) -> NDArray[np.float64]:
        """Brush-tip positions (frame :data:`TIP_FRAME`) in the world frame.

        The world frame is the platform frame: the fixed base, or the free
        flyer at :meth:`neutral`.

        Args:
            Q: ``(n, 6)`` arm angles [rad], ``(n, 3)`` with the wrist locked
                (eq. 26), or anything :meth:`full_q` takes per row; one
                configuration may be given as a ``(6,)`` or ``(3,)`` vector.

        Returns:
            ``(n, 3)`` array [m].

        Raises:
            InvalidInputError: a row :meth:`full_q` rejects.
        """
        import pinocchio as pin

        tip_id = self.model.getFrameId(TIP_FRAME)
        rows = np.atleast_2d(np.asarray(Q, dtype=float))
        out = np.empty((rows.shape[0], 3))
        for i, row in enumerate(rows):
            pin.framesForwardKinematics(self.model, self.data, self.full_q(row))
            out[i] = self.data.oMf[tip_id].translation
        return out

    def geometry_placements(
        self, q: ArrayLike, geometry_model: Any, geometry_data: Any = None
    ) -> list[NDArray[np.float64]]:
        """World placements of every object of a geometry model at ``q``.

        Args:
            q: a configuration as :meth:`full_q` takes it [rad].
            geometry_model: :attr:`visual_model`, :attr:`collision_model` or
                another ``pin.GeometryModel`` of this model.
            geometry_data: its work space (``pin.GeometryData``), reused by
                callers that ask often; a fresh one when omitted.

        Returns:
            One ``(4, 4)`` homogeneous transform [m] per geometry object, in
            the order of ``geometry_model.geometryObjects``.

        Raises:
            InvalidInputError: a ``q`` :meth:`full_q` rejects.
        """
        import pinocchio as pin

        full = self.full_q(q)
        gdata = geometry_data if geometry_data is not None else pin.GeometryData(geometry_model)
        pin.forwardKinematics(self.model, self.data, full)
        pin.updateGeometryPlacements(self.model, self.data, geometry_model, gdata)
        return [np.asarray(M.homogeneous) for M in gdata.oMg]


def _models_from_text(urdf_text: str, root_joint: Any) -> tuple[Any, Any, Any]:
    """Build (model, collision_model, visual_model) from URDF text."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "robot.urdf")
        Path(path).write_text(urdf_text)
        return _models_from_file(Path(path), root_joint)


def _models_from_file(path: Path, root_joint: Any) -> tuple[Any, Any, Any]:
    # Checked like any URDF (detumbler.model.urdf_check): nothing dropped silently.
    from detumbler.model.urdf_model import build_checked

    model, collision, visual, _ = build_checked(path, (), root_joint)
    return model, collision, visual


def load_robot(
    base: str = "fixed", urdf: str | Path | None = None, params: RobotParameters | None = None
) -> Robot:
    """Load the detumbling robot into Pinocchio.

    Args:
        base: ``"fixed"`` (platform fixed in space, the paper's model) or
            ``"floating"`` (a free-flyer root carrying platform and panels).
        urdf: another URDF with the same joint names; default: the packaged one.
        params: other masses, inertias or panel placement (e.g.
            ``PAPER.with_platform(panel_offset=2.5)``): the URDF is generated
            from them (:func:`detumbler.model.urdfgen.build_urdf`) instead of
            read; the packaged SRDF's disabled collision pairs are kept. Not
            with ``urdf``.

    Returns:
        A :class:`Robot`. Without gravity (orbit): ``model.gravity`` is zero.

    Raises:
        InvalidInputError: unknown ``base``, or both ``urdf`` and ``params``.
        ModelError: the URDF cannot be read or lacks the arm's joints.
    """
    import pinocchio as pin

    choice("base", base, BASES)
    if urdf is not None and params is not None:
        raise InvalidInputError("give urdf= or params=, not both")
    path = Path(urdf) if urdf is not None else urdf_path()
    if params is None and not path.is_file():
        raise ModelError(f"URDF not found: {path}")
    root = pin.JointModelFreeFlyer() if base == "floating" else None
    if params is not None:
        from detumbler.model.urdfgen import build_urdf

        model, collision, visual = _models_from_text(build_urdf(params), root)
    else:
        model, collision, visual = _models_from_file(path, root)
    names = list(model.names)
    missing = [j for j in ARM_JOINTS if j not in names]
    if missing:
        raise ModelError(f"URDF {path} lacks arm joints {missing}; expected {list(ARM_JOINTS)}")
    model.gravity.linear[:] = 0.0
    collision.addAllCollisionPairs()
    srdf = srdf_path() if urdf is None else path.with_suffix(".srdf")
    if srdf.is_file():
        pin.removeCollisionPairs(model, collision, str(srdf))
    else:
        log.warning("no SRDF beside %s: every collision pair is checked", path)
    return Robot(model, model.createData(), collision, visual, base, path)
