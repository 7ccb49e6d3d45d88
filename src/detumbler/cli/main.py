"""``detumbler`` command line: one subcommand per module in this package.

Each subcommand module defines ``HELP``, ``DESCRIPTION``, ``add_arguments(parser)``
and ``run(args) -> int`` (:func:`add_command` registers it), and imports its heavy
dependencies inside ``run`` only.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import signal
import sys
from collections.abc import Sequence

from detumbler import __version__
from detumbler.cli._signals import Terminated, raise_on
from detumbler.errors import DetumblerError

SUBCOMMANDS = ("simulate", "plan", "view", "benchmark", "campaign", "disturbance-map")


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
        add_command(sub, name)
    return parser


def add_command(
    subparsers: argparse._SubParsersAction[argparse.ArgumentParser], name: str
) -> argparse.ArgumentParser:
    """Register subcommand ``name`` from its module (``plan``: :mod:`detumbler.cli.plan`)."""
    module = importlib.import_module(f"detumbler.cli.{name.replace('-', '_')}")
    description = module.DESCRIPTION
    p = subparsers.add_parser(
        name,
        help=module.HELP,
        description=description,
        # A description of several lines is laid out as written; one line is wrapped.
        formatter_class=argparse.RawDescriptionHelpFormatter
        if description and "\n" in description
        else argparse.HelpFormatter,
    )
    module.add_arguments(p)
    p.set_defaults(run=module.run)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``detumbler`` console script; returns the exit code.

    Ctrl-C (SIGINT) ends any command with status 130 and one line on stderr,
    ``detumbler COMMAND: interrupted``; SIGTERM and SIGHUP end it the same way
    (every cleanup written for Ctrl-C runs: locks released, temporary files
    removed, workers stopped) with 128 + the signal's number and
    ``detumbler COMMAND: terminated by SIGTERM``.
    """
    command = None
    with raise_on([signal.SIGINT, signal.SIGTERM, signal.SIGHUP]):
        try:
            parser = build_parser()
            args = parser.parse_args(argv)
            command = args.command
            logging.basicConfig(
                level=logging.INFO if args.verbose else logging.WARNING,
                format="%(levelname)s %(name)s: %(message)s",
            )
            try:
                code = int(args.run(args))
            except DetumblerError as exc:
                print(f"detumbler {command}: error: {exc}", file=sys.stderr)
                code = 2
        except (KeyboardInterrupt, SystemError) as exc:
            interrupt = _interrupt_in(exc)
            if interrupt is None:
                raise
            # Every output is written whole or not at all, so there is nothing
            # to report but the interruption itself (a benchmark says how many
            # runs finished and how to continue).
            print(f"{_name(command)}: {str(interrupt) or 'interrupted'}", file=sys.stderr)
            code = interrupt.exit_code if isinstance(interrupt, Terminated) else 130
        except BrokenPipeError:
            # The reader of stdout left (`detumbler plan | head -3`): stop quietly,
            # as a shell tool does on SIGPIPE.
            _drop_stdout()
            code = 128 + int(getattr(signal, "SIGPIPE", 13))
        # Leave from inside: with OMPL loaded, _exit ends the process here, before
        # Python's own SIGINT handler (a traceback) is back.
        return _exit(code) if argv is None else code


def _interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or signal (:class:`Terminated`) ``exc`` is, or wraps.

    Raised inside a library's C callback (numba's cache loader, say), the
    interrupt comes out as a ``SystemError`` whose cause it is.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return None


def _drop_stdout() -> None:
    """Point stdout at the null device, so that the exit's flush cannot fail again."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError, AttributeError):  # a stdout without a file descriptor
        sys.stdout = open(os.devnull, "w")  # lives until the process exits


def _name(command: str | None) -> str:
    return "detumbler" if command is None else f"detumbler {command}"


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
