"""Tables and plots from a benchmark database (matplotlib, Agg)."""

from __future__ import annotations

import math
import sqlite3
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from detumbler_bench import settings


def load_runs(database: Path) -> list[dict[str, Any]]:
    """Every run as a dict: experiment, planner, solved, time, length, status."""
    con = sqlite3.connect(database)
    try:
        cols = {row[1] for row in con.execute("PRAGMA table_info(runs)")}
        length = "runs.solution_length" if "solution_length" in cols else "NULL"
        rows = con.execute(
            f"SELECT e.name, p.name, runs.solved, runs.time, {length}, runs.status, runs.id"
            " FROM runs JOIN experiments e ON runs.experimentid = e.id"
            " JOIN plannerConfigs p ON runs.plannerid = p.id ORDER BY runs.id"
        ).fetchall()
    finally:
        con.close()
    keys = ("experiment", "planner", "solved", "time", "length", "status", "id")
    out = [dict(zip(keys, row, strict=True)) for row in rows]
    for r in out:
        r["planner"] = r["planner"].removeprefix("geometric_")
    return out


def best_costs(runs: list[dict[str, Any]], optima: dict[str, float | None]) -> dict[str, float]:
    """Best known cost per experiment (query): the optimum or the best run."""
    best: dict[str, float] = {}
    for r in runs:
        if r["solved"] and r["length"] is not None:
            best[r["experiment"]] = min(best.get(r["experiment"], math.inf), r["length"])
    for name, opt in optima.items():
        if opt is not None:
            best[name] = min(best.get(name, math.inf), opt)
    return best


def summarize(
    runs: list[dict[str, Any]], optima: dict[str, float | None]
) -> dict[str, dict[str, float]]:
    """Per planner: runs, success rate, time quartiles [s], median relative cost."""
    best = best_costs(runs, optima)
    out: dict[str, dict[str, float]] = {}
    for planner in dict.fromkeys(r["planner"] for r in runs):
        mine = [r for r in runs if r["planner"] == planner]
        solved = [r for r in mine if r["solved"]]
        times = np.array([r["time"] for r in solved if r["time"] is not None], dtype=float)
        ratios = np.array(
            [r["length"] / best[r["experiment"]] for r in solved if r["length"] is not None]
        )
        q = np.percentile(times, [25, 50, 75]) if times.size else [math.nan] * 3
        out[planner] = {
            "runs": len(mine),
            "success": len(solved) / len(mine) if mine else math.nan,
            "t25": float(q[0]),
            "t50": float(q[1]),
            "t75": float(q[2]),
            "cost": float(np.median(ratios)) if ratios.size else math.nan,
            "crashes": sum(1 for r in mine if r["status"] == 7),
        }
    return out


def markdown(summary: dict[str, dict[str, float]], title: str) -> str:
    """The summary as a Markdown table."""
    lines = [
        f"### {title}",
        "",
        "| planner | runs | success | time median [ms] | time IQR [ms] | cost / best (median) |"
        " crashes |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in summary.items():
        lines.append(
            f"| {name} | {s['runs']} | {100 * s['success']:.0f} % | {1e3 * s['t50']:.2f} |"
            f" {1e3 * s['t25']:.2f}-{1e3 * s['t75']:.2f} | {s['cost']:.4f} | {s['crashes']} |"
        )
    return "\n".join(lines) + "\n"


def write(
    database: Path, root: Path, variants: Sequence[Any], crashes: dict[str, int]
) -> list[Path]:
    """Write ``results.md`` (a table per variant) and the PNG plots into ``root``.

    Each variant's results table is followed by its planners' settings
    (:mod:`detumbler_bench.settings`): neighbour count k at the
    variant's N and the setting giving it, motion resolution, termination.

    Args:
        database: the benchmark database.
        root: the folder to write into.
        variants: the :class:`~detumbler_bench.runner.Variant` objects
            the database holds (``name``, ``experiment``, ``planners``).
        crashes: crashed runs per planner label (unused: the table counts
            the runs with status Crash).

    Returns:
        The files written. The plots summarize one variant; with several
        (a campaign) only the tables are written, one per variant.
    """
    runs = load_runs(database)
    sections = []
    optima: dict[str, float | None] = {}
    for v in variants:
        exp = v.experiment
        queries = exp.build(exp.queries, exp.seed)
        mine = {f"{v.name}-q{i:02d}": getattr(q, "optimum", None) for i, q in enumerate(queries)}
        optima.update(mine)
        summary = summarize([r for r in runs if r["experiment"] in mine], mine)
        title = (
            f"{v.name}: {exp.description} ({exp.queries} queries x {exp.runs} runs,"
            f" N = {exp.samples}, time limit {exp.time_limit} s)"
        )
        sections.append(markdown(summary, title))
        planners = getattr(v, "planners", None)
        if planners and queries:
            q0 = queries[0]
            table_rows = settings.rows(
                planners, int(np.size(q0.start)), exp.samples, float(q0.resolution)
            )
            sections.append(settings.markdown(table_rows, f"{v.name}: planner settings"))
    table = root / "results.md"
    table.write_text("\n".join(sections))
    if len(variants) != 1:
        return [table]
    _plots(database, root, runs, optima)
    return [table, *(root / n for n in ("time.png", "cost.png", "success.png", "progress.png"))]


def _plots(
    database: Path, root: Path, runs: list[dict[str, Any]], optima: dict[str, float | None]
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    best = best_costs(runs, optima)
    planners = list(dict.fromkeys(r["planner"] for r in runs))
    times = [[r["time"] for r in runs if r["planner"] == p and r["solved"]] for p in planners]
    costs = [
        [
            r["length"] / best[r["experiment"]]
            for r in runs
            if r["planner"] == p and r["solved"] and r["length"] is not None
        ]
        for p in planners
    ]
    success = [
        np.mean([bool(r["solved"]) for r in runs if r["planner"] == p]) * 100 for p in planners
    ]
    for fname, data, ylabel, log in (
        ("time.png", times, "time [s]", True),
        ("cost.png", costs, "cost / best known", False),
    ):
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.boxplot([d if d else [math.nan] for d in data], tick_labels=planners)
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
        ax.tick_params(axis="x", rotation=30)
        fig.tight_layout()
        fig.savefig(root / fname, dpi=100)
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.bar(planners, success)
    ax.set_ylabel("success [%]")
    ax.set_ylim(0, 105)
    ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    fig.savefig(root / "success.png", dpi=100)
    plt.close(fig)
    _progress_plot(database, root, runs, best, plt)


def _progress_plot(
    database: Path, root: Path, runs: list[dict[str, Any]], best: dict[str, float], plt: Any
) -> None:
    con = sqlite3.connect(database)
    try:
        cols = {row[1] for row in con.execute("PRAGMA table_info(progress)")}
        if "best_cost" not in cols:
            return
        rows = con.execute("SELECT runid, time, best_cost FROM progress ORDER BY runid, time")
        progress: dict[int, list[tuple[float, float]]] = {}
        for run_id, t, c in rows:
            progress.setdefault(run_id, []).append((t, math.inf if c is None else c))
    finally:
        con.close()
    by_id = {r["id"]: r for r in runs}
    tmax = max((t for pts in progress.values() for t, _ in pts), default=1.0)
    grid = np.geomspace(1e-4, max(tmax, 1e-3), 60)
    fig, ax = plt.subplots(figsize=(8, 4))
    # Every planner with best-cost rows, in the order of the runs table.
    planners = dict.fromkeys(by_id[i]["planner"] for i in sorted(progress) if i in by_id)
    for planner in planners:
        curves = []
        for run_id, pts in progress.items():
            r = by_id.get(run_id)
            if r is None or r["planner"] != planner:
                continue
            t = np.array([p[0] for p in pts])
            c = np.array([p[1] for p in pts]) / best.get(r["experiment"], 1.0)
            idx = np.searchsorted(t, grid, side="right") - 1
            curves.append(np.where(idx >= 0, c[np.maximum(idx, 0)], np.inf))
        if curves:
            ax.step(grid, np.median(np.array(curves), axis=0), where="post", label=planner)
    ax.set_xscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("median best cost / best known")
    if ax.lines:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(root / "progress.png", dpi=100)
    plt.close(fig)
