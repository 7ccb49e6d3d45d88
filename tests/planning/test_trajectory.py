"""Trajectory timing, eqs. (21)-(25): continuity, rest, bounds, min-time, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.errors import InvalidInputError, TrajectoryError
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import resample, time_path

OMEGA, DOMEGA = math.radians(0.5), math.radians(5.0)
PATH = np.array(
    [[math.pi / 4, 0.0, math.pi], [0.5, 0.6, 1.8], [0.2, 1.0, 0.7], [0.0, math.pi / 2, 0.0]]
)


def test_paper_timing_equal_steps_and_continuity() -> None:
    tr = time_path(PATH, waypoints=10)
    assert tr.duration == pytest.approx(600.0) and tr.dt == pytest.approx(600.0 / 11)
    np.testing.assert_allclose(np.diff(tr.t), tr.dt)  # eq. (21)
    np.testing.assert_allclose(tr.knots[[0, -1]], PATH[[0, -1]])
    # at rest at both ends
    _, v, _ = tr.sample([0.0, tr.duration])
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    # eq. (24): the left piece's end and the right piece's start agree in q, v, a
    c, h = tr.spline.c, tr.dt  # c[:, i] holds piece i's cubic in (t - t_i)
    left_q = c[0] * h**3 + c[1] * h**2 + c[2] * h + c[3]
    left_v = 3 * c[0] * h**2 + 2 * c[1] * h + c[2]
    left_a = 6 * c[0] * h + 2 * c[1]
    np.testing.assert_allclose(left_q[:-1], c[3, 1:], atol=1e-12)
    np.testing.assert_allclose(left_v[:-1], c[2, 1:], atol=1e-12 * OMEGA)
    np.testing.assert_allclose(left_a[:-1], 2 * c[1, 1:], atol=1e-9 * DOMEGA)


def test_bounds_hold_on_a_dense_grid() -> None:
    tr = time_path(PATH)
    _, v, a = tr.sample(tr.grid(400))
    assert np.abs(v).max() <= OMEGA and np.abs(a).max() <= DOMEGA
    # the exact piecewise maxima agree with the dense grid
    assert tr.max_velocity == pytest.approx(np.abs(v).max(), rel=1e-5)
    assert tr.max_acceleration == pytest.approx(np.abs(a).max(), rel=1e-5)


def test_min_time_is_shorter_and_tight() -> None:
    paper = time_path(PATH)
    fast = time_path(PATH, timing="min-time")
    assert fast.duration < paper.duration <= 600.0
    _, v, a = fast.sample(fast.grid(400))
    assert np.abs(v).max() <= OMEGA * (1 + 1e-9) and np.abs(a).max() <= DOMEGA * (1 + 1e-9)
    # one bound is active (here the speed: accelerations are tiny at these time scales)
    assert max(fast.max_velocity / OMEGA, fast.max_acceleration / DOMEGA) == pytest.approx(1.0)
    # uniform time scaling: v scales 1/s
    s = fast.duration / paper.duration
    assert fast.max_velocity == pytest.approx(paper.max_velocity / s, rel=1e-9)


def test_acceleration_bound_can_be_the_active_one() -> None:
    fast = time_path(PATH, omega_max=10.0, domega_max=1e-3, timing="min-time")
    assert fast.max_acceleration == pytest.approx(1e-3, rel=1e-9)
    assert fast.max_velocity < 10.0


def test_too_short_T_plan_reports_the_shortest_that_works() -> None:
    with pytest.raises(TrajectoryError, match="need T_plan >=") as info:
        time_path(PATH, T_plan=100.0)
    T_min = info.value.min_T_plan
    assert T_min is not None and 100.0 < T_min < 600.0
    tr = time_path(PATH, T_plan=T_min)
    assert tr.max_velocity <= OMEGA * (1 + 1e-9)
    with pytest.raises(TrajectoryError):
        time_path(PATH, T_plan=0.99 * T_min)


def test_spline_checked_against_the_problem() -> None:
    problem = DeploymentProblem.paper()
    tr = time_path(PATH, problem=problem)
    assert problem.states_free(tr.sample(tr.grid(50))[0]).all()

    class Tight:  # only points within 1e-3 of the polyline PATH[0] -> PATH[1] are valid
        start, goal = PATH[0], PATH[1]
        lower, upper = problem.lower, problem.upper

        def states_free(self, Q: np.ndarray) -> np.ndarray:
            d = PATH[1] - PATH[0]
            s = np.clip((Q - PATH[0]) @ d / (d @ d), 0, 1)
            return np.linalg.norm(Q - PATH[0] - s[:, None] * d, axis=1) < 1e-3

        def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
            return np.ones(len(A), bool)

    # collinear knots: the spline stays on the segment, and is accepted
    time_path(PATH[:2], problem=Tight())
    # a bent path whose spline cuts the corner is rejected, saying where
    with pytest.raises(TrajectoryError, match="leaves the valid set"):
        time_path(PATH[:3], problem=Tight(), waypoints=2, max_waypoints=8)


def test_resample_equal_arc_length() -> None:
    P = resample([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], 5)
    np.testing.assert_allclose(P, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"omega_max": -1.0}, "omega_max"),
        ({"domega_max": 0.0}, "domega_max"),
        ({"omega_max": float("nan")}, "omega_max"),
        ({"T_plan": -5.0}, "T_plan"),
        ({"timing": "fast"}, "timing"),
        ({"waypoints": -1}, "waypoints"),
    ],
)
def test_bad_input(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        time_path(PATH, **kwargs)  # type: ignore[arg-type]


def test_bad_path() -> None:
    with pytest.raises(InvalidInputError, match="path"):
        time_path(PATH[:1])
    with pytest.raises(InvalidInputError, match="path"):
        time_path([[0.0, np.nan], [1.0, 1.0]])


def test_path_shape_must_fit_the_problem() -> None:
    """Before: a (k, 6) path on the 3-D paper problem was checked as (2k, 3) states."""
    with pytest.raises(
        InvalidInputError, match=r"path must be a \(k, 3\) array for this 3-D problem"
    ):
        time_path(np.zeros((4, 6)), problem=DeploymentProblem.paper())
    with pytest.raises(
        InvalidInputError, match=r"path must be an \(n, d\) array, got shape \(3,\)"
    ):
        time_path(np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"got shape \(1, 2\)"):
        resample([[0.0, 0.0]], 3)


def test_sample_takes_one_time_or_a_vector_of_times() -> None:
    tr = time_path(PATH)
    assert tr.sample(1.0)[0].shape == (1, 3) and tr.sample([1.0, 2.0])[0].shape == (2, 3)
    with pytest.raises(
        InvalidInputError, match=r"one time or an \(m,\) array of times, got shape \(2, 1\)"
    ):
        tr.sample([[1.0], [2.0]])
    with pytest.raises(InvalidInputError, match="real numbers"):
        tr.sample(["1.0"])
