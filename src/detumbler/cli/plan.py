"""``detumbler plan``: plan and time the paper's arm deployment (section 4.2).

Degrees exist only here, at the user boundary: ``--omega-max`` [deg/s] and
``--domega-max`` [deg/s^2] in, peak speed and acceleration in deg/s and
deg/s^2 out; ``--json`` and the files under ``--out`` use radians and seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

from detumbler.errors import InvalidInputError, PlanningError, TrajectoryError

if TYPE_CHECKING:
    # Annotations only: the planning modules load numba and scipy, which the
    # CLI imports when a command runs, not when it builds its parser.
    from detumbler.params import RobotParameters
    from detumbler.planning.options import BiFMTOptions
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import Trajectory
    from detumbler.protocol import PlanResult

#: Planners run by detumbler's own core (the names of their OMPL adapters); every
#: other name of :func:`planner_names` is planned through OMPL (``detumbler_ompl.solver``).
NATIVE = ("BiFMTstar", "FMTstar")

#: The longest ``--time-limit`` [s] (11.6 days). OMPL's anytime planners
#: (RRTstar, BITstar, ...) plan until the limit, so ``inf`` would never return,
#: and OMPL's clock overflows near 9e9 s, where a planner stops at once.
MAX_TIME_LIMIT = 1e6


def planner_names() -> tuple[str, ...]:
    """Every name ``--planner`` accepts, from the plugin registry.

    Returns:
        OMPL's planners, then the ``detumbler.planners`` entry points (ours and
        any installed package's).
    """
    from detumbler_ompl.registry import available_planners

    return available_planners()


HELP = "plan and time the arm deployment (paper section 4.2)"
"""``detumbler plan``'s line in ``detumbler --help``."""
DESCRIPTION = __doc__.splitlines()[0] if __doc__ else None
"""The head of ``detumbler plan --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler plan`` (see :func:`~detumbler.cli.main.add_command`)."""
    add_planning_arguments(p)
    from detumbler.cli._robot import add_robot_arguments

    add_robot_arguments(p)
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="write CSV, JSON and PNG files here (a rerun replaces the folder's files as a set)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--html",
        default=None,
        metavar="FILE",
        help="write the deployment as one self-contained meshcat page (detumbler view)",
    )
    p.add_argument(
        "--html-speed",
        type=float,
        default=20.0,
        help="animation speed-up over real time in the --html page (> 0; default 20)",
    )
    p.add_argument(
        "--html-floating",
        action="store_true",
        help="in the --html page, the free-floating platform turns as the arm deploys",
    )


def add_planning_arguments(p: argparse._ActionsContainer) -> list[argparse.Action]:
    """Add the options that set up, run and time the planner (``plan`` and ``view``).

    Args:
        p: a parser, or an argument group of one (``view`` groups them).

    Returns:
        The options added, for a command that needs to know which were given.
    """
    return [
        p.add_argument(
            "--samples",
            type=int,
            default=1000,
            help="valid Halton samples N, the paper's sampling number (default 1000)",
        ),
        p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)"),
        p.add_argument(
            "--eta",
            type=float,
            default=None,
            help="neighbourhood coefficient (> 0, default 0.2): with --neighbourhood ball the "
            "radius coefficient of eq. (20); with knn it sets k = ceil(e (2 + eta)^d / d ln n), "
            "e times the ball's expected count (eta = 2 (rm - 1) gives OMPL FMT's k)",
        ),
        p.add_argument(
            "--planner",
            default="BiFMTstar",
            help=f"one of {', '.join(planner_names())} (default BiFMTstar)",
        ),
        p.add_argument(
            "--variant",
            choices=("default", "paper"),
            default="default",
            help="BiFMTstar/FMTstar settings: 'default' = k nearest, cost-to-go order, optimal "
            "stop, path length; 'paper' = table 3 as written: eq. (20) ball with the exact "
            "free volume, cost order, first-meeting stop, J = tr(J J^T) of eq. (10)'s nine "
            "columns (the flags below then may only repeat the paper's choices)",
        ),
        p.add_argument(
            "--objective",
            choices=_objective_names(),
            default=None,
            help="edge cost: 'length' = joint-space path length [rad], 'jacobian-trace' = the "
            "paper's J = integral of tr(J J^T) along the path (the six revolute columns), "
            "'jacobian-trace-eq10' = the same with all nine columns of eq. (10) (the brush's "
            "translational d0, d7, a8 too: + 3 x length), 'platform-disturbance' = length "
            "+ W x the free-floating platform's rotation travelled (--disturbance-weight) "
            "(default: the variant's; OMPL's planners: length)",
        ),
        p.add_argument(
            "--neighbourhood",
            choices=("ball", "knn"),
            default=None,
            help="BiFMTstar/FMTstar neighbours: 'ball' = all within the eq. (20) radius, "
            "'knn' = the k nearest (default: the variant's, knn; paper: ball)",
        ),
        p.add_argument(
            "--ordering",
            choices=("cost", "cost-to-go"),
            default=None,
            help="BiFMTstar/FMTstar open-set order: 'cost' = cost-to-come (Dijkstra, the "
            "paper's FMT*), 'cost-to-go' = cost + straight-line distance to the tree's target "
            "(A*-like; path length only) (default: cost-to-go for length, cost for J)",
        ),
        p.add_argument(
            "--termination",
            choices=("first-meeting", "optimal", "starek"),
            default=None,
            help="BiFMTstar stop: 'first-meeting' = the first iteration where the trees meet, "
            "keeping the meeting node of least cost (table 3, steps 5-9); 'optimal' = once no "
            "later meeting can be cheaper (by more than 1 + --epsilon); 'starek' = after "
            "expanding a node both trees closed (OMPL BFMT's OPTIMALITY) (default: the "
            "variant's, optimal; paper: first-meeting; FMTstar: all agree)",
        ),
        p.add_argument(
            "--epsilon",
            type=float,
            default=None,
            help="with --termination optimal: stop once no later path can be cheaper by more "
            "than a factor 1 + epsilon (>= 0; default 0, exact)",
        ),
        p.add_argument("--validity", choices=("analytic", "collision"), default="analytic"),
        p.add_argument(
            "--time-limit",
            type=float,
            default=10.0,
            help=f"planning time limit [s] (0 < limit <= {MAX_TIME_LIMIT:.0f}; default 10)",
        ),
        p.add_argument("--timing", choices=("paper", "min-time"), default="paper"),
        p.add_argument(
            "--T-plan",
            dest="T_plan",
            type=float,
            default=600.0,
            help="time budget of the deployment [s] (default 600)",
        ),
        p.add_argument(
            "--omega-max",
            type=float,
            default=None,
            help="joint speed bound [deg/s] (default the problem's: 0.5 for the paper's, "
            "the URDF's velocity limits for --urdf/--robot)",
        ),
        p.add_argument(
            "--domega-max",
            type=float,
            default=None,
            help="acceleration bound [deg/s^2] (default the problem's: 5 for the paper's)",
        ),
        p.add_argument(
            "--waypoints",
            type=int,
            default=10,
            help="intermediate waypoints of the timed trajectory (default 10); eq. (23)'s step "
            "is dt = T_plan / (waypoints + 1), where the paper's N is its sampling number "
            "(README, 'Where the paper is loose')",
        ),
        p.add_argument(
            "--points",
            choices=("resample", "path"),
            default="resample",
            help="the timed trajectory's knots: 'resample' = --waypoints points at equal arc "
            "length along the path; 'path' = at most --waypoints + 2 of the path's own vertices "
            "(all when fewer, else the ones nearest equal arc-length marks), section 4.2's "
            "'small sample' of the path's points (default resample)",
        ),
        p.add_argument(
            "--interpolation",
            choices=("spline", "local-cubic"),
            default="spline",
            help="between the knots: 'spline' = the global C2 clamped cubic spline of eq. (24); "
            "'local-cubic' = table 3 step 12's local cubic polynomials (one cubic Hermite piece "
            "per step, Catmull-Rom knot velocities, at rest at both ends; C1, so the "
            "acceleration jumps at the knots) (default spline)",
        ),
        *add_objective_arguments(p),
    ]


def _objective_names() -> list[str]:
    """The ``--objective`` choices, from :data:`detumbler.planning.objectives.OBJECTIVES`."""
    from detumbler.planning.objectives import OBJECTIVES

    return sorted(OBJECTIVES)


#: The objectives that price tr(J J^T) of detumbler's arm (six or nine columns).
_JACOBIAN_TRACES = ("jacobian-trace", "jacobian-trace-eq10")

#: The ``--flag`` of each core ingredient, by option name.
_INGREDIENT_FLAGS = {
    "neighbourhood": "--neighbourhood",
    "ordering": "--ordering",
    "termination": "--termination",
    "epsilon": "--epsilon",
}


def core_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The BiFMTstar/FMTstar keywords the planning flags ask for (variant and ingredients).

    Returns:
        Keywords of :class:`~detumbler.planning.bifmt.BiFMTStar`: ``variant``,
        and each of ``objective``, ``neighbourhood``, ``ordering``,
        ``termination``, ``epsilon`` that was given; with ``--objective jacobian-trace``
        and no ``--ordering``, ``ordering="cost"`` (J has no cost-to-go bound).
    """
    kwargs: dict[str, Any] = {"variant": getattr(args, "variant", "default")}
    for name in ("objective", *_INGREDIENT_FLAGS):
        value = getattr(args, name, None)
        if value is not None:
            kwargs[name] = value
    if kwargs.get("objective") in _JACOBIAN_TRACES and kwargs["variant"] == "default":
        kwargs.setdefault("ordering", "cost")
    return kwargs


def _check_variant_flags(args: argparse.Namespace) -> None:
    """Refuse contradictory variant and ingredient flags, naming them."""
    from detumbler.planning.options import VARIANTS

    variant = getattr(args, "variant", "default")
    given = {
        name: getattr(args, name, None)
        for name in ("objective", *_INGREDIENT_FLAGS)
        if getattr(args, name, None) is not None
    }
    if args.planner not in NATIVE:
        ours = [f"--{name}" for name in given if name != "objective"]
        if variant != "default":
            ours.insert(0, "--variant")
        if ours:
            raise InvalidInputError(
                f"{', '.join(ours)} set{'s' if len(ours) == 1 else ''} detumbler's own planners "
                f"({', '.join(NATIVE)}); --planner {args.planner} takes only --objective"
            )
        return
    if variant != "default":
        for name, value in given.items():
            wanted = VARIANTS[variant][name]
            if value != wanted:
                raise InvalidInputError(
                    f"--variant {variant} uses --{name} {wanted}, got --{name} {value}; drop "
                    f"--{name}, or use --variant default with the flags you want"
                )
    from detumbler.cli._robot import wants_robot

    objective = given.get("objective", "length")
    if wants_robot(args) and (variant != "default" or objective in _JACOBIAN_TRACES):
        raise InvalidInputError(
            "with --urdf/--robot the objective is length or platform-disturbance (the "
            "robot on a free-flyer root): jacobian-trace and --variant paper price "
            "detumbler's own arm"
        )
    if given.get("objective") in _JACOBIAN_TRACES and given.get("ordering") == "cost-to-go":
        raise InvalidInputError(
            "--ordering cost-to-go needs a lower bound on cost per unit length, which "
            f"--objective {given['objective']} does not provide; use --ordering cost"
        )


#: The ``--flag`` of each setting the planning flags give, by option name.
_SETTING_FLAGS = {"samples": "--samples", "seed": "--seed", "eta": "--eta", **_INGREDIENT_FLAGS}


def planner_options(args: argparse.Namespace) -> BiFMTOptions:
    """The planner's settings from the planning flags, checked once, by :class:`BiFMTOptions`.

    ``--samples``, ``--seed`` and ``--eta`` for every planner (OMPL's FMT
    family takes the same N); for BiFMTstar/FMTstar also ``--variant`` and
    the ingredients of :func:`core_settings`.

    Raises:
        InvalidInputError: a setting out of range; the message names its
            flag and says what would be valid.
    """
    from detumbler.planning.options import BiFMTOptions

    settings: dict[str, Any] = {"samples": args.samples, "seed": args.seed}
    if args.eta is not None:
        settings["eta"] = args.eta
    native = args.planner in NATIVE
    variant = "default"
    if native:
        settings.update(core_settings(args))
        variant = settings.pop("variant")
    try:
        return BiFMTOptions.variant_options(variant, **settings)
    except InvalidInputError as exc:
        message = str(exc)
        for name, flag in _SETTING_FLAGS.items():
            if message.startswith(f"{name} "):
                message = flag + message.removeprefix(name)
        raise InvalidInputError(message) from exc


def add_objective_arguments(p: argparse._ActionsContainer) -> list[argparse.Action]:
    """Add ``--disturbance-weight`` and the free-floating platform's parameters.

    ``--panel-offset`` and ``--platform-inertia-scale`` set the model behind
    the attitude report and ``--objective platform-disturbance``.
    """
    from detumbler.planning.objective_names import DEFAULT_DISTURBANCE_WEIGHT

    return [
        p.add_argument(
            "--disturbance-weight",
            type=float,
            default=None,
            metavar="W",
            help="platform-disturbance only: cost = length + W * platform rotation travelled; "
            f"inf for the rotation alone (default {DEFAULT_DISTURBANCE_WEIGHT:g})",
        ),
        p.add_argument(
            "--panel-offset",
            type=float,
            default=None,
            metavar="M",
            help="solar panel centres at (0, +-M, 0) [m] in the free-floating platform's model "
            "(attitude report, platform-disturbance); >= 1.8, the paper gives none "
            "(default 1.8: the panels touch the platform)",
        ),
        p.add_argument(
            "--platform-inertia-scale",
            type=float,
            default=None,
            metavar="S",
            help="factor on the platform body's inertia diag(400, 400, 400) kg m^2 in the "
            "free-floating model (attitude report, platform-disturbance); > 0 (default 1)",
        ),
    ]


def robot_parameters(args: argparse.Namespace) -> RobotParameters | None:
    """The robot from ``--panel-offset`` and ``--platform-inertia-scale``; ``None``: the paper's.

    Raises:
        InvalidInputError: a value out of range (named by its flag), or either
            flag with ``--urdf``/``--robot``.
    """
    offset = getattr(args, "panel_offset", None)
    scale = getattr(args, "platform_inertia_scale", None)
    if offset is None and scale is None:
        return None
    from detumbler.cli._robot import wants_robot
    from detumbler.params import PAPER

    if wants_robot(args):
        raise InvalidInputError(
            "--panel-offset and --platform-inertia-scale set detumbler's own robot; "
            "with --urdf/--robot the robot's URDF holds its inertias"
        )
    try:
        return PAPER.with_platform(
            inertia_scale=1.0 if scale is None else scale, panel_offset=offset
        )
    except InvalidInputError as exc:
        message = str(exc)
        for name, flag in (
            ("panel_offset", "--panel-offset"),
            ("inertia_scale", "--platform-inertia-scale"),
        ):
            message = message.replace(name, flag)
        raise InvalidInputError(message) from exc


def objective_options(args: argparse.Namespace) -> dict[str, Any]:
    """The objective's options from ``--disturbance-weight`` and the platform's flags.

    Raises:
        InvalidInputError: a weight that is negative or NaN, or given with
            another objective than platform-disturbance; a bad platform flag.
    """
    weight = getattr(args, "disturbance_weight", None)
    objective = getattr(args, "objective", None) or "length"
    params = robot_parameters(args)
    options: dict[str, Any] = {}
    if params is not None and objective == "platform-disturbance":
        options["params"] = params
    if weight is None:
        return options
    if objective != "platform-disturbance":
        raise InvalidInputError(
            "--disturbance-weight applies to --objective platform-disturbance only, "
            f"got --objective {objective}"
        )
    if not weight >= 0:
        raise InvalidInputError(
            f"--disturbance-weight must be a number >= 0 (or inf: rotation only), got {weight}"
        )
    return {**options, "weight": float(weight)}


def check_planning_arguments(args: argparse.Namespace) -> None:
    """Refuse bad planning options before any work, naming them by their flags.

    Raises:
        InvalidInputError: a number out of range or an unknown planner; the
            message says what would be valid.
    """
    if math.isinf(args.time_limit) and args.time_limit > 0:
        raise InvalidInputError(
            f"--time-limit must be finite, at most {MAX_TIME_LIMIT:.0f} s: OMPL's anytime "
            "planners (RRTstar, BITstar, ...) plan until the limit, so inf would never "
            "return; BiFMTstar, FMTstar and RRTConnect stop once their search ends, so "
            f"--time-limit {MAX_TIME_LIMIT:.0f} is as good as no limit for them"
        )
    if not (0 < args.time_limit <= MAX_TIME_LIMIT):
        raise InvalidInputError(
            f"--time-limit must be a number of seconds in (0, {MAX_TIME_LIMIT:.0f}], "
            f"got {args.time_limit}"
        )
    for flag, value in (
        ("--T-plan [s]", args.T_plan),
        ("--omega-max [deg/s]", args.omega_max),
        ("--domega-max [deg/s^2]", args.domega_max),
    ):
        if value is None:
            continue
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{flag} must be a finite number > 0, got {value}")
    from detumbler.planning import trajectory as tr

    lo_rate, hi_rate = math.degrees(tr.MIN_RATE), math.degrees(tr.MAX_RATE)
    ranges: tuple[tuple[str, float | None, float, float, str], ...] = (
        ("--T-plan", args.T_plan, tr.MIN_T_PLAN, tr.MAX_T_PLAN, "s"),
        ("--omega-max", args.omega_max, lo_rate, hi_rate, "deg/s"),
        ("--domega-max", args.domega_max, lo_rate, hi_rate, "deg/s^2"),
    )
    for flag, value, lo, hi, unit in ranges:
        if value is not None and not lo <= value <= hi:
            raise InvalidInputError(f"{flag} must be in [{lo:.3g}, {hi:.3g}] {unit}, got {value:g}")
    if not 0 <= args.waypoints <= tr.MAX_WAYPOINTS:
        raise InvalidInputError(
            f"--waypoints must be an integer in [0, {tr.MAX_WAYPOINTS}], got {args.waypoints}"
        )
    objective_options(args)
    known = planner_names()
    if args.planner not in known:
        raise InvalidInputError(
            f"--planner: unknown planner {args.planner!r}; valid: {', '.join(known)}"
        )
    _check_variant_flags(args)
    planner_options(args)


def solve(args: argparse.Namespace, problem: DeploymentProblem) -> PlanResult:
    """Run the planner named by ``args.planner``; returns a ``PlanResult``."""
    import time

    name = getattr(args, "objective", None) or "length"
    options = objective_options(args)
    if args.planner in NATIVE:
        from detumbler.planning.bifmt import BiFMTStar, FMTStar, warm_up
        from detumbler.planning.objectives import make_objective

        cls = {c.name: c for c in (BiFMTStar, FMTStar)}[args.planner]
        settings = planner_options(args)
        if options:  # a named objective with options: built here for the problem
            objective = make_objective(settings.objective, problem, **options)
            settings = settings.with_objective(objective)
        planner = cls(options=settings)
        warm_up(planner, problem)  # the planning time excludes loading (or compiling) kernels
        deadline = time.perf_counter() + args.time_limit
        return planner.plan(problem, lambda: time.perf_counter() > deadline)
    try:
        from detumbler_ompl.solver import solve as ompl_solve
    except ImportError as exc:
        raise PlanningError(
            f"planner {args.planner!r} runs through OMPL, but the OMPL plugin "
            f"(detumbler_ompl.solver) cannot be imported: {exc}"
        ) from exc
    settings = planner_options(args)
    return ompl_solve(
        problem,
        planner=args.planner,
        samples=settings.samples,
        seed=settings.seed,
        time_limit=args.time_limit,
        objective=name,
        objective_options=options or None,
    )


def plan_path(args: argparse.Namespace) -> tuple[DeploymentProblem, PlanResult]:
    """Check the options of :func:`add_planning_arguments`, then plan.

    Returns:
        ``(problem, result)``: the ``DeploymentProblem`` and the ``PlanResult``.

    Raises:
        InvalidInputError: a bad option (before any planning).
    """
    from detumbler.cli._robot import robot_problem, wants_robot
    from detumbler.planning.problem import DeploymentProblem

    check_planning_arguments(args)
    if wants_robot(args):
        problem: Any = robot_problem(args)
    else:
        problem = DeploymentProblem.paper(validity=args.validity)
    return problem, solve(args, problem)


def time_plan(
    args: argparse.Namespace, problem: DeploymentProblem, result: PlanResult
) -> Trajectory | None:
    """Time a solved result's path with the timing options; ``None`` when unsolved.

    Raises:
        TrajectoryError: the path cannot be timed within ``--T-plan`` and the
            speed limits (``min_T_plan`` says how long it needs), or the
            timed spline leaves the valid set.
    """
    from detumbler.planning.trajectory import time_path

    if not result.solved:
        return None
    return time_path(
        result.path,
        T_plan=args.T_plan,
        omega_max=None if args.omega_max is None else math.radians(args.omega_max),
        domega_max=None if args.domega_max is None else math.radians(args.domega_max),
        waypoints=args.waypoints,
        timing=args.timing,
        problem=problem,
        points=args.points,
        interpolation=args.interpolation,
    )


def plan_and_time(
    args: argparse.Namespace,
) -> tuple[DeploymentProblem, PlanResult, Trajectory | None]:
    """Plan with the options of :func:`add_planning_arguments`, then time the path.

    Returns:
        ``(problem, result, trajectory)``: the ``DeploymentProblem``, the
        ``PlanResult`` and the ``Trajectory`` (``None`` when unsolved).

    Raises:
        InvalidInputError: a bad option (before any planning).
        TrajectoryError: the path cannot be timed (see :func:`time_plan`); the
            message names the flags (:func:`untimed`).
    """
    problem, result = plan_path(args)
    try:
        return problem, result, time_plan(args, problem, result)
    except TrajectoryError as exc:
        raise TrajectoryError(untimed(args, exc), exc.min_T_plan) from exc


def run(args: argparse.Namespace) -> int:
    """Plan, time, write, print a summary; returns the exit code.

    Every option and path is checked before planning. The exit code is 0 for
    a timed path, 1 for none, or for a path that cannot be timed within
    ``--T-plan`` (it is still reported and written, with the shortest
    ``--T-plan`` that would do).
    """
    from detumbler.checks import positive
    from detumbler.cli._plan_output import check_paths, write_all

    # Fail before planning, so nothing is written half-way.
    check_planning_arguments(args)
    positive("--html-speed", args.html_speed)
    out, page_in_out = check_paths(args.out, args.html)
    from detumbler.cli._robot import refuse_robot_options, wants_robot

    refuse_robot_options(args)
    if wants_robot(args) and args.out is not None:
        raise InvalidInputError(
            "--out writes the paper's arm's loads and plots; with --urdf/--robot use "
            "--json and --html"
        )
    problem, result = plan_path(args)
    traj, not_timed = None, None
    try:
        traj = time_plan(args, problem, result)
    except TrajectoryError as exc:
        not_timed = exc
    # the platform's motion is our arm's (the paper's platform); other robots have none here
    loads, attitude = (
        (None, None) if wants_robot(args) else _platform(problem, traj, robot_parameters(args))
    )
    report = _report(args, result, traj, not_timed)
    if traj is not None and wants_robot(args):
        from detumbler.dynamics.loads import joint_torques

        check = joint_torques(traj, problem)
        report["effort"] = {
            "joints": list(check.joints),
            "peak": check.peak.tolist(),
            "limit": check.effort_limits.tolist(),
            "within": check.within,
        }
    if attitude is not None:
        report.update(attitude.report())
    if wants_robot(args):
        if args.html is not None:
            from detumbler.viewer.robot_page import write_robot_page

            write_robot_page(args.html, problem, traj, speed=args.html_speed)
    else:
        write_all(
            out,
            args.html,
            page_in_out,
            problem,
            result,
            traj,
            report,
            args.html_speed,
            loads,
            attitude,
            floating=args.html_floating,
            params=robot_parameters(args),
        )
    if args.json:
        print(json.dumps(report))
    else:
        _print_summary(report)
    if not_timed is not None:
        print(f"detumbler plan: {report['timing_error']}", file=sys.stderr)
    return 0 if traj is not None else 1


def _platform(
    problem: DeploymentProblem, traj: Trajectory | None, params: RobotParameters | None = None
) -> tuple[Any, Any]:
    """Loads and the free-floating platform's attitude along ``traj`` (``None``s without one).

    ``params``: the robot's (``--panel-offset``, ``--platform-inertia-scale``);
    ``None``: the paper's.
    """
    if traj is None:
        return None, None
    from detumbler.dynamics.attitude import platform_attitude
    from detumbler.dynamics.loads import trajectory_loads

    floating = None
    if params is not None:
        from detumbler.model.robot import load_robot

        floating = load_robot("floating", params=params)
    loads = trajectory_loads(traj, lift=problem.to_full, floating_robot=floating)
    return loads, platform_attitude(traj, lift=problem.to_full, loads=loads, params=params)


def _report(
    args: argparse.Namespace,
    result: PlanResult,
    traj: Trajectory | None,
    not_timed: TrajectoryError | None,
) -> dict[str, Any]:
    native = args.planner in NATIVE
    trees = result.trees
    report: dict[str, Any] = {
        "planner": args.planner,
        "variant": getattr(args, "variant", "default") if native else None,
        "objective": _objective_of(args),
        "status": result.status.value,
        "cost": result.cost if result.solved else None,
        "planning_time": result.stats.seconds,
        "samples": result.stats.samples,
        "path": result.path.tolist(),
        "timed": traj is not None,
        "T_plan": args.T_plan,
        # eq. (23) with the paper's N, its sampling number (table 3, steps 1-2)
        "dt_paper_N": args.T_plan / (args.samples + 1),
    }
    if native and trees is not None:
        report.update(
            settings=core_settings(args),
            neighbours=trees.neighbours,
            radius=trees.radius,
            free_volume=trees.free_volume,
            free_volume_source=trees.free_volume_source,
            expansions=result.stats.iterations,
        )
    if traj is not None:
        report.update(
            waypoints=len(traj.t) - 2,
            points=traj.points,
            interpolation=traj.interpolation,
            dt=traj.dt,
            duration=traj.duration,
            max_velocity=traj.max_velocity,
            max_acceleration=traj.max_acceleration,
            trajectory=_dense(traj),
        )
    if not_timed is not None:
        report.update(min_T_plan=not_timed.min_T_plan, timing_error=untimed(args, not_timed))
    return report


def untimed(args: argparse.Namespace, exc: TrajectoryError) -> str:
    """Say why a planned path was not timed, naming the flags to change.

    Returns:
        One line; when the path needs a longer ``--T-plan`` it gives the
        shortest one (``exc.min_T_plan``).
    """
    need = exc.min_T_plan
    if need is None:
        return f"path found but not timed: {exc}"
    omega = "the problem's" if args.omega_max is None else f"{args.omega_max:g} deg/s"
    domega = "the problem's" if args.domega_max is None else f"{args.domega_max:g} deg/s^2"
    return (
        f"path found but not timed: with --omega-max {omega} and "
        f"--domega-max {domega} it needs --T-plan >= {need:.6g} s, "
        f"got --T-plan {args.T_plan:g}; rerun with --T-plan {math.ceil(need)} or more"
    )


def _dense(traj: Trajectory, per_step: int = 20) -> dict[str, list[Any]]:
    t = traj.grid(per_step)
    q, v, a = traj.sample(t)
    return {"t": t.tolist(), "q": q.tolist(), "v": v.tolist(), "a": a.tolist()}


def _objective_of(args: argparse.Namespace) -> str:
    """The objective's name the run optimises."""
    given = getattr(args, "objective", None)
    if given is not None:
        return str(given)
    if args.planner in NATIVE and getattr(args, "variant", "default") == "paper":
        from detumbler.planning.options import VARIANTS

        return str(VARIANTS["paper"]["objective"])
    return "length"


#: How the summary names each objective's cost, with its unit.
_COST_LABELS = {
    "length": "path length [rad]",
    "jacobian-trace": "J = integral of tr(J J^T) ds",
    "jacobian-trace-eq10": "J = integral of tr(J J^T) ds, eq. (10)'s nine columns",
}


def _print_summary(r: dict[str, Any]) -> None:
    planner = r["planner"] + (f" (variant {r['variant']})" if r.get("variant") else "")
    print(f"planner        {planner}")
    if r.get("settings") is not None and r.get("free_volume") is None:
        print(f"graph          not built: stopped after {r['samples']} samples")
    elif r.get("settings") is not None:
        graph = (
            f"k = {r['neighbours']} nearest"
            if r["neighbours"] is not None
            else f"ball r = {r['radius']:.4g} rad"
        )
        print(
            f"graph          N = {r['samples']} samples, {graph}, mu(X_free) = "
            f"{r['free_volume']:.4g} rad^3 ({r['free_volume_source']}), "
            f"{r['expansions']} expansions"
        )
    print(
        f"status         {r['status']}" + ("" if r["timed"] or r["cost"] is None else ", not timed")
    )
    print(f"planning time  {r['planning_time'] * 1e3:.2f} ms")
    if r["cost"] is None:
        return
    label = _COST_LABELS.get(r["objective"], r["objective"])
    print(f"cost           {r['cost']:.4f}, {label} (path of {len(r['path'])} points)")
    print("path [deg]     " + "; ".join(_degrees(q) for q in r["path"]))
    if not r["timed"]:
        return
    print(f"T_plan         {r['T_plan']:g} s")
    print(
        f"dt, eq. (23)   {r['dt']:.4g} s with N = {r['waypoints']} waypoints "
        f"(the paper's N = {r['samples']} samples would give {r['dt_paper_N']:.4g} s)"
    )
    knots = "resampled at equal arc length" if r["points"] == "resample" else "path vertices"
    print(f"interpolation  {r['interpolation']} through {r['waypoints'] + 2} knots, {knots}")
    print(f"duration       {r['duration']:.1f} s")
    print(f"peak speed     {math.degrees(r['max_velocity']):.4f} deg/s")
    print(f"peak accel.    {math.degrees(r['max_acceleration']):.4f} deg/s^2")
    effort = r.get("effort")
    if effort is not None:
        pairs = zip(effort["peak"], effort["limit"], strict=True)
        worst = max(p / lim if lim > 0 else float("inf") for p, lim in pairs)
        verdict = "within" if effort["within"] else "EXCEEDS"
        print(f"torques        {verdict} the URDF effort limits (peak {100 * worst:.1f} % of one)")

    if "platform_attitude_change" in r:
        turn = r["platform_attitude_change"]
        axis = ", ".join(f"{x:.3f}" for x in turn["axis"])
        print(
            f"platform turns {turn['angle_deg']:.4f} deg about ({axis}) (floating, zero momentum)"
        )
        print(f"platform rate  {r['platform_peak_rate']:.3g} deg/s peak")
        print(f"platform load  {r['platform_peak_torque']:.3g} N m peak (torque to hold it)")


def _degrees(q: list[float]) -> str:
    return "(" + ", ".join(f"{math.degrees(x):.1f}" for x in q) + ")"
