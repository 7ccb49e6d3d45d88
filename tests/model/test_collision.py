"""Collision checking on the URDF's collision model."""

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.collision import Box, CollisionChecker, Cylinder, Sphere

START = np.array([np.pi / 4, 0, np.pi, 0, np.pi / 2, 0])
GOAL = np.array([0, np.pi / 2, 0, 0, np.pi / 2, 0])


@pytest.fixture(scope="module")
def checker() -> CollisionChecker:
    return CollisionChecker()


def test_paper_start_and_goal_are_collision_free(checker: CollisionChecker) -> None:
    assert checker.states_free(np.array([START, GOAL])).all()


def test_arm_into_the_deck_collides(checker: CollisionChecker) -> None:
    # q2 < 0 swings L1 down into the platform.
    q = GOAL.copy()
    q[1] = -0.6
    assert checker.in_collision(q)
    assert any("platform" in a + b for a, b in checker.colliding_pairs(q))


def test_brush_against_panel_collides(checker: CollisionChecker) -> None:
    # Arm along -y over the right panel, elbow bent down so the wrist reaches it.
    q = np.array([0.0, 0.0, -1.2, 0.0, np.pi / 2, 0.0])
    pairs = checker.colliding_pairs(q)
    assert any("panel" in a or "panel" in b for a, b in pairs), pairs


def test_obstacle_blocks(checker: CollisionChecker) -> None:
    # A beam crossing the vertical line above the shoulder, clear of the deck.
    mast = Cylinder(radius=0.1, length=1.0, position=(0.0, 0.0, 2.0), rpy=(np.pi / 2, 0.0, 0.0))
    blocked = CollisionChecker(
        checker.robot, [mast, Sphere(0.2, (3, 3, 3)), Box((1, 1, 1), (5, 5, 5))]
    )
    assert not blocked.states_free(GOAL[None, :])[0]  # the upright arm passes through the beam
    assert blocked.states_free(START[None, :])[0]


def test_bad_obstacles() -> None:
    with pytest.raises(InvalidInputError, match="> 0"):
        Sphere(-1.0, (0, 0, 0))
    with pytest.raises(InvalidInputError, match="length 3"):
        Box((1, 1), (0, 0, 0))  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="finite"):
        Cylinder(0.1, 1.0, (0, np.nan, 0))
