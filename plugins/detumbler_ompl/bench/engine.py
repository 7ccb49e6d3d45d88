"""Running benchmark jobs on Dask: an embedded local cluster or an existing scheduler.

Each job (:mod:`detumbler_ompl.bench.tasks`) is one Dask task. The embedded
cluster is a ``LocalCluster`` of worker processes with one thread each, so
runs never share a process's time. A planner that kills its worker process
(a segfault, an abort) costs that worker only: its nanny starts a new one,
Dask reports the task as ``KilledWorker``, and the job is submitted again as
one task per run; a run that kills its worker again is stored as a crash
(logged with OMPL's status ``Crash``). With ``allowed-failures = 0`` and a
worker saturation of 1 (set for the embedded cluster; see the README for a
separately started scheduler) a task is not retried by Dask itself and a
worker holds only the task it runs, so no innocent task is blamed for a crash.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import signal
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from detumbler.errors import InvalidInputError
from detumbler_ompl.bench import tasks
from detumbler_ompl.bench.progress import Progress

log = logging.getLogger(__name__)

#: Dask settings of the embedded cluster (also what the README asks of a scheduler).
DASK_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
}

#: Environment variable naming a scheduler (``tcp://host:8786``), as ``--scheduler``.
SCHEDULER_ENV = "DETUMBLER_SCHEDULER"


@dataclass
class Engine:
    """A Dask client and, for the embedded cluster, the cluster it owns."""

    client: Any
    cluster: Any | None
    dashboard: str | None

    def stop_now(self) -> None:
        """Stop at once (Ctrl-C): kill our worker processes, or cancel our tasks."""
        if self.cluster is not None:
            for nanny in list(self.cluster.workers.values()):
                pid = getattr(getattr(nanny, "process", None), "pid", None)
                if pid:
                    with contextlib.suppress(OSError):
                        os.kill(pid, signal.SIGKILL)


def _has_dashboard() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


@contextlib.contextmanager
def connect(jobs: int, scheduler: str | None = None) -> Iterator[Engine]:
    """A Dask client on an embedded cluster of ``jobs`` workers, or on ``scheduler``.

    Args:
        jobs: worker processes of the embedded cluster (ignored with ``scheduler``).
        scheduler: address of a running scheduler (``tcp://host:8786``);
            ``None``: the embedded cluster.

    Yields:
        An :class:`Engine`; on leaving, the client is closed and the embedded
        cluster shut down (its worker processes end with it).

    Raises:
        InvalidInputError: ``scheduler`` cannot be reached.
    """
    import dask
    from distributed import Client, LocalCluster

    # distributed configures its loggers at import (INFO); the scheduler and
    # nannies of the embedded cluster run in this process, and what they say
    # (workers restarted, connections closed) is ours to report.
    for name in ("distributed", "bokeh", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    quiet = {"distributed.logging.distributed": "error"}
    if scheduler:
        try:
            with dask.config.set(quiet):
                client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InvalidInputError(
                f"--scheduler {scheduler}: cannot connect: {exc}; start one with "
                "`dask scheduler`, or leave --scheduler out for the embedded cluster"
            ) from exc
        engine = Engine(client, None, _link(client))
        try:
            yield engine
        finally:
            client.close(timeout=2)
        return
    with dask.config.set({**DASK_CONFIG, **quiet}):
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # a free port; a link is printed only with bokeh
            silence_logs=logging.CRITICAL,
        )
        try:
            client = Client(cluster)
        except BaseException:
            cluster.close(timeout=2)
            raise
    engine = Engine(client, cluster, _link(client) if _has_dashboard() else None)
    try:
        yield engine
    finally:
        with contextlib.suppress(Exception):
            client.close(timeout=2)
        with contextlib.suppress(Exception):
            cluster.close(timeout=2)


def _link(client: Any) -> str | None:
    """The dashboard's address, if the scheduler serves one (it needs bokeh)."""
    try:
        if "dashboard" not in client.scheduler_info().get("services", {}):
            return None
        return str(client.dashboard_link)
    except Exception:  # an old scheduler without the info
        return None


def run_jobs(
    engine: Engine,
    specs: list[dict[str, Any]],
    on_result: Callable[[dict[str, Any]], None],
    progress: Progress,
) -> dict[str, int]:
    """Run every job on ``engine``; ``on_result`` gets each result as it arrives.

    A job whose task killed its worker is run again one task per run; a
    one-run job that kills its worker (again) gives a :func:`tasks.crashed`
    result. Any other error of a task is logged and handled the same way.

    Returns:
        Jobs of several runs whose worker died, per planner label.

    Raises:
        KeyboardInterrupt: Ctrl-C; the pending tasks are cancelled (and, on
            the embedded cluster, the workers killed) before it propagates.
    """
    from distributed import wait

    client = engine.client
    pending: dict[Any, dict[str, Any]] = {}
    died: dict[str, int] = {}
    token = secrets.token_hex(4)  # keys of this run only, on a shared scheduler too

    def submit(spec: dict[str, Any]) -> None:
        key = f"detumbler-{token}-{tasks.job_id(spec)}"
        pending[client.submit(tasks.execute, spec, key=key, pure=False)] = spec

    try:
        for spec in specs:
            submit(spec)
        while pending:
            try:
                done, _ = wait(list(pending), timeout=1.0, return_when="FIRST_COMPLETED")
            except TimeoutError:
                progress.update()
                continue
            for fut in done:
                spec = pending.pop(fut)
                if fut.status == "finished":
                    on_result(fut.result())
                    progress.update(int(spec["runs"]))
                elif fut.status == "cancelled":
                    raise KeyboardInterrupt  # cancelled from outside (scheduler shut down)
                else:
                    exc = fut.exception()
                    if int(spec["runs"]) > 1:
                        log.warning(
                            "job %s died (%r); rerunning it one run per task",
                            tasks.job_id(spec),
                            exc,
                        )
                        died[spec["label"]] = died.get(spec["label"], 0) + 1
                        for single in tasks.split(spec):
                            submit(single)
                    else:
                        log.warning(
                            "run %s died (%r): recorded as a crash", tasks.job_id(spec), exc
                        )
                        on_result(tasks.crashed(spec, repr(exc)))
                        progress.update(1, failed=1)
                fut.release()
    except BaseException:
        engine.stop_now()
        with contextlib.suppress(Exception):
            client.cancel(list(pending), force=True)
        raise
    return died
