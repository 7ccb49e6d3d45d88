"""Plan page: a problem and a plan result drawn onto a viewer, as one self-contained page."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.collision import Box, Cylinder, Sphere
from detumbler.params import PAPER_GOAL, PAPER_START, lock_wrist
from detumbler.protocol import PlannerTrees
from detumbler.viewer.motion import JointMotion
from detumbler.viewer.page import read_page_commands
from detumbler.viewer.plan_page import add_plan, write_plan_page
from detumbler.viewer.viewer import LAYERS, Viewer

START3 = np.array(PAPER_START)
GOAL3 = np.array(PAPER_GOAL)


def to_full(Q: Any) -> np.ndarray:
    return lock_wrist(np.asarray(Q, dtype=float).reshape(-1, 3))


def problem_and_result() -> tuple[SimpleNamespace, SimpleNamespace]:
    """Stand-ins with the attributes of DeploymentProblem and PlanResult that the page uses."""
    problem = SimpleNamespace(
        start=START3,
        goal=GOAL3,
        to_full=to_full,
        obstacles=(
            Sphere(0.3, (1.5, 1.0, 2.5)),
            Box((0.2, 0.3, 0.4), (-1.5, 0.0, 2.0), (0.1, 0.2, 0.3)),
            Cylinder(0.1, 0.5, (0.0, -1.5, 2.0)),
        ),
    )
    rng = np.random.default_rng(5)
    samples = np.vstack([START3, GOAL3, rng.uniform(0.0, 1.5, (20, 3))])
    parents = np.full((2, samples.shape[0]), -1)
    parents[0, 2:12] = 0
    parents[1, 12:] = 1
    result = SimpleNamespace(path=np.vstack([START3, GOAL3]), trees=PlannerTrees(samples, parents))
    return problem, result


@pytest.fixture(scope="module")
def page(
    tmp_path_factory: pytest.TempPathFactory, straight_motion: Callable[..., JointMotion]
) -> str:
    problem, result = problem_and_result()
    path = tmp_path_factory.mktemp("page") / "plan.html"
    write_plan_page(path, problem, result, straight_motion(), speed=60.0)
    return path.read_text()


def objects_by_layer(commands: list[dict[str, Any]]) -> dict[str, list[str]]:
    layers: dict[str, list[str]] = {}
    for c in commands:
        if c["type"] == "set_object":
            top = c["path"].strip("/").split("/")[0]
            layers.setdefault(top, []).append(c["path"])
    return layers


def test_page_is_self_contained(page: str) -> None:
    markup = re.sub(r"(?s)<script\b[^>]*>.*?</script>", "<script></script>", page)
    assert re.search(r"\b(src|href)\s*=", markup) is None
    assert re.search(r"<(link|iframe|img)\b", markup) is None
    # The only URLs are XML namespace names inside three.js, never fetched.
    urls = set(re.findall(r"https?://[^\s\"'<>)]*", page))
    assert urls <= {"http://www.w3.org/1999/xhtml"}, urls
    assert "MeshCat.Viewer" in page


def test_page_has_every_layer(page: str) -> None:
    layers = objects_by_layer(read_page_commands(page))
    assert set(LAYERS) <= set(layers)
    assert len(layers["robot"]) == 12  # platform, 2 panels, 6 housings, 2 tubes, brush
    assert len(layers["start_pose"]) == len(layers["goal_pose"]) == 9  # the arm only
    assert len(layers["obstacles"]) == 3
    assert len(layers["trees"]) == 2


def test_optional_layers_start_hidden(page: str) -> None:
    hidden = {
        c["path"]
        for c in read_page_commands(page)
        if c["type"] == "set_property" and c["property"] == "visible" and c["value"] is False
    }
    assert {"/trees", "/samples"} <= hidden


def test_page_holds_the_animation(page: str) -> None:
    (anim,) = [c for c in read_page_commands(page) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert len(clips) == 9  # every moving part of the arm
    moving = ("/robot/link_", "/robot/tube_", "/robot/brush_0")
    assert all(p.startswith(moving) for p in clips)
    clip = next(iter(clips.values()))
    times = [k["time"] for k in clip["tracks"][0]["keys"]]
    # 600 s at speed 60 -> 10 s of page time at 30 fps.
    assert times[-1] / clip["fps"] == pytest.approx(10.0)
    assert anim["options"]["play"] is True


def test_the_camera_is_set(page: str) -> None:
    paths = {c["path"] for c in read_page_commands(page) if c["type"] == "set_property"}
    assert "/Cameras/default/rotated/<object>" in paths


def test_unwritable_page_path_is_checked_before_work(
    tmp_path: Path, straight_motion: Callable[..., JointMotion]
) -> None:
    problem, result = problem_and_result()
    target = tmp_path / "no" / "such" / "dir" / "page.html"
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_plan_page(target, problem, result, straight_motion())
    with pytest.raises(InvalidInputError, match="speed"):
        write_plan_page(tmp_path / "p.html", problem, result, straight_motion(), speed=0.0)
    with pytest.raises(InvalidInputError, match="is a folder"):
        Viewer().save_html(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_page_without_trajectory_draws_the_path(tmp_path: Path) -> None:
    problem, result = problem_and_result()
    html = write_plan_page(tmp_path / "p.html", problem, result).read_text()
    commands = read_page_commands(html)
    assert not [c for c in commands if c["type"] == "set_animation"]
    assert "tip_path" in objects_by_layer(commands)


def test_a_problem_alone_draws_the_poses_and_obstacles() -> None:
    problem, _ = problem_and_result()
    viewer = Viewer()
    add_plan(viewer, problem)
    layers = objects_by_layer(read_page_commands(viewer.html()))
    assert {"robot", "start_pose", "goal_pose", "obstacles"} <= set(layers)
    assert not {"tip_path", "trees", "samples"} & set(layers)


def test_floating_page_turns_the_platform_with_its_attitude() -> None:
    from detumbler.dynamics.attitude import platform_attitude
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import time_path
    from detumbler.viewer.plan_page import plan_page_html

    problem = DeploymentProblem.paper()
    traj = time_path(np.array([problem.start, [0.5, 0.6, 2.0], problem.goal]), T_plan=1200.0)
    html = plan_page_html(problem, None, traj, speed=60.0, floating=True)
    (anim,) = [c for c in read_page_commands(html) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert {"/robot/platform_0", "/robot/panel_left_0", "/robot/panel_right_0"} <= set(clips)
    (track,) = [t for t in clips["/robot/platform_0"]["tracks"] if t["name"] == ".quaternion"]
    final = platform_attitude(traj, lift=problem.to_full).quaternion[-1]
    np.testing.assert_allclose(track["keys"][-1]["value"], final, atol=1e-9)
    np.testing.assert_allclose(track["keys"][0]["value"], [0, 0, 0, 1], atol=1e-12)
    assert np.linalg.norm(final[:3]) > 1e-3  # it does turn
    # another robot's page turns its platform by that robot's attitude
    from detumbler.params import PAPER

    params = PAPER.with_platform(panel_offset=2.6)
    html = plan_page_html(problem, None, traj, speed=60.0, floating=True, params=params)
    (anim,) = [c for c in read_page_commands(html) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    (track,) = [t for t in clips["/robot/platform_0"]["tracks"] if t["name"] == ".quaternion"]
    moved = platform_attitude(traj, lift=problem.to_full, params=params).quaternion[-1]
    np.testing.assert_allclose(track["keys"][-1]["value"], moved, atol=1e-9)
    assert np.abs(moved - final).max() > 1e-5
    with pytest.raises(InvalidInputError, match="floating robot"):
        Viewer().play(
            traj, speed=60.0, base_attitude=lambda t: np.tile([0, 0, 0, 1.0], (len(t), 1))
        )
