"""``detumbler benchmark EXPERIMENT``: OMPL benchmark of Bi-FMT* against OMPL's planners."""

from __future__ import annotations

import argparse
import importlib
import sys


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register the ``benchmark`` subcommand."""
    p = subparsers.add_parser(
        "benchmark",
        help="run an OMPL benchmark experiment (logs, Planner Arena database, plots)",
        description="Run a named experiment with ompl.tools.Benchmark: BiFMTstar and FMTstar "
        "against OMPL's FMT, BFMT, RRTstar, RRTConnect, BITstar, PRMstar, InformedRRTstar.",
    )
    p.add_argument(
        "experiment",
        help="paper, paper-random, deck-obstacle, deck-random, arm6 or ur5",
    )
    p.add_argument("--runs", type=int, default=None, help="runs per planner and query")
    p.add_argument("--time-limit", type=float, default=None, help="per run [s]")
    p.add_argument("--samples", type=int, default=None, help="N for the FMT family")
    p.add_argument("--out", default="benchmarks/results", help="output directory")
    p.add_argument("--jobs", type=int, default=1, help="worker processes at a time")
    p.add_argument("--quick", action="store_true", help="tiny settings (tests, smoke checks)")
    p.add_argument("--planners", nargs="+", default=None, help="subset of planner labels")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiment and print where the results are."""
    runner = importlib.import_module("detumbler_ompl.bench.runner")
    outcome = runner.run_experiment(
        args.experiment,
        runs=args.runs,
        time_limit=args.time_limit,
        samples=args.samples,
        out=args.out,
        jobs=args.jobs,
        quick=args.quick,
        planners=args.planners,
        stream=sys.stderr,
    )
    root = outcome.database.parent
    print((root / "results.md").read_text())
    print(f"database: {outcome.database}  (plannerarena opens it)")
    print(f"plots: {root}/time.png cost.png success.png progress.png")
    if outcome.crashes:
        print("crashed runs: " + ", ".join(f"{k} {v}" for k, v in outcome.crashes.items()))
    print(f"wall time: {outcome.seconds:.1f} s")
    return 0
