"""Load the robot into Pinocchio: kinematics, dynamics, collision and visual models.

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

from detumbler._checks import choice
from detumbler.errors import ModelError
from detumbler.model.urdfgen import ARM_JOINTS, TIP_FRAME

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


def _models_from_text(urdf_text: str, root_joint: Any) -> tuple[Any, Any, Any]:
    """Build (model, collision_model, visual_model) from URDF text."""

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "robot.urdf")
        Path(path).write_text(urdf_text)
        return _models_from_file(Path(path), root_joint)


def _models_from_file(path: Path, root_joint: Any) -> tuple[Any, Any, Any]:
    import pinocchio as pin

    try:
        if root_joint is None:
            model = pin.buildModelFromUrdf(str(path))
        else:
            model = pin.buildModelFromUrdf(str(path), root_joint)
        collision = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION)
        visual = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL)
    except (ValueError, RuntimeError, OSError) as exc:
        raise ModelError(f"cannot load URDF {path}: {exc}") from exc
    return model, collision, visual


def load_robot(base: str = "fixed", urdf: str | Path | None = None) -> Robot:
    """Load the detumbling robot into Pinocchio.

    Args:
        base: ``"fixed"`` (platform fixed in space, the paper's model) or
            ``"floating"`` (a free-flyer root carrying platform and panels).
        urdf: another URDF with the same joint names; default: the packaged one.

    Returns:
        A :class:`Robot`. Without gravity (orbit): ``model.gravity`` is zero.

    Raises:
        InvalidInputError: unknown ``base``.
        ModelError: the URDF cannot be read or lacks the arm's joints.
    """
    import pinocchio as pin

    choice("base", base, BASES)
    path = Path(urdf) if urdf is not None else urdf_path()
    if not path.is_file():
        raise ModelError(f"URDF not found: {path}")
    root = pin.JointModelFreeFlyer() if base == "floating" else None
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
