"""Time BiFMTStar and FMTStar against OMPL's BFMT on the paper query.

Usage::

    python benchmarks/bench_planner_core.py [--seeds 50] [--max-n 100000] [--no-ompl]

Prints Markdown tables: each planner's settings (neighbour count k, motion
resolution, termination), per planner at N = 1000 over the seeds (success,
median and quartile planning time, median and worst cost), then BiFMTStar's
median time against N. All planners use the same analytic validity
(eqs. 27-29, tolerance 1e-9); OMPL's BFMT calls it per state from C++, ours
in batches. All check motions at the problem's resolution (0.05 rad), set
explicitly on OMPL's space. OMPL's BFMT runs at radius multiplier 1.1, the k
of our default ``eta = 0.2``, and as a reference at its default 1.0 (fewer
neighbours); its termination is OMPL's default ``OPTIMALITY``, which OMPL
2.0.1's Python bindings cannot switch to ``FEASIBILITY`` (first meeting).
OMPL runs through ``planner.solve(timedPlannerTerminationCondition)``
(see DESIGN.md on timing in the millisecond range).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from detumbler.planning.bifmt import BiFMTStar, FMTStar, nearest_count
from detumbler.planning.options import BiFMTOptions
from detumbler.planning.problem import DeploymentProblem

OPTIMUM = math.pi * math.sqrt(21) / 4
PAPER_MATLAB_S = 0.567
#: OMPL BFMT radius multipliers compared: ours (eta = 2 (rm - 1) = 0.2) and OMPL's default.
RADIUS_MULTIPLIERS = {"OMPL BFMT": 1.1, "OMPL BFMT rm 1.0": 1.0}


def ompl_k(n: int, d: int, rm: float) -> int:
    """OMPL FMT/BFMT's ``k = ceil((2 rm)^d e / d ln n)`` (``BFMT.cpp``, ``solve()``)."""
    return math.ceil((2.0 * rm) ** d * (math.e / d) * math.log(n))


def run_ours(cls: type[BiFMTStar], n: int, seeds: range) -> list[tuple[bool, float, float]]:
    """Plan the paper query once per seed with one of our planners.

    One untimed run (seed 0) first compiles the kernels and warms the caches.

    Args:
        cls: :class:`BiFMTStar` or :class:`FMTStar`.
        n: sample count N.
        seeds: the seeds, one run each.

    Returns:
        Per seed ``(solved, seconds, cost)``: the planner's own wall time
        (``stats.seconds``) [s] and the path cost (``inf`` when unsolved).
    """
    problem = DeploymentProblem.paper()
    cls(samples=n, seed=0).plan(problem)  # compile / warm caches
    out = []
    for seed in seeds:
        r = cls(samples=n, seed=seed).plan(problem)
        out.append((r.solved, r.stats.seconds, r.cost))
    return out


def make_ompl_bfmt(
    n: int, radius_multiplier: float, seed_rng: bool = True
) -> Callable[[int], tuple[bool, float, float]] | None:
    """Build a runner of OMPL's BFMT on the paper query, if OMPL is installed.

    The state space is the paper problem's box; validity is a plain-Python
    per-state function for the same set as ``DeploymentProblem.states_free``
    (eqs. 27-29, with the problem's tolerance); motions are checked at the
    problem's resolution [rad] (OMPL takes it as a fraction of the space's
    maximum extent). OMPL's RNG is seeded with 1 by the first runner built.

    Args:
        n: sample count N.
        radius_multiplier: BFMT's ``setRadiusMultiplier``.
        seed_rng: seed OMPL's RNG (only before its first draw in the process).

    Returns:
        ``solve(seed) -> (solved, seconds, cost)``, which plans once with a
        fresh BFMT under a 10 s ``timedPlannerTerminationCondition``: ``seconds``
        [s] times ``planner.solve`` alone, ``cost`` is the path length (``inf``
        when unsolved); ``seed`` is ignored, OMPL's sequence runs on. ``None``
        when ``ompl`` cannot be imported.
    """
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        return None
    if seed_rng:
        ou.RNG.setSeed(1)  # once, before OMPL draws: later calls are refused
    problem = DeploymentProblem.paper()
    lo, hi, tol = problem.lower, problem.upper, problem.tolerance
    pi = math.pi
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def valid(s: object) -> bool:  # the same set as DeploymentProblem.states_free
        q1, q2, q3 = s[0], s[1], s[2]  # type: ignore[index]
        return bool(
            -pi - tol <= q1 <= pi + tol
            and -tol <= q2 <= pi + tol
            and -pi - tol <= q3 <= pi + tol
            and -tol <= q2 + q3 <= pi + tol
        )

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(problem.resolution / space.getMaximumExtent())
    si.setup()
    ou.setLogLevel(ou.LOG_WARN)

    def solve(seed: int) -> tuple[bool, float, float]:
        del seed  # OMPL's sequence continues across runs from the seed set above
        pdef = ob.ProblemDefinition(si)
        start, goal = space.allocState(), space.allocState()
        for i in range(3):
            start[i] = float(problem.start[i])
            goal[i] = float(problem.goal[i])
        pdef.setStartAndGoalStates(start, goal)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = og.BFMT(si)
        planner.setNumSamples(n)
        planner.setRadiusMultiplier(radius_multiplier)
        planner.setProblemDefinition(pdef)
        planner.setup()
        ptc = ob.timedPlannerTerminationCondition(10.0)
        t0 = time.perf_counter()
        status = planner.solve(ptc)
        dt = time.perf_counter() - t0
        solved = pdef.hasExactSolution() and str(status) == "Exact solution"
        cost = pdef.getSolutionPath().length() if solved else math.inf
        return solved, dt, cost

    return solve


def row(name: str, runs: list[tuple[bool, float, float]]) -> str:
    """One Markdown table row summarising a planner's runs.

    Args:
        name: planner label, the first column.
        runs: ``(solved, seconds, cost)`` per run, ``seconds`` [s].

    Returns:
        ``| name | solved/runs | median ms | q1-q3 ms | median cost | worst cost |``:
        times over all runs (interquartile range from ``np.percentile``), costs
        over the solved runs only (``- | -`` when none solved).
    """
    ok = [r for r in runs if r[0]]
    t = sorted(r[1] * 1e3 for r in runs)
    c = [r[2] for r in ok]
    q1, q3 = np.percentile(t, [25, 75])
    cost = f"{statistics.median(c):.4f} | {max(c):.4f}" if c else "- | -"
    return (
        f"| {name} | {len(ok)}/{len(runs)} | {statistics.median(t):.2f} | "
        f"{q1:.2f}-{q3:.2f} | {cost} |"
    )


def print_settings(n: int, resolution: float, ompl_labels: list[str]) -> None:
    """Print each planner's neighbour count k, motion resolution and termination.

    ``k`` at ``n`` samples plus start and goal, as both OMPL's and our graphs
    count their nodes (3-D).
    """
    eta = BiFMTOptions().eta
    ours = nearest_count(n + 2, 3, eta)
    print(f"## Planner settings (N = {n}, d = 3)\n")
    print("| planner | k | neighbourhood | motion resolution [rad] | termination |")
    print("|---|---|---|---|---|")
    print(f"| BiFMTStar | {ours} | eta {eta:g} | {resolution:g} | optimal (core default) |")
    print(f"| FMTStar | {ours} | eta {eta:g} | {resolution:g} | goal reached (single tree) |")
    for label in ompl_labels:
        rm = RADIUS_MULTIPLIERS[label]
        k = ompl_k(n + 2, 3, rm)
        print(
            f"| {label} | {k} | rm {rm:g} | {resolution:g} | OPTIMALITY "
            "(OMPL's default; the bindings cannot set FEASIBILITY) |"
        )
    print()


def main() -> None:
    """Parse the options, run the benchmark and print both Markdown tables.

    At N = 1000, after one warm-up run of each of our planners, every seed runs
    BiFMTStar, FMTStar and (unless ``--no-ompl`` or OMPL is missing) OMPL's BFMT
    at both radius multipliers in turn; then BiFMTStar alone with
    :func:`run_ours` over 5 seeds for each N up to ``--max-n``.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--max-n", type=int, default=100000)
    parser.add_argument("--no-ompl", action="store_true")
    args = parser.parse_args()
    seeds = range(args.seeds)
    n = 1000
    results: dict[str, list[tuple[bool, float, float]]] = {}
    bfmts = {}
    if not args.no_ompl:
        for label, rm in RADIUS_MULTIPLIERS.items():
            made = make_ompl_bfmt(n, rm, seed_rng=not bfmts)
            if made is not None:
                bfmts[label] = made
    # interleave per seed so that machine load hits all planners alike
    ours = {"BiFMTStar": BiFMTStar, "FMTStar": FMTStar}
    for cls in ours.values():
        cls(samples=n, seed=0).plan(DeploymentProblem.paper())
    problem = DeploymentProblem.paper()
    for seed in seeds:
        for name, cls in ours.items():
            r = cls(samples=n, seed=seed).plan(problem)
            results.setdefault(name, []).append((r.solved, r.stats.seconds, r.cost))
        for label, bfmt in bfmts.items():
            results.setdefault(label, []).append(bfmt(seed))
    print_settings(n, problem.resolution, list(bfmts))
    print(f"## Paper query, N = {n}, {args.seeds} seeds (optimum {OPTIMUM:.4f})\n")
    print("| planner | success | median ms | IQR ms | median cost | worst cost |")
    print("|---|---|---|---|---|---|")
    for name, runs in results.items():
        print(row(name, runs))
    ours_t = statistics.median(r[1] for r in results["BiFMTStar"])
    for label in bfmts:
        ratio = ours_t / statistics.median(r[1] for r in results[label])
        print(f"\nBiFMTStar / {label} median time ratio: {ratio:.2f} ({args.seeds} runs each)")
    print(f"\nPaper (MATLAB, i7-4720HQ): {PAPER_MATLAB_S * 1e3:.0f} ms at N = 1000.\n")
    print("## BiFMTStar time against N (5 seeds each)\n")
    print("| N | median ms | median cost | success |")
    print("|---|---|---|---|")
    sizes = [s for s in (1000, 4000, 16000, 32000, 64000, 100000) if s <= args.max_n]
    for size in sizes:
        runs = run_ours(BiFMTStar, size, range(5))
        ok = [r for r in runs if r[0]]
        med_cost = statistics.median(r[2] for r in ok) if ok else math.inf
        med_t = statistics.median(r[1] for r in runs) * 1e3
        print(f"| {size} | {med_t:.1f} | {med_cost:.4f} | {len(ok)}/{len(runs)} |")


if __name__ == "__main__":
    main()
