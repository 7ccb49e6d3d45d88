"""SceneRecorder keeps meshcat's scene without a server; the page replays it."""

from __future__ import annotations

from typing import Any

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import numpy as np
import pytest

from detumbler.viewer.page import SceneRecorder, page_html, read_page_commands


class Collect:
    def __init__(self) -> None:
        self.sent: list[Any] = []

    def send(self, command: Any) -> None:
        self.sent.append(command)


def test_later_commands_replace_earlier_ones() -> None:
    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    vis["a/b"].set_object(mg.Box([1, 1, 1]))
    vis["a/b"].set_object(mg.Sphere(1.0))
    vis["a/b"].set_transform(np.eye(4))
    vis["a/c"].set_object(mg.Box([1, 2, 3]))
    vis["a/c"].delete()
    commands = read_page_commands(rec.get_scene())
    objects = [c for c in commands if c["type"] == "set_object"]
    assert [c["path"] for c in objects] == ["/meshcat/a/b"]
    assert objects[0]["object"]["geometries"][0]["type"] == "SphereGeometry"


def test_animations_come_after_their_objects_and_commands_are_forwarded() -> None:
    forward = Collect()
    rec = SceneRecorder(forward=forward)
    vis = meshcat.Visualizer(window=rec)
    anim = meshcat.animation.Animation()
    with anim.at_frame(vis, 0) as frame:
        frame["box"].set_transform(np.eye(4))
    vis.set_animation(anim)
    vis["box"].set_object(mg.Box([1, 1, 1]))
    kinds = [c["type"] for c in read_page_commands(page_html(rec.commands()))]
    assert kinds == ["set_object", "set_animation"]
    assert len(forward.sent) == 2


def test_page_without_commands_block() -> None:
    with pytest.raises(ValueError, match="detumbler-commands"):
        read_page_commands("<html></html>")
