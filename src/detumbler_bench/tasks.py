"""Benchmark jobs as Dask tasks: what a job is, and the task a worker runs.

A job is one (experiment, query, planner, chunk of runs). Its spec is a
JSON-able dict, the same one :func:`detumbler_bench.worker.run_job`
reads; :func:`execute` runs it in the worker process and returns the OMPL
log and side file as text, so workers on other machines need no shared
folder with the command.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any

_SAFE = re.compile(r"[^\w.+-]")


def job_id(spec: dict[str, Any]) -> str:
    """A file name for the job: variant, query, planner label and run range."""
    first = int(spec["run_offset"])
    last = first + int(spec["runs"]) - 1
    (q,) = spec["queries"]
    parts = (spec["name"], f"q{q:02d}", spec["label"], f"r{first:04d}-{last:04d}")
    return "__".join(_SAFE.sub("_", str(p)) for p in parts)


def runs_of(spec: dict[str, Any]) -> list[int]:
    """The run indices a job covers."""
    return list(range(int(spec["run_offset"]), int(spec["run_offset"]) + int(spec["runs"])))


def split(spec: dict[str, Any], runs: list[int] | None = None) -> list[dict[str, Any]]:
    """The job as one job per run (``runs``: only those), for a retry after a crash."""
    wanted = runs_of(spec) if runs is None else runs
    return [dict(spec, runs=1, run_offset=k) for k in wanted]


def execute(spec: dict[str, Any]) -> dict[str, Any]:
    """Run one job in this (worker) process; the Dask task.

    Returns:
        ``{"spec": spec, "status": "ok", "log": OMPL log text, "side": side
        file}`` where the side file is what the worker writes beside the log
        (``{"runs": [...], "reports_progress": bool, ...}``).
    """
    from detumbler_bench import worker

    _remove_leftovers()
    worker.prepare(spec)
    # A planner that never returns would hold its worker for ever: past the
    # job's time bound (counted from here, after the per-process set-up) the
    # process is killed, like a crash (rerun one run per task, then logged
    # with status Crash).
    watchdog = threading.Timer(timeout(spec), _kill_self, args=(job_id(spec),))
    watchdog.daemon = True
    watchdog.start()
    try:
        with tempfile.TemporaryDirectory(prefix=f"detumbler-job-{os.getpid()}-") as tmp:
            log = Path(tmp) / "job.log"
            worker.run_job(dict(spec, logs=[str(log)]))
            side_path = Path(str(log) + ".json")
            side = json.loads(side_path.read_text()) if side_path.exists() else {"runs": []}
            return {"spec": spec, "status": "ok", "log": log.read_text(), "side": side}
    finally:
        watchdog.cancel()


def timeout(spec: dict[str, Any]) -> float:
    """The job's time bound [s], from the end of :func:`worker.prepare` on.

    ``spec["timeout"]`` if given, else 60 s + 3 x runs x time limit.
    """
    if spec.get("timeout") is not None:
        return float(spec["timeout"])
    return 60.0 + 3.0 * int(spec["runs"]) * float(spec["time_limit"])


def _kill_self(job: str) -> None:
    sys.stderr.write(f"detumbler: job {job} passed its time bound; killing its worker\n")
    sys.stderr.flush()
    os.kill(os.getpid(), signal.SIGKILL)


def _remove_leftovers() -> None:
    """Remove the job folders of worker processes that died (a crash skips their cleanup)."""
    for path in Path(tempfile.gettempdir()).glob("detumbler-job-*-*"):
        try:
            pid = int(path.name.split("-")[2])
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(path, ignore_errors=True)
        except (ValueError, OSError):
            continue


def crashed(spec: dict[str, Any], reason: str) -> dict[str, Any]:
    """The stored result of a one-run job whose run killed its worker again."""
    return {"spec": spec, "status": "crash", "reason": reason}
