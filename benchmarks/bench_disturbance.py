"""Platform disturbance of planned deployments: length vs tr(J J^T) vs disturbance objectives.

Usage::

    python benchmarks/bench_disturbance.py [--out benchmarks/results/disturbance]
        [--sizes 1000 4000] [--queries 20] [--weights 0 10 30 100 300 1000 inf]

Queries: the paper's query and ``--queries`` seeded random valid queries
(``detumbler_bench.experiments.random_queries``, seed 1, as the
``paper-random`` experiment), analytic validity (eqs. 27-29). For every query
and N, our BiFMTStar (k-nearest graph, heuristic on, seed 0; the same samples
for every objective) plans with each objective, interleaved per query:

* ``length``: joint-space path length;
* ``jacobian-trace``: the paper's integral of tr(J J^T);
* ``disturbance-wW``: length + W * platform rotation travelled (default weight);
* ``disturbance-inf``: the platform rotation travelled alone.

Each path is timed with the paper's timing (T_plan = 600 s, omega_max =
0.5 deg/s, domega_max = 5 deg/s^2, 10 waypoints); a path that needs longer is
timed with the shortest T_plan that does (reported). The platform's final
attitude change is integrated along that timed trajectory (quaternion RK4,
zero momentum; it does not depend on the timing, only on the splined path).
A weight sweep on the paper query at N = 1000 picks the default weight.
``--arm6 N ...`` adds the paper query with the wrist free (6-D, coal collision
validity): the extra joints give a reaction null space. Writes ``results.md``
and ``results.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from detumbler.dynamics.attitude import platform_attitude
from detumbler.errors import TrajectoryError
from detumbler.planning.bifmt import BiFMTStar, warm_up
from detumbler.planning.objective_names import DEFAULT_DISTURBANCE_WEIGHT
from detumbler.planning.objectives import JacobianTrace, PathLength, PlatformDisturbance
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.trajectory import time_path


class _Query:
    """The paper problem with another start and goal (what the planner and timing need)."""

    def __init__(self, base: DeploymentProblem, start: np.ndarray, goal: np.ndarray) -> None:
        self.base = base
        self.start, self.goal = np.asarray(start, float), np.asarray(goal, float)
        self.lower, self.upper = base.lower, base.upper
        self.resolution = base.resolution
        self.states_free, self.segments_free = base.states_free, base.segments_free
        self.to_full = base.to_full


def arm6_query() -> _Query:
    """The paper's start and goal with the wrist free: 6-D, coal collision validity."""
    base = DeploymentProblem.paper(validity="collision", wrist="free")
    return _Query(base, base.start, base.goal)


def queries(count: int) -> list[_Query]:
    """The paper query, then ``count`` random valid ones (seed 1)."""
    from detumbler_bench.experiments import random_queries

    base = DeploymentProblem.paper(validity="analytic")
    out = [_Query(base, base.start, base.goal)]
    if count > 0:
        out += [_Query(base, q.start, q.goal) for q in random_queries(base, count, 1)]
    return out


def objectives(weight: float) -> dict[str, Any]:
    """Objective label -> factory(problem)."""
    return {
        "length": lambda p: PathLength(),
        "jacobian-trace": lambda p: JacobianTrace.for_problem(p),
        f"disturbance-w{weight:g}": lambda p: PlatformDisturbance.for_problem(p, weight=weight),
        "disturbance-inf": lambda p: PlatformDisturbance.for_problem(p),
    }


def measure(query: _Query, objective: Any, samples: int) -> dict[str, Any]:
    """Plan, time, integrate the attitude; the numbers of one run."""
    planner = BiFMTStar(samples=samples, seed=0, objective=objective)
    result = planner.plan(query)  # type: ignore[arg-type]
    row: dict[str, Any] = {"solved": result.solved, "seconds": result.stats.seconds}
    if not result.solved:
        return row
    path = result.path
    disturbance = PlatformDisturbance.for_problem(query)
    row["length"] = PathLength().path_cost(path)
    row["jacobian_cost"] = JacobianTrace.for_problem(query).path_cost(path)
    row["rotation_travelled_deg"] = math.degrees(disturbance.path_cost(path))
    T_plan = 600.0
    try:
        traj = time_path(path, T_plan=T_plan, problem=query)  # type: ignore[arg-type]
    except TrajectoryError as exc:
        if exc.min_T_plan is None:
            row["timing_error"] = str(exc)
            return row
        T_plan = float(math.ceil(exc.min_T_plan))
        try:
            traj = time_path(path, T_plan=T_plan, problem=query)  # type: ignore[arg-type]
        except TrajectoryError as exc2:
            row["timing_error"] = str(exc2)
            return row
    row["T_plan"] = T_plan
    att = platform_attitude(traj, lift=query.to_full)
    row["attitude_deg"] = math.degrees(att.angle)
    row["peak_rate_deg_s"] = math.degrees(att.peak_rate)
    return row


def run(
    sizes: list[int], count: int, weight: float, only: list[str] | None = None
) -> dict[str, Any]:
    """Every query, N and objective, objectives interleaved within each query.

    ``only``: objective labels to run (``length`` is always run, as the reference).
    """
    warm_up()
    qs = queries(count)
    out: dict[str, Any] = {"weight": weight, "sizes": sizes, "queries": len(qs), "runs": {}}
    chosen = {
        name: make
        for name, make in objectives(weight).items()
        if not only or name == "length" or name in only
    }
    for n in sizes:
        rows: dict[str, list[dict[str, Any]]] = {name: [] for name in chosen}
        t0 = time.perf_counter()
        for i, q in enumerate(qs):
            for name, make in chosen.items():
                rows[name].append(measure(q, make(q), n))
            print(f"N={n} query {i + 1}/{len(qs)} done ({time.perf_counter() - t0:.0f} s)")
        out["runs"][str(n)] = rows
    return out


def arm6(sizes: list[int], weight: float) -> dict[str, Any]:
    """The 6-D wrist-free paper query under length and the two disturbance objectives."""
    q = arm6_query()
    out: dict[str, Any] = {}
    for n in sizes:
        rows = {}
        for name, make in objectives(weight).items():
            if name == "jacobian-trace":
                continue
            rows[name] = measure(q, make(q), n)
            print(f"arm6 N={n} {name}: {rows[name]}")
        out[str(n)] = rows
    return out


def sweep(weights: list[float], samples: int = 1000) -> list[dict[str, Any]]:
    """The paper query under length + w * disturbance for each weight."""
    q = queries(0)[0]
    rows = []
    for w in weights:
        row = measure(q, PlatformDisturbance.for_problem(q, weight=w), samples)
        rows.append({"weight": w, **row})
        print(f"weight {w:g}: {row}")
    return rows


def _stats(values: list[float]) -> str:
    if not values:
        return "-"
    return f"{statistics.median(values):.3f} / {max(values):.3f}"


def report(
    data: dict[str, Any], swept: list[dict[str, Any]], six: dict[str, Any] | None = None
) -> str:
    """Markdown tables of :func:`run` and :func:`sweep`."""
    lines = [
        "# Platform disturbance of planned deployments",
        "",
        "Written by `benchmarks/bench_disturbance.py` (see its docstring for the settings).",
        "BiFMTStar, k-nearest, heuristic on, seed 0, the same samples for every objective;",
        f"{data['queries']} queries (paper query + {data['queries'] - 1} random valid ones);",
        "free-floating platform at zero momentum; attitude integrated along the timed path.",
        "",
    ]
    for n, rows in data["runs"].items():
        names = list(rows)
        lines += [
            f"## N = {n}",
            "",
            "median / worst over queries; paper query in the last columns",
            "",
            "| objective | final attitude [deg] | rotation travelled [deg] | path length [rad] "
            "| tr(JJ^T) cost | T_plan needed [s] | planning time [s] | paper: attitude [deg] "
            "| paper: length [rad] |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for name in names:
            ok = [r for r in rows[name] if "attitude_deg" in r]

            def col(key: str, rs: list[dict[str, Any]] = ok) -> list[float]:
                return [float(r[key]) for r in rs]

            paper = rows[name][0]
            lines.append(
                f"| {name} | {_stats(col('attitude_deg'))}"
                f" | {_stats(col('rotation_travelled_deg'))}"
                f" | {_stats(col('length'))} | {_stats(col('jacobian_cost'))}"
                f" | {_stats(col('T_plan'))} | {_stats(col('seconds', rows[name]))}"
                f" | {paper.get('attitude_deg', float('nan')):.3f}"
                f" | {paper.get('length', float('nan')):.3f} |"
            )
        base = [r["seconds"] for r in rows["length"]]
        lines.append("")
        for name in names[1:]:
            other = [r["seconds"] for r in rows[name]]
            ratio = statistics.median(other) / statistics.median(base)
            lines.append(
                f"- planning time {name} / length: ratio of medians {ratio:.0f}x "
                f"({len(other)} runs each)"
            )
        for name in names[1:]:
            ratios = [
                a["attitude_deg"] / b["attitude_deg"]
                for a, b in zip(rows[name], rows["length"], strict=True)
                if "attitude_deg" in a and "attitude_deg" in b and b["attitude_deg"] > 0
            ]
            if ratios:
                lines.append(
                    f"- final attitude {name} / length, per query: median "
                    f"{statistics.median(ratios):.2f}, worst {max(ratios):.2f}, best "
                    f"{min(ratios):.2f}"
                )
        lines.append("")
    if swept:
        lines += [
            "## Weight sweep, paper query, N = 1000",
            "",
            "| weight | final attitude [deg] | rotation travelled [deg] | length [rad] "
            "| T_plan needed [s] |",
            "|---|---|---|---|---|",
        ]
        for r in swept:
            lines.append(
                f"| {r['weight']:g} | {r.get('attitude_deg', float('nan')):.3f} "
                f"| {r.get('rotation_travelled_deg', float('nan')):.3f} "
                f"| {r.get('length', float('nan')):.3f} | {r.get('T_plan', float('nan')):g} |"
            )
    if six:
        lines += [
            "",
            "## Paper query, wrist free (6-D, coal collision validity)",
            "",
            "| N | objective | final attitude [deg] | rotation travelled [deg] | length [rad] "
            "| T_plan needed [s] | planning time [s] |",
            "|---|---|---|---|---|---|---|",
        ]
        for n, rows in six.items():
            for name, r in rows.items():
                lines.append(
                    f"| {n} | {name} | {r.get('attitude_deg', float('nan')):.3f} "
                    f"| {r.get('rotation_travelled_deg', float('nan')):.3f} "
                    f"| {r.get('length', float('nan')):.3f} | {r.get('T_plan', float('nan')):g} "
                    f"| {r['seconds']:.2f} |"
                )
    return "\n".join(lines) + "\n"


def main() -> None:
    """Run, then write the results."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/disturbance")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--weight", type=float, default=DEFAULT_DISTURBANCE_WEIGHT)
    ap.add_argument("--weights", type=float, nargs="*", default=[0, 10, 30, 100, 300, 1000, 3000])
    ap.add_argument("--arm6", type=int, nargs="*", default=[], help="N for the 6-D query")
    ap.add_argument("--only", nargs="*", default=None, help="objective labels to run")
    args = ap.parse_args()
    swept = sweep(args.weights) if args.weights else []
    data = run(args.sizes, args.queries, args.weight, args.only)
    six = arm6(args.arm6, args.weight) if args.arm6 else {}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps({"sweep": swept, "arm6": six, **data}, indent=1))
    (out / "results.md").write_text(report(data, swept, six))
    print((out / "results.md").read_text())


if __name__ == "__main__":
    main()
