"""The runner on Dask: embedded cluster, crash isolation, resume, a separate scheduler."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from detumbler_bench import folder, logs
from detumbler_bench.campaign import parse
from detumbler_bench.runner import (
    BenchmarkInterrupted,
    make_variant,
    run_experiment,
    run_variants,
)

pytestmark = pytest.mark.slow  # Dask clusters of worker processes

#: Safety net of every wait on a process or a cluster [s]: only a hang reaches it, so
#: it is far above what any step takes even with the machine fully loaded.
PATIENCE = 300


def _rows(db: Path) -> list[tuple[str, str, int, float | None, int]]:
    """(query, planner, solved, solution length, status) of every run, in order."""
    con = sqlite3.connect(db)
    try:
        return con.execute(
            "SELECT e.name, p.name, runs.solved, runs.solution_length, runs.status FROM runs"
            " JOIN experiments e ON runs.experimentid = e.id"
            " JOIN plannerConfigs p ON runs.plannerid = p.id ORDER BY e.name, p.name, runs.id"
        ).fetchall()
    finally:
        con.close()


def _crash_rows(db: Path) -> dict[str, tuple[int, int]]:
    """Per planner: (runs, runs with status Crash)."""
    out: dict[str, tuple[int, int]] = {}
    for _, planner, _, _, status in _rows(db):
        n, c = out.get(planner.removeprefix("geometric_"), (0, 0))
        out[planner.removeprefix("geometric_")] = (n + 1, c + (status == 7))
    return out


def test_a_planner_that_aborts_costs_only_its_run(tmp_path: Path, aborting_planner: Path) -> None:
    # Run 0 must plan, so a time limit no loaded machine reaches (quick's 0.05 s may not).
    outcome = run_experiment(
        "paper",
        quick=True,
        time_limit=600.0,
        out=tmp_path,
        jobs=2,
        planners=["AbortingFMT", "BFMT"],
    )
    # Quick: 2 runs; run 1 aborts its worker, in the job of both runs and alone again.
    assert outcome.worker_crashes == {"AbortingFMT": 1}
    assert outcome.crashes == {"AbortingFMT": 1}
    assert _crash_rows(outcome.database) == {"AbortingFMT": (2, 1), "BFMT": (2, 0)}
    merged = logs.parse(outcome.logs[0])
    block = next(b for b in merged.planners if b.name == "geometric_AbortingFMT")
    solved = [p.rsplit(" ", 1)[0] for p in block.properties].index("solved")
    assert [run.split("; ")[solved] for run in block.runs] == ["1", "0"]  # run 0 planned


CAMPAIGN = {
    "name": "tiny",
    # A time limit no loaded machine reaches: the databases compare planners' answers.
    "defaults": {"quick": True, "time_limit": 600.0, "planners": ["BiFMTstar", "BFMT"]},
    "experiments": [
        {"experiment": "paper", "samples": [100, 200]},
        {"experiment": "paper-random", "runs": 1},
    ],
}


def test_a_resumed_campaign_gives_the_uninterrupted_database(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    name, variants = parse(CAMPAIGN, "tiny")
    assert [v.name for v in variants] == ["paper-N100", "paper-N200", "paper-random"]
    whole = run_variants(variants, tmp_path / "whole", name, jobs=2)
    # 2 x (1 query x 2 planners x 2 runs) + 3 queries x 2 planners x 1 run
    assert whole.runs == 14 and len(_rows(whole.database)) == 14

    stored = folder.store_job
    calls = []

    def store_then_stop(root: Path, job: str, doc: dict, record: folder.Record) -> None:
        stored(root, job, doc, record)
        calls.append(job)
        if len(calls) == 3:
            raise KeyboardInterrupt  # Ctrl-C after the third finished job

    monkeypatch.setattr(folder, "store_job", store_then_stop)
    with pytest.raises(BenchmarkInterrupted) as info:
        run_variants(variants, tmp_path / "cut", name, jobs=2)
    assert 0 < info.value.finished < 14 and info.value.total == 14
    assert "rerun with --resume" in str(info.value)
    assert len(list((tmp_path / "cut" / "runs").glob("*.json"))) == 3
    assert not (tmp_path / "cut" / "tiny.db").exists()
    monkeypatch.setattr(folder, "store_job", stored)
    resumed = run_variants(variants, tmp_path / "cut", name, mode="resume", jobs=2)
    assert resumed.resumed == info.value.finished and resumed.runs == 14
    # Deterministic planners, seeded per run: the same rows, none twice, none lost.
    assert _rows(resumed.database) == _rows(whole.database)


#: Grace a ``dask worker`` or ``dask scheduler`` of the fixture gets after SIGTERM before
#: it is killed [s]; the tests are over by then, so a kill loses nothing.
GRACE = 30


@dataclass
class Scheduler:
    """A ``dask scheduler`` process the :func:`scheduler` fixture started."""

    address: str
    process: subprocess.Popen[bytes]
    log: Path

    def check_alive(self) -> None:
        """Fail at once, with the scheduler's log, if the scheduler process has ended."""
        code = self.process.poll()
        if code is not None:
            tail = self.log.read_text(errors="replace")[-3000:] if self.log.exists() else ""
            raise AssertionError(f"the dask scheduler exited with status {code}; its log:\n{tail}")


def _start(cmd: list[str], env: dict[str, str], cwd: Path, log: Path) -> subprocess.Popen[bytes]:
    """Start ``cmd`` in a session of its own (so a kill takes its children), stderr to ``log``."""
    with log.open("wb") as err:
        return subprocess.Popen(
            cmd, env=env, stdout=subprocess.DEVNULL, stderr=err, cwd=cwd, start_new_session=True
        )


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM to ``proc`` (as a user stops it), then SIGKILL to what is left of its group.

    The kill comes after :data:`GRACE` seconds, or at once when ``proc`` has
    ended: a nanny killed by the grace's end leaves its worker process behind.
    """
    proc.terminate()
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=GRACE)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.fixture
def scheduler(tmp_path: Path, aborting_planner: Path) -> Iterator[Scheduler]:
    """A ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (random port).

    The workers are stopped before the scheduler: a worker whose process its
    nanny is restarting (a planner aborted it) needs the scheduler to end; with
    both stopped at once such a worker waited for the gone scheduler until the
    teardown's safety net killed it.
    """
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    file = tmp_path / "scheduler.json"
    cli = [sys.executable, "-m"]
    log = tmp_path / "scheduler.log"
    process = _start(
        [*cli, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(file)],
        env, tmp_path, log,
    )  # fmt: skip
    workers: list[subprocess.Popen[bytes]] = []
    try:
        deadline = time.monotonic() + PATIENCE
        address = None
        while address is None:
            Scheduler("", process, log).check_alive()
            assert time.monotonic() < deadline, "the dask scheduler wrote no scheduler file"
            with contextlib.suppress(OSError, ValueError, KeyError):  # not yet, or half written
                address = json.loads(file.read_text())["address"]
            time.sleep(0.1)
        sched = Scheduler(address, process, log)
        for i in range(2):
            workers.append(
                _start(
                    [*cli, "distributed.cli.dask_worker", sched.address, "--nthreads", "1",
                     "--no-dashboard", "--host", "127.0.0.1"],
                    env, tmp_path, tmp_path / f"worker{i}.log",
                )
            )  # fmt: skip
        from distributed import Client

        with Client(sched.address, timeout=f"{PATIENCE}s") as client:
            while len(client.scheduler_info()["workers"]) < 2:
                sched.check_alive()
                assert time.monotonic() < deadline, "the two dask workers did not join"
                time.sleep(0.1)
        yield sched
    finally:
        for worker in workers:
            worker.terminate()  # both at once; _stop waits for each
        for worker in workers:
            _stop(worker)
        _stop(process)


def test_a_separately_started_scheduler_runs_the_jobs(tmp_path: Path, scheduler: Scheduler) -> None:
    assert re.fullmatch(r"tcp://127\.0\.0\.1:\d+", scheduler.address)
    outcome = run_experiment(
        "paper",
        quick=True,
        out=tmp_path / "out",
        scheduler=scheduler.address,
        planners=["AbortingFMT", "BiFMTstar", "RRTConnect"],
    )
    assert _crash_rows(outcome.database) == {
        "AbortingFMT": (2, 1),
        "BiFMTstar": (2, 0),
        "RRTConnect": (2, 0),
    }
    assert (outcome.database.parent / "results.md").exists()


def _running(pid: int) -> bool:
    """True when process ``pid`` exists and is not a zombie."""
    import psutil  # distributed's dependency

    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _interrupted(
    tmp_path: Path, scheduler: Scheduler | None = None
) -> tuple[subprocess.Popen[str], Path]:
    """`detumbler benchmark` with busy workers, once its first job is stored.

    With ``scheduler`` it runs there (``--scheduler``) and fails at once if that ends.
    """
    repo = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": f"{repo / 'src'}{os.pathsep}{repo / 'plugins'}"}
    cmd = [sys.executable, "-m", "detumbler", "benchmark", "paper-random", "--quick",
           "--out", str(tmp_path), "--jobs", "2", "--planners", "RRTstar", "PRMstar",
           "--time-limit", "4"]  # fmt: skip
    if scheduler is not None:
        cmd += ["--scheduler", scheduler.address]
    # Ctrl-C as in a terminal, even where this test runs as a background job (SIGINT ignored)
    proc = subprocess.Popen(
        cmd, env=env, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    runs = tmp_path / "paper-random" / "runs"
    deadline = time.monotonic() + PATIENCE
    while not (runs.is_dir() and any(runs.glob("*.json"))):
        if scheduler is not None and scheduler.process.poll() is not None:
            proc.kill()
            scheduler.check_alive()
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"no job finished: {proc.communicate()[1]}")
        time.sleep(0.1)
    return proc, runs


def _finish(proc: subprocess.Popen[str], scheduler: Scheduler | None = None) -> tuple[int, str]:
    """Wait for ``proc`` to end; its exit status and stderr. Fails at once if the scheduler ends."""
    deadline = time.monotonic() + PATIENCE
    while True:
        try:
            _, err = proc.communicate(timeout=1.0)
            return proc.returncode, err
        except subprocess.TimeoutExpired:
            if scheduler is not None:
                scheduler.check_alive()
            assert time.monotonic() < deadline, "the benchmark did not end after Ctrl-C"


LAST_LINE = (
    r"detumbler benchmark: interrupted: (\d+) of 12 runs finished; "
    r"rerun with --resume to continue"
)


def test_ctrl_c_cancels_our_tasks_on_a_separate_scheduler(
    tmp_path: Path, scheduler: Scheduler
) -> None:
    from distributed import Client

    proc, runs = _interrupted(tmp_path, scheduler)
    try:
        proc.send_signal(signal.SIGINT)
        code, err = _finish(proc, scheduler)
        assert code == 130
    finally:
        proc.kill()
        proc.wait()
    assert re.fullmatch(LAST_LINE, err.strip().splitlines()[-1]), err

    def ours(dask_scheduler: object) -> list[str]:
        tasks = dask_scheduler.tasks  # type: ignore[attr-defined]
        return [str(k) for k in tasks if str(k).startswith("detumbler-")]

    scheduler.check_alive()
    with Client(scheduler.address, timeout=f"{PATIENCE}s") as client:
        deadline = time.monotonic() + PATIENCE
        while client.run_on_scheduler(ours) and time.monotonic() < deadline:
            scheduler.check_alive()
            time.sleep(0.2)
        assert client.run_on_scheduler(ours) == []  # the scheduler holds none of our tasks


def test_ctrl_c_stops_the_workers_and_says_how_to_resume(tmp_path: Path) -> None:
    import psutil

    proc, runs = _interrupted(tmp_path)
    try:
        workers = [p.pid for p in psutil.Process(proc.pid).children(recursive=True)]
        assert len(workers) >= 2
        proc.send_signal(signal.SIGINT)
        code, err = _finish(proc)
        assert code == 130
    finally:
        proc.kill()
        proc.wait()
    lines = err.strip().splitlines()
    match = re.fullmatch(LAST_LINE, lines[-1])
    assert match, err
    assert int(match.group(1)) == 2 * len(list(runs.glob("*.json")))  # 2 runs a job
    assert "Traceback" not in err
    deadline = time.monotonic() + PATIENCE  # the workers leave after the command
    while [pid for pid in workers if _running(pid)] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert [pid for pid in workers if _running(pid)] == []
    assert not (tmp_path / "paper-random" / folder.LOCK).exists()


def test_a_planner_that_hangs_is_stopped_at_the_jobs_time_bound(
    tmp_path: Path, aborting_planner: Path
) -> None:
    outcome = run_variants(
        [make_variant("paper", quick=True, planners=["HangingFMT"])],
        tmp_path / "paper",
        "paper",
        jobs=2,
        job_timeout=6.0,  # a quick job takes well under a second
    )
    # The job of both runs is killed at 6 s, then run 1 alone again.
    assert outcome.worker_crashes == {"HangingFMT": 1}
    assert _crash_rows(outcome.database) == {"HangingFMT": (2, 1)}
