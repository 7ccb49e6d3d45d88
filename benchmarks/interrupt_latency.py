"""Ctrl-C on `detumbler benchmark`: seconds from SIGINT to exit, and leftover workers.

Runs ``detumbler benchmark paper-random --quick --jobs J`` (anytime planners
at 1 s per run, so workers are busy) ``--repeats`` times; once the first job
is stored, sends SIGINT and measures the time until the command has exited,
its exit status, its last stderr line, and which of its child processes (the
embedded cluster's workers) are still running 0.5 s later.

    python benchmarks/interrupt_latency.py --repeats 5
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil  # distributed's dependency

REPO = Path(__file__).resolve().parents[1]


def descendants(pid: int) -> list[int]:
    """Process ids below ``pid``."""
    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def running(pid: int) -> bool:
    """True when ``pid`` exists and is not a zombie."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def once(jobs: int) -> tuple[float, int, str, int]:
    """(seconds to exit, exit status, last stderr line, workers left running)."""
    out = Path(tempfile.mkdtemp(prefix="interrupt-"))
    env = {**os.environ, "PYTHONPATH": f"{REPO / 'src'}{os.pathsep}{REPO / 'plugins'}"}
    cmd = [sys.executable, "-m", "detumbler", "benchmark", "paper-random", "--quick"]
    cmd += ["--out", str(out), "--jobs", str(jobs), "--planners", "RRTstar", "PRMstar"]
    cmd += ["--time-limit", "1"]
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)
    runs = out / "paper-random" / "runs"
    while not (runs.is_dir() and any(runs.glob("*.json"))):
        time.sleep(0.05)
    kids = descendants(proc.pid)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read() if proc.stderr else ""
    code = proc.wait()
    seconds = time.perf_counter() - t0
    time.sleep(0.5)
    left = sum(running(k) for k in kids)
    return seconds, code, (err.strip().splitlines() or [""])[-1], left


def main() -> None:
    """Interrupt ``--repeats`` runs; print each and the median seconds."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args()
    times = []
    for _ in range(args.repeats):
        seconds, code, line, left = once(args.jobs)
        times.append(seconds)
        print(f"{seconds:.2f} s, exit {code}, {left} processes left: {line}", flush=True)
    print(f"median {statistics.median(times):.2f} s, max {max(times):.2f} s of {len(times)}")


if __name__ == "__main__":
    main()
