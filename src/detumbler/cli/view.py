"""``detumbler view``: the robot and a deployment motion in meshcat.

The motion comes from ``--trajectory FILE`` (``trajectory.csv`` or
``plan.json`` of ``detumbler plan --out``) or is planned on the spot with
``--plan`` and the planning options of ``detumbler plan``; a plan also brings
the Bi-FMT* trees and samples as layers (switch them on in the controls, or
with ``--show-trees``). Without ``--html`` it starts meshcat's local server
(listening on 127.0.0.1 only), prints the address and waits for Ctrl-C, SIGTERM
or SIGHUP, each of which stops the server (``--no-wait`` returns at once). With
``--html FILE`` it writes one self-contained page instead.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import threading
from typing import Any

from detumbler.cli._signals import raise_on
from detumbler.cli.plan import add_planning_arguments

#: Each arm joint's bound [deg]: the URDF's limits are [-pi, pi] rad.
JOINT_BOUND_DEG = 180.0


HELP = "show the robot and a deployment motion in meshcat (live or as an HTML page)"
"""``detumbler view``'s line in ``detumbler --help``."""
DESCRIPTION = __doc__
"""The head of ``detumbler view --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler view`` (see :func:`~detumbler.cli.main.add_command`)."""
    p.add_argument(
        "--trajectory",
        metavar="FILE",
        help="trajectory file to animate (CSV or JSON from 'detumbler plan --out', "
        "format in detumbler.viewer.motion)",
    )
    p.add_argument(
        "--plan",
        action="store_true",
        help="plan the paper's deployment now (options as for 'detumbler plan') and animate it",
    )
    p.add_argument(
        "--show-trees",
        action="store_true",
        help="with --plan: start with the planner's trees and samples switched on",
    )
    p.add_argument(
        "--q",
        metavar="DEG",
        type=float,
        nargs=6,
        help="show the arm at these six joint angles [deg] (default: the paper's start)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=20.0,
        help="animation speed-up over real time (> 0; default 20)",
    )
    p.add_argument("--fps", type=float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument(
        "--html",
        metavar="FILE",
        help="write one self-contained page (plays with no server) instead of serving live",
    )
    p.add_argument(
        "--no-wait",
        action="store_true",
        help="live mode: print the URL and stop at once (the server ends with the command; "
        "for scripts and tests) instead of waiting for Ctrl-C",
    )
    from detumbler.cli._robot import add_robot_arguments

    add_robot_arguments(p)
    planning = add_planning_arguments(p.add_argument_group("planning (with --plan)"))
    # Left unset unless given, so that run() can tell a planning option given
    # without --plan (an error) from one left at its default.
    defaults = {a.dest: (a.option_strings[0], a.default) for a in planning}
    for action in planning:
        action.default = argparse.SUPPRESS
    p.set_defaults(planning_options=defaults)


def run(args: argparse.Namespace) -> int:
    """Build the scene, then write the page or serve it live; returns the exit code."""
    from detumbler.checks import positive
    from detumbler.errors import InvalidInputError
    from detumbler.output import check_page
    from detumbler.viewer.motion import JointMotion, TimedMotion, load_motion

    # Check every input before the slow work, so nothing is written half-way.
    positive("--speed", args.speed)
    positive("--fps", args.fps)
    _check_planning_options(args)
    if args.q is not None:
        _check_q(args.q)
    if args.html is not None:
        check_page(args.html)
    if args.plan and args.trajectory:
        raise InvalidInputError("give --trajectory FILE or --plan, not both")
    from detumbler.cli._robot import refuse_robot_options, wants_robot

    refuse_robot_options(args)
    if wants_robot(args):
        return _view_robot(args)
    motion: TimedMotion | None = load_motion(args.trajectory) if args.trajectory else None
    plan = None
    if args.plan:
        from detumbler.cli.plan import plan_and_time

        plan = plan_and_time(args)

    from detumbler.params import STOWED
    from detumbler.viewer.plan_page import add_plan
    from detumbler.viewer.viewer import Viewer

    live = not args.html
    # SIGTERM and SIGHUP end a live view as Ctrl-C does: the viewer closes, which
    # stops its server, and cli.main reports the signal.
    signals = raise_on([signal.SIGTERM, signal.SIGHUP]) if live else contextlib.nullcontext()
    with signals, Viewer(live=live) as viewer:
        start = [math.radians(x) for x in args.q] if args.q else list(STOWED)
        if plan is not None:
            problem, result, motion = plan
            add_plan(viewer, problem, result, show_trees=args.show_trees)
            print(f"plan: {result.status.value}, {len(result.path)} waypoints")
        if motion is not None:
            if isinstance(motion, JointMotion):  # a file's; a plan drew its start and goal
                viewer.add_start_goal(motion.q[0], motion.q[-1])
            seconds = viewer.play(motion, speed=args.speed, fps=args.fps)
            print(
                f"animation: {motion.duration:.1f} s of motion shown in {seconds:.1f} s "
                f"(speed-up {args.speed:g})"
            )
        else:
            viewer.show(start)
        code = 0 if plan is None or plan[1].solved else 1
        if args.html:
            path = viewer.save_html(args.html)
            print(f"wrote {path}")
            return code
        print(f"meshcat: {viewer.url}")
        if not args.no_wait:
            print("press Ctrl-C to stop", flush=True)
            threading.Event().wait()  # until Ctrl-C, SIGTERM or SIGHUP raises here
        return code


def _check_planning_options(args: argparse.Namespace) -> None:
    """Refuse planning options without ``--plan``; with it, fill in the defaults and check them.

    Raises:
        InvalidInputError: a planning option without ``--plan``, or a bad one with it.
    """
    from detumbler.cli.plan import check_planning_arguments
    from detumbler.errors import InvalidInputError

    options: dict[str, tuple[str, object]] = getattr(args, "planning_options", {})
    given = [flag for dest, (flag, _) in options.items() if hasattr(args, dest)]
    if args.show_trees:
        given.insert(0, "--show-trees")
    if not args.plan:
        if given:
            raise InvalidInputError(
                f"{', '.join(given)} {'needs' if len(given) == 1 else 'need'} --plan: "
                "planning options only apply to a deployment planned on the spot; "
                "add --plan, or leave them out"
            )
        return
    for dest, (_, default) in options.items():
        if not hasattr(args, dest):
            setattr(args, dest, default)
    check_planning_arguments(args)


def _check_q(q: list[float]) -> None:
    """Refuse ``--q`` angles outside the joints' bounds [-pi, pi] rad (+-180 deg)."""
    from detumbler.errors import InvalidInputError

    bad = [
        f"q{j + 1} = {x:g}"
        for j, x in enumerate(q)
        if not (-JOINT_BOUND_DEG <= x <= JOINT_BOUND_DEG)
    ]
    if bad:
        raise InvalidInputError(
            f"--q: {', '.join(bad)} deg outside the joint bounds; every joint's bound is "
            f"[-{JOINT_BOUND_DEG:g}, {JOINT_BOUND_DEG:g}] deg ([-pi, pi] rad)"
        )


def _view_robot(args: argparse.Namespace) -> int:
    """``view --urdf/--robot``: the robot at ``--start`` (or its planned motion) as a page."""
    from detumbler.cli._robot import robot_problem
    from detumbler.errors import InvalidInputError
    from detumbler.viewer.robot_page import write_robot_page

    if args.html is None:
        raise InvalidInputError("--urdf/--robot are drawn as a page: give --html FILE")
    if args.trajectory or args.q is not None:
        raise InvalidInputError("with --urdf/--robot give --start (and --goal, --plan), not --q")
    traj = None
    code = 0
    problem: Any
    if args.plan:
        from detumbler.cli.plan import plan_and_time

        problem, result, traj = plan_and_time(args)
        print(f"plan: {result.status.value}, {len(result.path)} waypoints")
        code = 0 if result.solved else 1
    else:
        problem = robot_problem(args, need_goal=False)
    path = write_robot_page(args.html, problem, traj, speed=args.speed, fps=args.fps)
    print(f"wrote {path}")
    return code
