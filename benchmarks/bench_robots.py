"""Example-robot-data arms through RobotProblem: blocked queries, six planners, validity cost.

Usage::

    python benchmarks/bench_robots.py [--robots ur5 panda] [--samples 1000 4000]
        [--queries 2] [--runs 2] [--time-limit 30] [--anytime-limit 5]

The ``ur5`` and ``panda`` benchmark experiments
(:mod:`detumbler_bench.experiments`: the arm's SRDF pairs, a pillar,
seeded random queries whose straight segment is blocked). Every planner runs
through ``detumbler_ompl.solver.solve`` on the same problem: the same validity
function (coal through Pinocchio; OMPL's planners call the scalar twin
``state_free`` per state, ours the batch ``states_free``), the same motion
resolution (the problem's, 0.05 rad, set on OMPL's ``SpaceInformation``), and
the same neighbour count for the FMT family (k-nearest with radius multiplier
1.1: our eta = 0.2, FMT's default, BFMT set to 1.1), cost-to-go heuristics on
for all four. BITstar (anytime) runs to ``--anytime-limit`` and reports its best
cost then; RRTConnect stops at its first path. Runs are interleaved (planner
order rotated per run). Prints one Markdown table per robot and N: success,
median cost and median time; then the validity cost per state: the batch call
on 2000 random states against OMPL's per-state ``si.isValid`` on the same
states.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import ompl.util as ou
from detumbler_ompl.solver import setup_for, solve

from detumbler_bench import experiments

FMT_FAMILY = (
    ("BiFMTstar", "BiFMTstar", {"heuristic": True}),
    ("FMTstar", "FMTstar", {"heuristic": True}),
    ("BFMT", "BFMT", {"radius_multiplier": 1.1, "heuristics": True}),
    ("FMT", "FMT", {"radius_multiplier": 1.1, "heuristics": True}),
)
ANYTIME = (
    ("BITstar", "BITstar", {}),
    ("RRTConnect", "RRTConnect", {}),
)


def plan_table(robot: str, samples: int, args: argparse.Namespace) -> None:
    """Run the six planners on ``robot``'s blocked queries at N = ``samples``; print a table."""
    exp = experiments.get(robot)
    queries = exp.build(args.queries, exp.seed)
    configs = [(c, args.time_limit) for c in FMT_FAMILY] + [
        (c, args.anytime_limit) for c in ANYTIME
    ]
    rows: dict[str, list[tuple[bool, float, float]]] = {c[0]: [] for c, _ in configs}
    for run in range(args.runs):
        for qi, query in enumerate(queries):
            shift = (run + qi) % len(configs)
            for (label, name, settings), limit in configs[shift:] + configs[:shift]:
                seed = 1000 * run + qi
                t0 = time.perf_counter()
                result = solve(
                    query, name, samples=samples, seed=seed, time_limit=limit, **settings
                )
                wall = time.perf_counter() - t0
                rows[label].append((result.solved, result.cost, wall))
    print(f"\n### {robot}, N = {samples}: {len(queries)} blocked queries x {args.runs} runs\n")
    print("| planner | success | median cost | median time [s] |")
    print("|---|---|---|---|")
    for label, got in rows.items():
        ok = [r for r in got if r[0]]
        cost = statistics.median(r[1] for r in ok) if ok else float("nan")
        wall = statistics.median(r[2] for r in got)
        print(f"| {label} | {len(ok)}/{len(got)} | {cost:.3f} | {wall:.3f} |")


def validity_table(robots: list[str]) -> None:
    """Batch validity per state against OMPL's per-state ``si.isValid``, per robot."""
    print("\n### validity cost per state (2000 random states)\n")
    print("| robot | collision pairs | batch is_valid [us/state] | OMPL si.isValid [us/state] |")
    print("|---|---|---|---|")
    for robot in robots:
        base = experiments.arm_problem(robot)
        Q = np.random.default_rng(0).uniform(base.lower, base.upper, (2000, base.dim))
        base.states_free(Q[:10])
        t0 = time.perf_counter()
        want = base.states_free(Q)
        batch = (time.perf_counter() - t0) / len(Q)
        ss = setup_for(base)
        si = ss.getSpaceInformation()
        space = si.getStateSpace()
        states = []
        for q in Q:
            s = space.allocState()
            for i, x in enumerate(q):
                s[i] = float(x)
            states.append(s)
        t0 = time.perf_counter()
        got = [si.isValid(s) for s in states]
        single = (time.perf_counter() - t0) / len(Q)
        assert got == want.tolist(), "per-state and batch validity disagree"
        pairs = len(base.collision_model.collisionPairs)
        print(f"| {robot} | {pairs} | {1e6 * batch:.1f} | {1e6 * single:.1f} |")


def main() -> None:
    """Parse the options and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    parser.add_argument("--samples", nargs="+", type=int, default=[1000, 4000])
    parser.add_argument("--queries", type=int, default=2)
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("--anytime-limit", type=float, default=5.0)
    args = parser.parse_args()
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    validity_table(args.robots)
    for robot in args.robots:
        for n in args.samples:
            plan_table(robot, n, args)


if __name__ == "__main__":
    main()
