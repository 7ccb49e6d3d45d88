"""Per-state planning through ``og.SimpleSetup``: BiFMTstar/FMTstar vs OMPL BFMT/FMT.

Usage::

    python benchmarks/bench_per_state.py [--runs 15] [--samples 1000 10000]
        [--problems paper cylinder ball6 floor-plan]

An OMPL user's setup: a ``RealVectorStateSpace``, a plain Python validity
function (one C++ -> Python call per state), OMPL's default
``DiscreteMotionValidator`` at a resolution set explicitly. Problems
(:mod:`detumbler_bench.problems`): the paper query (analytic validity, eqs.
27-29, 0.05 rad), the paper query blocked by a cylinder, the 6-D ball and a
2-D walled floor plan (1300 x 800 pixels, three walls forming a zig-zag
corridor, one-pixel resolution). Planners, all at the same neighbour count:
our ``BiFMTstar`` (its default ``termination="optimal"``, and
``BiFMTstar-starek``: ``termination="starek"``, the rule of BFMT's
``OPTIMALITY``) and ``FMTstar`` with ``batch=False`` (k = OMPL FMT's k at
radius multiplier 1.1, their default; edges checked one at a time from the
compiled loop, as lazy FMT* asks for them) and OMPL's ``BFMT`` (its default
termination ``OPTIMALITY``) and ``FMT``, both with
``setRadiusMultiplier(1.1)``. Runs are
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
from typing import Any

import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
from detumbler_ompl.planners import BiFMTstar, FMTstar

from detumbler_bench.problems import PROBLEMS


def setup(problem: str) -> tuple[Any, dict[str, Any]]:
    """A set-up ``SimpleSetup`` with a counting Python checker; returns it and the counter."""
    p = PROBLEMS[problem]()
    lower, upper = p.lower.tolist(), p.upper.tolist()
    start, goal = p.start.tolist(), p.goal.tolist()
    valid, resolution = p.state_free, p.resolution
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
    if name.startswith(("BiFMTstar", "FMTstar")):
        cls = FMTstar if name == "FMTstar" else BiFMTstar
        extra = {"termination": "starek"} if name == "BiFMTstar-starek" else {}
        return cls(si, samples=n, seed=seed, batch=False, **extra)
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
    parser.add_argument("--samples", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_ERROR)
    names = ("BFMT", "BiFMTstar", "BiFMTstar-starek", "FMT", "FMTstar")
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
                ref = "FMT" if name in ("FMT", "FMTstar") else "BFMT"
                v = rows[name]
                print(
                    f"| {problem} | {n} | {name} | {len(v)} | {sum(x[3] for x in v)} "
                    f"| {1e3 * med[name]:.3f} | {med[name] / med[ref]:.2f} | {chk[name]:.0f} "
                    f"| {chk[name] / chk[ref]:.2f} | {statistics.median(x[2] for x in v):.0f} |"
                )


if __name__ == "__main__":
    main()
