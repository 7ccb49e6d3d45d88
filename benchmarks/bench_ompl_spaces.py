"""BiFMTstar on OMPL's SE2, SE3 and continuous-joint spaces, beside og.BFMT and og.FMT.

Usage::

    python benchmarks/bench_ompl_spaces.py [--problems se2,se3,arm7] [--samples 1000]
        [--runs 5] [--first-run 0] [--modes per-state,fast] [--time-limit 60]
        [--planners BFMT,FMT,BiFMTstar]

Problems (``tests/plugins/detumbler_ompl/spaces.py``, the OMPL adapter's test
problems; run from a checkout): ``se2`` a rod among two discs
(SE2StateSpace), ``se3`` a rod turning through a window in a wall
(SE3StateSpace), ``arm7`` a planar arm of 7 continuous joints (a
CompoundStateSpace of 7 SO2StateSpace) swinging past three discs.

Modes: ``per-state`` sets a plain Python function of one state as the
validity checker (what OMPL users write): every planner calls it once per
state. ``fast`` sets a ``BatchStateValidityChecker`` with the numpy batch
function and its scalar twin: OMPL's planners call the twin per state, ours
the batch function on whole arrays.

Settings, the same for every planner: N samples, radius multiplier 1.1 (FMT's
default; BFMT set to it; our eta = 0.2), so the same k = ceil((2.2)^d e/d ln n)
nearest neighbours; A* heuristics on (FMT set to it; BFMT's and our default);
motion-check resolution set to 0.5 % of the space's extent
(``si.setStateValidityCheckingResolution(0.005)``). Each run is one
``ss.solve(time_limit)`` on a fresh ``SimpleSetup``; the time is its wall time.
Runs are interleaved (for each run index, every planner and mode in turn) so
that changes in machine load hit them alike. Our planners get seed = run index;
OMPL's draw from OMPL's process-wide RNG. Before timing, each planner solves the
problem once (warm-up: numba's compiled kernels, OMPL's first allocations).

Prints a Markdown table per (problem, N): successes, median cost over the
solved runs, median time over all runs and its ratio to BFMT's in the same
mode; with ``--json PATH`` also writes the raw runs.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import ompl.geometric as og
import ompl.util as ou
from detumbler_ompl import BiFMTstar

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout: tests/
from tests.plugins.detumbler_ompl.spaces import problem  # noqa: E402

RESOLUTION = 0.005


def make_planner(name: str, si: Any, samples: int, seed: int) -> Any:
    """The planner called ``name`` with the benchmark's common settings."""
    if name == "BiFMTstar":
        return BiFMTstar(si, samples=samples, seed=seed)
    planner = og.BFMT(si) if name == "BFMT" else og.FMT(si)
    planner.setNumSamples(samples)
    planner.setRadiusMultiplier(1.1)
    planner.setHeuristics(True)
    return planner


def run_once(
    name: str, problem_name: str, mode: str, samples: int, seed: int, limit: float
) -> dict[str, Any]:
    """One solve; returns success, cost (path length) and wall time [s]."""
    p = problem(problem_name)
    ss = p.setup(batch=mode == "fast")
    ss.getSpaceInformation().setStateValidityCheckingResolution(RESOLUTION)
    ss.setPlanner(make_planner(name, ss.getSpaceInformation(), samples, seed))
    t0 = time.perf_counter()
    ss.solve(limit)
    seconds = time.perf_counter() - t0
    solved = bool(ss.haveExactSolutionPath())
    cost = ss.getSolutionPath().length() if solved else math.inf
    return {"solved": solved, "cost": cost, "seconds": seconds}


def main() -> None:
    """Parse the options, run the interleaved benchmark and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="se2,se3,arm7")
    parser.add_argument("--samples", default="1000", help="comma-separated N values")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--first-run", type=int, default=0, help="index of the first run (seeds)")
    parser.add_argument("--modes", default="per-state,fast")
    parser.add_argument("--planners", default="BFMT,FMT,BiFMTstar")
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--json", default=None, help="write the raw runs here")
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_NONE)
    planners = args.planners.split(",")
    modes = args.modes.split(",")
    raw: list[dict[str, Any]] = []
    for problem_name in args.problems.split(","):
        for samples in (int(n) for n in args.samples.split(",")):
            for name in planners:  # warm-up, untimed
                run_once(name, problem_name, modes[0], min(samples, 300), 0, args.time_limit)
            rows: dict[tuple[str, str], list[dict[str, Any]]] = {}
            for run in range(args.first_run, args.first_run + args.runs):
                for mode in modes:
                    for name in planners:
                        r = run_once(name, problem_name, mode, samples, run + 1, args.time_limit)
                        rows.setdefault((name, mode), []).append(r)
                        raw.append({"problem": problem_name, "N": samples, "planner": name,
                                    "mode": mode, "run": run, **r})  # fmt: skip
            _table(problem_name, samples, args.runs, args.time_limit, rows, modes, planners)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(raw, f, indent=1)


def _table(
    problem_name: str,
    samples: int,
    runs: int,
    limit: float,
    rows: dict[tuple[str, str], list[dict[str, Any]]],
    modes: list[str],
    planners: list[str],
) -> None:
    print(f"\n### {problem_name}, N = {samples}, {runs} runs, limit {limit:g} s\n")
    print("| planner | mode | solved | median cost | median time [s] | time / BFMT |")
    print("|---|---|---|---|---|---|")
    for mode in modes:
        base = rows.get(("BFMT", mode))
        base_t = statistics.median(r["seconds"] for r in base) if base else math.nan
        for name in planners:
            rs = rows[(name, mode)]
            costs = [r["cost"] for r in rs if r["solved"]]
            t = statistics.median(r["seconds"] for r in rs)
            cost = f"{statistics.median(costs):.4f}" if costs else "-"
            print(
                f"| {name} | {mode} | {len(costs)}/{len(rs)} | {cost} | {t:.3f} |"
                f" {t / base_t:.2f} |"
            )


if __name__ == "__main__":
    main()
