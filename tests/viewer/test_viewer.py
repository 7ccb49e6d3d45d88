"""Viewer: the page is self-contained, holds the robot, the layers and the animation."""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.collision import Box, Cylinder, Sphere
from detumbler.model.dh import DHChain
from detumbler.params import PAPER_GOAL, PAPER_START, lock_wrist
from detumbler.protocol import PlannerTrees
from detumbler.viewer.motion import JointMotion
from detumbler.viewer.page import read_page_commands
from detumbler.viewer.viewer import LAYERS, Viewer, write_plan_page

START3 = np.array(PAPER_START)
GOAL3 = np.array(PAPER_GOAL)


def to_full(Q: Any) -> np.ndarray:
    return lock_wrist(np.asarray(Q, dtype=float).reshape(-1, 3))


def straight_motion(T: float = 600.0, n: int = 13) -> JointMotion:
    t = np.linspace(0.0, T, n)
    return JointMotion.from_arrays(t, START3 + (GOAL3 - START3) * (t / T)[:, None])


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
def page(tmp_path_factory: pytest.TempPathFactory) -> str:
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
    assert all(p.startswith("/robot/link_") or p == "/robot/brush_0" for p in clips)
    clip = next(iter(clips.values()))
    times = [k["time"] for k in clip["tracks"][0]["keys"]]
    # 600 s at speed 60 -> 10 s of page time at 30 fps.
    assert times[-1] / clip["fps"] == pytest.approx(10.0)
    assert anim["options"]["play"] is True


def test_the_camera_is_set(page: str) -> None:
    paths = {c["path"] for c in read_page_commands(page) if c["type"] == "set_property"}
    assert "/Cameras/default/rotated/<object>" in paths


def test_layers_are_shifted_so_the_camera_looks_at_its_target() -> None:
    viewer = Viewer(eye=(5.0, 0.0, 1.0), target=(0.0, 0.0, 1.0))
    moved = {
        c["path"]: np.reshape(c["matrix"], (4, 4)).T
        for c in read_page_commands(viewer.html())
        if c["type"] == "set_transform" and c["path"].count("/") == 1
    }
    assert "/robot" in moved
    np.testing.assert_allclose(moved["/robot"][:3, 3], [0.0, 0.0, -1.0])
    camera = [
        c["value"]
        for c in read_page_commands(viewer.html())
        if c["path"] == "/Cameras/default/rotated/<object>"
    ]
    assert camera == [[5.0, 0.0, -0.0]]  # (x, z, -y) of eye - target


def test_tip_matches_the_dh_chain() -> None:
    viewer = Viewer()
    rng = np.random.default_rng(0)
    Q = rng.uniform(-math.pi, math.pi, (5, 6))
    chain = DHChain.paper()
    expected = np.array([chain.tip(q) for q in Q])
    np.testing.assert_allclose(viewer.tip_positions(Q), expected, atol=1e-9)


def test_play_returns_the_page_duration() -> None:
    viewer = Viewer()
    assert viewer.play(straight_motion(T=60.0), speed=4.0) == pytest.approx(15.0)
    assert viewer.duration == pytest.approx(15.0)


def test_play_keeps_the_speed_exact() -> None:
    viewer = Viewer()
    assert viewer.play(straight_motion(T=10.0), speed=3.0, fps=7.0) == pytest.approx(10.0 / 3.0)
    assert viewer.play(straight_motion(T=1e5), speed=1.0) == pytest.approx(1e5)


def test_play_accepts_a_trajectory_object() -> None:
    motion = straight_motion()

    class Timed:
        duration = 600.0

        def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            q = motion.sample(t)[:, :3]
            return q, np.zeros_like(q), np.zeros_like(q)

    viewer = Viewer()
    assert viewer.play(Timed(), speed=100.0) == pytest.approx(6.0)


@pytest.mark.parametrize("speed", [0.0, -1.0, math.inf, math.nan])
def test_bad_speed(speed: float) -> None:
    with pytest.raises(InvalidInputError, match="speed must be a finite number > 0"):
        Viewer().play(straight_motion(), speed=speed)


def test_bad_trajectory_objects() -> None:
    viewer = Viewer()
    with pytest.raises(InvalidInputError, match="JointMotion"):
        viewer.play(np.zeros((3, 6)))

    class SevenJoints:
        duration = 1.0

        def sample(self, t: np.ndarray) -> np.ndarray:
            return np.zeros((t.shape[0], 7))

    with pytest.raises(InvalidInputError, match=r"\(\d+, 6\) or \(\d+, 3\)"):
        viewer.play(SevenJoints())


def test_bad_configuration() -> None:
    viewer = Viewer()
    with pytest.raises(InvalidInputError, match="6 arm joint angles"):
        viewer.show(np.zeros(5))
    with pytest.raises(InvalidInputError, match="finite"):
        viewer.show([0, 0, math.nan, 0, 0, 0])


def test_bad_trees() -> None:
    viewer = Viewer()
    with pytest.raises(InvalidInputError, match=r"shape \(trees, 4\)"):
        viewer.add_trees(np.zeros((4, 3)), np.zeros((2, 5), dtype=int))
    with pytest.raises(InvalidInputError, match="-1..3"):
        viewer.add_trees(np.zeros((4, 3)), np.array([[-1, 0, 7, 1]]))


def test_unwritable_page_path_is_checked_before_work(tmp_path: Path) -> None:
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


def test_live_viewer_serves_on_localhost() -> None:
    with Viewer(live=True) as viewer:
        assert viewer.url is not None
        assert viewer.url.startswith("http://127.0.0.1:")
        viewer.show(np.zeros(6))
    assert viewer.url is None
