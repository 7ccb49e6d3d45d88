"""``detumbler plan --urdf FILE`` / ``--robot NAME``: another robot than the paper's arm.

The options build a :class:`~detumbler.planning.robot_problem.RobotProblem`;
the rest of ``detumbler plan`` (planner, timing) runs on it unchanged. Units
are SI and radians here (joint values, obstacle sizes and positions [m]).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from detumbler.errors import InvalidInputError

if TYPE_CHECKING:
    from detumbler.planning.robot_problem import RobotObstacle, RobotProblem

#: ``--obstacle KIND NUMBERS``: the numbers each kind takes, in order.
OBSTACLE_FIELDS = {
    "box": ("size_x", "size_y", "size_z", "x", "y", "z"),
    "sphere": ("radius", "x", "y", "z"),
    "cylinder": ("radius", "length", "x", "y", "z"),
}


def add_robot_arguments(p: argparse.ArgumentParser) -> None:
    """Add the robot-selection group to ``p``."""
    g = p.add_argument_group(
        "robot", "plan for another robot than the paper's arm (SI units, radians)"
    )
    who = g.add_mutually_exclusive_group()
    who.add_argument("--urdf", metavar="FILE", default=None, help="the robot's URDF")
    who.add_argument(
        "--robot", metavar="NAME", default=None, help="an example-robot-data arm (panda, ur5, ...)"
    )
    g.add_argument("--srdf", metavar="FILE", default=None, help="its SRDF (disabled pairs)")
    g.add_argument(
        "--package-dir",
        metavar="DIR",
        action="append",
        default=[],
        help="folder holding the packages of package:// mesh URIs (repeatable)",
    )
    g.add_argument("--joints", nargs="+", default=None, help="the planned joints (default all)")
    g.add_argument("--start", nargs="+", type=float, default=None, help="start joint values")
    g.add_argument("--goal", nargs="+", type=float, default=None, help="goal joint values")
    g.add_argument(
        "--obstacle",
        nargs="+",
        action="append",
        default=[],
        metavar="KIND_OR_NUMBER",
        help="box SX SY SZ X Y Z | sphere R X Y Z | cylinder R L X Y Z [m] (repeatable)",
    )
    g.add_argument("--base-frame", default=None, help="frame the obstacles are placed in")
    g.add_argument("--padding", type=float, default=0.0, help="collision margin [m]")
    g.add_argument(
        "--resolution", type=float, default=None, help="motion-check step (default 0.05)"
    )


def wants_robot(args: argparse.Namespace) -> bool:
    """True when ``--urdf`` or ``--robot`` was given."""
    return getattr(args, "urdf", None) is not None or getattr(args, "robot", None) is not None


#: Robot options and their "unset" values, for :func:`refuse_robot_options`.
_ROBOT_OPTIONS: dict[str, tuple[str, Any]] = {
    "srdf": ("--srdf", None),
    "package_dir": ("--package-dir", []),
    "joints": ("--joints", None),
    "start": ("--start", None),
    "goal": ("--goal", None),
    "obstacle": ("--obstacle", []),
    "base_frame": ("--base-frame", None),
    "padding": ("--padding", 0.0),
    "resolution": ("--resolution", None),
}


def refuse_robot_options(args: argparse.Namespace) -> None:
    """Refuse robot options given without ``--urdf``/``--robot``.

    Raises:
        InvalidInputError: the message names the options.
    """
    if wants_robot(args):
        return
    given = [
        flag
        for dest, (flag, unset) in _ROBOT_OPTIONS.items()
        if getattr(args, dest, unset) != unset
    ]
    if given:
        raise InvalidInputError(
            f"{', '.join(given)} {'needs' if len(given) == 1 else 'need'} --urdf FILE or "
            "--robot NAME (the paper's arm takes its query from the paper)"
        )


def parse_obstacle(words: list[str]) -> RobotObstacle:
    """One ``--obstacle`` value as a ``Box``, ``Sphere`` or ``Cylinder``.

    Raises:
        InvalidInputError: an unknown kind or the wrong count of numbers.
    """
    from detumbler.model.collision import Box, Cylinder, Sphere

    kind, rest = words[0], words[1:]
    if kind not in OBSTACLE_FIELDS:
        raise InvalidInputError(
            f"--obstacle: unknown kind {kind!r}; valid: {', '.join(OBSTACLE_FIELDS)}"
        )
    fields = OBSTACLE_FIELDS[kind]
    try:
        x = [float(w) for w in rest]
    except ValueError as exc:
        raise InvalidInputError(f"--obstacle {kind}: {exc}") from exc
    if len(x) != len(fields):
        raise InvalidInputError(
            f"--obstacle {kind} takes {len(fields)} numbers ({' '.join(fields)}), got {len(x)}"
        )
    if kind == "box":
        return Box(size=(x[0], x[1], x[2]), position=(x[3], x[4], x[5]))
    if kind == "sphere":
        return Sphere(radius=x[0], position=(x[1], x[2], x[3]))
    return Cylinder(radius=x[0], length=x[1], position=(x[2], x[3], x[4]))


def robot_problem(args: argparse.Namespace, need_goal: bool = True) -> RobotProblem:
    """The problem the robot options describe.

    Args:
        args: the parsed options.
        need_goal: refuse a missing ``--goal`` (planning); else the goal
            defaults to the start (``detumbler view`` of a pose).

    Raises:
        InvalidInputError: ``--goal`` missing, ``--srdf`` with ``--robot``, a bad
            obstacle, joint name, start or goal (the message says which).
        ModelError: the URDF, SRDF or a mesh cannot be read.
    """
    from detumbler.planning.problem import DEFAULT_RESOLUTION
    from detumbler.planning.robot_problem import RobotProblem

    if args.goal is None and need_goal:
        raise InvalidInputError("--urdf/--robot need --goal (and --start, default the hold pose)")
    kwargs: dict[str, Any] = {
        "obstacles": [parse_obstacle(o) for o in args.obstacle],
        "base_frame": args.base_frame,
        "start": args.start,
        "goal": args.goal,
        "padding": args.padding,
        "resolution": DEFAULT_RESOLUTION if args.resolution is None else args.resolution,
        "package_dirs": args.package_dir,
    }
    if args.joints is not None:
        kwargs["joints"] = args.joints
    if args.robot is not None:
        if args.srdf is not None:
            raise InvalidInputError("--srdf goes with --urdf; --robot brings its own SRDF")
        return RobotProblem.from_robot_data(args.robot, **kwargs)
    return RobotProblem.from_urdf(args.urdf, args.srdf, **kwargs)
