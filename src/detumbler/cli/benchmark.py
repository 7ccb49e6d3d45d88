"""``detumbler benchmark EXPERIMENT``: OMPL benchmark of Bi-FMT* against OMPL's planners."""

from __future__ import annotations

import argparse
import importlib
import math
import sys

from detumbler.errors import InvalidInputError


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
        help="paper, paper-random, deck-obstacle, deck-random, arm6, ur5, paper-disturbance "
        "or arm6-disturbance",
    )
    p.add_argument("--runs", type=int, default=None, help="runs per planner and query")
    p.add_argument("--time-limit", type=float, default=None, help="per run [s]")
    p.add_argument("--samples", type=int, default=None, help="N for the FMT family")
    p.add_argument(
        "--out",
        metavar="DIR",
        default="benchmarks/results",
        help="output folder; DIR/EXPERIMENT/ receives the files (default benchmarks/results)",
    )
    p.add_argument("--jobs", type=int, default=1, help="worker processes at a time")
    p.add_argument("--quick", action="store_true", help="tiny settings (tests, smoke checks)")
    p.add_argument("--planners", nargs="+", default=None, help="subset of planner labels")
    p.set_defaults(run=run)


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse bad numbers and an unusable ``--out`` before any work, naming the flags.

    Raises:
        InvalidInputError: the message says what would be valid.
    """
    from detumbler._output import check_folder_path
    from detumbler.cli.plan import MAX_TIME_LIMIT

    for flag, value, least in (
        ("--runs", args.runs, 1),
        ("--samples", args.samples, 2),
        ("--jobs", args.jobs, 1),
    ):
        if value is not None and value < least:
            raise InvalidInputError(f"{flag} must be an integer >= {least}, got {value}")
    limit = args.time_limit
    if limit is not None and not (0 < limit <= MAX_TIME_LIMIT):
        why = " (inf would never end: OMPL's anytime planners plan until the limit)"
        raise InvalidInputError(
            f"--time-limit must be a number of seconds in (0, {MAX_TIME_LIMIT:.0f}], got {limit}"
            + (why if math.isinf(limit) else "")
        )
    check_folder_path(args.out, "--out")


def run(args: argparse.Namespace) -> int:
    """Run the experiment and print where the results are."""
    check_arguments(args)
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
