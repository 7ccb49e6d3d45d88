"""The paper query timed under the paper's choices and ours: knots x interpolation (issue 28).

Usage::

    python benchmarks/paper_choices_timing.py [--samples 1000] [--seed 0]
        [--T-plan 600] [--waypoints 10]

Plans the paper's query (``DeploymentProblem.paper()``, analytic validity,
eqs. 27-29) with our BiFMTStar under ``--variant paper`` (table 3 as written:
eq. (20) ball with the exact free volume, cost order, first-meeting stop,
J = tr(J J^T)) and under the default settings (k nearest, cost-to-go order,
optimal stop, path length), N samples, one seed. Each path is then timed by
:func:`~detumbler.planning.trajectory.time_path` with the paper's timing
(T = T_plan, eq. 23; omega_max = 0.5 deg/s, domega_max = 5 deg/s^2, eq. 25)
under the four combinations of

* ``points``: ``resample`` (ours: N = --waypoints points at equal arc length)
  or ``path`` (section 4.2: a small sample of the path's own vertices);
* ``interpolation``: ``spline`` (ours, eq. (24)'s global C2 clamped spline) or
  ``local-cubic`` (table 3 step 12: local cubic polynomials, C1).

For each it prints: the knots and dt; the peak joint speed and acceleration at
T = T_plan (the exact piecewise maxima, timed without bounds so that a choice
that breaks them shows by how much); whether ``time_path`` accepts T_plan
under the bounds (else it refuses with ``TrajectoryError.min_T_plan``); the
shortest duration within the bounds (``timing="min-time"``); the largest
joint-space distance of the timed curve from the planned polyline; and the
platform's final attitude change along the timed trajectory
(:func:`~detumbler.dynamics.attitude.platform_attitude`, zero momentum,
quaternion RK4). Deviation and attitude depend on the curve's shape only, not
on T (uniform time scaling keeps the shape). The planning itself is the same
for the four.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler.dynamics.attitude import platform_attitude
from detumbler.errors import TrajectoryError
from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import (
    INTERPOLATIONS,
    MAX_T_PLAN,
    POINTS,
    Trajectory,
    time_path,
)

VARIANTS = ("paper", "default")


def polyline_distance(Q: NDArray[np.float64], path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance of each row of ``Q`` ``(m, d)`` from the polyline ``path`` ``(k, d)``: ``(m,)``."""
    A, B = path[:-1], path[1:]
    D = B - A
    L2 = np.maximum(np.einsum("sd,sd->s", D, D), 1e-300)
    s = np.clip(np.einsum("msd,sd->ms", Q[:, None, :] - A[None], D) / L2, 0.0, 1.0)
    nearest = A[None] + s[..., None] * D[None]
    dist: NDArray[np.float64] = np.linalg.norm(Q[:, None, :] - nearest, axis=2).min(axis=1)
    return dist


def measure(
    path: NDArray[np.float64],
    problem: DeploymentProblem,
    points: str,
    interpolation: str,
    args: argparse.Namespace,
) -> dict[str, Any]:
    """One timing choice on one path: the row of the table."""
    common: dict[str, Any] = {
        "waypoints": args.waypoints,
        "problem": problem,
        "points": points,
        "interpolation": interpolation,
    }
    # peaks at T_plan with no bounds: what the choice asks of the joints at T_plan
    traj: Trajectory = time_path(path, args.T_plan, math.inf, math.inf, **common)
    fast = time_path(path, MAX_T_PLAN, timing="min-time", **common)
    try:
        time_path(path, args.T_plan, **common)
        within = "yes"
    except TrajectoryError as exc:
        if exc.min_T_plan is None:
            raise
        within = f"no, >= {exc.min_T_plan:.1f} s"
    q = traj.sample(traj.grid(200))[0]
    turn = platform_attitude(traj, lift=problem.to_full)
    return {
        "knots": len(traj.t),
        "within": within,
        "dt": traj.dt,
        "v_deg": math.degrees(traj.max_velocity),
        "a_deg": math.degrees(traj.max_acceleration),
        "min_T": fast.duration,
        "dev_deg": math.degrees(float(polyline_distance(q, path).max())),
        "turn_deg": math.degrees(turn.angle),
        "axis": np.asarray(turn.axis),
    }


def main() -> None:
    """Plan both variants, time each path four ways, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--samples", type=int, default=1000, help="N (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    parser.add_argument("--T-plan", dest="T_plan", type=float, default=600.0, help="[s]")
    parser.add_argument("--waypoints", type=int, default=10, help="N of eq. (23) (default 10)")
    args = parser.parse_args()
    problem = DeploymentProblem.paper(validity="analytic")
    print(
        f"paper query, analytic validity; BiFMTStar N = {args.samples}, seed {args.seed}; "
        f"timing 'paper': T_plan = {args.T_plan:g} s, omega_max = 0.5 deg/s, domega_max = "
        f"5 deg/s^2, --waypoints {args.waypoints}"
    )
    header = (
        f"{'variant':8} {'points':9} {'interpolation':13} {'knots':>5} {'dt [s]':>7} "
        f"{'peak v [deg/s]':>14} {'peak a [deg/s^2]':>16} {'T_plan within bounds':>20} "
        f"{'min-time T [s]':>14} "
        f"{'max dev [deg]':>13} {'platform turn [deg]':>19}  axis"
    )
    for variant in VARIANTS:
        result = BiFMTStar(samples=args.samples, seed=args.seed, variant=variant).plan(problem)
        path = np.asarray(result.path)
        cost = "J" if variant == "paper" else "length [rad]"
        print(
            f"\n--variant {variant}: cost {cost} = {result.cost:.6g}, path of {len(path)} vertices"
        )
        print("path [deg]: " + "; ".join(str(np.round(np.degrees(q), 2).tolist()) for q in path))
        print(header)
        for points in POINTS:
            for interpolation in INTERPOLATIONS:
                r = measure(path, problem, points, interpolation, args)
                axis = ", ".join(f"{x:+.3f}" for x in r["axis"])
                print(
                    f"{variant:8} {points:9} {interpolation:13} {r['knots']:5d} {r['dt']:7.2f} "
                    f"{r['v_deg']:14.4f} {r['a_deg']:16.5f} {r['within']:>20} {r['min_T']:14.1f} "
                    f"{r['dev_deg']:13.3f} {r['turn_deg']:19.4f}  ({axis})"
                )


if __name__ == "__main__":
    main()
