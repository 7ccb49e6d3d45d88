"""Single-tree vs bidirectional FMT* in d = 2..8: the paper's 2^(d-1) claim, tested fairly.

Usage::

    python benchmarks/study_bidirectional.py [--dims 2 3 4 5 6 7 8] [--seeds 3]
        [--budget 1e7] [--max-n 32000] [--ompl-max-n 4000] [--time-limit 30]
        [--out benchmarks/results/study_bidirectional]

The argument (Starek et al. 2015, the paper's section 3.3): with cost-ordered
fronts in free space, FMT* expands every node of cost below c* around the
start, a ball of radius c*, while Bi-FMT* expands two balls of radius c*/2, so
it does 2 (1/2)^d = 2^(1-d) of the work. The study puts that in the setting the
argument assumes:

* box ``[-1.5, 1.5] x [-1, 1]^(d-1)``, start ``-0.5 e1``, goal ``+0.5 e1``
  (c* = 1 in free space, and the single tree's ball of radius 1 lies inside the box);
* ``free`` and ``obstacle`` (a ball of radius 0.25 at the origin, blocking the
  straight segment; c* = 2 sqrt(0.1875) + 0.25 pi / 3 = 1.128);
* our FMTStar and BiFMTStar on identical samples (same seed: the same Halton
  set, the same k-nearest graph, k = ceil(e (2.2)^d / d ln n)), in cost order
  (Dijkstra, the argument's) and cost-to-go order (A*-like, our default), the
  optimal stop (our default; in cost order it expands up to c*/2 per tree);
* N doubling from 1000 while a run's neighbour work, N k, stays under
  ``--budget`` (the machine limit: 2 shared cores, about 10 minutes for all);
* counted per run: expansions (``stats.iterations``), edge evaluations
  (neighbour edges priced while choosing parents, ``stats.edge_evaluations``),
  collision checks (motion checks, ``stats.collision_checks``) and wall time;
* OMPL's FMT vs BFMT on the same problems (same validity set through a
  plain-Python per-state function, the same motion resolution 0.01, rm = 1.1
  so k equals ours, heuristics matching the ordering, OMPL's RNG seeded alike
  for both; BFMT's exploration stays OMPL's default, balanced, which its
  Python bindings cannot change), wall time only, up to ``--ompl-max-n``.

Runs are interleaved per seed (FMTStar, BiFMTStar, FMT, BFMT). Ratios are
single-tree / bidirectional of medians over the seeds. Writes ``runs.csv``
(one row per run), ``ratios.csv`` (one row per d, problem, ordering, N),
``results.md``, ``ratio.png`` (ratios at the largest N against 2^(d-1)) and
``convergence.png`` (the expansion ratio against N) under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from sweep import real_vector_si, solve_fmt

from detumbler.model.segments import segments_at_resolution
from detumbler.planning.bifmt import BiFMTStar, FMTStar, nearest_count, warm_up

RESOLUTION = 0.01
OBSTACLE_RADIUS = 0.25


class StudyProblem:
    """``[-1.5, 1.5] x [-1, 1]^(d-1)``, start ``-0.5 e1``, goal ``+0.5 e1`` (PlanningProblem).

    Args:
        d: dimension, >= 2.
        obstacle: a ball of radius :data:`OBSTACLE_RADIUS` at the origin.
    """

    def __init__(self, d: int, obstacle: bool) -> None:
        self.lower = np.array([-1.5] + [-1.0] * (d - 1))
        self.upper = -self.lower
        self.start = np.zeros(d)
        self.goal = np.zeros(d)
        self.start[0], self.goal[0] = -0.5, 0.5
        self.obstacle = obstacle
        self.resolution = RESOLUTION
        r, h = OBSTACLE_RADIUS, 0.5
        # around the ball: two tangent segments and the arc between them
        self.optimum = 2 * math.sqrt(h * h - r * r) + r * (math.pi - 2 * math.acos(r / h))
        if not obstacle:
            self.optimum = 1.0

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        """Inside the box and (with the obstacle) strictly outside the ball; ``(n,)`` bools."""
        Q = np.asarray(Q, dtype=float)
        ok = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        if self.obstacle:
            ok &= np.sum(Q * Q, axis=1) > OBSTACLE_RADIUS**2
        return ok

    def state_free(self, q: list[float]) -> bool:
        """The same set as :meth:`is_valid`, one state at a time, for OMPL."""
        if not -1.5 <= q[0] <= 1.5:
            return False
        r2 = q[0] * q[0]
        for x in q[1:]:
            if not -1.0 <= x <= 1.0:
                return False
            r2 += x * x
        return not self.obstacle or r2 > OBSTACLE_RADIUS**2

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Segments ``A[i] -> B[i]`` checked every :data:`RESOLUTION`; ``(m,)`` bools."""
        return segments_at_resolution(self.states_free, A, B, self.resolution)


def ours(cls: type[BiFMTStar], problem: StudyProblem, n: int, seed: int, ordering: str,
         limit: float) -> dict[str, Any]:  # fmt: skip
    """One run of FMTStar or BiFMTStar; the counters and wall time of :class:`PlanStats`."""
    deadline = time.perf_counter() + limit
    planner = cls(samples=n, seed=seed, ordering=ordering)
    r = planner.plan(problem, lambda: time.perf_counter() > deadline)
    return {
        "solved": r.solved,
        "seconds": r.stats.seconds,
        "cost": r.cost if r.solved else math.nan,
        "expansions": r.stats.iterations,
        "edge_evaluations": r.stats.edge_evaluations,
        "collision_checks": r.stats.collision_checks,
    }


def ompl_runner(problem: StudyProblem) -> Any:
    """A runner ``run(name, n, seed, ordering, limit) -> dict`` of OMPL's FMT or BFMT."""
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    si = real_vector_si(problem, RESOLUTION / float(np.linalg.norm(problem.upper - problem.lower)))

    def run(name: str, n: int, seed: int, ordering: str, limit: float) -> dict[str, Any]:
        heuristics = ordering == "cost-to-go"
        solved, seconds, cost = solve_fmt(si, problem, name, n, seed, limit, heuristics)
        return {"solved": solved, "seconds": seconds, "cost": cost}

    return run


def sizes_for(d: int, budget: float, max_n: int) -> list[int]:
    """N = 1000, 2000, ... while N k (the neighbour work of one full graph) <= ``budget``."""
    out = []
    n = 1000
    while n <= max_n and n * min(nearest_count(n + 2, d, 0.2), n + 1) <= budget:
        out.append(n)
        n *= 2
    return out or [1000]


def study(args: argparse.Namespace, log: Any) -> list[dict[str, Any]]:
    """Every run, as flat rows (``d, problem, ordering, N, seed, planner`` and its counters)."""
    rows: list[dict[str, Any]] = []
    for d in args.dims:
        for obstacle in (False, True):
            problem = StudyProblem(d, obstacle)
            run_ompl = ompl_runner(problem) if not args.no_ompl else None
            name = "obstacle" if obstacle else "free"
            for cls in (FMTStar, BiFMTStar):  # untimed: first use of this d's arrays
                ours(cls, problem, 1000, 0, "cost", args.time_limit)
            for n in sizes_for(d, args.budget, args.max_n):
                for ordering in ("cost", "cost-to-go"):
                    t0 = time.perf_counter()
                    for seed in range(args.seeds):
                        base = {"d": d, "problem": name, "ordering": ordering, "N": n,
                                "seed": seed, "optimum": problem.optimum}  # fmt: skip
                        for cls in (FMTStar, BiFMTStar):
                            r = ours(cls, problem, n, seed, ordering, args.time_limit)
                            rows.append({**base, "planner": cls.name, **r})
                        if run_ompl is not None and n <= args.ompl_max_n:
                            for planner in ("FMT", "BFMT"):
                                r = run_ompl(planner, n, seed, ordering, args.time_limit)
                                rows.append({**base, "planner": planner, **r})
                    log(f"d={d} {name} {ordering} N={n}: {time.perf_counter() - t0:.1f} s")
    return rows


COUNTERS = ("expansions", "edge_evaluations", "collision_checks", "seconds")


def ratios(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (d, problem, ordering, N): single / bidirectional ratios of medians over the seeds."""
    groups: dict[tuple[Any, ...], dict[str, list[dict[str, Any]]]] = {}
    for r in rows:
        key = (r["d"], r["problem"], r["ordering"], r["N"])
        groups.setdefault(key, {}).setdefault(r["planner"], []).append(r)
    out = []
    for (d, problem, ordering, n), by in groups.items():
        single, bi = by["FMTstar"], by["BiFMTstar"]
        row: dict[str, Any] = {"d": d, "problem": problem, "ordering": ordering, "N": n,
                               "runs": len(single), "claim": 2 ** (d - 1),
                               "solved": sum(r["solved"] for r in single + bi)
                               / (len(single) + len(bi))}  # fmt: skip
        for c in COUNTERS:
            row[f"{c}_ratio"] = _med(single, c) / _med(bi, c)
        row["FMTstar_ms"] = 1e3 * _med(single, "seconds")
        row["BiFMTstar_ms"] = 1e3 * _med(bi, "seconds")
        row["cost_ratio"] = _med(bi, "cost") / _med(single, "cost")
        if "FMT" in by and "BFMT" in by:
            row["ompl_seconds_ratio"] = _med(by["FMT"], "seconds") / _med(by["BFMT"], "seconds")
        else:
            row["ompl_seconds_ratio"] = math.nan
        out.append(row)
    return out


def _med(runs: list[dict[str, Any]], key: str) -> float:
    values = [float(r[key]) for r in runs if r["solved"]]
    return statistics.median(values) if values else math.nan


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Write ``rows`` (dicts with the same keys) as CSV."""
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def table(rat: list[dict[str, Any]]) -> str:
    """Markdown table of the ratios, one row per (d, problem, ordering, N)."""
    lines = [
        "| d | problem | ordering | N | runs | 2^(d-1) | expansions | edge evaluations |"
        " collision checks | wall time | ms FMTstar / BiFMTstar | cost Bi / single |"
        " OMPL FMT / BFMT time |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in rat:
        lines.append(
            f"| {r['d']} | {r['problem']} | {r['ordering']} | {r['N']} | {r['runs']} |"
            f" {r['claim']} | {r['expansions_ratio']:.2f} | {r['edge_evaluations_ratio']:.2f} |"
            f" {r['collision_checks_ratio']:.2f} | {r['seconds_ratio']:.2f} |"
            f" {r['FMTstar_ms']:.1f} / {r['BiFMTstar_ms']:.1f} | {r['cost_ratio']:.3f} |"
            f" {r['ompl_seconds_ratio']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def plot(rat: list[dict[str, Any]], out: Path) -> None:
    """``ratio.png``: at each d's largest N, measured ratios against 2^(d-1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dims = sorted({r["d"] for r in rat})
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), sharey=True)
    panels = (("expansions_ratio", "expansions"), ("edge_evaluations_ratio", "edge evaluations"),
              ("seconds_ratio", "wall time"))  # fmt: skip
    for ax, (key, title) in zip(axes, panels, strict=True):
        ax.plot(dims, [2 ** (d - 1) for d in dims], "k--", label="claim 2^(d-1)")
        for problem in ("free", "obstacle"):
            for ordering, marker in (("cost", "o"), ("cost-to-go", "s")):
                ys = []
                for d in dims:
                    sel = [r for r in rat if (r["d"], r["problem"], r["ordering"]) ==
                           (d, problem, ordering)]  # fmt: skip
                    ys.append(max(sel, key=lambda r: r["N"])[key] if sel else math.nan)
                ax.plot(dims, ys, marker=marker, ls="-" if problem == "free" else ":",
                        label=f"{problem}, {ordering} order")  # fmt: skip
        if key == "seconds_ratio":
            for problem, colour in (("free", "grey"), ("obstacle", "black")):
                ys = [_largest_n(rat, d, problem, "cost", "ompl_seconds_ratio") for d in dims]
                ax.plot(dims, ys, marker="^", ls="-.", color=colour,
                        label=f"OMPL FMT/BFMT, {problem}, cost order")  # fmt: skip
        ax.set_yscale("log", base=2)
        ax.set_xlabel("d")
        ax.set_title(f"FMT* / Bi-FMT*: {title} (largest N per d)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("single-tree / bidirectional")
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "ratio.png", dpi=100)
    plt.close(fig)
    # does the ratio settle with N? expansions ratio against N, cost order
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for ax, problem in zip(axes, ("free", "obstacle"), strict=True):
        for d in dims:
            sel = sorted((r for r in rat if (r["d"], r["problem"], r["ordering"]) ==
                          (d, problem, "cost")), key=lambda r: r["N"])  # fmt: skip
            line = ax.plot([r["N"] for r in sel], [r["expansions_ratio"] for r in sel],
                           marker="o", label=f"d = {d}")  # fmt: skip
            ax.axhline(2 ** (d - 1), color=line[0].get_color(), ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("log", base=2)
        ax.set_xlabel("N (samples)")
        ax.set_title(f"{problem}, cost order: expansions FMT* / Bi-FMT* (dotted: 2^(d-1))")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("single-tree / bidirectional")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=100)
    plt.close(fig)


def _largest_n(rat: list[dict[str, Any]], d: int, problem: str, ordering: str, key: str) -> float:
    """``key`` of the row with the largest N where it is known (not NaN)."""
    sel = [
        r
        for r in rat
        if (r["d"], r["problem"], r["ordering"]) == (d, problem, ordering)
        and not math.isnan(r[key])
    ]
    return float(max(sel, key=lambda r: r["N"])[key]) if sel else math.nan


def main(argv: list[str] | None = None) -> int:
    """Run the study and write ``runs.csv``, ``ratios.csv``, ``results.md``, ``ratio.png``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3, 4, 5, 6, 7, 8])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=float, default=1e7, help="largest N k per run")
    ap.add_argument("--max-n", type=int, default=32000)
    ap.add_argument("--ompl-max-n", type=int, default=4000)
    ap.add_argument("--time-limit", type=float, default=30.0, help="per run [s]")
    ap.add_argument("--no-ompl", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/study_bidirectional"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    warm_up()
    t0 = time.perf_counter()
    rows = study(args, lambda msg: print(msg, file=sys.stderr, flush=True))
    rat = ratios(rows)
    write_csv(args.out / "runs.csv", rows)
    write_csv(args.out / "ratios.csv", rat)
    command = "python benchmarks/study_bidirectional.py " + " ".join(argv or sys.argv[1:])
    text = (
        f"`{command.strip()}`\n\nWall time {time.perf_counter() - t0:.0f} s; ratios are"
        " single-tree / bidirectional of medians over the seeds (solved runs).\n\n" + table(rat)
    )
    (args.out / "results.md").write_text(text)
    plot(rat, args.out)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
