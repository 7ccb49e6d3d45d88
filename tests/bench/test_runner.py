"""The benchmark runner in quick mode: logs, database, progress rows, crashes."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from detumbler.errors import InvalidInputError
from detumbler.planning.bifmt import nearest_count
from detumbler_bench import logs
from detumbler_bench.runner import run_experiment

pytestmark = pytest.mark.slow  # Dask clusters of worker processes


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
    # the settings table: BFMT at our k (6-D, quick N = 200 plus start and goal)
    k = nearest_count(202, 6, 0.2)
    assert f"| BFMT | {k} | rm 1.1 |" in table and "| OPTIMALITY" in table
    assert "| RRTConnect | - | - |" in table
    for png in ("time.png", "cost.png", "success.png", "progress.png"):
        assert (outcome.database.parent / png).stat().st_size > 0
    merged = logs.parse(outcome.logs[0])
    bfmt = next(b for b in merged.planners if b.name == "geometric_BFMT")
    status = [p.rsplit(" ", 1)[0] for p in bfmt.properties].index("status")
    assert sum(run.split("; ")[status] == "7" for run in bfmt.runs) == 1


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


def _results(db: Path) -> dict[tuple[str, str, int], tuple[int, float | None]]:
    """(query, planner, run) -> (solved, solution length), runs in log order."""
    con = sqlite3.connect(db)
    try:
        rows = con.execute(
            "SELECT e.name, p.name, runs.solved, runs.solution_length FROM runs"
            " JOIN experiments e ON runs.experimentid = e.id"
            " JOIN plannerConfigs p ON runs.plannerid = p.id ORDER BY runs.id"
        ).fetchall()
    finally:
        con.close()
    out: dict[tuple[str, str, int], tuple[int, float | None]] = {}
    seen: dict[tuple[str, str], int] = {}
    for exp, planner, solved, length in rows:
        k = seen.get((exp, planner), 0)
        seen[(exp, planner)] = k + 1
        out[(exp, planner, k)] = (solved, length)
    return out


def test_jobs_give_the_same_results_as_serial(tmp_path: Path) -> None:
    # Deterministic planners only (anytime planners' answers depend on timing), and a
    # time limit no loaded machine reaches (quick mode's 0.05 s is: a timeout differs).
    planners = ["BiFMTstar", "BFMT"]
    settings = {"quick": True, "time_limit": 600.0, "planners": planners}
    serial = run_experiment("paper-random", out=tmp_path / "serial", jobs=1, **settings)
    parallel = run_experiment("paper-random", out=tmp_path / "jobs", jobs=2, **settings)
    a, b = _results(serial.database), _results(parallel.database)
    assert len(a) == 3 * 2 * len(planners)  # 3 queries x 2 runs in quick mode
    assert a == b


def test_quick_cli_writes_only_into_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from detumbler.cli.main import main

    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    code = main(["benchmark", "paper", "--quick", "--out", str(tmp_path / "out"),
                 "--planners", "BiFMTstar", "BFMT"])  # fmt: skip
    assert code == 0
    assert list(work.iterdir()) == []  # no .console or other stray files in the cwd
    root = tmp_path / "out" / "paper"
    assert (root / "paper.db").exists() and (root / "results.md").exists()


def _settings(con: sqlite3.Connection, planner: str) -> dict[str, str]:
    """A plannerConfigs row's settings (OMPL's ``name = value`` lines ended by ``;``) as a dict."""
    (text,) = con.execute(
        "SELECT settings FROM plannerConfigs WHERE name = ?", (f"geometric_{planner}",)
    ).fetchone()
    lines = [line.strip() for line in text.split(";") if " = " in line]
    return dict(line.split(" = ", 1) for line in lines)


def test_database_describes_our_planner_as_ompls(tmp_path: Path) -> None:
    # A time limit no loaded machine reaches: both runs must solve (quick's 0.05 s may not).
    outcome = run_experiment(
        "paper", quick=True, time_limit=600.0, out=tmp_path, planners=["BiFMTstar", "FMT"]
    )
    con = sqlite3.connect(outcome.database)
    try:
        ours, fmt = _settings(con, "BiFMTstar"), _settings(con, "FMT")
        assert fmt["num_samples"] == "200"  # what OMPL writes for its planner
        assert ours["samples"] == "200"  # quick mode's N
        assert ours["eta"] == "0.2" and ours["heuristic"] == "1" and ours["balanced"] == "0"
        assert ours["k_nearest"] == "1" and int(ours["neighbours"]) > 1
        assert ours["seed"].startswith("per run")
        assert "longest_valid_segment_fraction" in ours  # the space's, as in FMT's row
        graphs = con.execute(
            "SELECT p.name, runs.graph_states, runs.graph_motions, runs.solved FROM runs"
            " JOIN plannerConfigs p ON runs.plannerid = p.id"
        ).fetchall()
        for name, states, motions, solved in graphs:
            assert states == 202, name  # samples + start + goal, as FMT counts its nodes
            if solved:
                # tree edges: every node of the solution path but the roots has a parent
                assert 0 < motions < 2 * states, name
        rows = con.execute(
            "SELECT progress.time, runs.time FROM progress JOIN runs ON progress.runid = runs.id"
            " JOIN plannerConfigs p ON runs.plannerid = p.id"
            " WHERE p.name = 'geometric_BiFMTstar' AND progress.best_cost IS NOT NULL"
        ).fetchall()
        assert len(rows) == 2  # both quick runs solve the paper query
        assert all(t_progress == t_run for t_progress, t_run in rows)
        total, seed, runcount, setup = con.execute(
            "SELECT totaltime, seed, runcount, setup FROM experiments"
        ).fetchone()
    finally:
        con.close()
    stored = sorted((outcome.database.parent / "runs").glob("*.json"))
    jobs = [logs.parse_text(json.loads(p.read_text())["log"]) for p in stored]
    spent = [
        float(line.split()[0])
        for job in jobs
        for line in job.header
        if line.endswith(" seconds spent to collect the data")
    ]
    assert len(spent) == 2 and total == pytest.approx(sum(spent), rel=1e-3)
    assert seed == "0" and runcount == 2  # the paper experiment's seed and quick runs
    assert "Planner BiFMTstar specs:" in setup and "Planner FMT specs:" in setup
