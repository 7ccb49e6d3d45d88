"""``detumbler campaign FILE.toml``: a declared set of benchmark experiments, resumable."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from detumbler.cli.benchmark import (
    add_cluster_arguments,
    check_cluster_arguments,
    mode,
    report,
    warn_jobs,
)

#: Where a campaign's folder goes by default: benchmarks/campaigns/results/NAME.
DEFAULT_ROOT = "benchmarks/campaigns/results"


HELP = "run a campaign file (experiments x planners x N x runs x time limits)"
"""``detumbler campaign``'s line in ``detumbler --help``."""
DESCRIPTION = (
    "Run every benchmark variant a TOML campaign file declares into one "
    "results folder with one Planner Arena database; --resume continues an interrupted "
    "campaign without redoing finished runs."
)
"""The head of ``detumbler campaign --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler campaign`` (see :func:`~detumbler.cli.main.add_command`)."""
    p.add_argument("file", metavar="FILE.toml", help="the campaign file")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help=f"results folder (default {DEFAULT_ROOT}/NAME, NAME the campaign's)",
    )
    add_cluster_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Run the campaign and print where the results are."""
    from detumbler.output import check_folder_path

    check_cluster_arguments(args)
    campaign = importlib.import_module("detumbler_bench.campaign")
    runner = importlib.import_module("detumbler_bench.runner")
    name, variants = campaign.load(args.file)
    out = Path(args.out) if args.out is not None else Path(DEFAULT_ROOT) / name
    check_folder_path(out, "--out")
    warn_jobs(args)
    outcome = runner.run_variants(
        variants,
        out,
        name,
        mode=mode(args),
        jobs=args.jobs,
        scheduler=args.scheduler,
        stream=sys.stderr,
    )
    report(outcome)
    return 0
