"""Viewer: the scene's layers, the camera, the animation and the live server."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.viewer.motion import JointMotion
from detumbler.viewer.page import read_page_commands
from detumbler.viewer.viewer import Viewer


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


def test_play_returns_the_page_duration(straight_motion: Callable[..., JointMotion]) -> None:
    viewer = Viewer()
    assert viewer.play(straight_motion(T=60.0), speed=4.0) == pytest.approx(15.0)
    assert viewer.duration == pytest.approx(15.0)


@pytest.mark.slow
def test_play_keeps_the_speed_exact(straight_motion: Callable[..., JointMotion]) -> None:
    viewer = Viewer()
    assert viewer.play(straight_motion(T=10.0), speed=3.0, fps=7.0) == pytest.approx(10.0 / 3.0)
    assert viewer.play(straight_motion(T=1e5), speed=1.0) == pytest.approx(1e5)


def test_play_accepts_a_trajectory_object(straight_motion: Callable[..., JointMotion]) -> None:
    motion = straight_motion()

    class Timed:
        duration = 600.0

        def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            q = motion.sample(t)[:, :3]
            return q, np.zeros_like(q), np.zeros_like(q)

    viewer = Viewer()
    assert viewer.play(Timed(), speed=100.0) == pytest.approx(6.0)


@pytest.mark.parametrize("speed", [0.0, -1.0, math.inf, math.nan])
def test_bad_speed(speed: float, straight_motion: Callable[..., JointMotion]) -> None:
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


def test_live_viewer_serves_on_localhost() -> None:
    with Viewer(live=True) as viewer:
        assert viewer.url is not None
        assert viewer.url.startswith("http://127.0.0.1:")
        viewer.show(np.zeros(6))
    assert viewer.url is None
