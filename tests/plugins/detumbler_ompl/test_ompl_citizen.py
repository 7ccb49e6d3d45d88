"""BiFMTstar / FMTstar called as OMPL users call og.FMT / og.BFMT: solve's
arguments, re-solving before clear(), goal types, and FMT/BFMT's setters.
"""

from __future__ import annotations

import gc
import logging
import math
import time

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from detumbler_ompl import BiFMTstar, FMTstar
from detumbler_ompl._states import path_to_array

from detumbler.errors import InvalidInputError, UnsupportedSettingError


def _planner(ss: og.SimpleSetup, cls: type = BiFMTstar, **kwargs: object) -> BiFMTstar:
    """A planner set up on ``ss``'s problem definition, to call ``solve`` on directly."""
    ss.setup()
    planner = cls(ss.getSpaceInformation(), **kwargs)
    planner.setProblemDefinition(ss.getProblemDefinition())
    planner.setup()
    return planner


# --- solve's argument -------------------------------------------------------


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_solve_takes_seconds_a_callable_or_a_condition(cls, disc_problem, simple_setup) -> None:
    for ptc in (5.0, 5, lambda: False, ob.PlannerTerminationCondition(lambda: False)):
        ss = simple_setup(disc_problem())
        planner = _planner(ss, cls, samples=300, seed=3)
        assert planner.solve(ptc) == ob.PlannerStatus.EXACT_SOLUTION
        assert ss.getProblemDefinition().hasExactSolution()
    ss = simple_setup(disc_problem())
    assert _planner(ss, cls, samples=300).solve(lambda: True) == ob.PlannerStatus.TIMEOUT
    assert _planner(ss, cls, samples=300).solve(0.0) == ob.PlannerStatus.TIMEOUT
    for bad in ("2.0", None, True, math.nan):
        with pytest.raises(TypeError, match="number of seconds"):
            _planner(ss, cls).solve(bad)


def test_setup_loads_the_compiled_kernels_once_per_kind(
    disc_problem, simple_setup, monkeypatch: pytest.MonkeyPatch
) -> None:
    from detumbler_ompl import planners

    calls: list[tuple[str, str]] = []
    monkeypatch.setattr(
        planners, "warm_up", lambda core, box: calls.append((core.name, core.neighbourhood))
    )
    monkeypatch.setattr(planners, "_KERNELS", planners._Kernels())
    ss = simple_setup(disc_problem())
    for cls, extra in (
        (BiFMTstar, {}),
        (FMTstar, {}),
        (BiFMTstar, {}),
        (BiFMTstar, {"k_nearest": False}),
    ):
        ss.setPlanner(cls(ss.getSpaceInformation(), samples=100, **extra))
        ss.setup()  # SimpleSetup.solve and Benchmark call it before solve
    # one warm-up per core and neighbourhood: the ball's kernels only when asked for
    assert calls == [("BiFMTstar", "knn"), ("FMTstar", "knn"), ("BiFMTstar", "ball")]


def test_solve_without_setup_spends_no_more_than_its_deadline_on_the_kernels(
    disc_problem, simple_setup, monkeypatch: pytest.MonkeyPatch
) -> None:
    import threading

    from detumbler_ompl import planners

    release = threading.Event()
    monkeypatch.setattr(planners, "warm_up", lambda core, box: release.wait(60))
    monkeypatch.setattr(planners, "_KERNELS", planners._Kernels())
    ss = simple_setup(disc_problem())
    planner = BiFMTstar(ss.getSpaceInformation(), samples=100, seed=0)
    planner.setProblemDefinition(ss.getProblemDefinition())
    # kernels still loading (a fresh install compiling them): the deadline wins
    assert planner.solve(0.05) == ob.PlannerStatus.TIMEOUT
    release.set()  # loading ends, outside any deadline
    planners._KERNELS.start(*planner._warm_up_kind()).join(60)
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION


def _slow_setup(simple_setup, disc_problem, slow_after: int) -> tuple[og.SimpleSetup, list[float]]:
    """A per-state checker that sleeps 1 ms a state after its first ``slow_after`` calls.

    Returns the setup and a list that receives the time the checker turned slow.
    """
    problem = disc_problem()
    ss = simple_setup(problem, checker="callback")
    calls = [0]
    slow_since: list[float] = []

    def valid(state: ob.State) -> bool:
        calls[0] += 1
        if calls[0] > slow_after:
            if not slow_since:
                slow_since.append(time.perf_counter())
            time.sleep(0.001)
        return math.hypot(state[0], state[1]) > problem.r

    ss.setStateValidityChecker(valid)
    return ss, slow_since


def test_deadline_holds_during_sampling_with_a_slow_checker(disc_problem, simple_setup) -> None:
    # 1000 samples at >= 1 ms a state take > 1 s. A behaviour bound with a wide
    # margin (timing itself belongs in benchmarks/): TIMEOUT well before that.
    ss, _ = _slow_setup(simple_setup, disc_problem, slow_after=0)
    planner = _planner(ss, samples=1000, seed=1)
    t0 = time.perf_counter()
    status = planner.solve(0.05)
    assert time.perf_counter() - t0 < 0.5
    assert status == ob.PlannerStatus.TIMEOUT
    assert not ss.getProblemDefinition().hasSolution()


def test_deadline_holds_inside_a_batch_of_edge_checks(disc_problem, simple_setup) -> None:
    # Fast while sampling (300 samples, < 1000 draws), slow for the edge checks
    # of the first round (thousands of states): the stop must come from
    # polling between edges, not between rounds.
    ss, slow_since = _slow_setup(simple_setup, disc_problem, slow_after=1000)

    def stop() -> bool:
        return bool(slow_since) and time.perf_counter() > slow_since[0] + 0.05

    planner = _planner(ss, samples=300, seed=1, batch=False)
    status = planner.solve(stop)
    assert slow_since, "the checker never turned slow: sampling drew more states than expected"
    assert status == ob.PlannerStatus.TIMEOUT
    assert time.perf_counter() - slow_since[0] < 0.5
    assert planner.last_result is not None and not planner.last_result.solved


# --- solve again before clear() ---------------------------------------------


def test_solve_before_clear_returns_the_previous_solution_as_fmt(
    disc_problem, simple_setup
) -> None:
    ss = simple_setup(disc_problem())
    planner = _planner(ss, samples=300, seed=5)
    pdef = ss.getProblemDefinition()
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    first = planner.last_result
    path = path_to_array(pdef.getSolutionPath(), 2)
    pdef.clearSolutionPaths()
    # og.FMT: "solve() called before clear(); returning previous solution"
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.last_result is first
    np.testing.assert_array_equal(path_to_array(pdef.getSolutionPath(), 2), path)
    planner.clear()
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.last_result is not first


def test_solve_after_a_timeout_or_on_a_new_query_plans_afresh(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    planner = _planner(ss, samples=300, seed=5)
    assert planner.solve(lambda: True) == ob.PlannerStatus.TIMEOUT
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    first = planner.last_result
    pdef = ss.getProblemDefinition()
    goal = ss.getSpaceInformation().allocState()
    goal[0], goal[1] = 0.8, 0.5
    pdef.setGoalState(goal)
    assert planner.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.last_result is not first
    np.testing.assert_allclose(path_to_array(pdef.getSolutionPath(), 2)[-1], [0.8, 0.5])


# --- goals ------------------------------------------------------------------


def _goal_states(ss: og.SimpleSetup, points: list[tuple[float, float]]) -> ob.GoalStates:
    si = ss.getSpaceInformation()
    goal = ob.GoalStates(si)
    for x, y in points:
        state = si.allocState()
        state[0], state[1] = x, y
        goal.addState(state)
    return goal


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_goal_states_with_one_state(cls, disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    ss.setGoal(_goal_states(ss, [(0.8, 0.0)]))
    ss.setPlanner(cls(ss.getSpaceInformation(), samples=300, seed=2))
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    np.testing.assert_allclose(path_to_array(ss.getSolutionPath(), 2)[-1], [0.8, 0.0])


def test_goal_states_skip_invalid_ones_and_end_at_the_best(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    # inside the disc, out of bounds, far, near the start
    ss.setGoal(_goal_states(ss, [(0.1, 0.0), (2.0, 0.0), (0.9, 0.9), (-0.2, 0.7)]))
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=300, seed=2))
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    np.testing.assert_allclose(path_to_array(ss.getSolutionPath(), 2)[-1], [-0.2, 0.7])


#: Goal states around a disc of radius 0.5, start (-0.8, 0): the nearest, (0.6, 0),
#: is behind the disc (~1.79 around it); (0.3, 0.98) is farther but in plain sight
#: (~1.47); (0.9, -0.9) is behind it too (~1.95).
BLOCKED_GOALS = [(0.6, 0.0), (0.3, 0.98), (0.9, -0.9)]
BEST_GOAL = (0.3, 0.98)


def _blocked_goal_setup(disc_problem, simple_setup) -> og.SimpleSetup:
    ss = simple_setup(disc_problem(r=0.5))
    ss.getStateSpace().setLongestValidSegmentFraction(0.005)  # motion resolution, all planners
    ss.setGoal(_goal_states(ss, BLOCKED_GOALS))
    return ss


def _solved_cost(ss: og.SimpleSetup, planner: object) -> tuple[float, np.ndarray]:
    ss.setPlanner(planner)
    assert ss.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert ss.haveExactSolutionPath()
    return ss.getSolutionPath().length(), path_to_array(ss.getSolutionPath(), 2)


@pytest.mark.parametrize(("cls", "reference"), [(BiFMTstar, og.BFMT), (FMTstar, og.FMT)])
def test_goal_states_path_ends_at_the_best_not_the_nearest(
    cls, reference, disc_problem, simple_setup
) -> None:
    """Every goal state is a root of the goal tree (FMTstar: a target), so the
    path ends at the cheapest one. Same N = 1000, radius multiplier 1.1 and
    motion resolution as OMPL's planner; cost within 5 % of it, or better
    (OMPL 2.0.1's BFMT plans to one goal state only: measured over four
    orders, its path ends at the goal state added last, here (0.9, -0.9),
    cost ~1.95; og.FMT's at the best one, ~1.475, as ours: 1.4755-1.4771
    over seeds 0-3).
    """
    costs, ends = {}, {}
    for name in ("ompl", "ours"):
        ss = _blocked_goal_setup(disc_problem, simple_setup)
        si = ss.getSpaceInformation()
        planner = reference(si) if name == "ompl" else cls(si, samples=1000, seed=1)
        planner.setNumSamples(1000)
        planner.setRadiusMultiplier(1.1)
        costs[name], path = _solved_cost(ss, planner)
        ends[name] = path[-1]
        if name == "ours":
            np.testing.assert_allclose(path[0], [-0.8, 0.0])
    np.testing.assert_allclose(ends["ours"], BEST_GOAL)
    assert costs["ours"] <= 1.05 * costs["ompl"]
    nearest_alone = _blocked_goal_setup(disc_problem, simple_setup)
    nearest_alone.setGoal(_goal_states(nearest_alone, BLOCKED_GOALS[:1]))
    cost_nearest, _ = _solved_cost(
        nearest_alone, cls(nearest_alone.getSpaceInformation(), samples=1000, seed=1)
    )
    assert costs["ours"] < cost_nearest / 1.1  # planning to the nearest would cost more


def test_fmt_and_bifmt_agree_on_the_best_goal_state(disc_problem, simple_setup) -> None:
    costs = []
    for cls in (BiFMTstar, FMTstar):
        ss = _blocked_goal_setup(disc_problem, simple_setup)
        cost, path = _solved_cost(ss, cls(ss.getSpaceInformation(), samples=1000, seed=2))
        np.testing.assert_allclose(path[-1], BEST_GOAL)
        costs.append(cost)
    # same samples and graph; the bidirectional optimal stop (measured: equal to 1e-12)
    assert costs[0] <= costs[1] + 1e-9
    ss = _blocked_goal_setup(disc_problem, simple_setup)
    ss.setPlanner(og.FMT(ss.getSpaceInformation()))
    ss.getPlanner().setNumSamples(1000)
    assert ss.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert costs[1] == pytest.approx(ss.getSolutionPath().length(), rel=0.05)


def test_goal_states_all_invalid_gives_invalid_goal(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    ss.setGoal(_goal_states(ss, [(0.1, 0.0), (2.0, 0.0)]))
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=100, seed=2))
    assert ss.solve(1.0) == ob.PlannerStatus.INVALID_GOAL


def test_goal_states_cost_near_bfmt_at_equal_samples(disc_problem, simple_setup) -> None:
    costs = {}
    for name in ("BFMT", "BiFMTstar"):
        ss = simple_setup(disc_problem())
        ss.setGoal(_goal_states(ss, [(0.8, 0.0), (0.8, 0.05)]))
        si = ss.getSpaceInformation()
        if name == "BFMT":
            planner = og.BFMT(si)
            planner.setNumSamples(1000)
            planner.setRadiusMultiplier(1.1)
        else:
            planner = BiFMTstar(si, samples=1000, seed=4)
            planner.setRadiusMultiplier(1.1)
        ss.setPlanner(planner)
        assert ss.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
        costs[name] = ss.getSolutionPath().length()
    # both sampled planners at N = 1000: within 5 % of each other
    assert costs["BiFMTstar"] == pytest.approx(costs["BFMT"], rel=0.05)


class _DiscGoal(ob.GoalSampleableRegion):
    """Goal region: the disc of radius 0.1 around (0.8, 0), sampled on its rim."""

    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)
        self.setThreshold(0.1)
        self.count = 0

    def distanceGoal(self, state: ob.State) -> float:  # noqa: N802 - OMPL's name
        return max(0.0, math.hypot(state[0] - 0.8, state[1]) - 0.1)

    def sampleGoal(self, state: ob.State) -> None:  # noqa: N802 - OMPL's name
        self.count += 1
        angle = 2.4 * self.count
        state[0], state[1] = 0.8 + 0.1 * math.cos(angle), 0.1 * math.sin(angle)

    def maxSampleCount(self) -> int:  # noqa: N802 - OMPL's name
        return 2**31


def test_sampleable_goal_region_and_goal_space(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    si = ss.getSpaceInformation()
    region = _DiscGoal(si)
    ss.setGoal(region)
    ss.setPlanner(BiFMTstar(si, samples=300, seed=2))
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    end = path_to_array(ss.getSolutionPath(), 2)[-1]
    assert math.hypot(end[0] - 0.8, end[1]) == pytest.approx(0.1)
    assert end[0] < 0.8  # a rim sample on the start's side (the cheapest to reach)
    assert region.count > 1  # goal states were sampled up front
    space_goal = ob.GoalSpace(si)
    space_goal.setSpace(ss.getStateSpace())
    ss.setGoal(space_goal)
    ss.clear()
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION


class _RegionOnly(ob.GoalRegion):
    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)
        self.setThreshold(0.1)

    def distanceGoal(self, state: ob.State) -> float:  # noqa: N802 - OMPL's name
        return math.hypot(state[0] - 0.8, state[1])


def test_unsampleable_goal_gives_unrecognized_goal_type(disc_problem, simple_setup, caplog) -> None:
    ss = simple_setup(disc_problem())
    ss.setGoal(_RegionOnly(ss.getSpaceInformation()))
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=100))
    with caplog.at_level(logging.ERROR, logger="detumbler_ompl.planners"):
        assert ss.solve(1.0) == ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE
    assert "cannot be sampled" in caplog.text and "GoalStates" in caplog.text


@pytest.mark.slow
def test_many_goal_states_problems_come_and_go(disc_problem, simple_setup) -> None:
    # Goal states are read through PlannerInputStates.nextGoal(), which reuses
    # one state: each is copied at once. Many problems, no crash, right ends.
    for k in range(150):
        ss = simple_setup(disc_problem())
        points = [(0.8, 0.0), (0.8, 0.1 + 0.001 * k)]
        ss.setGoal(_goal_states(ss, points))
        ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=30, seed=k))
        if ss.solve(1.0) == ob.PlannerStatus.EXACT_SOLUTION:
            end = path_to_array(ss.getSolutionPath(), 2)[-1]
            assert any(np.array_equal(end, p) for p in points)
        del ss
        if k % 10 == 0:
            gc.collect()


# --- FMT / BFMT settings ------------------------------------------------------


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_fmt_setters_round_trip_through_the_attributes(cls, disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    planner = cls(ss.getSpaceInformation(), samples=300)
    assert planner.getNumSamples() == 300
    planner.setNumSamples(1234)
    assert planner.getNumSamples() == planner.samples == 1234
    planner.samples = 77
    assert planner.getNumSamples() == 77
    for value in (False, True):
        planner.setNearestK(value)
        assert planner.getNearestK() is planner.k_nearest is value
        planner.setHeuristics(value)
        assert planner.getHeuristics() is planner.heuristic is value
    assert planner.getRadiusMultiplier() == pytest.approx(1.1)  # eta 0.2, FMT's default
    planner.setRadiusMultiplier(1.5)
    assert planner.eta == pytest.approx(1.0)
    assert planner.getRadiusMultiplier() == pytest.approx(1.5)
    planner.eta = 0.6
    assert planner.getRadiusMultiplier() == pytest.approx(1.3)
    core = planner.make_core()
    assert (core.samples, core.eta, core.k_nearest, core.heuristic) == (77, 0.6, True, True)
    planner.setCacheCC(True)
    assert planner.getCacheCC() is True
    planner.setExtendedFMT(False)
    assert planner.getExtendedFMT() is False


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_fmt_setters_refuse_what_the_core_does_not_do(cls, disc_problem, simple_setup) -> None:
    planner = cls(simple_setup(disc_problem()).getSpaceInformation())
    with pytest.raises(InvalidInputError, match="samples"):
        planner.setNumSamples(1)
    with pytest.raises(InvalidInputError, match="radius multiplier must be > 1"):
        planner.setRadiusMultiplier(1.0)
    with pytest.raises(InvalidInputError, match="True or False"):
        planner.setNearestK("yes")
    assert planner.getNumSamples() == 1000 and planner.getRadiusMultiplier() == pytest.approx(1.1)
    with pytest.raises(NotImplementedError, match="setRadiusMultiplier"):
        planner.setFreeSpaceVolume(4.0)
    with pytest.raises(UnsupportedSettingError, match="setRadiusMultiplier"):
        planner.getFreeSpaceVolume()
    with pytest.raises(UnsupportedSettingError, match="always caches"):
        planner.setCacheCC(False)
    with pytest.raises(UnsupportedSettingError, match="fixed sample set"):
        planner.setExtendedFMT(True)


def test_bfmt_exploration_and_termination(disc_problem, simple_setup) -> None:
    planner = BiFMTstar(simple_setup(disc_problem()).getSpaceInformation())
    assert planner.getExploration() is planner.balanced is False  # the core's default
    planner.setExploration(True)
    assert planner.getExploration() is planner.balanced is True
    assert planner.make_core().balanced is True
    assert BiFMTstar(planner.getSpaceInformation(), balanced=True).getExploration() is True
    planner.setTermination(True)
    assert planner.getTermination() is True
    assert planner.make_core().termination == "optimal"
    planner.setTermination(False)  # BFMT's FEASIBILITY: table 3's first-meeting stop
    assert planner.getTermination() is False
    assert planner.make_core().termination == "first-meeting"
    assert planner.settings()["termination"] == "first-meeting"
    with pytest.raises(InvalidInputError, match="True or False"):
        planner.setTermination("no")  # type: ignore[arg-type]
    assert planner.settings()["balanced"] is True
