"""SpaceLayout against OMPL: rows, distances, interpolation, measure, samples, motion checks."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from detumbler_ompl import BiFMTstar, OMPLProblem
from detumbler_ompl._spaces import SpaceLayout
from detumbler_ompl.validity import BatchStateValidityChecker

from detumbler.errors import UnsupportedSpaceError
from tests.plugins.detumbler_ompl.spaces import PROBLEMS


def _box(n: int, lo: float = -1.0, hi: float = 1.0) -> Any:
    b = ob.RealVectorBounds(n)
    b.setLow(lo)
    b.setHigh(hi)
    return b


def _real() -> Any:
    s = ob.RealVectorStateSpace(3)
    s.setBounds(_box(3, -2.0, 1.0))
    return s


def _se2() -> Any:
    s = ob.SE2StateSpace()
    s.setBounds(_box(2))
    return s


def _se3() -> Any:
    s = ob.SE3StateSpace()
    s.setBounds(_box(3))
    return s


def _base_arm() -> Any:
    s = ob.CompoundStateSpace()
    s.addSubspace(_se2(), 1.0)
    arm = ob.RealVectorStateSpace(4)
    arm.setBounds(-2.0, 2.0)
    s.addSubspace(arm, 0.3)
    return s


def _nested() -> Any:
    joints = ob.CompoundStateSpace()
    joints.addSubspace(ob.SO2StateSpace(), 1.0)
    joints.addSubspace(ob.SO2StateSpace(), 2.0)
    s = ob.CompoundStateSpace()
    s.addSubspace(_se3(), 1.5)
    s.addSubspace(joints, 0.5)
    s.addSubspace(ob.SO3StateSpace(), 0.25)
    return s


SPACES: dict[str, Callable[[], Any]] = {
    "real": _real,
    "so2": ob.SO2StateSpace,
    "so3": ob.SO3StateSpace,
    "se2": _se2,
    "se3": _se3,
    "base_arm": _base_arm,
    "nested": _nested,
}


def _random_rows(space: Any, layout: SpaceLayout, n: int) -> np.ndarray:
    sampler = space.allocDefaultStateSampler()
    state = space.allocState()
    rows = []
    for _ in range(n):
        sampler.sampleUniform(state)
        rows.append(layout.to_array(state))
    return np.array(rows)


@pytest.mark.parametrize("name", sorted(SPACES))
def test_distance_interpolation_and_measure_agree_with_ompl(name: str) -> None:
    space = SPACES[name]()
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: True)
    si.setup()
    layout = SpaceLayout(space)
    A = _random_rows(space, layout, 60)
    B = _random_rows(space, layout, 60)
    t = np.random.default_rng(0).random(60)
    metric = layout.metric if layout.metric is not None else None
    a, b, m = space.allocState(), space.allocState(), space.allocState()
    ompl_d, ompl_mid = [], []
    for i in range(60):
        layout.fill(a, A[i])
        layout.fill(b, B[i])
        ompl_d.append(si.distance(a, b))
        space.interpolate(a, b, float(t[i]), m)
        ompl_mid.append(layout.to_array(m))
    if metric is None:  # the Euclidean fast path
        assert name == "real"
        np.testing.assert_allclose(np.linalg.norm(A - B, axis=1), ompl_d, rtol=1e-12)
        return
    np.testing.assert_allclose(metric.distances(A, B), ompl_d, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(metric.interpolate(A, B, t), ompl_mid, rtol=0, atol=1e-12)
    assert metric.measure == pytest.approx(space.getMeasure(), rel=1e-12)
    assert metric.dimension == space.getDimension()


@pytest.mark.parametrize("name", sorted(SPACES))
def test_rows_round_trip_and_samples_stay_in_bounds(name: str) -> None:
    space = SPACES[name]()
    layout = SpaceLayout(space)
    rows = _random_rows(space, layout, 30)
    state = space.allocState()
    for row in rows:
        np.testing.assert_array_equal(layout.to_array(layout.fill(state, row)), row)
    if layout.metric is not None:
        samples = layout.metric.from_unit(
            np.random.default_rng(1).random((300, space.getDimension()))
        )
        for row in samples:
            assert space.satisfiesBounds(layout.fill(state, row))
        assert np.all(layout.metric.inside(rows))


def test_so2_path_goes_through_pi() -> None:
    space = ob.SO2StateSpace()
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: True)
    a, b = space.allocState(), space.allocState()
    a.value, b.value = 3.0, -3.0
    ss.setStartAndGoalStates(a, b)
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=200, seed=1))
    assert ss.solve(5.0)
    path = ss.getSolutionPath()
    assert path.length() == pytest.approx(2 * math.pi - 6.0, rel=1e-12)
    # every waypoint lies on the short arc through pi: |angle| >= 3
    assert all(abs(path.getState(i).value) >= 3.0 - 1e-12 for i in range(path.getStateCount()))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (ob.DubinsStateSpace, "DubinsStateSpace is not supported: its distance is not symmetric"),
        (ob.ReedsSheppStateSpace, "ReedsSheppStateSpace is not supported"),
        (lambda: ob.DiscreteStateSpace(0, 5), "DiscreteStateSpace is not supported"),
        (ob.TimeStateSpace, "TimeStateSpace is not supported"),
    ],
)
def test_other_spaces_are_refused_naming_the_supported_ones(make: Any, match: str) -> None:
    space = make()
    si = ob.SpaceInformation(space)
    with pytest.raises(UnsupportedSpaceError, match=match) as info:
        BiFMTstar(si)
    assert "ob.SE3StateSpace" in str(info.value) and "CompoundStateSpace" in str(info.value)


def test_dubins_inside_a_compound_space_is_refused() -> None:
    space = ob.CompoundStateSpace()
    space.addSubspace(ob.SO2StateSpace(), 1.0)
    space.addSubspace(ob.DubinsStateSpace(), 1.0)
    with pytest.raises(UnsupportedSpaceError, match="Dubins"):
        BiFMTstar(ob.SpaceInformation(space))


@pytest.mark.parametrize("name", ["se2", "se3", "arm7"])
def test_fast_path_motion_checks_equal_ompl_check_motion(name: str) -> None:
    """Cross-check: numpy interpolation + batch validity against si.checkMotion per motion."""
    p = PROBLEMS[name]
    space = p.make_space()
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(BatchStateValidityChecker(si, p.valid_rows, p.valid_row))
    si.setStateValidityCheckingResolution(0.01)
    layout = SpaceLayout(space)
    start = layout.fill(space.allocState(), np.array(p.start))
    ss.setStartAndGoalStates(start, layout.fill(space.allocState(), np.array(p.goals[0])))
    si.setup()
    fast = OMPLProblem(si, ss.getProblemDefinition())
    slow = OMPLProblem(si, ss.getProblemDefinition(), batch=False)
    assert fast.fast_motions and not slow.fast_motions
    rng = np.random.default_rng(7)
    A = fast.metric.from_unit(rng.random((300, fast.metric.dimension)))
    B = fast.metric.from_unit(rng.random((300, fast.metric.dimension)))
    B[:150] = fast.metric.interpolate(A[:150], B[:150], 0.1)  # short motions too
    expected = slow.segments_free(A, B)
    assert 0.1 < expected.mean() < 0.9  # both outcomes occur
    np.testing.assert_array_equal(fast.segments_free(A, B), expected)


def test_a_layout_describes_a_real_vector_space_of_its_bounds_only() -> None:
    space = ob.RealVectorStateSpace(2)
    space.setBounds(_box(2))
    layout = SpaceLayout(space)
    assert layout.describes(space)
    same = ob.RealVectorStateSpace(2)
    same.setBounds(_box(2))
    assert layout.describes(same)
    wider = ob.RealVectorStateSpace(3)
    wider.setBounds(_box(3))
    assert not layout.describes(wider)
    space.setBounds(_box(2, -1.0, 2.0))
    assert not layout.describes(space)
    se2 = ob.SE2StateSpace()
    se2.setBounds(_box(2))
    assert not SpaceLayout(se2).describes(se2)  # other spaces are read again every time
