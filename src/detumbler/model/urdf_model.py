"""Load any URDF (and its SRDF) into Pinocchio, with errors that say what is wrong.

This is the loading half of :class:`~detumbler.planning.robot_problem.RobotProblem`:
the URDF is checked first (:mod:`detumbler.model.urdf_check`: every geometry,
the kinematic tree, the inertias, every mesh resolved inside the package
directories), Pinocchio reads the checked text, and the SRDF's links are checked
against the model, so that a bad file gives a :class:`~detumbler.errors.ModelError`
naming the link, the URI, the directories searched or the unknown links, not a
C++ message or a geometry silently dropped. Collision pairs are per geometry
object: all pairs of geometry objects on different links, minus the link pairs
the SRDF disables (every geometry of one link against every geometry of the
other), minus pairs on one joint body (they never move relative to each other).

``example-robot-data`` ships its robots as data (``share/example-robot-data``);
:data:`ROBOT_DATA` names the arms :func:`robot_data_files` finds by the names
of that package's Python loaders (``"panda"``, ``"ur5"``, ...).
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from detumbler.errors import InvalidInputError, ModelError
from detumbler.model.urdf_check import CheckedUrdf, checked_urdf, read_xml, ros_package_path
from detumbler.model.urdf_check import resolve_mesh as resolve_mesh

__all__ = [
    "ROBOT_DATA",
    "RobotData",
    "UrdfModels",
    "build_checked",
    "load_urdf_models",
    "robot_data_files",
    "robot_data_share",
]


@dataclass(frozen=True)
class RobotData:
    """An arm of example-robot-data.

    Attributes:
        urdf: URDF path below ``robots/``.
        srdf: SRDF path below ``robots/``.
        joints: the arm's joints (planned by default; the rest are held).
        pose: name of the SRDF group state used for held joints.
    """

    urdf: str
    srdf: str
    joints: tuple[str, ...]
    pose: str


def _numbered(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(1, n + 1))


_UR = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)

#: example-robot-data arms by loader name.
ROBOT_DATA: dict[str, RobotData] = {
    "panda": RobotData(
        "panda_description/urdf/panda.urdf",
        "panda_description/srdf/panda.srdf",
        _numbered("panda_joint", 7),
        "default",
    ),
    "ur5": RobotData("ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", _UR, ""),
    "ur5_limited": RobotData(
        "ur_description/urdf/ur5_joint_limited_robot.urdf",
        "ur_description/srdf/ur5_joint_limited_robot.srdf",
        _UR,
        "",
    ),
    "xarm7": RobotData(
        "xarm_description/urdf/xarm7.urdf",
        "xarm_description/srdf/xarm7.srdf",
        _numbered("joint", 7),
        "",
    ),
}


def robot_data_share() -> Path:
    """The ``share`` folder holding ``example-robot-data/robots`` (a package dir).

    Raises:
        ModelError: example-robot-data is not installed.
    """
    try:
        files = importlib.metadata.distribution("example-robot-data").files or []
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError(
            "example-robot-data is not installed (pip install example-robot-data)"
        ) from exc
    for f in files:
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            located = Path(str(f.locate()))
            while located.name != "example-robot-data":
                located = located.parent
            return located.parent
    raise ModelError("example-robot-data is installed but holds no robots/ folder")


def robot_data_files(name: str) -> tuple[Path, Path, Path]:
    """URDF, SRDF and package dir of the example-robot-data arm ``name``.

    Raises:
        InvalidInputError: an unknown name; the message lists the known ones.
        ModelError: example-robot-data is not installed or lacks the files.
    """
    if name not in ROBOT_DATA:
        raise InvalidInputError(
            f"unknown example-robot-data arm {name!r}; known: {', '.join(sorted(ROBOT_DATA))}"
        )
    share = robot_data_share()
    robots = share / "example-robot-data" / "robots"
    entry = ROBOT_DATA[name]
    urdf, srdf = robots / entry.urdf, robots / entry.srdf
    for path in (urdf, srdf):
        if not path.is_file():
            raise ModelError(f"example-robot-data lacks {path}")
    return urdf, srdf, share


@dataclass(frozen=True)
class UrdfModels:
    """Pinocchio models of one URDF.

    Attributes:
        model: ``pin.Model``.
        collision_model: ``pin.GeometryModel`` with its collision pairs set.
        visual_model: ``pin.GeometryModel`` of the visual elements.
        urdf: the URDF path.
        srdf: the SRDF path, or ``None``.
        package_dirs: directories searched for ``package://`` URIs.
        disabled_pairs: link pairs the SRDF disables, with its reason.
        xml: the checked URDF text Pinocchio read (mesh URIs replaced by
            their files), for building more models of the same robot.
    """

    model: Any
    collision_model: Any
    visual_model: Any
    urdf: Path
    srdf: Path | None
    package_dirs: tuple[Path, ...]
    disabled_pairs: tuple[tuple[str, str, str], ...]
    xml: str = ""


def _parse(path: Path, kind: str) -> ET.Element:
    return read_xml(path, kind)


def srdf_disabled_pairs(srdf: Path, links: Sequence[str]) -> tuple[tuple[str, str, str], ...]:
    """The SRDF's ``disable_collisions`` entries ``(link1, link2, reason)``.

    Raises:
        ModelError: malformed SRDF, or an entry naming a link the model lacks
            (the message lists the model's links).
    """
    root = _parse(srdf, "SRDF")
    known = set(links)
    out = []
    for el in root.findall("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        unknown = [x for x in (a, b) if x not in known]
        if unknown:
            raise ModelError(
                f"SRDF {srdf} disables collisions of unknown link(s) {unknown}; "
                f"the URDF's links: {sorted(known)}"
            )
        out.append((str(a), str(b), el.get("reason", "")))
    return tuple(out)


def set_collision_pairs(model: Any, gmodel: Any, disabled: Sequence[tuple[str, str, str]]) -> None:
    """All geometry pairs on different joint bodies, minus SRDF-disabled link pairs.

    Pinocchio's pairs are per geometry object; a link pair the SRDF disables
    removes every pair of the two links' geometries. Geometries on one joint
    body never move relative to each other and are not paired.
    """
    import pinocchio as pin

    off = {frozenset((a, b)) for a, b, _ in disabled}
    objs = list(gmodel.geometryObjects)
    link = [model.frames[g.parentFrame].name for g in objs]
    gmodel.removeAllCollisionPairs()
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            if objs[i].parentJoint == objs[j].parentJoint:
                continue
            if frozenset((link[i], link[j])) in off:
                continue
            gmodel.addCollisionPair(pin.CollisionPair(i, j))


def load_urdf_models(
    urdf: str | Path,
    srdf: str | Path | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> UrdfModels:
    """Check and load a URDF and its SRDF.

    The URDF is checked first (:func:`~detumbler.model.urdf_check.checked_urdf`:
    sizes, shapes, the kinematic tree, inertias, meshes) and Pinocchio reads
    the checked text, so it loads the files that were checked; afterwards every
    ``<collision>`` and ``<visual>`` must have its geometry object. Capsules
    are loaded as coal ``Capsule`` s.

    Args:
        urdf: the URDF file.
        srdf: an SRDF whose ``disable_collisions`` are honoured pair by pair;
            ``None`` checks every pair of geometries on different bodies.
        package_dirs: folders that hold the packages of ``package://`` URIs;
            the folders of ``ROS_PACKAGE_PATH`` are searched after them.
            Meshes must lie inside these folders or the URDF's own.

    Returns:
        :class:`UrdfModels`.

    Raises:
        ModelError: a missing, malformed or refused URDF/SRDF (the message
            names the link and element), a mesh that cannot be found or lies
            outside the folders allowed, an SRDF naming unknown links, or a
            URDF Pinocchio rejects.
    """
    import pinocchio as pin

    path = Path(urdf)
    dirs = tuple(Path(d) for d in package_dirs) + ros_package_path()
    model, collision, visual, xml = build_checked(path, dirs)
    srdf_path = Path(srdf) if srdf is not None else None
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    disabled = srdf_disabled_pairs(srdf_path, links) if srdf_path is not None else ()
    set_collision_pairs(model, collision, disabled)
    return UrdfModels(model, collision, visual, path, srdf_path, dirs, disabled, xml)


def build_checked(
    path: Path, package_dirs: Sequence[Path], root_joint: Any = None
) -> tuple[Any, Any, Any, str]:
    """Pinocchio's model, collision and visual models of a checked URDF, and its text.

    Args:
        path: the URDF file.
        package_dirs: the folders meshes are searched (and must lie) in.
        root_joint: a ``pin.JointModel`` to put the robot on, or ``None``.

    Returns:
        ``(model, collision_model, visual_model, xml)``: no pairs set yet;
        ``xml`` is the checked text Pinocchio read.

    Raises:
        ModelError: see :func:`~detumbler.model.urdf_check.checked_urdf`, or
            a URDF Pinocchio rejects, or an element Pinocchio did not load.
    """
    import pinocchio as pin

    checked = checked_urdf(path, package_dirs)
    xml = checked.text()
    str_dirs = [str(d) for d in package_dirs]
    try:
        if root_joint is None:
            model = pin.buildModelFromXML(xml)
        else:
            model = pin.buildModelFromXML(xml, root_joint)
        collision = pin.buildGeomFromUrdfString(model, xml, pin.COLLISION, package_dirs=str_dirs)
        visual = pin.buildGeomFromUrdfString(model, xml, pin.VISUAL, package_dirs=str_dirs)
    except (ValueError, RuntimeError, OSError) as exc:
        raise ModelError(f"cannot load URDF {path}: {exc}") from exc
    for kind, gmodel, counts in (
        ("collision", collision, checked.collisions),
        ("visual", visual, checked.visuals),
    ):
        per_link = _objects_per_link(model, gmodel)
        _check_counts(path, kind, per_link, counts)
        _load_capsules(checked, kind, per_link)
    return model, collision, visual, xml


def _objects_per_link(model: Any, gmodel: Any) -> dict[str, list[Any]]:
    """The geometry objects of each link, in the order of its elements."""
    out: dict[str, list[Any]] = {}
    for obj in gmodel.geometryObjects:
        out.setdefault(str(model.frames[obj.parentFrame].name), []).append(obj)
    return out


def _check_counts(
    path: Path, kind: str, per_link: dict[str, list[Any]], counts: dict[str, int]
) -> None:
    """Every ``<kind>`` element of the file has its geometry object."""
    lost = {
        link: (n, len(per_link.get(link, [])))
        for link, n in counts.items()
        if n != len(per_link.get(link, []))
    }
    if lost:
        shown = ", ".join(
            f"link {k!r} has {n} in the file, {m} loaded" for k, (n, m) in lost.items()
        )
        raise ModelError(
            f"URDF {path}: Pinocchio did not load every <{kind}> element ({shown}); "
            "nothing is dropped silently"
        )


def _load_capsules(checked: CheckedUrdf, kind: str, per_link: dict[str, list[Any]]) -> None:
    """Turn the cylinders that stand in for capsules into coal capsules."""
    import coal

    for capsule_kind, link, index in checked.capsules:
        if capsule_kind != kind:
            continue
        obj = per_link[link][index]
        cylinder = obj.geometry
        obj.geometry = coal.Capsule(float(cylinder.radius), 2.0 * float(cylinder.halfLength))
        obj.meshPath = "CAPSULE"


def srdf_pose(srdf: Path, name: str) -> dict[str, float]:
    """Joint values of the SRDF group state ``name`` (``{}`` when absent)."""
    root = _parse(srdf, "SRDF")
    for state in root.findall("group_state"):
        if state.get("name") == name:
            return {str(j.get("name")): float(j.get("value", "0")) for j in state.findall("joint")}
    return {}
