"""Robot parameters: validation, the platform's inertia and panel placement as parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.dynamics.generalized_jacobian import paper_base_jacobians, pinocchio_base_jacobians
from detumbler.dynamics.lagrangian_floating import platform_inertia
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.params import PAPER, RobotParameters


def test_the_papers_platform_inertia_comes_from_the_panel_offset() -> None:
    mass, inertia = platform_inertia(PAPER)
    assert mass == 1040.0
    np.testing.assert_allclose(np.diag(inertia), [569.6, 402.0, 569.6])
    moved = PAPER.with_platform(panel_offset=2.5)
    np.testing.assert_allclose(
        np.diag(platform_inertia(moved)[1]), [440.0 + 40.0 * 2.5**2, 402.0, 440.0 + 250.0]
    )
    scaled = PAPER.with_platform(inertia_scale=1.2)
    assert scaled.platform_inertia == pytest.approx((480.0, 480.0, 480.0))
    assert scaled.panel_offset == PAPER.panel_offset and scaled.panel_inertia == (20.0, 1.0, 20.0)
    assert PAPER.with_platform() == PAPER


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"panel_offset": 1.7}, "panel_offset must be a finite number >= 1.8 m"),
        ({"panel_offset": math.nan}, "panel_offset must be a finite number >= 1.8 m"),
        ({"platform_mass": 0.0}, "platform_mass must be a finite number > 0"),
        ({"platform_inertia": (400.0, 400.0)}, "platform_inertia must be a tuple of 3"),
        ({"platform_inertia": (1.0, 1.0, 400.0)}, "principal moments of a body"),
        ({"panel_size": (1.6, 2.0, -1.0)}, "panel_size must be a tuple of 3 finite numbers > 0"),
    ],
)
def test_bad_parameters_are_refused(changes: dict, message: str) -> None:
    with pytest.raises(InvalidInputError, match=message):
        RobotParameters(**changes)


@pytest.mark.parametrize("scale", [0.0, -1.0, math.inf, math.nan])
def test_bad_inertia_scales_are_refused(scale: float) -> None:
    with pytest.raises(InvalidInputError, match="inertia_scale must be a finite number > 0"):
        PAPER.with_platform(inertia_scale=scale)


def test_generated_floating_model_matches_the_hand_derived_jacobian() -> None:
    params = PAPER.with_platform(inertia_scale=1.2, panel_offset=2.5)
    robot = load_robot("floating", params=params)
    Q = np.random.default_rng(3).uniform(-np.pi, np.pi, (8, 6))
    ours = paper_base_jacobians(Q, compiled=False, params=params)
    np.testing.assert_allclose(pinocchio_base_jacobians(robot.model)(Q), ours, atol=1e-10)
    # and differs from the paper's robot, which the packaged URDF still holds
    paper = paper_base_jacobians(Q, compiled=False)
    assert np.abs(ours - paper).max() > 1e-3
    packaged = pinocchio_base_jacobians(load_robot("floating").model)(Q)
    np.testing.assert_allclose(packaged, paper, atol=1e-10)
    with pytest.raises(InvalidInputError, match="urdf= or params="):
        load_robot("floating", urdf=robot.urdf, params=params)
