"""``detumbler`` command line: one subcommand per module in this package.

Each subcommand module defines ``add_parser(subparsers)`` and ``run(args) -> int``
and imports its heavy dependencies inside ``run`` only.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from detumbler import __version__
from detumbler.errors import DetumblerError

SUBCOMMANDS = ("simulate", "plan", "view", "benchmark")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="detumbler",
        description="Model, plan and check the arm deployment of a space detumbling robot.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    parser.add_argument("--version", action="version", version=f"detumbler {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"detumbler.cli.{name}").add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``detumbler`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        code = int(args.run(args))
    except DetumblerError as exc:
        print(f"detumbler {args.command}: error: {exc}", file=sys.stderr)
        code = 2
    return _exit(code) if argv is None else code


def _exit(code: int) -> int:
    # OMPL's nanobind bindings print "nanobind: leaked ..." lines at interpreter
    # exit; a command-line user should not see them, so leave without finalizers.
    if "ompl" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


if __name__ == "__main__":
    sys.exit(main())
