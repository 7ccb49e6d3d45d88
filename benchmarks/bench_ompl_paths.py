"""Bi-FMT* through OMPL: per-state validity vs the batch fast path, beside BFMT.

Usage::

    python benchmarks/bench_ompl_paths.py [--seeds 50] [--samples 1000]

The paper query (analytic validity, eqs. 27-29) through
``detumbler_ompl.solver.solve``, which builds an ``og.SimpleSetup`` and times
``planner.solve(timedPlannerTerminationCondition)`` alone. Every planner checks
motions at the problem's resolution (0.05 rad, set explicitly on the shared
space by ``setup_for``) and the k-nearest ones see the same k. Four rows:

- ``BFMT``: OMPL's planner at radius multiplier 1.1 (our ``eta = 0.2``, the
  same k), one C++ -> Python validity call per state (the problem's scalar
  twin of the analytic check); termination ``OPTIMALITY``, OMPL's default,
  which OMPL 2.0.1's Python bindings cannot switch to ``FEASIBILITY``;
- ``BFMT rm 1.0``: the same at OMPL's default radius multiplier (fewer neighbours);
- ``BiFMTstar per-state``: our planner with ``batch=False``, so every state and
  motion goes through ``si.isValid`` / ``si.checkMotion`` like OMPL's planners;
- ``BiFMTstar batch``: our planner on the ``BatchStateValidityChecker`` fast
  path (whole arrays per call).

Prints each planner's settings (k, resolution, termination), then a Markdown
table and the time ratios against BFMT.
"""

from __future__ import annotations

import argparse
import statistics

import ompl.util as ou
from detumbler_ompl.solver import solve

from detumbler.planning.problem import DeploymentProblem
from detumbler_bench import settings as fair
from detumbler_bench.experiments import OMPL_RADIUS_MULTIPLIER, Query

CONFIGS = (
    ("BFMT", "BFMT", {"radius_multiplier": OMPL_RADIUS_MULTIPLIER}),
    ("BFMT rm 1.0", "BFMT", {"radius_multiplier": 1.0}),
    ("BiFMTstar per-state", "BiFMTstar", {"batch": False}),
    ("BiFMTstar batch", "BiFMTstar", {"batch": True}),
)


def main() -> None:
    """Parse the options, run the configurations and print the Markdown tables.

    Each configuration is solved once first (seed 0) as a warm-up; then, for
    seeds 1 to ``--seeds``, all are run in turn on the same seed, so that
    changes in machine load hit them alike. Prints per configuration the
    success count, the median planning time [ms] over all runs, its ratio to
    BFMT's median and the median cost over the solved runs.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--samples", type=int, default=1000)
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_WARN)
    base = DeploymentProblem.paper()
    query = Query(base, base.start, base.goal)
    for _, planner, settings in CONFIGS:  # warm up compiled kernels and OMPL
        solve(query, planner=planner, samples=args.samples, seed=0, **settings)
    rows: dict[str, list[tuple[bool, float, float]]] = {label: [] for label, _, _ in CONFIGS}
    for seed in range(args.seeds):  # interleaved, so load changes hit every planner alike
        for label, planner, settings in CONFIGS:
            r = solve(query, planner=planner, samples=args.samples, seed=seed + 1, **settings)
            rows[label].append((r.solved, r.stats.seconds, r.cost))
    bfmt = statistics.median(t for _, t, _ in rows["BFMT"])
    table = fair.rows(
        [(label, planner, opts) for label, planner, opts in CONFIGS],
        base.start.shape[0],
        args.samples,
        query.resolution,
    )
    print(fair.markdown(table, f"planner settings (N = {args.samples})"))
    print(f"paper query, N = {args.samples}, {args.seeds} seeds\n")
    print("| planner | success | median time [ms] | ratio to BFMT | median cost |")
    print("|---|---|---|---|---|")
    for label, runs in rows.items():
        ok = [r for r in runs if r[0]]
        t = statistics.median(r[1] for r in runs)
        cost = statistics.median(r[2] for r in ok) if ok else float("nan")
        print(f"| {label} | {len(ok)}/{len(runs)} | {1e3 * t:.2f} | {t / bfmt:.2f} | {cost:.4f} |")


if __name__ == "__main__":
    main()
