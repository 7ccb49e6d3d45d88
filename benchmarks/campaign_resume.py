"""A campaign through a separately started Dask scheduler, killed half-way and resumed.

Starts ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1
(random port), runs ``detumbler campaign FILE --scheduler ADDRESS`` until
half of its runs are stored, kills it with SIGKILL (the worst case: no
cleanup at all), runs it again with ``--resume``, and counts the database's
runs per (query, planner) against the plan: total, duplicated and lost runs.
Prints the wall times of both parts.

    python benchmarks/campaign_resume.py benchmarks/campaigns/resume-1000.toml
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _env() -> dict[str, str]:
    paths = [str(REPO / "src"), str(REPO / "plugins"), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}
    # What the README asks of a scheduler for detumbler (see engine.DASK_CONFIG).
    env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = "0"
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    return env


def start_cluster(work: Path, workers: int = 2) -> tuple[str, list[subprocess.Popen[bytes]]]:
    """A scheduler and ``workers`` worker processes; returns its address and the processes."""
    file = work / "scheduler.json"
    log = open(work / "cluster.log", "wb")  # noqa: SIM115 - lives as long as the processes
    cmd = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
    cmd += ["--port", "0", "--no-dashboard", "--scheduler-file", str(file)]
    procs = [subprocess.Popen(cmd, env=_env(), stdout=log, stderr=log, cwd=work)]
    while not file.exists():
        time.sleep(0.1)
    address = json.loads(file.read_text())["address"]
    for _ in range(workers):
        cmd = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1"]
        cmd += ["--no-dashboard", "--host", "127.0.0.1"]
        procs.append(subprocess.Popen(cmd, env=_env(), stdout=log, stderr=log, cwd=work))
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(workers, timeout=120)
    return address, procs


def campaign(file: Path, out: Path, address: str, resume: bool) -> subprocess.Popen[bytes]:
    """``detumbler campaign`` as a child process."""
    cmd = [sys.executable, "-m", "detumbler", "campaign", str(file), "--out", str(out)]
    cmd += ["--scheduler", address] + (["--resume"] if resume else [])
    return subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def stored_runs(out: Path) -> int:
    """Runs in the finished-job files of the results folder."""
    total = 0
    for path in (out / "runs").glob("*.json"):
        try:
            total += int(json.loads(path.read_text())["spec"]["runs"])
        except (OSError, ValueError, KeyError):
            continue
    return total


def count(database: Path, plan: dict[str, int]) -> tuple[int, int, int]:
    """(runs, duplicated, lost) of the database against ``plan`` ((query, planner) -> runs)."""
    con = sqlite3.connect(database)
    try:
        found = dict(
            con.execute(
                "SELECT e.name || '/' || p.name, COUNT(*) FROM runs"
                " JOIN experiments e ON runs.experimentid = e.id"
                " JOIN plannerConfigs p ON runs.plannerid = p.id GROUP BY e.id, p.id"
            ).fetchall()
        )
    finally:
        con.close()
    dup = sum(max(0, found.get(k, 0) - n) for k, n in plan.items())
    dup += sum(n for k, n in found.items() if k not in plan)
    lost = sum(max(0, n - found.get(k, 0)) for k, n in plan.items())
    return sum(found.values()), dup, lost


def main() -> None:
    """Run, kill half-way, resume; print runs, duplicates, lost runs and times."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", type=Path)
    p.add_argument("--fraction", type=float, default=0.5, help="kill after this share of runs")
    args = p.parse_args()
    sys.path[:0] = [str(REPO / "src"), str(REPO / "plugins")]
    from detumbler_bench.campaign import load

    name, variants = load(args.file)
    plan = {
        f"{v.name}-q{q:02d}/geometric_{label}": v.experiment.runs
        for v in variants
        for q in range(v.experiment.queries)
        for label, _, _ in v.planners
    }
    total = sum(plan.values())
    work = Path(tempfile.mkdtemp(prefix="campaign-resume-"))
    out = work / name
    address, procs = start_cluster(work)
    try:
        t0 = time.perf_counter()
        first = campaign(args.file, out, address, resume=False)
        while stored_runs(out) < args.fraction * total and first.poll() is None:
            time.sleep(0.05)
        first.send_signal(signal.SIGKILL)
        first.wait()
        t1 = time.perf_counter()
        kept = stored_runs(out)
        second = campaign(args.file, out, address, resume=True)
        _, err = second.communicate()
        t2 = time.perf_counter()
        if second.returncode != 0:
            raise SystemExit(f"resume failed ({second.returncode}): {err.decode()[-2000:]}")
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            proc.wait()
    runs, dup, lost = count(out / f"{name}.db", plan)
    print(f"campaign {args.file}: {total} runs planned; scheduler {address}, 2 workers")
    print(f"killed (SIGKILL) after {t1 - t0:.1f} s with {kept} runs stored")
    print(f"resumed: {t2 - t1:.1f} s; database: {runs} runs, {dup} duplicated, {lost} lost")
    print(f"folder: {out}")


if __name__ == "__main__":
    main()
