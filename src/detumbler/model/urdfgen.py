"""Generate the robot's URDF and SRDF from the DH table and the mass table.

``python -m detumbler.model.urdfgen [DIR]`` writes ``detumbler.urdf`` and
``detumbler.srdf`` (default: the package's ``urdf`` folder, ``urdf/`` in the
repository). The committed files must equal what this writes; a test checks.

Each DH row ``A(theta) = Rz'(q + theta0) Tz(d) Tx(a) Rx'(alpha)`` (eq. 1, with
``Rz'(x) = Rz(-x)``, ``Rx'(x) = Rx(-x)``) becomes, for a joint row ``j``:
a revolute ``joint_j`` (origin ``Rz(-theta0)``, axis ``-z``) into ``link_j``,
then a fixed joint into ``frame_j`` with origin ``Tz(d) Tx(a) Rx(-alpha)``.
A fixed row becomes one fixed joint into ``frame_i``. Body ``j``'s 10 kg sit at
the origin of frame ``j`` (DESIGN.md), so ``link_j``'s inertial is placed there.
"""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from detumbler.errors import ModelError
from detumbler.model.dh import PAPER_ROWS, DHRow, dh_transform
from detumbler.params import PAPER, STOWED, RobotParameters

ROBOT_NAME = "detumbler"
TIP_FRAME = "brush_tip"
"""Name of the brush-tip frame (the last DH frame) in the URDF."""
ARM_JOINTS = tuple(f"joint_{j}" for j in range(1, 7))
"""Names of the arm's revolute joints in the URDF, q1..q6."""

COLOURS = {
    "platform": (0.85, 0.65, 0.13, 1.0),
    "panel": (0.10, 0.25, 0.70, 1.0),
    "joint": (0.55, 0.57, 0.60, 1.0),
    "link": (0.92, 0.92, 0.92, 1.0),
    "brush": (0.95, 0.40, 0.05, 1.0),
}


def _f(x: float) -> str:
    # repr gives the shortest string that round-trips exactly; -0.0 reads as 0.
    return repr(float(x) + 0.0)


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


Vec3 = tuple[float, float, float]
ZERO3: Vec3 = (0.0, 0.0, 0.0)


def _origin(parent: ET.Element, xyz: Vec3, rpy: Vec3) -> None:
    ET.SubElement(parent, "origin", xyz=_v(*xyz), rpy=_v(*rpy))


def _shape(
    link: ET.Element,
    kind: str,
    geometry: tuple[str, dict[str, str]],
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
    name: str = "",
) -> None:
    """Add the same geometry as ``<visual>`` and ``<collision>``."""
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag, name=name) if name else ET.SubElement(link, tag)
        _origin(el, xyz, rpy)
        geom = ET.SubElement(el, "geometry")
        ET.SubElement(geom, geometry[0], attrib=geometry[1])
        if tag == "visual":
            ET.SubElement(el, "material", name=kind)


def _inertial(
    link: ET.Element,
    mass: float,
    moments: tuple[float, float, float],
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> None:
    el = ET.SubElement(link, "inertial")
    _origin(el, xyz, rpy)
    ET.SubElement(el, "mass", value=_f(mass))
    ixx, iyy, izz = moments
    ET.SubElement(el, "inertia", ixx=_f(ixx), ixy="0", ixz="0", iyy=_f(iyy), iyz="0", izz=_f(izz))


def _box(size: tuple[float, float, float]) -> tuple[str, dict[str, str]]:
    return "box", {"size": _v(*size)}


def _cylinder(radius: float, length: float) -> tuple[str, dict[str, str]]:
    return "cylinder", {"radius": _f(radius), "length": _f(length)}


def _fixed(robot: ET.Element, name: str, parent: str, child: str, xyz: Vec3, rpy: Vec3) -> None:
    j = ET.SubElement(robot, "joint", name=name, type="fixed")
    _origin(j, xyz, rpy)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)


def _row_offset(row: DHRow) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Origin of ``Tz(d) Tx(a) Rx(-alpha)`` as (xyz, rpy)."""
    return (row.a, 0.0, row.d), (-row.alpha, 0.0, 0.0)


def _brush_length(tail: tuple[DHRow, ...]) -> float:
    """Length [m] of the fixed rows after the last joint, which must point along z."""
    T = np.eye(4)
    for row in tail:
        T = T @ dh_transform(row.a, row.alpha, row.d, row.theta)
    p = T[:3, 3]
    if np.linalg.norm(p[:2]) > 1e-12 or p[2] <= 0.0:
        raise ModelError(f"the brush (rows after the last joint) must extend along +z, got {p}")
    return float(p[2])


def build_urdf(params: RobotParameters = PAPER, rows: tuple[DHRow, ...] = PAPER_ROWS) -> str:
    """Return the URDF text of the robot.

    Args:
        params: masses, inertias and geometry.
        rows: the DH table (default: the paper's table 5).

    Returns:
        The URDF document as a string (deterministic: same input, same bytes).
    """
    robot = ET.Element("robot", name=ROBOT_NAME)
    for kind, rgba in COLOURS.items():
        ET.SubElement(ET.SubElement(robot, "material", name=kind), "color", rgba=_v(*rgba))

    platform = ET.SubElement(robot, "link", name="platform")
    _inertial(platform, params.platform_mass, params.platform_inertia)
    s = params.platform_size
    _shape(platform, "platform", _box((s, s, s)))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        name = f"panel_{side}"
        panel = ET.SubElement(robot, "link", name=name)
        _inertial(panel, params.panel_mass, params.panel_inertia)
        _shape(panel, "panel", _box(params.panel_size))
        _fixed(
            robot,
            f"platform_to_{name}",
            "platform",
            name,
            (0.0, sign * params.panel_offset, 0.0),
            (0.0, 0.0, 0.0),
        )

    parent = "platform"
    for i, row in enumerate(rows):
        frame = f"frame_{i}"
        if row.joint is None:
            ct, st = math.cos(row.theta), math.sin(row.theta)
            ET.SubElement(robot, "link", name=frame)
            _fixed(
                robot,
                f"row_{i}",
                parent,
                frame,
                (row.a * ct, -row.a * st, row.d),
                (-row.alpha, 0.0, -row.theta),
            )
            parent = frame
            continue
        j = row.joint
        link = ET.SubElement(robot, "link", name=f"link_{j}")
        xyz, rpy = _row_offset(row)
        _inertial(link, params.body_mass, (params.body_inertia,) * 3, xyz, rpy)
        _shape(
            link,
            "joint",
            _cylinder(params.joint_radius, params.joint_length),
            name=f"joint_{j}_housing",
        )
        if row.a > 0.0:
            # Link tube from this joint to the next frame's origin, along x, in a
            # massless link of its own rigidly attached to link_j: SRDF pairs are
            # per link, and one geometry per link makes them per geometry.
            tube = ET.SubElement(robot, "link", name=f"tube_{j}")
            _shape(
                tube,
                "link",
                _cylinder(params.link_radius, row.a),
                (row.a / 2, 0.0, 0.0),
                (0.0, math.pi / 2, 0.0),
                name=f"tube_{j}",
            )
            _fixed(robot, f"link_{j}_to_tube_{j}", f"link_{j}", f"tube_{j}", ZERO3, ZERO3)
        joint = ET.SubElement(robot, "joint", name=ARM_JOINTS[j - 1], type="revolute")
        _origin(joint, (0.0, 0.0, 0.0), (0.0, 0.0, -row.theta))
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=f"link_{j}")
        ET.SubElement(joint, "axis", xyz="0 0 -1")
        ET.SubElement(
            joint, "limit", lower=_f(-math.pi), upper=_f(math.pi), effort="10", velocity="1"
        )
        ET.SubElement(robot, "link", name=frame)
        _fixed(robot, f"row_{i}", f"link_{j}", frame, xyz, rpy)
        parent = frame

    # The brush is a massless tube along z of the last joint's frame, d7 long. Its
    # first joint_radius lies inside the wrist housings and is left to them, so
    # that the brush does not count as touching the housings it is mounted in.
    last_row = max(i for i, r in enumerate(rows) if r.joint is not None)
    last_joint_frame = f"frame_{last_row}"
    brush_length = _brush_length(rows[last_row + 1 :])
    brush = ET.SubElement(robot, "link", name="brush")
    exposed = brush_length - params.joint_radius
    centre = params.joint_radius + exposed / 2
    _shape(
        brush, "brush", _cylinder(params.brush_radius, exposed), (0.0, 0.0, centre), name="brush"
    )
    _fixed(robot, "brush_mount", last_joint_frame, "brush", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    ET.SubElement(robot, "link", name=TIP_FRAME)
    _fixed(robot, "tip", parent, TIP_FRAME, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    return _document(
        robot,
        "Generated by detumbler.model.urdfgen from the paper's DH table (table 5) and\n"
        "     mass table (table 4). Do not edit: run `python -m detumbler.model.urdfgen`.",
    )


PENETRATION_TOLERANCE = 1e-3
"""Overlap [m] below which two bodies count as touching, not colliding.

The paper's geometry rests the shoulder and elbow housings (r = 0.15 m) exactly
on the deck (d0 - 0.8 m = 0.15 m) at q2 = 0, so exact contact must be valid.
"""

WRIST_ASSEMBLY = frozenset({"link_4", "link_5", "link_6", "brush"})
"""Links of the spherical wrist and the brush mounted in it."""

BASE_LINKS = frozenset({"platform", "panel_left", "panel_right"})
"""Links fixed to the platform: their pairs are only dropped when adjacent."""


def geometry_parents(urdf_text: str) -> dict[str, str]:
    """Each link with collision geometry mapped to its nearest ancestor with geometry.

    MoveIt's ``Adjacent``: a link and its parent in the link tree, skipping
    links without collision geometry (here the DH ``frame_i`` links).
    """
    root = ET.fromstring(urdf_text)
    parent: dict[str | None, str | None] = {}
    for joint in root.iter("joint"):
        child_el, parent_el = joint.find("child"), joint.find("parent")
        if child_el is not None and parent_el is not None:
            parent[child_el.get("link")] = parent_el.get("link")
    solid = {link.get("name") for link in root.iter("link") if link.find("collision") is not None}
    out: dict[str, str] = {}
    for link in solid:
        up = parent.get(link)
        while up is not None and up not in solid:
            up = parent.get(up)
        if link is not None and up is not None:
            out[str(link)] = str(up)
    return out


def build_srdf(urdf_text: str, samples: int = 2000, seed: int = 0) -> str:
    """Return an SRDF that disables collision pairs the way MoveIt's setup assistant does.

    Every link carries at most one collision geometry (the tubes have links of
    their own), so the SRDF's link pairs are geometry pairs. A pair is disabled
    with MoveIt's reason names, as MoveIt means them:

    * ``Adjacent``: parent and child in the link tree (links without geometry
      skipped, :func:`geometry_parents`), e.g. a housing and its tube;
    * ``Always``: in collision in every one of ``samples`` random
      configurations; here structural contacts: a tube ends at the centre of
      the next housing (L1 at the elbow, L2 at the wrist centre), and the
      three wrist housings share one centre;
    * ``Default``: in contact in the default pose, which is the paper's stowed
      start: with no lateral DH offsets the folded L2 lies on L1 and the wrist
      housings and the brush's root sit in the shoulder's. Pairs with the
      platform or the panels are not dropped for this;
    * ``User``: structural pairs inside the spherical wrist
      (:data:`WRIST_ASSEMBLY`) not caught above: the brush leaves from the
      wrist centre, inside the first wrist housing (link_4), so they overlap
      whenever q5 is away from pi/2 without that meaning anything.

    Every other pair is checked ("Never" pairs are not dropped: the random
    test cannot prove a pair never collides).

    Args:
        urdf_text: the URDF from :func:`build_urdf`.
        samples: random configurations for the ``Always`` test.
        seed: seed of those configurations.

    Returns:
        The SRDF document as a string.
    """
    import pinocchio as pin

    from detumbler.model.robot import _models_from_text

    model, collision_model, _ = _models_from_text(urdf_text, None)
    data = model.createData()
    objects = list(collision_model.geometryObjects)
    collision_model.removeAllCollisionPairs()
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            collision_model.addCollisionPair(pin.CollisionPair(i, j))
    cdata = pin.GeometryData(collision_model)
    rng = np.random.default_rng(seed)

    def colliding(q: np.ndarray) -> np.ndarray:
        pin.computeCollisions(model, data, collision_model, cdata, q, False)
        return np.array([r.isCollision() for r in cdata.collisionResults])

    for request in cdata.collisionRequests:
        request.security_margin = -PENETRATION_TOLERANCE
    always = np.ones(len(collision_model.collisionPairs), dtype=bool)
    for _ in range(samples):
        always &= colliding(rng.uniform(-np.pi, np.pi, model.nq))
    default = colliding(np.array(STOWED))
    adjacent = geometry_parents(urdf_text)

    def link_of(geom_index: int) -> str:
        return str(model.frames[objects[geom_index].parentFrame].name)

    reasons: dict[tuple[str, str], str] = {}
    for k, pair in enumerate(collision_model.collisionPairs):
        a, b = sorted((link_of(pair.first), link_of(pair.second)))
        if adjacent.get(a) == b or adjacent.get(b) == a:
            reason = "Adjacent"
        elif {a, b} <= BASE_LINKS:  # rigidly attached to each other, never moved
            reason = "Adjacent"
        elif always[k]:
            reason = "Always"
        elif default[k] and not ({a, b} & BASE_LINKS):
            reason = "Default"
        elif {a, b} <= WRIST_ASSEMBLY:
            reason = "User"
        else:
            continue
        reasons[(a, b)] = reason

    root = ET.Element("robot", name=ROBOT_NAME)
    group = ET.SubElement(root, "group", name="arm")
    ET.SubElement(group, "chain", base_link="platform", tip_link=TIP_FRAME)
    state = ET.SubElement(root, "group_state", name="stowed", group="arm")
    for j, value in enumerate(STOWED, start=1):
        ET.SubElement(state, "joint", name=ARM_JOINTS[j - 1], value=_f(value))
    for (a, b), reason in sorted(reasons.items()):
        ET.SubElement(root, "disable_collisions", link1=a, link2=b, reason=reason)
    return _document(
        root,
        "Generated by detumbler.model.urdfgen. Do not edit: "
        "run `python -m detumbler.model.urdfgen`.",
    )


def _document(root: ET.Element, comment: str) -> str:
    """``root`` as an indented XML document headed by ``comment``."""
    ET.indent(root, space="  ")
    header = f'<?xml version="1.0"?>\n<!-- {comment} -->\n'
    return header + ET.tostring(root, encoding="unicode") + "\n"


def write(directory: Path) -> tuple[Path, Path]:
    """Write ``detumbler.urdf`` and ``detumbler.srdf`` into ``directory``.

    Both documents are built before anything is written.

    Returns:
        The paths of the URDF and the SRDF.
    """
    urdf = build_urdf()
    srdf = build_srdf(urdf)
    directory.mkdir(parents=True, exist_ok=True)
    urdf_path, srdf_path = directory / f"{ROBOT_NAME}.urdf", directory / f"{ROBOT_NAME}.srdf"
    urdf_path.write_text(urdf)
    srdf_path.write_text(srdf)
    return urdf_path, srdf_path


if __name__ == "__main__":
    target = (
        Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[3] / "urdf"
    )
    for path in write(target):
        print(path)
