"""``detumbler benchmark EXPERIMENT``: OMPL benchmark of Bi-FMT* against OMPL's planners."""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from pathlib import Path

from detumbler.errors import InvalidInputError

#: Where results go: the committed tables for full runs, a git-ignored folder
#: for ``--quick`` ones (a smoke test never replaces a committed result).
DEFAULT_OUT = "benchmarks/results"
DEFAULT_QUICK_OUT = "benchmarks/quick-results"
#: Names a Dask scheduler when ``--scheduler`` is not given.
SCHEDULER_ENV = "DETUMBLER_SCHEDULER"
#: The most runs per planner and query (``--runs``, a campaign's ``runs``):
#: far beyond any statistics, small enough that a run's bookkeeping fits.
MAX_RUNS = 100_000
#: The longest name of an experiment variant or a campaign: it names files
#: (``NAME-qNN.log``, ``runs/NAME__qNN__PLANNER__rNNNN-NNNN.json``) that must
#: stay within the 255 bytes a file name may have.
MAX_NAME_LENGTH = 64


def add_cluster_arguments(p: argparse.ArgumentParser) -> None:
    """The flags ``benchmark`` and ``campaign`` share: workers, scheduler, resume."""
    p.add_argument(
        "--jobs", type=int, default=1, help="worker processes of the embedded Dask cluster"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help=f"run on a running Dask scheduler (tcp://host:8786) instead of an embedded "
        f"cluster (default: ${SCHEDULER_ENV} if set)",
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--resume", action="store_true", help="continue an interrupted run in the same folder"
    )
    mode.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier result in the folder (only detumbler's files are removed)",
    )


HELP = "run an OMPL benchmark experiment (logs, Planner Arena database, plots)"
"""``detumbler benchmark``'s line in ``detumbler --help``."""
DESCRIPTION = (
    "Run a named experiment with ompl.tools.Benchmark on a Dask cluster: "
    "BiFMTstar and FMTstar against OMPL's FMT, BFMT, RRTstar, RRTConnect, BITstar, "
    "PRMstar, InformedRRTstar."
)
"""The head of ``detumbler benchmark --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler benchmark`` (see :func:`~detumbler.cli.main.add_command`)."""
    p.add_argument(
        "experiment",
        help="paper, paper-random, deck-obstacle, deck-random (collision kernel), "
        "deck-obstacle-coal, deck-random-coal (coal alone), arm6, ur5, panda, ball6, "
        "paper-disturbance or arm6-disturbance",
    )
    p.add_argument("--runs", type=int, default=None, help="runs per planner and query")
    p.add_argument("--time-limit", type=float, default=None, help="per run [s]")
    p.add_argument("--samples", type=int, default=None, help="N for the FMT family")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help=f"output folder; DIR/EXPERIMENT/ receives the files (default {DEFAULT_OUT}, "
        f"with --quick {DEFAULT_QUICK_OUT})",
    )
    p.add_argument("--quick", action="store_true", help="tiny settings (tests, smoke checks)")
    p.add_argument("--planners", nargs="+", default=None, help="subset of planner labels")
    add_cluster_arguments(p)


def check_cluster_arguments(args: argparse.Namespace) -> None:
    """Refuse a missing Dask, a bad ``--jobs`` or ``--scheduler``; fill the scheduler in.

    Raises:
        BenchmarkError: Dask, the ``bench`` extra, is not installed.
        InvalidInputError: the message says what would be valid.
    """
    from detumbler_bench.engine import check_dask, check_scheduler

    check_dask()  # first: without it no benchmark runs, whatever the flags
    if args.jobs < 1:
        raise InvalidInputError(f"--jobs must be an integer >= 1, got {args.jobs}")
    if args.scheduler is None:
        args.scheduler = os.environ.get(SCHEDULER_ENV) or None
    if args.scheduler is not None and not args.scheduler.strip():
        raise InvalidInputError("--scheduler: empty address; give one such as tcp://host:8786")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)  # the scheme and form; the peer is probed on connecting


def warn_jobs(args: argparse.Namespace) -> None:
    """One line on stderr when ``--jobs`` exceeds the cores this process may use.

    Called once every argument is checked, so a refused command prints only
    its error; ``--jobs`` sizes the embedded cluster only.
    """
    cores = usable_cores()
    if args.scheduler is None and args.jobs > cores:
        print(
            f"detumbler {getattr(args, 'command', 'benchmark')}: warning: --jobs {args.jobs} "
            f"starts more workers than the {cores} cores this process may use; runs share "
            "cores, so their times grow",
            file=sys.stderr,
        )


def usable_cores() -> int:
    """Cores this process may run on: its CPU affinity, else the machine's count."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


def mode(args: argparse.Namespace) -> str:
    """``resume``, ``overwrite`` or ``new`` from the flags."""
    return "resume" if args.resume else "overwrite" if args.overwrite else "new"


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse bad numbers and an unusable ``--out`` before any work, naming the flags.

    Raises:
        InvalidInputError: the message says what would be valid.
    """
    from detumbler.cli.plan import MAX_TIME_LIMIT
    from detumbler.output import check_folder_path
    from detumbler.planning.options import MAX_SAMPLES

    for flag, value, least, most in (
        ("--runs", args.runs, 1, MAX_RUNS),
        ("--samples", args.samples, 2, MAX_SAMPLES),
    ):
        if value is not None and not least <= value <= most:
            raise InvalidInputError(f"{flag} must be an integer in [{least}, {most}], got {value}")
    check_cluster_arguments(args)
    limit = args.time_limit
    if limit is not None and not (0 < limit <= MAX_TIME_LIMIT):
        why = " (inf would never end: OMPL's anytime planners plan until the limit)"
        raise InvalidInputError(
            f"--time-limit must be a number of seconds in (0, {MAX_TIME_LIMIT:.0f}], got {limit}"
            + (why if math.isinf(limit) else "")
        )
    if args.out is None:
        args.out = DEFAULT_QUICK_OUT if args.quick else DEFAULT_OUT
    check_folder_path(args.out, "--out")


def run(args: argparse.Namespace) -> int:
    """Run the experiment and print where the results are."""
    check_arguments(args)
    warn_jobs(args)
    runner = importlib.import_module("detumbler_bench.runner")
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
        mode=mode(args),
        scheduler=args.scheduler,
    )
    report(outcome)
    return 0


def report(outcome: object) -> None:
    """Print the results table, the database and the plots of a finished run."""
    database: Path = outcome.database  # type: ignore[attr-defined]
    root = database.parent
    print((root / "results.md").read_text())
    print(f"database: {database}  (plannerarena opens it)")
    if (root / "time.png").exists():
        print(f"plots: {root}/time.png cost.png success.png progress.png")
    crashes: dict[str, int] = outcome.crashes  # type: ignore[attr-defined]
    if crashes:
        print("crashed runs: " + ", ".join(f"{k} {v}" for k, v in crashes.items()))
    resumed = getattr(outcome, "resumed", 0)
    if resumed:
        print(f"runs: {outcome.runs} ({resumed} finished earlier, kept)")  # type: ignore[attr-defined]
    print(f"wall time: {outcome.seconds:.1f} s")  # type: ignore[attr-defined]
