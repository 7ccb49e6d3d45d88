"""BiFMTstar / FMTstar as OMPL planners: SimpleSetup, Benchmark, statuses."""

from __future__ import annotations

import gc

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.tools as ot
import pytest
from detumbler_ompl import BiFMTstar, FMTstar
from detumbler_ompl._states import path_to_array


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_solves_under_simple_setup(cls: type, disc_problem, simple_setup) -> None:
    problem = disc_problem()
    ss = simple_setup(problem)
    ss.setPlanner(cls(ss.getSpaceInformation(), samples=400, seed=2))
    status = ss.solve(5.0)
    assert status == ob.PlannerStatus.EXACT_SOLUTION
    assert ss.haveExactSolutionPath()
    assert ss.getSolutionPlannerName() == cls.ompl_name
    path = path_to_array(ss.getSolutionPath(), 2)
    np.testing.assert_allclose(path[0], problem.start)
    np.testing.assert_allclose(path[-1], problem.goal)
    assert ss.getSolutionPath().check()
    # Around the disc: longer than the blocked straight segment.
    assert ss.getSolutionPath().length() > 1.6


def test_settings_are_attributes_and_reach_the_core(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    planner = BiFMTstar(ss.getSpaceInformation(), samples=300, seed=7, eta=0.8)
    assert (planner.samples, planner.seed, planner.eta) == (300, 7, 0.8)
    planner.samples, planner.seed, planner.eta = 123, 9, 1.5
    core = planner.make_core()
    assert (core.samples, core.seed, core.eta) == (123, 9, 1.5)
    assert planner.getName() == "BiFMTstar"
    assert planner.settings()["samples"] == 123
    # the core's default, then settable like the others
    assert planner.heuristic is True and planner.settings()["heuristic"] is True
    planner.heuristic = False
    assert planner.make_core().heuristic is False
    assert planner.settings()["heuristic"] is False


def test_a_core_variant_passes_through_with_its_ingredients(disc_problem, simple_setup) -> None:
    from detumbler.errors import InvalidInputError
    from detumbler.planning.objectives import JacobianTrace, PathLength

    ss = simple_setup(disc_problem())
    planner = BiFMTstar(ss.getSpaceInformation(), samples=300, variant="paper")
    # the settings left out take the paper variant's values, as the core's would
    assert (planner.k_nearest, planner.heuristic, planner.termination) == (
        False, False, "first-meeting",
    )  # fmt: skip
    assert planner.getTermination() is False and planner.getNearestK() is False
    core = planner.make_core(objective=JacobianTrace(columns="eq10"))
    assert core.variant == "paper" and core.free_volume == "exact"
    # the paper variant's cost is eq. (10)'s J: path length or six-column J contradict it
    with pytest.raises(InvalidInputError, match="variant 'paper' uses objective"):
        planner.make_core(objective=PathLength())
    # table 3's ingredients on path length: the benchmark's BiFMTstar-paper
    mixed = BiFMTstar(ss.getSpaceInformation(), samples=300, k_nearest=False, heuristic=False,
                      termination="first-meeting")  # fmt: skip
    core = mixed.make_core()
    assert (core.neighbourhood, core.ordering, core.termination) == (
        "ball", "cost", "first-meeting",
    )  # fmt: skip
    ss.setPlanner(mixed)
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert ss.getSolutionPath().check()


def test_same_answer_through_fast_path_and_per_state_path(disc_problem, simple_setup) -> None:
    results = []
    for batch in (True, False):
        ss = simple_setup(disc_problem())
        ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=300, seed=11, batch=batch))
        assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
        results.append(path_to_array(ss.getSolutionPath(), 2))
    np.testing.assert_array_equal(results[0], results[1])


def test_invalid_start_and_goal_statuses(disc_problem, simple_setup) -> None:
    def status_with(start: tuple[float, float], goal: tuple[float, float]) -> object:
        problem = disc_problem()
        problem.start, problem.goal = np.array(start), np.array(goal)
        ss = simple_setup(problem)
        ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=100, seed=0))
        return ss.solve(1.0)

    assert status_with((0.0, 0.0), (0.8, 0.0)) == ob.PlannerStatus.INVALID_START
    assert status_with((-0.8, 0.0), (0.1, 0.1)) == ob.PlannerStatus.INVALID_GOAL


def test_terminated_condition_gives_timeout(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    ss.setup()
    planner = BiFMTstar(ss.getSpaceInformation(), samples=400, seed=1)
    planner.setProblemDefinition(ss.getProblemDefinition())
    planner.setup()
    status = planner.solve(ob.PlannerTerminationCondition(lambda: True))
    assert status == ob.PlannerStatus.TIMEOUT
    assert not ss.getProblemDefinition().hasSolution()
    planner.clear()
    assert planner.last_result is None


def test_runs_in_ompl_benchmark_next_to_fmt_bfmt_rrtstar(
    tmp_path, disc_problem, simple_setup
) -> None:  # noqa: ANN001
    ss = simple_setup(disc_problem())
    si = ss.getSpaceInformation()
    bench = ot.Benchmark(ss, "disc")
    bench.addPlanner(BiFMTstar(si, samples=200, seed=0))
    for cls in (og.FMT, og.BFMT):
        planner = cls(si)
        planner.setNumSamples(200)
        bench.addPlanner(planner)
    bench.addPlanner(og.RRTstar(si))
    request = ot.Request()
    request.maxTime, request.runCount = 0.05, 2
    request.displayProgress = False
    request.saveConsoleOutput = False
    bench.benchmark(request)
    log = tmp_path / "disc.log"
    bench.saveResultsToFile(str(log))
    text = log.read_text()
    for name in ("geometric_BiFMTstar", "geometric_FMT", "geometric_BFMT", "geometric_RRTstar"):
        assert name in text
    lines = text.split("geometric_BiFMTstar\n")[1].split("\n.\n")[0].splitlines()
    start = next(i for i, line in enumerate(lines) if line.endswith("properties for each run"))
    names = [" ".join(line.split()[:-1]) for line in lines[start + 1 :] if " " in line][:22]
    names = names[: int(lines[start].split()[0])]
    runs = [line.split("; ") for line in lines if line.endswith("; ")]
    assert len(runs) == 2
    assert all(run[names.index("solved")] == "1" for run in runs)


@pytest.mark.slow
def test_many_problem_definitions_come_and_go(disc_problem, simple_setup) -> None:
    # Regression: reading the start through pdef.getStartState() left a dangling
    # state wrapper behind every problem definition; nanobind later handed it
    # out for a new state at the same address and writing to it crashed
    # (about once in 50 solves).
    solved = 0
    for k in range(150):
        problem = disc_problem()
        ss = simple_setup(problem)
        ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=30, seed=k))
        if ss.solve(1.0) == ob.PlannerStatus.EXACT_SOLUTION:
            path = path_to_array(ss.getSolutionPath(), 2)
            # The start state was read intact; every waypoint avoids the disc.
            np.testing.assert_array_equal(path[0], problem.start)
            np.testing.assert_array_equal(path[-1], problem.goal)
            assert problem.states_free(path).all()
            solved += 1
        del ss
        if k % 10 == 0:
            gc.collect()
    # 30 samples in a blocked square: most seeds find a way round the disc.
    assert solved >= 100


@pytest.mark.parametrize("checker", ["batch", "callback"])
def test_a_second_solve_sees_new_bounds(disc_problem, simple_setup, checker: str) -> None:
    ss = simple_setup(disc_problem(), checker)
    planner = BiFMTstar(ss.getSpaceInformation(), samples=200, seed=3, batch=checker == "batch")
    ss.setPlanner(planner)
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    # twice the box, start and goal outside the old one: a stale layout would refuse them
    space = ss.getStateSpace()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-2.0)
    bounds.setHigh(2.0)
    space.setBounds(bounds)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1], goal[0], goal[1] = -1.8, 0.0, 1.8, 0.0
    ss.clear()
    ss.setStartAndGoalStates(start, goal)
    assert ss.solve(5.0) == ob.PlannerStatus.EXACT_SOLUTION
    path = path_to_array(ss.getSolutionPath(), 2)
    np.testing.assert_allclose(path[[0, -1]], [[-1.8, 0.0], [1.8, 0.0]])
    assert np.abs(planner.last_result.trees.samples).max() > 1.0  # samples fill the new box
