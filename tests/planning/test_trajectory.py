"""Trajectory timing, eqs. (21)-(25): continuity, rest, bounds, min-time, errors.

Both knot selections (``points``) and both interpolants (``interpolation``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.errors import InvalidInputError, TrajectoryError
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.spline import ClampedSpline, LocalCubic
from detumbler.planning.trajectory import path_points, resample, time_path

OMEGA, DOMEGA = math.radians(0.5), math.radians(5.0)
PATH = np.array(
    [[math.pi / 4, 0.0, math.pi], [0.5, 0.6, 1.8], [0.2, 1.0, 0.7], [0.0, math.pi / 2, 0.0]]
)


class Tight:
    """A problem where only points within 1e-3 of the polyline PATH[0] -> PATH[1] are valid."""

    start, goal = PATH[0], PATH[1]
    lower, upper = np.array([-math.pi, 0.0, -math.pi]), np.full(3, math.pi)  # the paper's box

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        d = PATH[1] - PATH[0]
        s = np.clip((Q - PATH[0]) @ d / (d @ d), 0, 1)
        return np.linalg.norm(Q - PATH[0] - s[:, None] * d, axis=1) < 1e-3

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return np.ones(len(A), bool)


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
        ({"points": "halton"}, r"unknown points 'halton'; valid: resample, path"),
        ({"interpolation": "cubic"}, r"unknown interpolation 'cubic'; valid: spline, local-cubic"),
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


#: A path of many vertices (a bent curve in 3-D), so "path" selects a proper subset.
LONG = np.column_stack(
    [np.linspace(0.0, 1.2, 31), 0.6 * np.sin(np.linspace(0.0, 3.0, 31)), np.linspace(2.0, 0.5, 31)]
)


def test_defaults_are_the_clamped_spline_through_equal_arc_length_knots() -> None:
    """The defaults stay today's timing: scipy's clamped spline through ``resample``'s knots."""
    from scipy.interpolate import CubicSpline

    for path in (PATH, LONG):
        tr = time_path(path)
        assert (tr.points, tr.interpolation) == ("resample", "spline")
        assert isinstance(tr.spline, ClampedSpline)
        knots = resample(path, 12)
        np.testing.assert_array_equal(tr.knots, knots)
        ref = CubicSpline(np.linspace(0.0, 600.0, 12), knots, bc_type="clamped")
        np.testing.assert_allclose(tr.spline.c, ref.c, rtol=0, atol=1e-12)
        explicit = time_path(path, points="resample", interpolation="spline")
        np.testing.assert_array_equal(explicit.spline.c, tr.spline.c)
        assert explicit.max_velocity == tr.max_velocity


def test_path_points_are_vertices_spread_by_arc_length() -> None:
    P = path_points(LONG, 8)
    assert P.shape == (8, 3)
    rows = [int(np.flatnonzero((LONG == q).all(axis=1))[0]) for q in P]
    assert rows[0] == 0 and rows[-1] == 30 and np.all(np.diff(rows) > 0)
    # each kept vertex is the one nearest its equal arc-length mark (no two marks share one here)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(LONG, axis=0), axis=1))]
    marks = np.linspace(0.0, s[-1], 8)
    assert rows == [int(np.abs(s - m).argmin()) for m in marks]
    # few vertices: all of them; crowded marks still give distinct vertices in order
    np.testing.assert_array_equal(path_points(PATH, 12), PATH)
    crowded = np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.0], [3.0, 0.0], [6.0, 0.0]])
    # marks 2 and 4 are both nearest vertex 3: the first takes the vertex before it
    np.testing.assert_array_equal(path_points(crowded, 4), crowded[[0, 2, 3, 4]])


@pytest.mark.parametrize("points", ["resample", "path"])
@pytest.mark.parametrize("interpolation", ["spline", "local-cubic"])
@pytest.mark.parametrize("timing", ["paper", "min-time"])
def test_each_choice_passes_its_knots_at_rest_within_its_limits(
    points: str, interpolation: str, timing: str
) -> None:
    tr = time_path(LONG, points=points, interpolation=interpolation, timing=timing)
    assert (tr.points, tr.interpolation) == (points, interpolation)
    assert tr.knots.shape == (12, 3)
    np.testing.assert_allclose(np.diff(tr.t), tr.dt)  # eq. (21)
    q, v, _ = tr.sample(tr.t)
    np.testing.assert_allclose(q, tr.knots, atol=1e-12)
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-15)
    if points == "path":  # every knot is one of the path's vertices
        assert all((LONG == k).all(axis=1).any() for k in tr.knots)
    else:
        assert not all((LONG == k).all(axis=1).any() for k in tr.knots)
    _, v, a = tr.sample(tr.grid(400))
    assert np.abs(v).max() <= OMEGA * (1 + 1e-9) and np.abs(a).max() <= DOMEGA * (1 + 1e-9)
    # the exact piecewise maxima it reports agree with the dense grid
    assert tr.max_velocity == pytest.approx(np.abs(v).max(), rel=1e-5)
    assert tr.max_acceleration == pytest.approx(np.abs(a).max(), rel=1e-5)
    if timing == "min-time":
        assert max(tr.max_velocity / OMEGA, tr.max_acceleration / DOMEGA) == pytest.approx(1.0)


def test_path_points_with_few_vertices_give_fewer_knots() -> None:
    tr = time_path(PATH, T_plan=1200.0, points="path", waypoints=10)
    np.testing.assert_array_equal(tr.knots, PATH)
    assert len(tr.t) == 4 and tr.dt == pytest.approx(1200.0 / 3)


def test_local_cubic_is_c1_with_catmull_rom_velocities() -> None:
    tr = time_path(LONG, interpolation="local-cubic")
    assert isinstance(tr.spline, LocalCubic)
    c, h = tr.spline.c, tr.dt
    left_v = 3 * c[0] * h**2 + 2 * c[1] * h + c[2]
    left_a = 6 * c[0] * h + 2 * c[1]
    np.testing.assert_allclose(left_v[:-1], c[2, 1:], atol=1e-12 * OMEGA)  # C1
    # knot velocities: central differences of the neighbouring knots
    central = (tr.knots[2:] - tr.knots[:-2]) / (2 * h)
    np.testing.assert_allclose(c[2, 1:], central, atol=1e-15)
    # not C2: the acceleration jumps at the knots, unlike eq. (24)'s spline
    assert np.abs(left_a[:-1] - 2 * c[1, 1:]).max() > 1e-3 * tr.max_acceleration
    # local: moving one knot changes only the pieces within two steps of it
    moved = tr.knots.copy()
    moved[6] += 0.01
    other = LocalCubic(tr.t, moved)
    changed = np.flatnonzero(np.abs(other.c - c).max(axis=(0, 2)) > 0)
    np.testing.assert_array_equal(changed, [4, 5, 6, 7])


def test_local_cubic_too_short_T_plan_reports_the_shortest_that_works() -> None:
    with pytest.raises(TrajectoryError, match="need T_plan >=") as info:
        time_path(LONG, T_plan=50.0, interpolation="local-cubic", points="path")
    T_min = info.value.min_T_plan
    assert T_min is not None and 50.0 < T_min < 600.0
    tr = time_path(LONG, T_plan=T_min, interpolation="local-cubic", points="path")
    assert max(tr.max_velocity / OMEGA, tr.max_acceleration / DOMEGA) == pytest.approx(1.0)
    with pytest.raises(TrajectoryError):
        time_path(LONG, T_plan=0.99 * T_min, interpolation="local-cubic", points="path")


def test_path_points_stop_doubling_once_every_vertex_is_a_knot() -> None:
    with pytest.raises(TrajectoryError, match="every vertex of the path is a knot"):
        time_path(PATH[:3], problem=Tight(), points="path", interpolation="local-cubic")
