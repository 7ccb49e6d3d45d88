"""The benchmark runner in quick mode: logs, database, progress rows, crashes."""

from __future__ import annotations

import importlib.util
import sqlite3
from pathlib import Path

import pytest
from detumbler_ompl.bench import logs
from detumbler_ompl.bench.runner import run_experiment

from detumbler.errors import InvalidInputError

HAVE_CORE = importlib.util.find_spec("detumbler.bifmt") is not None


def _counts(db: Path) -> dict[str, int]:
    con = sqlite3.connect(db)
    try:
        rows = con.execute(
            "SELECT p.name, COUNT(*) FROM runs JOIN plannerConfigs p ON runs.plannerid = p.id"
            " GROUP BY p.name"
        ).fetchall()
        return {name.removeprefix("geometric_"): n for name, n in rows}
    finally:
        con.close()


def test_quick_ur5_builds_database_with_crash_recorded(tmp_path: Path) -> None:
    outcome = run_experiment(
        "ur5",
        quick=True,
        out=tmp_path,
        jobs=2,
        planners=["BFMT", "RRTConnect"],
        crash_at={"BFMT": 1},
    )
    con = sqlite3.connect(outcome.database)
    tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    con.close()
    assert {"experiments", "plannerConfigs", "runs", "progress", "enums"} <= tables
    assert _counts(outcome.database) == {"BFMT": 2, "RRTConnect": 2}
    assert outcome.worker_crashes == {"BFMT": 1}
    assert outcome.crashes == {"BFMT": 1}
    table = (outcome.database.parent / "results.md").read_text()
    assert "| BFMT | 2 |" in table
    for png in ("time.png", "cost.png", "success.png", "progress.png"):
        assert (outcome.database.parent / png).stat().st_size > 0
    merged = logs.parse(outcome.logs[0])
    bfmt = next(b for b in merged.planners if b.name == "geometric_BFMT")
    status = [p.rsplit(" ", 1)[0] for p in bfmt.properties].index("status")
    assert sum(run.split("; ")[status] == "7" for run in bfmt.runs) == 1


@pytest.mark.skipif(not HAVE_CORE, reason="detumbler.bifmt (planner core) has not landed")
def test_quick_paper_has_progress_rows_for_our_planner(tmp_path: Path) -> None:
    outcome = run_experiment(
        "paper", quick=True, out=tmp_path, planners=["BiFMTstar", "BFMT", "RRTstar"]
    )
    con = sqlite3.connect(outcome.database)
    rows = con.execute(
        "SELECT COUNT(*) FROM progress JOIN runs ON progress.runid = runs.id"
        " JOIN plannerConfigs p ON runs.plannerid = p.id"
        " WHERE p.name = 'geometric_BiFMTstar' AND progress.best_cost IS NOT NULL"
    ).fetchone()[0]
    con.close()
    assert rows >= 1


def test_unknown_experiment_and_planner_are_rejected(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="valid: paper, paper-random"):
        run_experiment("moon", out=tmp_path)
    with pytest.raises(InvalidInputError, match="unknown planner"):
        run_experiment("ur5", quick=True, out=tmp_path, planners=["Dijkstra"])
