"""The paper query under both readings of three model choices the paper leaves loose.

Usage::

    python benchmarks/paper_choices_model.py [--samples 1000] [--seed 0] [--repeats 5]

Plans the paper query (section 4.2, analytic validity eqs. 27-29) with
:class:`~detumbler.planning.bifmt.BiFMTStar`, times each path with
:func:`~detumbler.planning.trajectory.time_path` (T_plan = 600 s, the
default timing), integrates the free-floating platform's attitude along it
(:func:`~detumbler.dynamics.attitude.platform_attitude`) and prints one
Markdown table per choice (README "Where the paper is loose"):

1. J's columns: the paper variant's settings with ``jacobian-trace`` (the six
   revolute columns) and ``jacobian-trace-eq10`` (all nine columns of
   eq. (10), the paper variant's); ``cost`` is each run's own objective.
2. The platform's inertia and panel placement: the paper variant's path, its
   attitude on the paper's robot (panels at +-1.8 m), with the platform body's
   inertia x0.8 and x1.2, and with the panels at +-2.2 m and +-2.6 m.
3. eta: the paper variant (eq. (20)'s ball) and the default variant (k
   nearest) at eta = 0.2 (ours), 0.1 and 1.0.

Planning time is the median of ``--repeats`` runs after one untimed warm-up
(``stats.seconds``); every other number is deterministic for a seed.
"""

from __future__ import annotations

import argparse
import math
import statistics
from typing import Any

from detumbler.dynamics.attitude import platform_attitude
from detumbler.dynamics.lagrangian_floating import platform_inertia
from detumbler.params import PAPER, RobotParameters
from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.objectives import PathLength
from detumbler.planning.options import VARIANTS, BiFMTOptions
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import time_path

HEADER = (
    "| choice | cost | length [rad] | waypoints | peak speed [deg/s] | peak accel. [deg/s^2] "
    "| final attitude [deg] | peak platform rate [deg/s] | planning [ms] |"
)


def plan(problem: DeploymentProblem, options: BiFMTOptions, repeats: int) -> tuple[Any, float]:
    """The result of one run and the median planning time [s] of ``repeats`` more."""
    planner = BiFMTStar(options=options)
    result = planner.plan(problem)  # warm-up (kernels, caches)
    times = [planner.plan(problem).stats.seconds for _ in range(repeats)]
    return result, statistics.median(times)


def row(
    label: str,
    problem: DeploymentProblem,
    result: Any,
    seconds: float,
    params: RobotParameters = PAPER,
) -> str:
    """One table row: the path's numbers, its timed trajectory's and its attitude's."""
    traj = time_path(result.path, T_plan=600.0, problem=problem)
    att = platform_attitude(traj, lift=problem.to_full, params=params)
    return (
        f"| {label} | {result.cost:.4f} | {PathLength().path_cost(result.path):.4f} "
        f"| {result.path.shape[0]} | {math.degrees(traj.max_velocity):.4f} "
        f"| {math.degrees(traj.max_acceleration):.5f} | {math.degrees(att.angle):.4f} "
        f"| {math.degrees(att.peak_rate):.5f} "
        f"| {'-' if math.isnan(seconds) else f'{1e3 * seconds:.1f}'} |"
    )


def main() -> None:
    """Print the three tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    problem = DeploymentProblem.paper()
    common = {"samples": args.samples, "seed": args.seed}
    print(
        f"paper query, N = {args.samples}, seed {args.seed}, T_plan = 600 s, "
        f"median planning time of {args.repeats} runs\n"
    )

    print("## 1. J's columns (paper variant's ingredients)\n")
    print(HEADER)
    print("|---|---|---|---|---|---|---|---|---|")
    paths = {}
    for objective, label in (
        ("jacobian-trace", "six revolute columns (jacobian-trace)"),
        ("jacobian-trace-eq10", "nine columns of eq. (10) (--variant paper)"),
    ):
        ingredients = {**VARIANTS["paper"], "objective": objective}
        result, seconds = plan(problem, BiFMTOptions(**common, **ingredients), args.repeats)
        paths[objective] = result
        print(row(label, problem, result, seconds))
    same = (paths["jacobian-trace"].path == paths["jacobian-trace-eq10"].path).all()
    print(f"\nsame path under both: {bool(same)}\n")

    print("## 2. Platform inertia and panel placement (the paper variant's path)\n")
    print(HEADER.replace("| choice |", "| robot | I_xx, I_yy, I_zz [kg m^2] |"))
    print("|---|---|---|---|---|---|---|---|---|---|")
    result, seconds = paths["jacobian-trace-eq10"], math.nan
    for label, params in (
        ("paper: panels +-1.8 m (ours)", PAPER),
        ("platform inertia x0.8", PAPER.with_platform(inertia_scale=0.8)),
        ("platform inertia x1.2", PAPER.with_platform(inertia_scale=1.2)),
        ("panels +-2.2 m", PAPER.with_platform(panel_offset=2.2)),
        ("panels +-2.6 m", PAPER.with_platform(panel_offset=2.6)),
    ):
        moments = ", ".join(f"{x:.1f}" for x in platform_inertia(params)[1].diagonal())
        print(row(f"{label} | {moments}", problem, result, seconds, params))

    print("\n## 3. eta\n")
    print(HEADER)
    print("|---|---|---|---|---|---|---|---|---|")
    for variant in ("paper", "default"):
        for eta in (0.2, 0.1, 1.0):
            options = BiFMTOptions.variant_options(variant, eta=eta, **common)
            result, seconds = plan(problem, options, args.repeats)
            label = f"--variant {variant}, eta = {eta:g}" + (" (ours)" if eta == 0.2 else "")
            print(row(label, problem, result, seconds))


if __name__ == "__main__":
    main()
