"""``detumbler plan --robot NAME`` / ``--urdf FILE``: another robot from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from detumbler import Box
from detumbler.cli.main import main
from detumbler.planning.robot_problem import RobotProblem
from detumbler.viewer.page import read_page_commands

# a time limit far above any plan here, so that a loaded machine cannot time them out
UR5 = ["--robot", "ur5_limited", "--start", "-0.8", "-1.2", "1.2", "0", "0", "0",
       "--time-limit", "600"]  # fmt: skip
GOAL = ["--goal", "0.8", "-1.2", "1.2", "0", "0", "0"]
PILLAR = ["--obstacle", "box", "0.1", "0.1", "0.8", "0.45", "0", "0.4"]


def test_robot_plan_json_reports_urdf_limits_and_torques(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["plan", *UR5, *GOAL, *PILLAR, "--samples", "150", "--timing", "min-time", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "exact_solution"
    problem = RobotProblem.from_robot_data(
        "ur5_limited", start=out["path"][0], goal=out["path"][-1]
    )
    q = np.array(out["trajectory"]["q"])
    # the pillar blocks the straight line; the planned trajectory goes round it
    blocked = problem.with_query(out["path"][0], out["path"][-1])
    walled = RobotProblem.from_robot_data(
        "ur5_limited",
        obstacles=[Box((0.1, 0.1, 0.8), (0.45, 0.0, 0.4))],
        start=out["path"][0],
        goal=out["path"][-1],
    )
    assert blocked.segment_free(blocked.start, blocked.goal)
    assert not walled.segment_free(walled.start, walled.goal)
    assert walled.states_free(q).all()
    v = np.abs(np.array(out["trajectory"]["v"])).max(axis=0)
    assert np.all(v <= problem.velocity_limits * (1 + 1e-6))
    assert out["effort"]["limit"] == problem.effort_limits.tolist()
    assert out["effort"]["within"] is True


def test_urdf_errors_are_clean(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = Path(__file__).resolve().parents[1] / "data" / "planar.urdf"
    base = ["plan", "--urdf", str(urdf), "--goal", "1", "0"]
    assert main([*base, "--joints", "shoulder", "knee"]) == 2
    assert "unknown joint 'knee'" in capsys.readouterr().err
    assert main([*base, "--obstacle", "cone", "1", "2"]) == 2
    assert "unknown kind 'cone'; valid: box, sphere, cylinder" in capsys.readouterr().err
    assert main([*base, "--obstacle", "sphere", "1", "2"]) == 2
    assert "sphere takes 4 numbers (radius x y z), got 2" in capsys.readouterr().err
    assert main(["plan", "--urdf", str(urdf)]) == 2
    assert "need --goal" in capsys.readouterr().err
    assert main(["plan", "--goal", "1", "0", "--padding", "0.1"]) == 2
    assert "--goal, --padding need --urdf FILE or --robot NAME" in capsys.readouterr().err
    assert main(["view", "--start", "1", "0", "--html", str(tmp_path / "v.html")]) == 2
    assert "--start needs --urdf" in capsys.readouterr().err
    assert main([*base, "--out", str(tmp_path / "o")]) == 2
    assert "use --json and --html" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_robot_html_page_draws_the_meshes(tmp_path: Path) -> None:
    page = tmp_path / "ur5.html"
    argv = ["plan", *UR5, *GOAL, *PILLAR, "--samples", "200", "--timing", "min-time"]
    assert main([*argv, "--html", str(page), "--html-speed", "5"]) == 0
    commands = read_page_commands(page.read_text())
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    problem = RobotProblem.from_robot_data("ur5_limited")
    names = [g.name for g in problem.visual_model.geometryObjects]
    for layer in ("robot", "start_pose", "goal_pose"):
        assert {f"/{layer}/{n}" for n in names} <= set(objects)
    assert "/obstacles/0_box" in objects
    # the visual meshes are embedded (DAE files of example-robot-data), not primitives
    geometry = objects["/robot/" + names[1]]["geometries"][0]
    assert geometry["type"] == "_meshfile" and geometry["format"] == "dae"
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert {a["path"] for a in anim["animations"]} == {f"/robot/{n}" for n in names}


def test_view_draws_a_urdf_robot_at_its_start(tmp_path: Path) -> None:
    urdf = Path(__file__).resolve().parents[1] / "data" / "planar.urdf"
    page = tmp_path / "arm.html"
    argv = ["view", "--urdf", str(urdf), "--start", "0.5", "1.0", "--html", str(page)]
    assert main(argv) == 0
    commands = read_page_commands(page.read_text())
    transforms = {c["path"]: c["matrix"] for c in commands if c["type"] == "set_transform"}
    # the fore bar's centre: elbow at (cos 0.5, sin 0.5), then 0.3 m at 1.5 rad
    T = np.array(transforms["/robot/fore_0"], dtype=float).reshape(4, 4).T
    want = [np.cos(0.5) + 0.3 * np.cos(1.5), np.sin(0.5) + 0.3 * np.sin(1.5), 0.0]
    np.testing.assert_allclose(T[:3, 3], want, atol=1e-9)
    assert main(["view", "--urdf", str(urdf)]) == 2


def test_robot_plans_for_its_free_floating_base(capsys: pytest.CaptureFixture[str]) -> None:
    from detumbler.planning.objectives import make_objective

    argv = ["plan", *UR5, *GOAL, "--samples", "100", "--timing", "min-time", "--json"]
    assert main([*argv, "--objective", "platform-disturbance", "--disturbance-weight", "inf"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective"] == "platform-disturbance" and out["status"] == "exact_solution"
    # the reported cost is the robot's platform rotation along the returned path
    problem = RobotProblem.from_robot_data("ur5_limited")
    path = np.array(out["path"])
    rotation = make_objective("platform-disturbance", problem, weight=float("inf"))
    assert out["cost"] == pytest.approx(rotation.edge_costs(path[:-1], path[1:]).sum(), rel=1e-9)
    assert main(argv) == 0  # path length: the rotation-optimal path turns the base less
    length_path = np.array(json.loads(capsys.readouterr().out)["path"])
    assert rotation.edge_costs(length_path[:-1], length_path[1:]).sum() >= out["cost"] - 1e-9


def _arm(tmp_path: Path, geometry: str) -> Path:
    """A one-joint arm whose link's collision geometry is ``geometry``, 0.35 m up."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="r"><link name="base"/><link name="arm">'
        '<collision><origin xyz="0 0 0.35"/><geometry>' + geometry + "</geometry></collision>"
        '<visual><origin xyz="0 0 0.35"/><geometry>' + geometry + "</geometry></visual></link>"
        '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>'
    )
    return urdf


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        (
            '<cylinder radius="nan" length="0.3"/>',
            "link 'arm' <collision> 0 <cylinder>: radius must be a finite number > 0 [m], "
            "got 'nan'",
        ),
        ('<capsule radius="0.05" length="0.3"/>', "start violates collision-free: colliding"),
    ],
    ids=["nan-cylinder", "capsule"],
)
def test_the_start_inside_an_obstacle_is_never_planned_from(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], geometry: str, message: str
) -> None:
    # Before: urdfdom dropped the geometry and this plan exited 0 with exact_solution.
    argv = ["plan", "--urdf", str(_arm(tmp_path, geometry)), "--goal", "0.5"]
    assert main([*argv, "--obstacle", "sphere", "0.05", "0", "0", "0.35"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.splitlines()) == 1, err


def test_a_page_never_embeds_a_mesh_from_outside_the_package(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    secret = tmp_path / "secret.obj"
    secret.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")
    (tmp_path / "pkgs" / "pkg").mkdir(parents=True)
    (tmp_path / "pkgs" / "pkg" / "tri.obj").symlink_to(secret)
    urdf = _arm(tmp_path, '<mesh filename="package://pkg/tri.obj"/>')
    page = tmp_path / "page.html"
    argv = ["view", "--urdf", str(urdf), "--package-dir", str(tmp_path / "pkgs")]
    assert main([*argv, "--html", str(page)]) == 2
    assert "resolves to" in capsys.readouterr().err
    assert not page.exists()
