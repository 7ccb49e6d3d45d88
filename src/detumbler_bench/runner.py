"""Run experiments on Dask into a results folder: jobs, finished runs, database, report.

An experiment with its settings is a :class:`Variant`; a benchmark runs one,
a campaign (:mod:`detumbler_bench.campaign`) several into one folder.
Each (variant, query, planner) pair is one job of all its runs, a Dask task
(:mod:`detumbler_bench.engine`). Every finished job is stored in the
folder's ``runs/`` as it arrives (:mod:`detumbler_bench.folder`), so an
interrupted run is continued with ``resume`` without redoing finished runs;
the merged logs, the database and the report are then rebuilt from all
stored jobs and moved into place by rename. Jobs are seeded by their
identity, so the number of workers does not change the runs.
"""

from __future__ import annotations

import json
import logging
import math
import os
import secrets
import shutil
import sqlite3
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TextIO

from detumbler_ompl.registry import available_planners

from detumbler.cli.benchmark import MAX_NAME_LENGTH, MAX_RUNS
from detumbler.cli.plan import MAX_TIME_LIMIT
from detumbler.errors import BenchmarkError, InvalidInputError
from detumbler.planning.options import MAX_SAMPLES
from detumbler_bench import experiments, folder, logs, tasks
from detumbler_bench.progress import Progress

log = logging.getLogger(__name__)

PlannerConfig = tuple[str, str, dict[str, Any]]


class BenchmarkInterrupted(KeyboardInterrupt):
    """A benchmark or campaign was stopped by Ctrl-C; the finished runs are kept.

    Not a :class:`~detumbler.errors.DetumblerError`: like ``KeyboardInterrupt`` it passes every
    ``except Exception`` on its way to the command line, which prints it as
    one line and exits with status 130.

    Args:
        finished: runs finished (stored in the results folder).
        total: runs planned.

    Attributes:
        finished: runs finished.
        total: runs planned.
    """

    def __init__(self, finished: int, total: int) -> None:
        super().__init__(finished, total)
        self.finished = finished
        self.total = total

    def __str__(self) -> str:
        return (
            f"interrupted: {self.finished} of {self.total} runs finished; "
            "rerun with --resume to continue"
        )


@dataclass(frozen=True)
class Variant:
    """An experiment with its settings, as one part of a results folder.

    Attributes:
        name: its name in logs and the database (queries are ``NAME-qNN``).
        experiment: the experiment with the settings applied.
        quick: whether the experiment's quick settings apply (the workers
            rebuild its queries from name and ``quick``).
        planners: ``(label, registry name, settings)`` per planner.
    """

    name: str
    experiment: experiments.Experiment
    quick: bool
    planners: tuple[PlannerConfig, ...]

    def runs(self) -> int:
        """Runs of the variant: queries x planners x runs."""
        return self.experiment.queries * len(self.planners) * self.experiment.runs

    def plan(self) -> dict[str, Any]:
        """The variant as JSON data (what a resumed folder must match)."""
        e = self.experiment
        doc = {
            "name": self.name,
            "experiment": e.name,
            "quick": self.quick,
            "queries": e.queries,
            "runs": e.runs,
            "time_limit": e.time_limit,
            "samples": e.samples,
            "planners": [list(p) for p in self.planners],
        }
        return json.loads(json.dumps(doc))


@dataclass(frozen=True)
class Outcome:
    """What a benchmark run produced.

    Attributes:
        database: the SQLite database (Planner Arena opens it).
        logs: the merged OMPL logs, one per query.
        crashes: crashed runs per planner label (logged with status Crash).
        worker_crashes: jobs whose worker died, per planner label (their
            runs were rerun one per task).
        seconds: wall time [s].
        runs: runs in the database.
        resumed: runs found finished in the folder (not run again).
    """

    database: Path
    logs: tuple[Path, ...]
    crashes: dict[str, int]
    worker_crashes: dict[str, int]
    seconds: float
    runs: int = 0
    resumed: int = 0


def make_variant(
    experiment: str,
    runs: int | None = None,
    time_limit: float | None = None,
    samples: int | None = None,
    quick: bool = False,
    planners: Sequence[str] | None = None,
    name: str | None = None,
) -> Variant:
    """The experiment ``experiment`` with settings, checked (nothing touches the disk).

    Args:
        experiment: an experiment of :data:`experiments.EXPERIMENTS`.
        runs: runs per planner and query (default: the experiment's).
        time_limit: per run [s] (default: the experiment's).
        samples: sample count N of the FMT family (default: the experiment's).
        quick: the experiment's quick settings.
        planners: labels from :data:`experiments.PLANNERS` (run with the
            experiment's settings) or any other name of
            :func:`~detumbler_ompl.registry.available_planners` (run with its
            defaults); all of :data:`experiments.PLANNERS` if None.
        name: its name in the database (default: the experiment's).

    Raises:
        InvalidInputError: unknown experiment or planner, bad numbers (the
            bounds of ``detumbler benchmark``'s flags: runs at most
            ``MAX_RUNS``, time limit at most ``MAX_TIME_LIMIT``, samples at
            most ``MAX_SAMPLES``), a name that cannot name files.
    """
    exp = experiments.get(experiment, quick=quick)
    if runs is not None:
        _check_int("runs", runs, 1, MAX_RUNS)
        exp = replace(exp, runs=int(runs))
    if time_limit is not None:
        t = time_limit
        if (
            isinstance(t, bool)
            or not isinstance(t, int | float)
            or not math.isfinite(t)
            or not 0 < t <= MAX_TIME_LIMIT
        ):
            raise InvalidInputError(
                f"time_limit must be a number of seconds in (0, {MAX_TIME_LIMIT:.0f}], "
                f"got {_shown(t)}"
            )
        exp = replace(exp, time_limit=float(t))
    if samples is not None:
        _check_int("samples", samples, 2, MAX_SAMPLES)
        exp = replace(exp, samples=int(samples))
    label = exp.name if name is None else name
    check_name(label)
    return Variant(label, exp, quick, tuple(_planner_configs(planners)))


def check_name(name: Any, what: str = "name") -> None:
    """Refuse a variant or campaign name that cannot name its files.

    Raises:
        InvalidInputError: not 1 to ``MAX_NAME_LENGTH`` ASCII letters, digits
            and ``. _ + -``, or starting with ``.`` (``.``, ``..``, hidden files).
    """
    ok = (
        isinstance(name, str)
        and 0 < len(name) <= MAX_NAME_LENGTH
        and name.isascii()
        and all(c.isalnum() or c in "._+-" for c in name)
        and not name.startswith(".")
    )
    if not ok:
        raise InvalidInputError(
            f"{what} {_shown(name)}: use 1 to {MAX_NAME_LENGTH} of the ASCII letters, digits "
            "and . _ + -, not starting with . (it names files)"
        )


def _shown(value: Any) -> str:
    """``repr(value)``, cut to 40 characters (a value from a file may be huge)."""
    if isinstance(value, list | dict):
        return f"a {type(value).__name__}"
    text = repr(value) if not isinstance(value, int) or abs(value) < 10**30 else "a huge integer"
    return text if len(text) <= 40 else text[:40] + "..."


def _check_int(what: str, value: Any, least: int, most: int | None = None) -> None:
    bad = isinstance(value, bool) or not isinstance(value, int) or value < least
    if bad or (most is not None and value > most):
        valid = f">= {least}" if most is None else f"in [{least}, {most}]"
        raise InvalidInputError(f"{what} must be an integer {valid}, got {_shown(value)}")


def make_jobs(variants: Sequence[Variant]) -> list[dict[str, Any]]:
    """Job specs: one per variant, query and planner, all its runs."""
    jobs = []
    for v in variants:
        e = v.experiment
        for q in range(e.queries):
            for label, planner, settings in v.planners:
                jobs.append(
                    {
                        "name": v.name,
                        "experiment": e.name,
                        "quick": v.quick,
                        "queries": [q],
                        "label": label,
                        "planner": planner,
                        "settings": settings,
                        "runs": e.runs,
                        "run_offset": 0,
                        "time_limit": e.time_limit,
                        "samples": e.samples,
                    }
                )
    return jobs


def _key(spec: dict[str, Any]) -> tuple[str, int, str]:
    return (spec["name"], int(spec["queries"][0]), spec["label"])


def _coverage(docs: dict[str, dict[str, Any]]) -> dict[tuple[str, int, str], set[int]]:
    covered: dict[tuple[str, int, str], set[int]] = {}
    for doc in docs.values():
        covered.setdefault(_key(doc["spec"]), set()).update(tasks.runs_of(doc["spec"]))
    return covered


def remaining(specs: list[dict[str, Any]], docs: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The jobs still to run: those of ``specs`` whose runs are not all in ``docs``.

    A job of which some runs finished (its worker died, then some of its
    one-run retries finished) continues as one job per missing run.
    """
    covered = _coverage(docs)
    todo = []
    for spec in specs:
        done = covered.get(_key(spec), set())
        missing = [k for k in tasks.runs_of(spec) if k not in done]
        if len(missing) == int(spec["runs"]):
            todo.append(spec)
        elif missing:
            todo += tasks.split(spec, missing)
    return todo


def run_variants(
    variants: Sequence[Variant],
    root: Path | str,
    database: str,
    mode: str = "new",
    jobs: int = 1,
    scheduler: str | None = None,
    stream: TextIO | None = None,
    crash_at: dict[str, int] | None = None,
    flag: str = "--out",
    job_timeout: float | None = None,
) -> Outcome:
    """Run ``variants`` into folder ``root``: logs, database ``DATABASE.db``, report.

    Args:
        variants: what to run (distinct names).
        root: the results folder.
        database: the database's file name without ``.db``.
        mode: ``"new"`` (``root`` must be new or empty), ``"resume"`` (keep
            the finished runs of the same plan) or ``"overwrite"`` (remove
            detumbler's files in ``root`` first).
        jobs: worker processes of the embedded cluster.
        scheduler: address of a Dask scheduler to use instead.
        stream: where progress goes (``None``: nowhere).
        crash_at: fault injection for tests: planner label -> run index at
            which that planner's worker kills itself with SIGSEGV.
        flag: the flag ``root`` came from, for messages.
        job_timeout: seconds after which a job's worker is killed (its runs
            then count as crashes after the one-run retry); ``None``: 60 s +
            3 x runs x time limit.

    Raises:
        BenchmarkError: Dask (the ``bench`` extra) is not installed (nothing written).
        InvalidInputError: bad arguments or a refused folder (nothing written).
        BenchmarkInterrupted: Ctrl-C; finished runs are kept for ``resume``.
    """
    from detumbler_bench.engine import check_dask, probe_scheduler

    t0 = time.perf_counter()
    check_dask()
    _check_int("jobs", jobs, 1)
    if scheduler is not None and not str(scheduler).strip():
        raise InvalidInputError("--scheduler: empty address; give one such as tcp://host:8786")
    if scheduler is not None:
        probe_scheduler(scheduler)  # before the folder is touched
    names = [v.name for v in variants]
    if not variants or len(set(names)) != len(names):
        raise InvalidInputError(f"variants need distinct names, got {names}")
    root = Path(os.path.abspath(root))
    plan = {"database": database, "variants": [v.plan() for v in variants]}
    folder.check(root, plan, mode, flag)  # first: it is quick, building the queries is not
    for v in variants:
        v.experiment.build(v.experiment.queries, v.experiment.seed)  # fail here if it cannot
    specs = make_jobs(variants)
    if job_timeout is not None and not (math.isfinite(job_timeout) and job_timeout > 0):
        raise InvalidInputError(f"job_timeout must be a number of seconds > 0, got {job_timeout}")
    for spec in specs:
        if crash_at and spec["label"] in crash_at:
            spec["crash_at"] = crash_at[spec["label"]]
        if job_timeout is not None:
            spec["timeout"] = float(job_timeout)
    total = sum(v.runs() for v in variants)
    with folder.locked(root, flag):
        folder.check(root, plan, mode, flag)  # again, now that no other run can write
        if mode == "overwrite":
            folder.clear(root)
        record = folder.Record.of(root, plan)
        docs = _belonging(folder.finished_jobs(root), specs)
        todo = remaining(specs, docs)
        resumed = sum(len(r) for r in _coverage(docs).values())
        progress = Progress(stream, names[0] if len(names) == 1 else database, total, resumed)
        died: dict[str, int] = {}
        try:
            if todo:

                def store(result: dict[str, Any]) -> None:
                    job = tasks.job_id(result["spec"])
                    folder.store_job(root, job, result, record)  # listed in the marker first
                    docs[job] = result

                try:
                    died = _execute(todo, store, progress, jobs, scheduler, stream)
                except BenchmarkInterrupted:
                    raise
                except KeyboardInterrupt as exc:
                    if hasattr(exc, "exit_code"):  # SIGTERM/SIGHUP: reported by the CLI as such
                        raise
                    kept = _stored(root, specs)
                    raise BenchmarkInterrupted(kept, total) from None
            progress.finish()
            merged, db, crashes = build(root, variants, docs, database, record)
            record.prune()
        except OSError as exc:  # a full disk, a quota: what is stored is kept for --resume
            raise BenchmarkError(
                f"{flag} {root}: cannot write {_written(exc, root)}: {exc.strerror or exc}; "
                f"{_stored(root, specs)} of {total} runs are stored there: make room and "
                "rerun with --resume to continue"
            ) from exc
    runs = sum(len(r) for r in _coverage(docs).values())
    return Outcome(db, tuple(merged), crashes, died, time.perf_counter() - t0, runs, resumed)


def _execute(
    todo: list[dict[str, Any]],
    store: Any,
    progress: Progress,
    jobs: int,
    scheduler: str | None,
    stream: TextIO | None,
) -> dict[str, int]:
    """Run ``todo`` on Dask; returns the jobs whose worker died, per planner label."""
    from detumbler_bench import engine

    with engine.connect(jobs, scheduler) as eng:
        if stream is not None:
            where = f"scheduler {scheduler}" if scheduler else f"local cluster of {jobs} workers"
            shown = f", dashboard {eng.dashboard}" if eng.dashboard else ""
            stream.write(f"running on {where}{shown}\n")
        progress.update(force=True)
        return engine.run_jobs(eng, todo, store, progress)


def _stored(root: Path, specs: list[dict[str, Any]]) -> int:
    """Runs of ``specs`` stored in folder ``root`` (what a resume keeps), counted from the disk."""
    return sum(map(len, _coverage(_belonging(folder.finished_jobs(root), specs)).values()))


def _written(exc: OSError, root: Path) -> str:
    """The file an ``OSError`` names, relative to ``root`` where it lies inside."""
    name = exc.filename
    if not name:
        return "the results"
    try:
        return str(Path(os.fsdecode(name)).relative_to(root))
    except ValueError:
        return os.fsdecode(name)


def _belonging(docs: dict[str, dict[str, Any]], specs: list[dict[str, Any]]) -> dict[str, Any]:
    """The stored jobs that are runs of ``specs`` (a later plan's folder may hold others)."""
    planned = {_key(s): set(tasks.runs_of(s)) for s in specs}
    out = {}
    for job, doc in docs.items():
        spec = doc.get("spec", {})
        try:
            runs = set(tasks.runs_of(spec))
            ok = runs <= planned.get(_key(spec), set()) and doc.get("status") in ("ok", "crash")
        except (KeyError, TypeError, ValueError):
            ok = False
        if ok:
            out[job] = doc
    return out


def build(
    root: Path,
    variants: Sequence[Variant],
    docs: dict[str, dict[str, Any]],
    database: str,
    record: folder.Record | None = None,
) -> tuple[list[Path], Path, dict[str, int]]:
    """Rebuild merged logs, database and report in ``root`` from the stored jobs.

    Everything is made in a hidden folder inside ``root``, then moved into
    place file by file (by rename), the report last. With ``record``, the
    marker lists the hidden folder before it is made and each file before
    it is moved into place.

    Returns:
        The merged logs, the database, crashed runs per planner label.

    Raises:
        BenchmarkError: a query of which every run crashed.
    """
    from detumbler_bench import report

    record = record or folder.Record.of(root, {})
    tmp = root / f".build-{os.getpid()}-{secrets.token_hex(4)}"
    record.building.add(tmp.name)
    record.write()
    tmp.mkdir()
    try:
        merged: list[Path] = []
        crashes: dict[str, int] = {}
        for v in variants:
            files, counts = _merge(tmp, v, docs)
            merged += files
            for label, n in counts.items():
                crashes[label] = crashes.get(label, 0) + n
        db = tmp / f"{database}.db"
        _statistics(db, merged)
        for v in variants:
            _add_progress(db, v, docs)
        written = report.write(db, tmp, variants, crashes)
        names = [p.name for p in [*merged, db, *written]]
        record.add(names)
        folder.publish(root, tmp, names)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        record.building.discard(tmp.name)
    return [root / p.name for p in merged], root / db.name, crashes


def _ordered(v: Variant, docs: dict[str, dict[str, Any]], q: int) -> list[dict[str, Any]]:
    """The finished jobs of query ``q`` of ``v``, by planner order then first run, no overlap."""
    labels = [p[0] for p in v.planners]
    mine = [d for d in docs.values() if d["spec"]["name"] == v.name and _key(d["spec"])[1] == q]
    mine.sort(key=lambda d: (labels.index(d["spec"]["label"]), int(d["spec"]["run_offset"])))
    out: list[dict[str, Any]] = []
    seen: set[tuple[str, int]] = set()
    for d in mine:
        runs = {(d["spec"]["label"], k) for k in tasks.runs_of(d["spec"])}
        if runs & seen:
            log.warning("skipping job %s: its runs are stored twice", tasks.job_id(d["spec"]))
            continue
        seen |= runs
        out.append(d)
    return out


def _merge(
    tmp: Path, v: Variant, docs: dict[str, dict[str, Any]]
) -> tuple[list[Path], dict[str, int]]:
    labels = [p[0] for p in v.planners]
    out, total = [], dict.fromkeys(labels, 0)
    for q in range(v.experiment.queries):
        jobs = _ordered(v, docs, q)
        parsed = [logs.parse_text(d["log"], tasks.job_id(d["spec"])) for d in jobs if _ok(d)]
        counts = dict.fromkeys(labels, 0)
        for d in jobs:
            if not _ok(d):
                counts[d["spec"]["label"]] += 1
        if not parsed:
            raise BenchmarkError(f"{v.name} query {q}: every run crashed or none finished")
        path = tmp / f"{v.name}-q{q:02d}.log"
        path.write_text(logs.merge(parsed, counts, labels, seed=v.experiment.seed).text())
        out.append(path)
        for label, n in counts.items():
            total[label] += n
    return out, {k: n for k, n in total.items() if n}


def _ok(doc: dict[str, Any]) -> bool:
    return doc.get("status") == "ok"


def _statistics(database: Path, merged: list[Path]) -> None:
    """Run OMPL's ``ompl_benchmark_statistics`` on the merged logs."""
    script = shutil.which("ompl_benchmark_statistics", path=str(Path(sys.executable).parent))
    cmd = [script] if script else [sys.executable, "-m", "ompl.ompl_benchmark_statistics"]
    cmd += ["-d", str(database), *map(str, merged)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0 or not database.exists():
        last = [ln for ln in done.stderr.splitlines() if ln.strip()][-1:] or ["no message"]
        raise BenchmarkError(f"ompl_benchmark_statistics failed: {last[0][:500]}")


def _planner_configs(planners: Sequence[str] | None) -> list[PlannerConfig]:
    """(label, registry name, settings) of the planners to run.

    Raises:
        InvalidInputError: a name that is neither a label of
            :data:`experiments.PLANNERS` nor a registered planner.
    """
    configs = list(experiments.PLANNERS)
    if planners is None:
        return configs
    if isinstance(planners, str) or not planners:
        raise InvalidInputError(
            f"planners must be a non-empty list of names, got {_shown(planners)}"
        )
    labels = [c[0] for c in configs]
    if any(p not in labels for p in planners):  # the registry's scan only when needed
        known = list(dict.fromkeys(labels + list(available_planners())))
        for p in planners:
            if p not in known:
                raise InvalidInputError(f"unknown planner {_shown(p)}; valid: {', '.join(known)}")
    chosen = [c for c in configs if c[0] in planners]
    return chosen + [(p, p, {}) for p in dict.fromkeys(planners) if p not in labels]


def _add_progress(database: Path, v: Variant, docs: dict[str, dict[str, Any]]) -> int:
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
        for q in range(v.experiment.queries):
            jobs = [d for d in _ordered(v, docs, q) if _ok(d)]
            # Planners that report their own solution time and cost (detumbler's
            # adapters: OMPL 2.0.1's bindings cannot record progress properties).
            labels = sorted({d["spec"]["label"] for d in jobs if d["side"].get("reports_progress")})
            for label in labels:
                records = [
                    r for d in jobs if d["spec"]["label"] == label for r in d["side"]["runs"]
                ]
                runs = con.execute(
                    "SELECT runs.id, runs.time FROM runs"
                    " JOIN experiments e ON runs.experimentid = e.id"
                    " JOIN plannerConfigs p ON runs.plannerid = p.id"
                    " WHERE e.name = ? AND p.name = ? ORDER BY runs.id",
                    (f"{v.name}-q{q:02d}", f"geometric_{label}"),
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
    mode: str = "new",
    scheduler: str | None = None,
) -> Outcome:
    """Run experiment ``name`` and write logs, database and report into ``out/NAME/``.

    Args:
        name: an experiment of :data:`experiments.EXPERIMENTS`.
        runs: runs per planner and query (see :func:`make_variant`).
        time_limit: per run [s].
        samples: sample count N of the FMT family.
        quick: the experiment's quick settings.
        planners: planner labels or registered names (all of the experiment's if None).
        out: output folder; ``out/NAME/`` receives the files.
        jobs: worker processes of the embedded Dask cluster.
        stream: where progress goes (``None``: nowhere).
        crash_at: fault injection for tests, see :func:`run_variants`.
        mode: ``"new"``, ``"resume"`` or ``"overwrite"``, see :func:`run_variants`.
        scheduler: a Dask scheduler's address (``None``: the embedded cluster).

    Returns:
        An :class:`Outcome`.

    Raises:
        InvalidInputError: unknown experiment or planner, bad numbers, a
            refused folder.
        BenchmarkInterrupted: Ctrl-C (finished runs kept for ``resume``).
    """
    variant = make_variant(name, runs, time_limit, samples, quick, planners)
    return run_variants(
        [variant],
        Path(out) / variant.name,
        variant.name,
        mode=mode,
        jobs=jobs,
        scheduler=scheduler,
        stream=stream,
        crash_at=crash_at,
    )
