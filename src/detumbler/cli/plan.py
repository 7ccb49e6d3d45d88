"""``detumbler plan``: plan and time the paper's arm deployment (section 4.2).

Degrees exist only here, at the user boundary: ``--omega-max`` [deg/s] and
``--domega-max`` [deg/s^2] in, peak speed and acceleration in deg/s and
deg/s^2 out; ``--json`` and the files under ``--out`` use radians and seconds.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from detumbler.errors import InvalidInputError, PlanningError

if TYPE_CHECKING:
    # Annotations only: the planning modules load numba and scipy, which the
    # CLI imports when a command runs, not when it builds its parser.
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import Trajectory
    from detumbler.protocol import PlanResult

#: Planners run by detumbler's own core (the names of their OMPL adapters); every
#: other name of :func:`planner_names` is planned through OMPL (``detumbler_ompl.solver``).
NATIVE = ("BiFMTstar", "FMTstar")


def planner_names() -> tuple[str, ...]:
    """Every name ``--planner`` accepts, from the plugin registry.

    Returns:
        OMPL's planners, then the ``detumbler.planners`` entry points (ours and
        any installed package's).
    """
    from detumbler_ompl.registry import available_planners

    return available_planners()


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``plan`` on the top-level parser's subparsers."""
    p = subparsers.add_parser(
        "plan",
        help="plan and time the arm deployment (paper section 4.2)",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    add_planning_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="write CSV, JSON and PNG files here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--html",
        type=Path,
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
    p.set_defaults(run=run)


def add_planning_arguments(p: argparse._ActionsContainer) -> None:
    """Add the options that set up, run and time the planner (``plan`` and ``view``).

    Args:
        p: a parser, or an argument group of one (``view`` groups them).
    """
    p.add_argument("--samples", type=int, default=1000, help="valid samples N (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    p.add_argument("--eta", type=float, default=None, help="radius coefficient of eq. (20)")
    p.add_argument(
        "--planner",
        default="BiFMTstar",
        help=f"one of {', '.join(planner_names())} (default BiFMTstar)",
    )
    p.add_argument("--validity", choices=("analytic", "collision"), default="analytic")
    p.add_argument("--time-limit", type=float, default=10.0, help="planning time limit [s]")
    p.add_argument("--timing", choices=("paper", "min-time"), default="paper")
    p.add_argument("--T-plan", dest="T_plan", type=float, default=600.0, help="[s]")
    p.add_argument("--omega-max", type=float, default=0.5, help="joint speed bound [deg/s]")
    p.add_argument("--domega-max", type=float, default=5.0, help="acceleration bound [deg/s^2]")
    p.add_argument("--waypoints", type=int, default=10, help="intermediate waypoints N, eq. (23)")


def solve(args: argparse.Namespace, problem: DeploymentProblem) -> PlanResult:
    """Run the planner named by ``args.planner``; returns a ``PlanResult``."""
    import time

    if args.planner in NATIVE:
        from detumbler.planning.bifmt import BiFMTStar, FMTStar, warm_up

        warm_up()  # so that the planning time excludes loading compiled code
        cls = {c.name: c for c in (BiFMTStar, FMTStar)}[args.planner]
        kwargs: dict[str, Any] = {"samples": args.samples, "seed": args.seed}
        if args.eta is not None:
            kwargs["eta"] = args.eta
        deadline = time.perf_counter() + args.time_limit
        return cls(**kwargs).plan(problem, lambda: time.perf_counter() > deadline)
    try:
        from detumbler_ompl.solver import solve as ompl_solve
    except ImportError as exc:
        raise PlanningError(
            f"planner {args.planner!r} runs through OMPL, but the OMPL plugin "
            f"(detumbler_ompl.solver) cannot be imported: {exc}"
        ) from exc
    return ompl_solve(
        problem,
        planner=args.planner,
        samples=args.samples,
        seed=args.seed,
        time_limit=args.time_limit,
    )


def plan_and_time(
    args: argparse.Namespace,
) -> tuple[DeploymentProblem, PlanResult, Trajectory | None]:
    """Plan with the options of :func:`add_planning_arguments`, then time the path.

    Returns:
        ``(problem, result, trajectory)``: the ``DeploymentProblem``, the
        ``PlanResult`` and the ``Trajectory`` (``None`` when unsolved).
    """
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import time_path

    if args.time_limit <= 0 or not math.isfinite(args.time_limit):
        raise InvalidInputError(f"--time-limit must be > 0, got {args.time_limit}")
    for flag, value in (
        ("--omega-max [deg/s]", args.omega_max),
        ("--domega-max [deg/s^2]", args.domega_max),
    ):
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{flag} must be a finite number > 0, got {value}")
    known = planner_names()
    if args.planner not in known:
        raise InvalidInputError(f"unknown planner {args.planner!r}; valid: {', '.join(known)}")
    problem = DeploymentProblem.paper(validity=args.validity)
    result = solve(args, problem)
    traj = None
    if result.solved:
        traj = time_path(
            result.path,
            T_plan=args.T_plan,
            omega_max=math.radians(args.omega_max),
            domega_max=math.radians(args.domega_max),
            waypoints=args.waypoints,
            timing=args.timing,
            problem=problem,
        )
    return problem, result, traj


def run(args: argparse.Namespace) -> int:
    """Plan, time, print a summary; returns the exit code (0 solved, 1 not)."""
    if args.html is not None:
        # Fail before planning, so nothing is written half-way.
        from detumbler._checks import positive
        from detumbler._output import check_writable

        positive("--html-speed", args.html_speed)
        # A page inside --out is checked once --out exists (it is made first).
        if args.out is None or args.html.resolve().parent != args.out.resolve():
            check_writable(args.html, "HTML page")
    problem, result, traj = plan_and_time(args)
    report: dict[str, Any] = {
        "planner": args.planner,
        "status": result.status.value,
        "cost": result.cost if result.solved else None,
        "planning_time": result.stats.seconds,
        "samples": result.stats.samples,
        "path": result.path.tolist(),
    }
    if traj is not None:
        report.update(
            waypoints=len(traj.t) - 2,
            duration=traj.duration,
            max_velocity=traj.max_velocity,
            max_acceleration=traj.max_acceleration,
            trajectory=_dense(traj),
        )
    if args.out is not None:
        from detumbler.cli._plan_output import write_outputs
        from detumbler.dynamics.loads import trajectory_loads

        loads = None if traj is None else trajectory_loads(traj, lift=problem.to_full)
        write_outputs(args.out, problem, result, traj, report, loads)
    if args.html is not None:
        from detumbler.viewer.plan_page import write_plan_page

        write_plan_page(args.html, problem, result, traj, speed=args.html_speed)
    if args.json:
        print(json.dumps(report))
    else:
        _print_summary(report)
    return 0 if result.solved else 1


def _dense(traj: Trajectory, per_step: int = 20) -> dict[str, list[Any]]:
    t = traj.grid(per_step)
    q, v, a = traj.sample(t)
    return {"t": t.tolist(), "q": q.tolist(), "v": v.tolist(), "a": a.tolist()}


def _print_summary(r: dict[str, Any]) -> None:
    print(f"planner        {r['planner']}")
    print(f"status         {r['status']}")
    print(f"planning time  {r['planning_time'] * 1e3:.2f} ms")
    if r["cost"] is None:
        return
    print(f"cost           {r['cost']:.4f} rad (path of {len(r['path'])} points)")
    print(f"waypoints      {r['waypoints']}")
    print(f"duration       {r['duration']:.1f} s")
    print(f"peak speed     {math.degrees(r['max_velocity']):.4f} deg/s")
    print(f"peak accel.    {math.degrees(r['max_acceleration']):.4f} deg/s^2")
