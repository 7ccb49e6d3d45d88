"""Checks of a URDF's XML before Pinocchio reads it, so that nothing is dropped silently.

urdfdom (Pinocchio's URDF reader) prints a message and drops a ``<collision>``
or ``<visual>`` it cannot parse (a ``radius="nan"``, a ``<capsule>``), and the
robot then plans through what it lost. The checks here read the file
themselves, bounded in size, and refuse with a
:class:`~detumbler.errors.ModelError` naming the link and element what urdfdom
would drop or Pinocchio would take for a different robot: a size that is not a
finite number > 0, an unknown shape, a ``<!DOCTYPE>`` (entities, which Python
and urdfdom expand differently), a link with two parents or a kinematic cycle,
a negative mass or an inertia that is not positive semi-definite, more joints
or geometries than :data:`MAX_JOINTS` / :data:`MAX_GEOMETRIES`, and mesh URIs
that resolve outside the folders the caller gave (``package://pkg/../../x``, a
symlink leaving the package) or to a file over :data:`MAX_MESH_BYTES`.

:func:`checked_urdf` returns the checked tree with every mesh URI replaced by
the file it resolved to; :mod:`detumbler.model.urdf_model` hands Pinocchio that
tree's text, so Pinocchio reads exactly what was checked.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
import xml.parsers.expat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import ModelError

__all__ = [
    "GEOMETRY_SHAPES",
    "MAX_GEOMETRIES",
    "MAX_JOINTS",
    "MAX_MESH_BYTES",
    "MAX_XML_BYTES",
    "CheckedUrdf",
    "checked_urdf",
    "read_xml",
    "resolve_mesh",
    "ros_package_path",
]

#: Largest URDF or SRDF file read [bytes] (16 MiB; example-robot-data's largest is 0.1 MiB).
MAX_XML_BYTES = 16 * 2**20
#: Largest mesh file a URDF may name [bytes] (64 MiB; a 200 MB STL took 2.9 GB to load).
MAX_MESH_BYTES = 64 * 2**20
#: Most joints in one URDF (collision pairs, and memory, grow with their square).
MAX_JOINTS = 128
#: Most ``<collision>`` (and, separately, ``<visual>``) elements in one URDF.
MAX_GEOMETRIES = 256

#: The shapes a ``<geometry>`` may hold and their size attributes (each a finite number > 0).
GEOMETRY_SHAPES: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": (),
}

_SIZE_WORDS = {"size": 3, "radius": 1, "length": 1}
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def read_xml(path: Path, kind: str) -> ET.Element:
    """The root element of an XML file of at most :data:`MAX_XML_BYTES`, without DOCTYPE.

    The encoding is the one the XML declaration names (UTF-8 without one).

    Args:
        path: the file.
        kind: what it is (``"URDF"``, ``"SRDF"``), for messages.

    Raises:
        ModelError: not a regular file, too large, not well-formed, not in its
            declared encoding, or with a ``<!DOCTYPE>``.
    """
    if not path.is_file():
        raise ModelError(f"{kind} not found: {path}")
    _refuse_over(path, MAX_XML_BYTES, f"{kind} {path}", "is read")
    with path.open("rb") as f:
        data = f.read(MAX_XML_BYTES + 1)
    if len(data) > MAX_XML_BYTES:  # grew since stat
        raise ModelError(f"{kind} {path} is over {MAX_XML_BYTES // 2**20} MiB")
    _refuse_doctype(data, path, kind)
    try:
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise ModelError(
            f"{kind} {path} is not well-formed XML: {exc}{_encoding_hint(data)}"
        ) from exc


def _refuse_doctype(data: bytes, path: Path, kind: str) -> None:
    """Refuse a DOCTYPE: its entities are expanded by Python's parser, not by urdfdom's."""

    def doctype(*_: object) -> None:
        raise ModelError(
            f"{kind} {path} has a <!DOCTYPE> (entity declarations); a {kind} needs none, "
            "remove it and write the values out"
        )

    parser = xml.parsers.expat.ParserCreate()
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError:
        pass  # ET.fromstring reports it, with the same line and column


def _encoding_hint(data: bytes) -> str:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        return (
            f" (byte 0x{data[exc.start]:02x} at offset {exc.start} is not UTF-8: save the file "
            'as UTF-8 or name its encoding, <?xml version="1.0" encoding="ISO-8859-1"?>)'
        )
    return ""


def ros_package_path() -> tuple[Path, ...]:
    """The folders of ``ROS_PACKAGE_PATH`` (searched after the given package dirs)."""
    value = os.environ.get("ROS_PACKAGE_PATH", "")
    return tuple(Path(p) for p in value.split(os.pathsep) if p)


def _inside(path: Path, folder: Path) -> bool:
    return path.is_relative_to(folder.resolve())


def resolve_mesh(uri: str, urdf: Path, package_dirs: Sequence[Path]) -> Path:
    """The file a URDF mesh URI names, resolved only inside the folders allowed.

    ``package://PKG/REST`` is ``DIR/PKG/REST`` for the first package dir
    ``DIR`` that has it, and must stay inside ``DIR/PKG`` once ``..`` and
    symlinks are resolved; ``file://PATH`` and plain paths are taken relative
    to the URDF's folder and must lie inside it or inside a package dir.

    Args:
        uri: the ``filename`` of a ``<mesh>``.
        urdf: the URDF file.
        package_dirs: the folders that hold packages.

    Returns:
        The mesh file, with symlinks resolved.

    Raises:
        ModelError: no such file, a file outside the folders allowed, not a
            regular file, or one over :data:`MAX_MESH_BYTES`; the message gives
            the URI and the folders searched.
    """
    searched = ", ".join(str(d) for d in package_dirs) or "none (give --package-dir DIR)"
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        package, _, inner = rest.partition("/")
        if package in ("", ".", "..") or not inner:
            raise ModelError(f"mesh {uri}: package:// needs a package name and a file, PKG/FILE")
        for d in package_dirs:
            candidate = d / package / inner
            if candidate.exists():
                real = candidate.resolve()
                if not _inside(real, d / package):
                    raise ModelError(
                        f"mesh {uri} resolves to {real}, outside its package {d / package}; "
                        "a mesh must lie inside the package it names"
                    )
                return _checked_file(real, uri)
        raise ModelError(f"mesh {uri} not found in the package dirs searched: {searched}")
    plain = uri[len("file://") :] if uri.startswith("file://") else uri
    if "://" in plain:
        raise ModelError(f"mesh {uri}: unknown URI scheme; valid: package://, file://, a path")
    candidate = Path(plain) if Path(plain).is_absolute() else urdf.parent / plain
    if not candidate.exists():
        raise ModelError(f"mesh {uri} not found (looked for {candidate})")
    real = candidate.resolve()
    allowed = (urdf.parent, *package_dirs)
    if not any(_inside(real, folder) for folder in allowed):
        raise ModelError(
            f"mesh {uri} resolves to {real}, outside the URDF's folder {urdf.parent} and the "
            f"package dirs ({searched}); give the folder holding it as a package dir"
        )
    return _checked_file(real, uri)


def _checked_file(real: Path, uri: str) -> Path:
    if not real.is_file():
        raise ModelError(f"mesh {uri} is not a regular file ({real})")
    _refuse_over(
        real,
        MAX_MESH_BYTES,
        f"mesh {uri}",
        "is loaded (simplify it, e.g. to a convex hull, for collision checking)",
    )
    return real


def _refuse_over(path: Path, limit: int, what: str, done: str) -> None:
    """Refuse a file of more than ``limit`` bytes, saying what is done with one in bounds."""
    size = path.stat().st_size
    if size > limit:
        raise ModelError(f"{what} is {size / 2**20:.1f} MiB; at most {limit // 2**20} MiB {done}")


@dataclass(frozen=True)
class CheckedUrdf:
    """A URDF that passed :func:`checked_urdf`.

    Attributes:
        root: its ``<robot>`` element, mesh URIs replaced by their files.
        collisions: per link, its count of ``<collision>`` elements.
        visuals: per link, its count of ``<visual>`` elements.
        capsules: ``(kind, link, index)`` of each capsule, ``kind`` being
            ``"collision"`` or ``"visual"`` and ``index`` its place among the
            link's elements of that kind; in :attr:`root` each is a cylinder
            of the same radius and length, which urdfdom reads (see
            :func:`~detumbler.model.urdf_model.load_urdf_models`).
    """

    root: ET.Element
    collisions: dict[str, int]
    visuals: dict[str, int]
    capsules: tuple[tuple[str, str, int], ...]

    def text(self) -> str:
        """The URDF as text, for Pinocchio's ``buildModelFromXML``."""
        return ET.tostring(self.root, encoding="unicode")


def checked_urdf(path: Path, package_dirs: Sequence[Path]) -> CheckedUrdf:
    """Read and check a URDF; see the module docstring for what is refused.

    Args:
        path: the URDF file.
        package_dirs: folders holding the packages of ``package://`` URIs.

    Returns:
        A :class:`CheckedUrdf`.

    Raises:
        ModelError: the message names the link or joint, the element and what
            would be valid.
    """
    root = read_xml(path, "URDF")
    if root.tag != "robot":
        raise ModelError(f"URDF {path}: the root element must be <robot>, got <{root.tag}>")
    _check_tree(root, path)
    collisions: dict[str, int] = {}
    visuals: dict[str, int] = {}
    capsules: list[tuple[str, str, int]] = []
    for link in root.findall("link"):
        name = str(link.get("name"))
        where = f"URDF {path}: link {name!r}"
        inertial = link.find("inertial")
        if inertial is not None:
            _check_inertial(inertial, where)
        for kind, counts in (("collision", collisions), ("visual", visuals)):
            elements = link.findall(kind)
            counts[name] = len(elements)
            for k, element in enumerate(elements):
                here = f"{where} <{kind}> {k}"
                _check_origin(element, here)
                shape = _check_geometry(element, here)
                if shape.tag == "mesh":
                    real = resolve_mesh(str(shape.get("filename")), path, package_dirs)
                    shape.set("filename", str(real))
                elif shape.tag == "capsule":
                    shape.tag = "cylinder"
                    capsules.append((kind, name, k))
    for kind, counts in (("collision", collisions), ("visual", visuals)):
        total = sum(counts.values())
        if total > MAX_GEOMETRIES:
            raise ModelError(
                f"URDF {path} has {total} <{kind}> elements; at most {MAX_GEOMETRIES} are "
                "loaded (pairs, and memory, grow with their square)"
            )
    return CheckedUrdf(root, collisions, visuals, tuple(capsules))


def _check_tree(root: ET.Element, path: Path) -> None:
    """Links and joints form one tree: names unique, one root, no cycle."""
    links = [str(link.get("name") or "") for link in root.findall("link")]
    if not links:
        raise ModelError(f"URDF {path} has no <link>")
    _unique(links, "link", path)
    joints = root.findall("joint")
    if len(joints) > MAX_JOINTS:
        raise ModelError(f"URDF {path} has {len(joints)} joints; at most {MAX_JOINTS} are loaded")
    _unique([str(j.get("name") or "") for j in joints], "joint", path)
    known = set(links)
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (joint, parent link)
    for joint in joints:
        jname = joint.get("name")
        ends = []
        for tag in ("parent", "child"):
            el = joint.find(tag)
            link = None if el is None else el.get("link")
            if link not in known:
                raise ModelError(
                    f"URDF {path}: joint {jname!r} names {tag} link {link!r}, "
                    f"which is not a <link>; links: {sorted(known)}"
                )
            ends.append(str(link))
        parent, child = ends
        if child in parent_of:
            raise ModelError(
                f"URDF {path}: link {child!r} is the child of joints {parent_of[child][0]!r} and "
                f"{jname!r}; a URDF is a tree, each link has at most one parent joint"
            )
        parent_of[child] = (str(jname), parent)
        _check_origin(joint, f"URDF {path}: joint {jname!r}")
        axis = joint.find("axis")
        if axis is not None:
            xyz = _numbers(axis, "xyz", 3, f"URDF {path}: joint {jname!r} <axis>")
            if not np.any(xyz):
                raise ModelError(f"URDF {path}: joint {jname!r} <axis xyz> must not be 0 0 0")
    for link in links:  # walking up from every link ends at the root unless there is a cycle
        seen = [link]
        while seen[-1] in parent_of:
            up = parent_of[seen[-1]][1]
            if up in seen:
                cycle = seen[seen.index(up) :] + [up]
                raise ModelError(
                    f"URDF {path}: kinematic cycle {' -> '.join(reversed(cycle))} "
                    "(parent to child); a URDF is a tree"
                )
            seen.append(up)
    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        raise ModelError(
            f"URDF {path}: links {roots} have no parent joint; a URDF has one root link, "
            "join the others to it"
        )


def _unique(names: list[str], what: str, path: Path) -> None:
    seen: set[str] = set()
    for name in names:
        if not name:
            raise ModelError(f"URDF {path}: a <{what}> without a name")
        if name in seen:
            raise ModelError(f"URDF {path}: two <{what}> elements named {name!r}")
        seen.add(name)


def _numbers(
    element: ET.Element, attr: str, count: int, where: str, valid: str = ""
) -> NDArray[np.float64]:
    """``count`` finite numbers in the attribute ``attr`` of ``element``.

    ``valid`` (such as ``"> 0 [m]"``) completes the message of a refusal.
    """
    text = element.get(attr)
    words = [] if text is None else text.split()
    try:
        values = np.array([float(w) for w in words])
    except ValueError:
        values = np.array([])
    if values.size != count or not np.all(np.isfinite(values)):
        shown = "absent" if text is None else repr(text[:40])
        what = "a finite number" if count == 1 else f"{count} finite numbers"
        raise ModelError(
            f"{where}: {attr} must be {what}{' ' + valid if valid else ''}, got {shown}"
        )
    return values


def _check_origin(element: ET.Element, where: str) -> None:
    origin = element.find("origin")
    if origin is None:
        return
    for attr in ("xyz", "rpy"):
        if origin.get(attr) is not None:
            _numbers(origin, attr, 3, f"{where} <origin>")


def _check_geometry(element: ET.Element, where: str) -> ET.Element:
    """The one shape of ``element``'s ``<geometry>``, its sizes checked."""
    shapes_valid = ", ".join(f"<{s}>" for s in GEOMETRY_SHAPES)
    geometry = element.findall("geometry")
    if len(geometry) != 1:
        raise ModelError(f"{where} needs one <geometry>, got {len(geometry)}")
    shapes = list(geometry[0])
    if len(shapes) != 1:
        raise ModelError(f"{where} <geometry> needs one shape ({shapes_valid}), got {len(shapes)}")
    shape = shapes[0]
    if shape.tag not in GEOMETRY_SHAPES:
        raise ModelError(f"{where}: unknown shape <{shape.tag}>; valid: {shapes_valid}")
    for attr in GEOMETRY_SHAPES[shape.tag]:
        valid = "> 0 [m]" if _SIZE_WORDS[attr] == 1 else "each > 0 [m]"
        values = _numbers(shape, attr, _SIZE_WORDS[attr], f"{where} <{shape.tag}>", valid)
        if not np.all(values > 0.0):
            shown = repr(str(shape.get(attr))[:40])
            raise ModelError(f"{where} <{shape.tag}>: {attr} must be {valid}, got {shown}")
    if shape.tag == "mesh":
        if not shape.get("filename"):
            raise ModelError(f"{where} <mesh> needs a filename")
        if shape.get("scale") is not None:
            scale = _numbers(shape, "scale", 3, f"{where} <mesh>")
            if not np.all(scale != 0.0):
                raise ModelError(f"{where} <mesh>: scale entries must not be 0")
    return shape


def _check_inertial(inertial: ET.Element, where: str) -> None:
    here = f"{where} <inertial>"
    _check_origin(inertial, here)
    mass = inertial.find("mass")
    if mass is None:
        raise ModelError(f"{here} needs a <mass value>")
    m = float(_numbers(mass, "value", 1, f"{here} <mass>")[0])
    if m < 0.0:
        raise ModelError(f"{here} <mass>: value must be >= 0 [kg], got {m:g}")
    inertia = inertial.find("inertia")
    if inertia is None:
        return
    v = {k: float(_numbers(inertia, k, 1, f"{here} <inertia>")[0]) for k in _INERTIA}
    matrix = np.array(
        [
            [v["ixx"], v["ixy"], v["ixz"]],
            [v["ixy"], v["iyy"], v["iyz"]],
            [v["ixz"], v["iyz"], v["izz"]],
        ]
    )
    lowest = float(np.linalg.eigvalsh(matrix)[0])
    scale = max(1.0, float(np.abs(matrix).max()))
    if lowest < -1e-9 * scale:
        raise ModelError(
            f"{here} <inertia> must be positive semi-definite [kg m^2] (ixx, iyy, izz >= 0 "
            f"and no larger off-diagonal terms), got lowest eigenvalue {lowest:.3g}"
        )
