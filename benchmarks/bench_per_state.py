"""Per-state planning through ``og.SimpleSetup``: BiFMTstar/FMTstar vs OMPL BFMT/FMT.

Usage::

    python benchmarks/bench_per_state.py [--runs 15] [--samples 10 1000]

An OMPL user's setup: a ``RealVectorStateSpace``, a plain Python validity
function (one C++ -> Python call per state), OMPL's default
``DiscreteMotionValidator`` at a resolution set explicitly. Problems: the
paper query (analytic validity, eqs. 27-29, resolution 0.05 rad) and a 2-D
walled floor plan (800 x 1300 pixels, three walls forming a zig-zag corridor,
one-pixel resolution). Planners, all at the same neighbour count: our
``BiFMTstar`` and ``FMTstar`` with ``batch=False`` (k = OMPL FMT's k at radius
multiplier 1.1, their default) and OMPL's ``BFMT`` (its default termination
``OPTIMALITY``) and ``FMT``, both with ``setRadiusMultiplier(1.1)``. Runs are
interleaved; each planner is timed on ``planner.solve(ptc)`` alone (a fresh
planner per run). A counting checker counts the states checked and how many
of them had been checked before in the same plan. Prints a Markdown table:
median time, ratio of medians to BFMT's (or FMT's), median state checks,
median repeated checks, success count.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
from detumbler_ompl.bench.experiments import Query
from detumbler_ompl.planners import BiFMTstar, FMTstar

from detumbler.planning.problem import DeploymentProblem

Check = Callable[[list[float]], bool]


def paper() -> tuple[list[float], list[float], list[float], list[float], Check, float]:
    """The paper query: bounds, start, goal, scalar analytic validity, resolution [rad]."""
    base = DeploymentProblem.paper()
    query = Query(base, base.start, base.goal)
    return (
        base.lower.tolist(), base.upper.tolist(), base.start.tolist(), base.goal.tolist(),
        query.is_valid_state, 0.05,
    )  # fmt: skip


def floor_plan() -> tuple[list[float], list[float], list[float], list[float], Check, float]:
    """A walled 2-D floor plan (pixels): three 20-pixel walls leaving alternate gaps."""
    # x0, y0, x1, y1: walls at x = 300, 600, 900, gaps alternately at the top and bottom
    walls = ((300.0, 0.0, 320.0, 680.0), (600.0, 120.0, 620.0, 800.0), (900.0, 0.0, 920.0, 680.0))

    def valid(q: list[float]) -> bool:
        x, y = q[0], q[1]
        for x0, y0, x1, y1 in walls:
            if x0 <= x <= x1 and y0 <= y <= y1:
                return False
        return True

    return [0.0, 0.0], [1300.0, 800.0], [50.0, 50.0], [1250.0, 750.0], valid, 1.0


PROBLEMS = {"paper": paper, "floor-plan": floor_plan}


def setup(problem: str) -> tuple[Any, dict[str, Any]]:
    """A set-up ``SimpleSetup`` with a counting Python checker; returns it and the counter."""
    lower, upper, start, goal, valid, resolution = PROBLEMS[problem]()
    dim = len(lower)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, lower[i])
        bounds.setHigh(i, upper[i])
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    counter: dict[str, Any] = {"checks": 0, "seen": set(), "repeats": 0}

    def check(state: Any) -> bool:
        q = [state[i] for i in range(dim)]
        counter["checks"] += 1
        key = tuple(q)
        if key in counter["seen"]:
            counter["repeats"] += 1
        counter["seen"].add(key)
        return valid(q)

    ss.setStateValidityChecker(check)
    space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    for i in range(dim):
        s[i], g[i] = start[i], goal[i]
    ss.setStartAndGoalStates(s, g)
    ss.getSpaceInformation().setup()
    return ss, counter


def make(name: str, si: Any, n: int, seed: int) -> Any:
    """A fresh planner ``name`` with ``n`` samples (radius multiplier 1.1 for OMPL's)."""
    if name in ("BiFMTstar", "FMTstar"):
        cls = BiFMTstar if name == "BiFMTstar" else FMTstar
        return cls(si, samples=n, seed=seed, batch=False)
    planner = og.BFMT(si) if name == "BFMT" else og.FMT(si)
    planner.setNumSamples(n)
    planner.setRadiusMultiplier(1.1)
    return planner


def run_once(
    ss: Any, counter: dict[str, Any], name: str, n: int, seed: int
) -> tuple[float, int, int, bool]:
    """Time one ``planner.solve``; returns seconds, state checks, repeated checks, solved."""
    ss.clear()
    planner = make(name, ss.getSpaceInformation(), n, seed)
    ss.setPlanner(planner)
    ss.setup()
    counter.update(checks=0, seen=set(), repeats=0)
    ptc = ob.timedPlannerTerminationCondition(60.0)
    t0 = time.perf_counter()
    status = planner.solve(ptc)
    seconds = time.perf_counter() - t0
    solved = ss.getProblemDefinition().hasExactSolution()
    del status
    return seconds, counter["checks"], counter["repeats"], solved


def main() -> None:
    """Parse options, run the planners interleaved, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--samples", type=int, nargs="+", default=[10, 1000])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_ERROR)
    names = ("BFMT", "BiFMTstar", "FMT", "FMTstar")
    print(
        "| problem | N | planner | runs | solved | median time [ms] | ratio"
        " | median checks | check ratio | median repeats |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for problem in args.problems:
        ss, counter = setup(problem)
        for n in args.samples:
            for name in names:  # warm-up
                run_once(ss, counter, name, n, 0)
            rows: dict[str, list[tuple[float, int, int, bool]]] = {k: [] for k in names}
            for r in range(args.runs):
                for name in names:
                    rows[name].append(run_once(ss, counter, name, n, r + 1))
            med = {k: statistics.median(x[0] for x in v) for k, v in rows.items()}
            chk = {k: statistics.median(x[1] for x in v) for k, v in rows.items()}
            for name in names:
                ref = "BFMT" if name in ("BFMT", "BiFMTstar") else "FMT"
                v = rows[name]
                print(
                    f"| {problem} | {n} | {name} | {len(v)} | {sum(x[3] for x in v)} "
                    f"| {1e3 * med[name]:.3f} | {med[name] / med[ref]:.2f} | {chk[name]:.0f} "
                    f"| {chk[name] / chk[ref]:.2f} | {statistics.median(x[2] for x in v):.0f} |"
                )


if __name__ == "__main__":
    main()
