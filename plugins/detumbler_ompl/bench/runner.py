"""Run an experiment: jobs in separate processes, logs, database, report.

Each (query, planner) pair is one job: a worker process running
``ompl.tools.Benchmark`` for all its runs. A worker that dies (OMPL's FMT in
radius mode with ``extended_fmt`` segfaults on repeated solves) is rerun one
run per process, so a crash costs only the crashing run, which is logged with
status ``Crash``. Jobs are independent and seeded by their identity, so
``jobs=J`` gives the same runs as a serial run (up to timing).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import sqlite3
import subprocess
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TextIO

from detumbler.errors import InvalidInputError, PlanningError
from detumbler_ompl.bench import experiments, logs
from detumbler_ompl.registry import available_planners

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Outcome:
    """What a benchmark run produced.

    Attributes:
        database: the SQLite database (Planner Arena opens it).
        logs: the merged OMPL logs, one per query.
        crashes: crashed runs per planner label (logged with status Crash).
        worker_crashes: worker processes that died, per planner label
            (their runs were rerun one per process).
        seconds: wall time [s].
    """

    database: Path
    logs: tuple[Path, ...]
    crashes: dict[str, int]
    worker_crashes: dict[str, int]
    seconds: float


def make_jobs(
    exp: experiments.Experiment,
    out: Path,
    planners: Sequence[tuple[str, str, dict[str, Any]]],
    quick: bool,
    chunk: int = 1,
) -> list[dict[str, Any]]:
    """Job specs: per planner configuration, the queries in chunks of ``chunk``.

    A worker process costs about a second to start (imports, problem
    building), so a job runs one planner on several queries.
    """
    jobs = []
    for label, name, settings in planners:
        for first in range(0, exp.queries, chunk):
            queries = list(range(first, min(first + chunk, exp.queries)))
            jobs.append(
                {
                    "experiment": exp.name,
                    "quick": quick,
                    "queries": queries,
                    "label": label,
                    "planner": name,
                    "settings": settings,
                    "runs": exp.runs,
                    "run_offset": 0,
                    "time_limit": exp.time_limit,
                    "samples": exp.samples,
                    "logs": [str(out / "jobs" / f"q{q:02d}-{label}-r0.log") for q in queries],
                }
            )
    return jobs


def _per_query(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """A finished job as one record per query (what merging and progress read)."""
    return [
        dict(spec, query=q, log=log) for q, log in zip(spec["queries"], spec["logs"], strict=True)
    ]


def _run_worker(spec: dict[str, Any], timeout: float) -> int:
    path = Path(spec["logs"][0] + ".spec.json")
    path.write_text(json.dumps(spec))
    cmd = [sys.executable, "-m", "detumbler_ompl.bench.worker", str(path)]
    try:
        done = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout, check=False, env=_worker_env()
        )
    except subprocess.TimeoutExpired:
        return -9
    if done.returncode != 0:
        log.warning("job %s failed (%d): %s", path.name, done.returncode, done.stderr[-2000:])
    return done.returncode


def _worker_env() -> dict[str, str]:
    """The environment for a worker: it imports the packages this process imported.

    A relative ``PYTHONPATH`` or another installed copy would otherwise give
    the worker other code than the runner's (its cwd may differ).
    """
    import detumbler
    import detumbler_ompl

    roots = [str(Path(m.__file__ or "").resolve().parents[1]) for m in (detumbler_ompl, detumbler)]
    inherited = os.environ.get("PYTHONPATH", "")
    paths = [p for p in dict.fromkeys([*roots, *inherited.split(os.pathsep)]) if p]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


def run_experiment(
    name: str,
    runs: int | None = None,
    time_limit: float | None = None,
    samples: int | None = None,
    out: Path | str = "benchmarks/results",
    jobs: int = 1,
    quick: bool = False,
    planners: Sequence[str] | None = None,
    stream: TextIO | None = None,
    crash_at: dict[str, int] | None = None,
) -> Outcome:
    """Run experiment ``name`` and write logs, database and report into ``out``.

    Args:
        name: an experiment of :data:`experiments.EXPERIMENTS`.
        runs: runs per planner and query (default: the experiment's).
        time_limit: per run [s] (default: the experiment's).
        samples: sample count N of the FMT family (default: the experiment's).
        out: output directory; ``out/NAME/`` receives the files.
        jobs: worker processes at a time.
        quick: the experiment's quick settings (for tests).
        planners: labels from :data:`experiments.PLANNERS` (run with the
            experiment's settings) or any other name of
            :func:`~detumbler_ompl.registry.available_planners` (run with its
            defaults); all of :data:`experiments.PLANNERS` if None.
        stream: where the progress bar goes (``None``: no bar).
        crash_at: fault injection for tests: planner label -> run index at
            which that planner's worker kills itself with SIGSEGV.

    Returns:
        An :class:`Outcome`.

    Raises:
        InvalidInputError: unknown experiment or planner, bad numbers.
        PlanningError: the experiment's problems cannot be built.
    """
    t0 = time.perf_counter()
    exp = experiments.get(name, quick=quick)
    if runs is not None:
        exp = replace(exp, runs=int(runs))
    if time_limit is not None:
        exp = replace(exp, time_limit=float(time_limit))
    if samples is not None:
        exp = replace(exp, samples=int(samples))
    if exp.runs < 1 or exp.time_limit <= 0 or exp.samples < 2 or jobs < 1:
        raise InvalidInputError("runs >= 1, time_limit > 0, samples >= 2 and jobs >= 1 required")
    configs = _planner_configs(planners)
    exp.build(exp.queries, exp.seed)  # fail here, once, if the problem cannot be built
    root = Path(out) / exp.name
    if root.exists():
        shutil.rmtree(root)
    (root / "jobs").mkdir(parents=True)
    # Enough jobs per planner to keep `jobs` workers busy, few enough to start cheaply.
    chunk = max(1, -(-exp.queries // (2 * jobs)))
    pending = make_jobs(exp, root, configs, quick, chunk)
    for spec in pending:
        if crash_at and spec["label"] in crash_at:
            spec["crash_at"] = crash_at[spec["label"]]
    crashes: dict[tuple[int, str], int] = {}
    done: list[dict[str, Any]] = []
    worker_crashes: dict[str, int] = {}
    timeout = 60.0 + 3.0 * chunk * exp.runs * exp.time_limit
    total = len(pending)
    finished = 0
    _bar(stream, finished, total, exp.name)
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(_run_worker, spec, timeout): spec for spec in pending}
        while futures:
            for fut in as_completed(list(futures)):
                spec = futures.pop(fut)
                code = fut.result()
                if code == 0 and all(Path(log).exists() for log in spec["logs"]):
                    done += _per_query(spec)
                elif spec["runs"] > 1 or len(spec["queries"]) > 1:
                    worker_crashes[spec["label"]] = worker_crashes.get(spec["label"], 0) + 1
                    # Rerun one query and run per process so that only crashing runs are lost.
                    total += spec["runs"] * len(spec["queries"]) - 1
                    for q, log in zip(spec["queries"], spec["logs"], strict=True):
                        for k in range(spec["runs"]):
                            single = dict(spec, queries=[q], runs=1)
                            single["run_offset"] = spec["run_offset"] + k
                            single["logs"] = [log.replace("-r0.log", f"-r{k}.log")]
                            futures[pool.submit(_run_worker, single, timeout)] = single
                    continue
                else:
                    key = (spec["queries"][0], spec["label"])
                    crashes[key] = crashes.get(key, 0) + 1
                finished += 1
                _bar(stream, finished, total, exp.name)
    if stream is not None:
        stream.write("\n")
    merged = _merge(root, exp, done, crashes, [c[0] for c in configs])
    database = root / f"{exp.name}.db"
    _statistics(database, merged)
    _add_progress(database, exp, done)
    by_planner: dict[str, int] = {}
    for (_, label), n in crashes.items():
        by_planner[label] = by_planner.get(label, 0) + n
    from detumbler_ompl.bench import report

    report.write(database, root, exp, by_planner)
    return Outcome(database, tuple(merged), by_planner, worker_crashes, time.perf_counter() - t0)


def _bar(stream: TextIO | None, k: int, n: int, name: str) -> None:
    if stream is None:
        return
    width = 30
    fill = int(width * k / max(n, 1))
    stream.write(f"\r{name}: [{'#' * fill}{'.' * (width - fill)}] {k}/{n} jobs")
    stream.flush()


def _merge(
    root: Path,
    exp: experiments.Experiment,
    done: list[dict[str, Any]],
    crashes: dict[tuple[int, str], int],
    labels: list[str],
) -> list[Path]:
    out = []
    for q in range(exp.queries):
        specs = sorted(
            (s for s in done if s["query"] == q), key=lambda s: (s["label"], s["run_offset"])
        )
        parsed = [logs.parse(Path(s["log"])) for s in specs]
        counts = {label: crashes.get((q, label), 0) for label in labels}
        if not parsed:
            raise PlanningError(f"{exp.name} query {q}: every planner crashed")
        path = root / f"{exp.name}-q{q:02d}.log"
        path.write_text(logs.merge(parsed, counts, labels, seed=exp.seed).text())
        out.append(path)
    return out


def _statistics(database: Path, merged: list[Path]) -> None:
    """Run OMPL's ``ompl_benchmark_statistics`` on the merged logs."""
    script = shutil.which("ompl_benchmark_statistics", path=str(Path(sys.executable).parent))
    cmd = [script] if script else [sys.executable, "-m", "ompl.ompl_benchmark_statistics"]
    cmd += ["-d", str(database), *map(str, merged)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0 or not database.exists():
        raise PlanningError(f"ompl_benchmark_statistics failed: {done.stderr[-2000:]}")


def _planner_configs(planners: Sequence[str] | None) -> list[tuple[str, str, dict[str, Any]]]:
    """(label, registry name, settings) of the planners to run.

    Raises:
        InvalidInputError: a name that is neither a label of
            :data:`experiments.PLANNERS` nor a registered planner.
    """
    configs = list(experiments.PLANNERS)
    if planners is None:
        return configs
    labels = [c[0] for c in configs]
    known = list(dict.fromkeys(labels + list(available_planners())))
    for p in planners:
        if p not in known:
            raise InvalidInputError(f"unknown planner {p!r}; valid: {', '.join(known)}")
    chosen = [c for c in configs if c[0] in planners]
    return chosen + [(p, p, {}) for p in dict.fromkeys(planners) if p not in labels]


def _side_file(spec: dict[str, Any]) -> dict[str, Any]:
    """The worker's JSON beside its OMPL log.

    Returns:
        ``{"runs": [record, ...], "reports_progress": bool, "settings": {...}}``:
        per-run records of :func:`worker.run_record` (the core's solution
        time, cost and graph counts), whether the planner reported them, and
        its settings as logged.
    """
    path = Path(spec["log"] + ".json")
    return json.loads(path.read_text()) if path.exists() else {"runs": []}


def _add_progress(database: Path, exp: experiments.Experiment, done: list[dict[str, Any]]) -> int:
    """Add best-cost-over-time rows for our planners; returns the rows added.

    FMT-family planners are not anytime: the best cost is unknown (NULL) at
    time 0 and the solution's cost from the solution time on. The solution
    time is the run's ``time`` as OMPL measured it (the run's clock, which
    includes the adapter's work around the core), not the core's seconds.
    """
    con = sqlite3.connect(database)
    try:
        cols = [row[1] for row in con.execute("PRAGMA table_info(progress)")]
        if "best_cost" not in cols:
            con.execute("ALTER TABLE progress ADD best_cost REAL")
        added = 0
        # Planners that report their own solution time and cost (detumbler's
        # adapters: OMPL 2.0.1's bindings cannot record progress properties).
        labels = sorted({s["label"] for s in done if _side_file(s).get("reports_progress")})
        for q in range(exp.queries):
            for label in labels:
                specs = sorted(
                    (s for s in done if s["query"] == q and s["label"] == label),
                    key=lambda s: s["run_offset"],
                )
                records = []
                for s in specs:
                    records += _side_file(s)["runs"]
                runs = con.execute(
                    "SELECT runs.id, runs.time FROM runs"
                    " JOIN experiments e ON runs.experimentid = e.id"
                    " JOIN plannerConfigs p ON runs.plannerid = p.id"
                    " WHERE e.name = ? AND p.name = ? ORDER BY runs.id",
                    (f"{exp.name}-q{q:02d}", f"geometric_{label}"),
                ).fetchall()
                # Crashed runs come last in the merged log and have no record.
                for (run_id, seconds), record in zip(runs, records, strict=False):
                    cost = record["cost"]
                    con.execute(
                        "INSERT OR REPLACE INTO progress (runid, time, best_cost) VALUES (?,?,?)",
                        (run_id, 0.0, None),
                    )
                    added += 1
                    if cost is not None and seconds is not None:
                        con.execute(
                            "INSERT OR REPLACE INTO progress (runid, time, best_cost)"
                            " VALUES (?,?,?)",
                            (run_id, max(float(seconds), 1e-9), float(cost)),
                        )
                        added += 1
        con.commit()
    finally:
        con.close()
    return added
