"""The planner core against OMPL's BFMT from N = 1e3 to 1e6: time, memory, checks, phases.

Usage::

    python benchmarks/bench_scaling.py [--sizes 1000 10000 100000 1000000]
        [--runs 5 3 3 1] [--problems paper cylinder floor-plan] [--json FILE]

Problems (:mod:`detumbler_bench.problems`): the paper query, the paper query with
a cylinder blocking the straight line, and the walled 2-D floor plan.
Planners, at the same neighbour count (our ``eta = 0.2``, OMPL's radius
multiplier 1.1) and the same validity and motion resolution:

- ``BiFMTStar`` (the core, ``BiFMTStar(samples=N, seed=s).plan(problem)``):
  batch numpy validity, termination ``optimal``; and ``BiFMTStar-starek``
  (termination ``starek``, the rule of BFMT's ``OPTIMALITY``);
- OMPL ``BFMT`` (C++): a plain Python checker per state, OMPL's
  ``DiscreteMotionValidator`` at the same resolution, its default
  ``OPTIMALITY`` termination, heuristics on, ``setRadiusMultiplier(1.1)``.

Every run is a fresh process (so that peak memory is the run's own): it
imports, warms up (our compiled kernels load from numba's cache) and then
times one plan; the peak-RSS increase over the warmed-up process is the run's
memory. Runs are interleaved (run r of every planner before run r + 1).
State checks count every state the validity saw (sampling included). Our
planner's time is split into phases (sampling with its validity, graph set-up,
heuristic, wavefront with the neighbour rows it computes, edge validity; the
neighbour rows' share is timed again afterwards on the rows the run filled).
Prints Markdown tables (medians) and the log-log slope of time against N.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
PLANNERS = ("BiFMTStar", "BiFMTStar-starek", "BFMT")


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _refill() -> Any:
    """A compiled loop computing the given nodes' neighbour rows again (into scratch)."""
    from numba import njit

    from detumbler.planning import _neighbours as nb

    @njit
    def refill(rows, k, X, lower, grid, indices, dist):  # type: ignore[no-untyped-def]
        for p in rows:
            nb.knn_row(p, k, X, lower, grid, indices, dist, 0, 0)

    return refill


def run_ours(problem_name: str, n: int, seed: int, termination: str) -> dict[str, Any]:
    """One plan by the core, with its phases and counts."""
    import detumbler.planning.bifmt as bifmt
    from detumbler.planning import sampling
    from detumbler_bench.problems import PROBLEMS

    problem = PROBLEMS[problem_name]()
    counts = {"states": 0}
    spent = {"sampling": 0.0, "graph": 0.0, "heuristic": 0.0, "edge validity": 0.0}
    batch = problem.batch

    def counted(Q: np.ndarray) -> np.ndarray:
        counts["states"] += Q.shape[0]
        return batch(Q)

    problem.batch = counted
    captured: dict[str, Any] = {}

    def timed(name: str, fn: Any, keep: str | None = None) -> Any:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            out = fn(*args, **kwargs)
            spent[name] += time.perf_counter() - t
            if keep:
                captured[keep] = out
            return out

        return wrapper

    planner = bifmt.BiFMTStar(samples=20, seed=0, termination=termination)
    planner.plan(problem)  # warm-up: the compiled kernels
    bifmt.sample_free = timed("sampling", sampling.sample_free)
    bifmt.BiFMTStar._graph = timed("graph", bifmt.BiFMTStar._graph, keep="graph")
    bifmt.BiFMTStar._cost_to_go = timed("heuristic", bifmt.BiFMTStar._cost_to_go)
    problem.segments_free = timed("edge validity", problem.segments_free)  # type: ignore[method-assign]
    for k in spent:
        spent[k] = 0.0
    counts["states"] = 0
    base = _rss_mb()
    t = time.perf_counter()
    result = bifmt.BiFMTStar(samples=n, seed=seed, termination=termination).plan(problem)
    seconds = time.perf_counter() - t
    peak = _rss_mb() - base

    graph = captured["graph"]
    rows = np.flatnonzero(graph.row_lo >= 0)
    X = result.trees.samples
    scratch_i, scratch_w = np.empty(graph.k, dtype=np.int32), np.empty(graph.k)
    refill = _refill()
    refill(rows[:1], graph.k, X, problem.lower, graph.grid, scratch_i, scratch_w)
    t = time.perf_counter()
    refill(rows, graph.k, X, problem.lower, graph.grid, scratch_i, scratch_w)
    rows_s = time.perf_counter() - t
    wavefront = seconds - sum(spent.values())
    return {
        "seconds": seconds, "peak_mb": peak, "states": counts["states"],
        "cost": result.cost if result.solved else math.inf, "solved": result.solved,
        "phases": {
            "sampling": spent["sampling"], "graph set-up": spent["graph"],
            "heuristic": spent["heuristic"], "wavefront": wavefront,
            "of it neighbour rows": rows_s, "edge validity": spent["edge validity"],
        },
        "rows": int(rows.size), "k": graph.k, "expansions": result.stats.iterations,
        "edges": result.stats.collision_checks,
    }  # fmt: skip


def run_bfmt(problem_name: str, n: int, seed: int) -> dict[str, Any]:
    """One plan by OMPL's BFMT with a plain Python checker per state."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    from detumbler_bench.problems import PROBLEMS

    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(seed + 1)
    problem = PROBLEMS[problem_name]()
    d = problem.lower.shape[0]
    space = ob.RealVectorStateSpace(d)
    bounds = ob.RealVectorBounds(d)
    for i in range(d):
        bounds.setLow(i, float(problem.lower[i]))
        bounds.setHigh(i, float(problem.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    valid = problem.state_free
    counts = [0]

    def check(state: Any) -> bool:
        counts[0] += 1
        return valid([state[i] for i in range(d)])

    ss.setStateValidityChecker(check)
    space.setLongestValidSegmentFraction(problem.resolution / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    for i in range(d):
        s[i], g[i] = float(problem.start[i]), float(problem.goal[i])
    ss.setStartAndGoalStates(s, g)
    planner = og.BFMT(ss.getSpaceInformation())
    planner.setNumSamples(n)
    planner.setRadiusMultiplier(1.1)
    planner.setHeuristics(True)
    ss.setPlanner(planner)
    ss.setup()
    counts[0] = 0
    base = _rss_mb()
    t = time.perf_counter()
    planner.solve(ob.timedPlannerTerminationCondition(600.0))
    seconds = time.perf_counter() - t
    peak = _rss_mb() - base
    solved = ss.getProblemDefinition().hasExactSolution()
    cost = ss.getSolutionPath().length() if solved else math.inf
    return {"seconds": seconds, "peak_mb": peak, "states": counts[0], "cost": cost,
            "solved": solved}  # fmt: skip


def child(args: argparse.Namespace) -> None:
    """Run one plan (``--child``) and print its measurements as JSON."""
    problem, planner, n, seed = args.child
    n, seed = int(n), int(seed)
    if planner == "BFMT":
        out = run_bfmt(problem, n, seed)
    else:
        termination = "starek" if planner.endswith("starek") else "optimal"
        out = run_ours(problem, n, seed, termination)
    print(json.dumps(out))


def spawn(problem: str, planner: str, n: int, seed: int) -> dict[str, Any]:
    """One run in a fresh process."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(HERE), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, str(Path(__file__)), "--child", problem, planner, str(n), str(seed)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    out: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


def _median(rows: list[dict[str, Any]], key: str) -> float:
    return float(statistics.median(r[key] for r in rows))


def report(results: dict[str, dict[int, dict[str, list[dict[str, Any]]]]]) -> None:
    """Print the tables: per problem and N, each planner against BFMT; phases; slopes."""
    for problem, by_n in results.items():
        print(f"\n#### {problem}\n")
        print(
            "| N | planner | runs | solved | median time [s] | min-max [s] | time / BFMT "
            "| peak RSS [MB] "
            "| RSS / BFMT | state checks | checks / BFMT | median cost |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for n, by_planner in by_n.items():
            ref = by_planner["BFMT"]
            for planner, rows in by_planner.items():
                t, m, c = (_median(rows, k) for k in ("seconds", "peak_mb", "states"))
                print(
                    f"| {n} | {planner} | {len(rows)} | {sum(r['solved'] for r in rows)} "
                    f"| {t:.4g} | {min(r['seconds'] for r in rows):.4g}-"
                    f"{max(r['seconds'] for r in rows):.4g} | {t / _median(ref, 'seconds'):.2f} "
                    f"| {m:.0f} "
                    f"| {m / max(_median(ref, 'peak_mb'), 1e-9):.2f} | {c:.0f} "
                    f"| {c / _median(ref, 'states'):.2f} | {_median(rows, 'cost'):.5g} |"
                )
        print("\nPhases of BiFMTStar (median share of its time):\n")
        names = list(next(iter(by_n.values()))["BiFMTStar"][0]["phases"])
        print("| N | " + " | ".join(names) + " | rows filled | k | expansions | edges |")
        print("|---|" + "---|" * (len(names) + 4))
        for n, by_planner in by_n.items():
            rows = by_planner["BiFMTStar"]
            shares = [statistics.median(r["phases"][p] / r["seconds"] for r in rows) for p in names]
            extra = [int(statistics.median(r[k] for r in rows)) for k in
                     ("rows", "k", "expansions", "edges")]  # fmt: skip
            print(f"| {n} | " + " | ".join(f"{100 * s:.0f} %" for s in shares)
                  + " | " + " | ".join(str(x) for x in extra) + " |")  # fmt: skip
        sizes = list(by_n)
        if len(sizes) > 1:
            print()
            for planner in PLANNERS:
                logn = np.log([float(n) for n in sizes])
                logt = np.log([_median(by_n[n][planner], "seconds") for n in sizes])
                slope = float(np.polyfit(logn, logt, 1)[0])
                span = f"N = {sizes[0]}..{sizes[-1]}"
                print(f"- {planner}: time ~ N^{slope:.2f} (log-log fit, {span})")


def main() -> None:
    """Parse the options; run every (problem, N, planner, run) in a fresh process."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000, 1000000])
    parser.add_argument("--runs", type=int, nargs="+", default=[5, 3, 3, 1])
    parser.add_argument("--problems", nargs="+", default=["paper", "cylinder", "floor-plan"])
    parser.add_argument("--json", type=Path, help="also write the raw results here")
    parser.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    if len(args.runs) not in (1, len(args.sizes)):
        parser.error("--runs takes one count, or one per size")
    runs = dict(zip(args.sizes, args.runs * len(args.sizes) if len(args.runs) == 1 else args.runs,
                    strict=True))  # fmt: skip
    results: dict[str, dict[int, dict[str, list[dict[str, Any]]]]] = {}
    for problem in args.problems:
        results[problem] = {}
        for n in args.sizes:
            results[problem][n] = {p: [] for p in PLANNERS}
            for r in range(runs[n]):
                for planner in PLANNERS:
                    results[problem][n][planner].append(spawn(problem, planner, n, r + 1))
            print(f"done: {problem} N = {n}", file=sys.stderr, flush=True)
    report(results)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
