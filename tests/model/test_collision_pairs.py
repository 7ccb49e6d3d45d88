"""Our robot's collision pairs, per geometry: which are checked, which are not and why."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from detumbler.model.collision import CollisionChecker
from detumbler.model.robot import load_robot, srdf_path
from detumbler.model.urdfgen import PENETRATION_TOLERANCE, build_urdf, geometry_parents
from detumbler.params import PAPER_GOAL, PAPER_START, lock_wrist

BASE = ("platform_0", "panel_left_0", "panel_right_0")
MOVING = ("link_2_0", "tube_2_0", "link_3_0", "tube_3_0", "link_4_0", "link_5_0", "link_6_0")

#: Every geometry pair checked: the arm against the platform and panels (link_1's
#: housing is mounted on the deck: only the panels), and these self pairs.
SELF_ENABLED = {
    ("brush_0", "link_1_0"),
    ("brush_0", "link_2_0"),
    ("brush_0", "link_3_0"),
    ("brush_0", "tube_2_0"),
    ("brush_0", "tube_3_0"),
    ("link_1_0", "link_3_0"),
    ("link_3_0", "link_5_0"),
    ("link_3_0", "link_6_0"),
}
ENABLED = (
    SELF_ENABLED
    | {(b, "link_1_0") for b in BASE[1:]}
    | {(b, m) for b in BASE for m in (*MOVING, "brush_0")}
)

#: The SRDF's disabled link pairs (one geometry per link) with MoveIt's reasons.
DISABLED = {
    ("brush", "link_4"): "User",  # the brush leaves from inside the wrist housings
    ("brush", "link_5"): "User",
    ("brush", "link_6"): "Adjacent",
    ("link_1", "link_2"): "Adjacent",
    ("link_1", "link_4"): "Default",  # stowed: the wrist sits in the shoulder
    ("link_1", "link_5"): "Default",
    ("link_1", "link_6"): "Default",
    ("link_1", "platform"): "Adjacent",
    ("link_1", "tube_2"): "Always",  # L1 leaves from the shoulder centre
    ("link_1", "tube_3"): "Default",  # stowed: L2 ends at the shoulder centre
    ("link_2", "link_3"): "Adjacent",
    ("link_2", "link_4"): "Default",
    ("link_2", "link_5"): "Default",
    ("link_2", "link_6"): "Default",
    ("link_2", "tube_2"): "Adjacent",
    ("link_2", "tube_3"): "Default",
    ("link_3", "link_4"): "Adjacent",
    ("link_3", "tube_2"): "Always",  # L1 ends at the elbow centre
    ("link_3", "tube_3"): "Adjacent",
    ("link_4", "link_5"): "Adjacent",
    ("link_4", "link_6"): "Always",  # the wrist housings share one centre
    ("link_4", "tube_2"): "Default",  # stowed: folded L2 lies on L1
    ("link_4", "tube_3"): "Always",  # L2 ends at the wrist centre
    ("link_5", "link_6"): "Adjacent",
    ("link_5", "tube_2"): "Default",
    ("link_5", "tube_3"): "Always",
    ("link_6", "tube_2"): "Default",
    ("link_6", "tube_3"): "Always",
    ("panel_left", "panel_right"): "Adjacent",
    ("panel_left", "platform"): "Adjacent",
    ("panel_right", "platform"): "Adjacent",
    ("tube_2", "tube_3"): "Default",
}


def _names(gmodel: pin.GeometryModel, pairs: list[pin.CollisionPair]) -> set[tuple[str, str]]:
    n = [g.name for g in gmodel.geometryObjects]
    out = set()
    for p in pairs:
        a, b = sorted((n[p.first], n[p.second]))
        out.add((a, b))
    return out


def _norm(pairs: set[tuple[str, str]]) -> set[tuple[str, str]]:
    return {(min(a, b), max(a, b)) for a, b in pairs}


def test_enabled_pairs_are_the_listed_ones() -> None:
    robot = load_robot()
    gm = robot.collision_model
    assert _names(gm, list(gm.collisionPairs)) == _norm(ENABLED)
    assert len(ENABLED) == 34


def test_srdf_reasons_are_the_listed_ones() -> None:
    root = ET.parse(srdf_path()).getroot()
    got = {
        (el.get("link1"), el.get("link2")): el.get("reason")
        for el in root.findall("disable_collisions")
    }
    assert got == DISABLED
    parents = geometry_parents(build_urdf())
    for (a, b), reason in DISABLED.items():
        tree_adjacent = parents.get(a) == b or parents.get(b) == a
        rigid_to_platform = {a, b} <= {"platform", "panel_left", "panel_right"}
        assert (reason == "Adjacent") == (tree_adjacent or rigid_to_platform), (a, b)


def test_collision_model_agrees_with_all_pairs_except_the_listed() -> None:
    robot = load_robot()
    reference = robot.collision_model.copy()
    reference.removeAllCollisionPairs()
    objs = list(reference.geometryObjects)
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            if objs[i].parentJoint != objs[j].parentJoint:  # rigid pairs never move
                reference.addCollisionPair(pin.CollisionPair(i, j))
    rdata = pin.GeometryData(reference)
    for request in rdata.collisionRequests:
        request.security_margin = -PENETRATION_TOLERANCE
    names = [g.name for g in objs]
    ref_pairs = [tuple(sorted((names[p.first], names[p.second]))) for p in reference.collisionPairs]
    enabled = np.array([pair in _norm(ENABLED) for pair in ref_pairs])
    listed = {(f"{a}_0", f"{b}_0") for a, b in DISABLED}
    assert all(pair in listed for pair, on in zip(ref_pairs, enabled, strict=True) if not on)
    checker = CollisionChecker(robot)
    model, data = robot.model, robot.model.createData()
    Q = np.random.default_rng(14).uniform(-np.pi, np.pi, (600, 6))
    Q[:100, 4] = np.pi / 2  # wrist straight, where the wrist pairs are at rest
    hidden = 0
    for q in Q:
        pin.computeCollisions(model, data, reference, rdata, q, False)
        ref = np.array([r.isCollision() for r in rdata.collisionResults])
        assert checker.in_collision(q) == bool(ref[enabled].any())
        assert _norm(set(checker.colliding_pairs(q))) == {
            p for p, c, on in zip(ref_pairs, ref, enabled, strict=True) if c and on
        }
        hidden += int(ref[~enabled].any())
    assert hidden > 0  # the listed pairs do overlap somewhere: the test can tell


@pytest.mark.parametrize("q", [PAPER_START, PAPER_GOAL])
def test_paper_start_and_goal_stay_collision_free(q: tuple[float, ...]) -> None:
    checker = CollisionChecker(load_robot())
    assert checker.colliding_pairs(lock_wrist(np.atleast_2d(q))[0]) == []
