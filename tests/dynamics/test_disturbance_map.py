"""Disturbance map of the (q2, q3) plane against Pinocchio's generalized Jacobian.

Tolerances: 1e-12 [rad/rad] for the map's singular values against a
Pinocchio crba Jacobian at the same points (exact linear algebra); the
least-turning direction turns the platform by < 1e-12 of the most-turning one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.dynamics.disturbance_map import disturbance_map
from detumbler.dynamics.generalized_jacobian import pinocchio_base_jacobian
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.params import lock_wrist


def test_map_matches_pinocchio_and_the_null_direction_does_not_turn_the_platform() -> None:
    dmap = disturbance_map(q1=0.4, resolution=9)
    robot = load_robot("floating")
    q = robot.neutral()
    rng = np.random.default_rng(5)
    rows, cols = np.nonzero(dmap.valid)
    for k in rng.choice(rows.shape[0], 12, replace=False):
        i, j = rows[k], cols[k]
        q[7:] = lock_wrist([0.4, dmap.q2[j], dmap.q3[i]])
        Jw = pinocchio_base_jacobian(robot.model, robot.data, q)[3:, 1:3]
        s = np.linalg.svd(Jw, compute_uv=False)
        assert dmap.sigma_max[i, j] == pytest.approx(s[0], abs=1e-12)
        assert dmap.sigma_min[i, j] == pytest.approx(s[1], abs=1e-12)
        u = dmap.direction[i, j]
        assert np.linalg.norm(u) == pytest.approx(1.0)
        assert np.linalg.norm(Jw @ u) < 1e-12 * s[0]
        assert s[0] > 1e-3  # other directions do turn it
    assert np.all(np.isnan(dmap.sigma_max[~dmap.valid]))


@pytest.mark.parametrize(("q1", "resolution"), [(math.nan, 9), (0.0, 2), (0.0, 9.5), (0.0, True)])
def test_bad_arguments_are_refused(q1: float, resolution: object) -> None:
    with pytest.raises(InvalidInputError):
        disturbance_map(q1, resolution)  # type: ignore[arg-type]
