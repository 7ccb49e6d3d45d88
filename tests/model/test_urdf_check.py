"""A URDF's geometry is either in the model or refused by name; reads and meshes are bounded."""

from __future__ import annotations

import os
from pathlib import Path

import coal
import pytest

from detumbler.errors import InvalidStateError, ModelError
from detumbler.model import urdf_check
from detumbler.model.collision import Sphere
from detumbler.model.urdf_model import _check_counts, load_urdf_models
from detumbler.planning.robot_problem import RobotProblem

INERTIAL = (
    '<inertial><mass value="1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
)
ARM_COLLISION = '<cylinder radius="0.05" length="0.3"/>'


def urdf_text(
    arm_geometry: str = ARM_COLLISION, inertial: str = INERTIAL, head: str = "", extra: str = ""
) -> str:
    """A two-link arm; the arm's collision is ``arm_geometry``, 0.35 m above the base."""
    return f"""{head}<robot name="r">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="arm">{inertial}
    <collision><origin xyz="0 0 0.35"/><geometry>{arm_geometry}</geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>{extra}
</robot>
"""


def write(tmp_path: Path, text: str, name: str = "r.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# geometry -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        ('<cylinder radius="nan" length="0.3"/>', "<cylinder>: radius must be a finite number > 0"),
        ('<cylinder radius="0.05" length="inf"/>', "<cylinder>: length must be a finite number"),
        ('<sphere radius="-0.1"/>', "<sphere>: radius must be > 0 [m], got '-0.1'"),
        ('<box size="0.1 0 0.1"/>', "<box>: size must be each > 0 [m], got '0.1 0 0.1'"),
        ('<box size="0.1 0.1"/>', "<box>: size must be 3 finite numbers each > 0"),
        ('<cylinder radius="0.05"/>', "length must be a finite number > 0 [m], got absent"),
        ('<torus radius="0.05"/>', "unknown shape <torus>; valid: <box>, <cylinder>, <sphere>"),
        ("", "<geometry> needs one shape"),
        ("<mesh/>", "<mesh> needs a filename"),
    ],
)
def test_a_bad_geometry_is_refused_naming_link_and_element(
    tmp_path: Path, geometry: str, message: str
) -> None:
    path = write(tmp_path, urdf_text(geometry))
    with pytest.raises(ModelError, match="link 'arm' <collision> 0") as info:
        RobotProblem.from_urdf(path)
    assert message in str(info.value)


def test_a_bad_visual_geometry_is_refused_too(tmp_path: Path) -> None:
    visual = '<visual><geometry><sphere radius="nan"/></geometry></visual>'
    path = write(tmp_path, urdf_text().replace("</link>\n  <joint", f"{visual}</link>\n  <joint"))
    with pytest.raises(ModelError, match=r"link 'arm' <visual> 0 <sphere>: radius must be"):
        RobotProblem.from_urdf(path)


def test_the_nan_cylinder_no_longer_hides_a_collision(tmp_path: Path) -> None:
    # Before: urdfdom dropped the cylinder, the model kept ['base_0'] and this start was valid.
    with pytest.raises(ModelError, match="radius must be"):
        RobotProblem.from_urdf(
            write(tmp_path, urdf_text('<cylinder radius="nan" length="0.3"/>')),
            obstacles=[Sphere(0.05, (0.0, 0.0, 0.35))],
        )


def test_a_capsule_is_a_coal_capsule_and_collides(tmp_path: Path) -> None:
    path = write(tmp_path, urdf_text('<capsule radius="0.05" length="0.3"/>'))
    problem = RobotProblem.from_urdf(path, goal=[0.5])
    shapes = {g.name: type(g.geometry) for g in problem.collision_model.geometryObjects}
    assert shapes == {"base_0": coal.Box, "arm_0": coal.Capsule}
    capsule = problem.collision_model.geometryObjects[1].geometry
    assert (capsule.radius, capsule.halfLength) == (0.05, 0.15)
    with pytest.raises(InvalidStateError, match="start violates collision-free.*arm_0"):
        RobotProblem.from_urdf(path, obstacles=[Sphere(0.05, (0.0, 0.0, 0.35))])
    # beyond the cylinder's flat end (z = 0.5) but inside the capsule's cap
    RobotProblem.from_urdf(path, obstacles=[Sphere(0.01, (0.0, 0.0, 0.6))])
    with pytest.raises(InvalidStateError, match="arm_0 - obstacle_0"):
        RobotProblem.from_urdf(path, obstacles=[Sphere(0.01, (0.0, 0.0, 0.535))])


def test_visual_capsules_too(tmp_path: Path) -> None:
    visual = '<visual><geometry><capsule radius="0.05" length="0.3"/></geometry></visual>'
    path = write(tmp_path, urdf_text().replace("</link>\n  <joint", f"{visual}</link>\n  <joint"))
    models = load_urdf_models(path)
    assert [type(g.geometry) for g in models.visual_model.geometryObjects] == [coal.Capsule]


def test_every_element_must_have_its_geometry_object(tmp_path: Path) -> None:
    path = tmp_path / "r.urdf"
    with pytest.raises(
        ModelError, match=r"did not load every <collision>.*'arm' has 1 in the file, 0"
    ):
        _check_counts(path, "collision", {"base": ["object"]}, {"base": 1, "arm": 1})


# the kinematic tree and inertias ---------------------------------------------------


def test_a_kinematic_cycle_is_reported_as_one(tmp_path: Path) -> None:
    text = """<robot name="c"><link name="base"/><link name="l1"/><link name="l2"/>
      <joint name="a" type="fixed"><parent link="l1"/><child link="l2"/></joint>
      <joint name="b" type="fixed"><parent link="l2"/><child link="l1"/></joint></robot>"""
    with pytest.raises(ModelError, match=r"kinematic cycle l(1|2) -> l(2|1) -> l\1"):
        RobotProblem.from_urdf(write(tmp_path, text))


def test_two_parents_and_two_roots_are_refused(tmp_path: Path) -> None:
    two = urdf_text(
        extra='<joint name="j2" type="fixed"><parent link="base"/><child link="arm"/></joint>'
    )
    with pytest.raises(ModelError, match="'arm' is the child of joints 'j1' and 'j2'"):
        RobotProblem.from_urdf(write(tmp_path, two))
    roots = urdf_text().replace('<robot name="r">', '<robot name="r"><link name="loose"/>')
    with pytest.raises(ModelError, match=r"links \['loose', 'base'\] have no parent joint"):
        RobotProblem.from_urdf(write(tmp_path, roots))


def test_too_many_joints_are_refused_before_pinocchio_builds(tmp_path: Path) -> None:
    n = urdf_check.MAX_JOINTS + 1
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
        for i in range(n)
    )
    path = write(tmp_path, f'<robot name="c">{links}{joints}</robot>')
    with pytest.raises(ModelError, match=f"has {n} joints; at most {n - 1} are loaded"):
        RobotProblem.from_urdf(path)


@pytest.mark.parametrize(
    ("inertial", "message"),
    [
        (INERTIAL.replace('value="1"', 'value="-2"'), "<mass>: value must be >= 0 [kg], got -2"),
        (INERTIAL.replace('ixx="0.01"', 'ixx="-0.01"'), "<inertia> must be positive semi-def"),
        (INERTIAL.replace('ixy="0"', 'ixy="0.5"'), "lowest eigenvalue -0.49"),
        (INERTIAL.replace('izz="0.01"', 'izz="nan"'), "izz must be a finite number"),
        ("<inertial/>", "<inertial> needs a <mass value>"),
    ],
)
def test_negative_mass_or_inertia_is_refused(tmp_path: Path, inertial: str, message: str) -> None:
    with pytest.raises(ModelError, match="link 'arm' <inertial>") as info:
        RobotProblem.from_urdf(write(tmp_path, urdf_text(inertial=inertial)))
    assert message in str(info.value)


# reading the file ------------------------------------------------------------------


def test_a_doctype_is_refused(tmp_path: Path) -> None:
    head = '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY r "0.05">]>\n'
    path = write(tmp_path, urdf_text('<cylinder radius="&r;" length="0.3"/>', head=head))
    with pytest.raises(ModelError, match=r"has a <!DOCTYPE> \(entity declarations\)"):
        RobotProblem.from_urdf(path)


def test_latin1_by_its_declaration_is_read_and_without_one_refused(tmp_path: Path) -> None:
    head = '<?xml version="1.0" encoding="ISO-8859-1"?>\n'
    text = urdf_text(head=head).replace('name="arm"', 'name="bras_\u00e9"')
    text = text.replace('link="arm"', 'link="bras_\u00e9"')
    declared = tmp_path / "declared.urdf"
    declared.write_bytes(text.encode("latin-1"))
    problem = RobotProblem.from_urdf(declared, goal=[0.5])
    assert "bras_\u00e9" in [f.name for f in problem.model.frames]
    assert problem.floating_model().nq == problem.model.nq + 7
    bare = tmp_path / "bare.urdf"
    bare.write_bytes(text.replace(head, "").encode("latin-1"))
    with pytest.raises(ModelError, match="byte 0xe9 at offset .* is not UTF-8") as info:
        RobotProblem.from_urdf(bare)
    assert "\n" not in str(info.value)


def test_a_file_over_the_cap_is_not_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path, urdf_text())
    monkeypatch.setattr(urdf_check, "MAX_XML_BYTES", 100)
    with pytest.raises(ModelError, match=r"URDF .* is 0.0 MiB; at most 0 MiB is read"):
        RobotProblem.from_urdf(path)


def test_a_special_file_is_not_read(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="URDF not found: /dev/zero"):
        RobotProblem.from_urdf("/dev/zero")


# meshes ----------------------------------------------------------------------------

TRIANGLE = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"


def mesh(uri: str) -> str:
    return f'<mesh filename="{uri}"/>'


@pytest.fixture()
def package(tmp_path: Path) -> Path:
    """``tmp_path/pkgs/pkg/meshes/tri.obj``, a folder of packages; returns ``pkgs``."""
    meshes = tmp_path / "pkgs" / "pkg" / "meshes"
    meshes.mkdir(parents=True)
    (meshes / "tri.obj").write_text(TRIANGLE)
    return tmp_path / "pkgs"


def test_a_mesh_inside_its_package_is_loaded_from_the_file_checked(
    tmp_path: Path, package: Path
) -> None:
    path = write(tmp_path, urdf_text(mesh("package://pkg/meshes/tri.obj")))
    models = load_urdf_models(path, package_dirs=[package])
    arm = models.collision_model.geometryObjects[1]
    assert Path(arm.meshPath) == (package / "pkg" / "meshes" / "tri.obj").resolve()


def test_dot_dot_out_of_the_package_is_refused(tmp_path: Path, package: Path) -> None:
    uri = "package://pkg/../../../../../../../../etc/passwd"
    path = write(tmp_path, urdf_text(mesh(uri)))
    with pytest.raises(ModelError, match=r"resolves to /etc/passwd, outside its package"):
        load_urdf_models(path, package_dirs=[package])


def test_a_symlink_leaving_the_package_is_refused(tmp_path: Path, package: Path) -> None:
    outside = tmp_path / "secret.obj"
    outside.write_text(TRIANGLE)
    os.symlink(outside, package / "pkg" / "meshes" / "link.obj")
    path = write(tmp_path, urdf_text(mesh("package://pkg/meshes/link.obj")))
    with pytest.raises(ModelError, match="outside its package"):
        load_urdf_models(path, package_dirs=[package])


def test_the_urdfs_parents_are_not_package_dirs(tmp_path: Path, package: Path) -> None:
    # Before: every parent of the URDF up to / was searched.
    urdf_dir = package / "pkg" / "urdf"
    urdf_dir.mkdir()
    path = write(urdf_dir, urdf_text(mesh("package://pkg/meshes/tri.obj")))
    with pytest.raises(ModelError, match="not found in the package dirs searched: none"):
        load_urdf_models(path)
    up = write(urdf_dir, urdf_text(mesh("../meshes/tri.obj")), "up.urdf")
    with pytest.raises(ModelError, match="outside the URDF's folder"):
        load_urdf_models(up)
    assert len(load_urdf_models(up, package_dirs=[package]).collision_model.geometryObjects) == 2


def test_ros_package_path_is_searched_after_the_package_dirs(
    tmp_path: Path, package: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write(tmp_path, urdf_text(mesh("package://pkg/meshes/tri.obj")))
    monkeypatch.setenv("ROS_PACKAGE_PATH", os.pathsep.join([str(tmp_path / "none"), str(package)]))
    models = load_urdf_models(path)
    assert models.package_dirs == (tmp_path / "none", package)


def test_a_mesh_over_the_cap_is_not_loaded(
    tmp_path: Path, package: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(urdf_check, "MAX_MESH_BYTES", 10)
    path = write(tmp_path, urdf_text(mesh("package://pkg/meshes/tri.obj")))
    with pytest.raises(ModelError, match="tri.obj is 0.0 MiB; at most 0 MiB is loaded"):
        load_urdf_models(path, package_dirs=[package])


def test_a_device_is_not_a_mesh(tmp_path: Path) -> None:
    path = write(tmp_path, urdf_text(mesh("file:///dev/zero")), "r.urdf")
    with pytest.raises(ModelError, match="outside the URDF's folder"):
        load_urdf_models(path)
    # inside an allowed folder it is still not a regular file
    with pytest.raises(ModelError, match="not a regular file"):
        urdf_check.resolve_mesh("zero", Path("/dev/r.urdf"), ())
