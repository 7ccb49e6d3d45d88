"""Running benchmark jobs on Dask: an embedded local cluster or an existing scheduler.

Each job (:mod:`detumbler_bench.tasks`) is one Dask task. The embedded
cluster is a ``LocalCluster`` of worker processes with one thread each, so
runs never share a process's time. A planner that kills its worker process
(a segfault, an abort) costs that worker only: its nanny starts a new one,
Dask reports the task as ``KilledWorker``, and the job is submitted again as
one task per run; a run that kills its worker again is stored as a crash
(logged with OMPL's status ``Crash``). With ``allowed-failures = 0`` and a
worker saturation of 1 (set for the embedded cluster; see the README for a
separately started scheduler) a task is not retried by Dask itself and a
worker holds only the task it runs, so no innocent task is blamed for a crash.

Every socket of the embedded cluster (scheduler, its HTTP server, nannies,
workers and their HTTP servers) listens on 127.0.0.1. A scheduler named by
address is checked before Dask talks to it (:func:`check_scheduler`,
:func:`probe_scheduler`): ``tcp://`` or, with Dask's TLS settings,
``tls://``; a peer that does not greet as a Dask scheduler within
:data:`CONNECT_TIMEOUT` is refused in one line, before Dask reads a frame
length from it (an HTTP server's reply read as one is 3 EiB).
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import signal
import socket
import ssl
import struct
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from detumbler.errors import BenchmarkError, InvalidInputError
from detumbler_bench import tasks
from detumbler_bench.progress import Progress

log = logging.getLogger(__name__)

#: Dask settings of the embedded cluster (also what the README asks of a scheduler).
DASK_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
}

#: Environment variable naming a scheduler (``tcp://host:8786``), as ``--scheduler``.
SCHEDULER_ENV = "DETUMBLER_SCHEDULER"

#: Loopback address every socket of the embedded cluster listens on.
HOST = "127.0.0.1"

#: Longest wait for a scheduler named by address to greet [s].
CONNECT_TIMEOUT = 10.0

#: Largest greeting accepted from a scheduler [bytes] (Dask's is about 200).
MAX_GREETING = 2**16

#: Schemes ``--scheduler`` takes; ``tls://`` needs Dask's TLS settings (README).
SCHEMES = ("tcp://", "tls://")

#: Dask settings a ``tls://`` scheduler needs, as environment variables.
TLS_SETTINGS = (
    "DASK_DISTRIBUTED__COMM__TLS__CA_FILE",
    "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT",
    "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY",
)


#: How to install what the benchmark framework needs beyond the core (Dask).
INSTALL_BENCH = 'pip install "detumbler[bench]"'


def check_dask() -> None:
    """Refuse, in one line, to run benchmarks where Dask is not installed.

    Dask (``dask[distributed]``) is the ``bench`` extra: planning does not need
    it. Checked before anything is written; nothing is imported.

    Raises:
        BenchmarkError: ``dask`` or ``distributed`` is missing; the message says
            what to install.
    """
    import importlib.util

    missing = [name for name in ("dask", "distributed") if importlib.util.find_spec(name) is None]
    if missing:
        raise BenchmarkError(
            f"benchmarks run on Dask, and {' and '.join(missing)} "
            f"{'is' if len(missing) == 1 else 'are'} not installed: {INSTALL_BENCH}"
        )


def check_scheduler(address: str) -> tuple[str, str, int]:
    """The scheme, host and port of a scheduler's address, or a one-line refusal.

    Args:
        address: ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (``[IPv6]:PORT``).

    Returns:
        ``(scheme, host, port)``, the scheme without ``://``.

    Raises:
        InvalidInputError: another scheme (``ucx://``, ``ws://``, none), a
            missing host or port, or ``tls://`` without Dask's TLS settings;
            the message lists what is valid.
    """
    valid = "valid: tcp://HOST:PORT, or tls://HOST:PORT with Dask's TLS settings"
    scheme, sep, location = address.strip().partition("://")
    if not sep:
        raise InvalidInputError(
            f"--scheduler {address}: no scheme; {valid} (such as tcp://{address.strip()})"
        )
    if f"{scheme}://" not in SCHEMES:
        raise InvalidInputError(f"--scheduler {address}: scheme {scheme}:// not supported; {valid}")
    host, colon, port_text = location.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")
    if not colon or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise InvalidInputError(
            f"--scheduler {address}: needs a host and a port 1-65535 ({scheme}://HOST:PORT)"
        )
    if scheme == "tls":
        import dask

        if not dask.config.get("distributed.comm.tls.ca-file", None) or not dask.config.get(
            "distributed.comm.tls.client.cert", None
        ):
            raise InvalidInputError(
                f"--scheduler {address}: tls:// needs Dask's TLS settings, a CA file and a "
                f"client certificate ({', '.join(TLS_SETTINGS)}; see the README)"
            )
    return scheme, host, int(port_text)


def _security(scheme: str) -> Any:
    """Dask's ``Security`` from its settings for ``tls``, else ``None``."""
    if scheme != "tls":
        return None
    from distributed.security import Security

    return Security(require_encryption=True)


def probe_scheduler(address: str, timeout: float | None = None) -> None:
    """Refuse, in one line, a peer at ``address`` that does not greet as a Dask scheduler.

    A Dask scheduler sends its handshake as soon as a connection is accepted:
    an 8-byte length, then that many bytes. A peer that sends nothing within
    ``timeout`` (a silent listener, an HTTP server waiting for a request), or
    a length over :data:`MAX_GREETING`, is not one.

    Args:
        address: the scheduler's address (checked by :func:`check_scheduler`).
        timeout: longest wait [s]; default :data:`CONNECT_TIMEOUT`.

    Raises:
        InvalidInputError: the address is invalid, nothing listens there, or
            the peer does not greet as a Dask scheduler in time.
    """
    scheme, host, port = check_scheduler(address)
    limit = CONNECT_TIMEOUT if timeout is None else float(timeout)
    deadline = time.monotonic() + limit
    hint = "start one with `dask scheduler`, or leave --scheduler out for the embedded cluster"

    def left() -> float:
        return max(1e-3, deadline - time.monotonic())

    def read(conn: socket.socket, n: int) -> bytes:
        data = b""
        while len(data) < n:
            conn.settimeout(left())
            chunk = conn.recv(n - len(data))
            if not chunk:
                raise ConnectionResetError("closed the connection")
            data += chunk
        return data

    try:
        with socket.create_connection((host, port), timeout=limit) as raw:
            conn: socket.socket = raw
            if scheme == "tls":
                context = _security(scheme).get_connection_args("client")["ssl_context"]
                conn = context.wrap_socket(raw, server_hostname=None)  # takes over raw's socket
            with conn:  # closed here, TLS or not
                (size,) = struct.unpack("Q", read(conn, 8))  # as distributed.comm.tcp
                if not 8 <= size <= MAX_GREETING:
                    raise InvalidInputError(
                        f"--scheduler {address}: the peer is not a Dask scheduler (its first "
                        f"bytes are no Dask handshake; an HTTP or other server?); {hint}"
                    )
                read(conn, size)
    except TimeoutError as exc:
        raise InvalidInputError(
            f"--scheduler {address}: no Dask scheduler greeted within {limit:g} s "
            f"(a silent peer, or another protocol); {hint}"
        ) from exc
    except ssl.SSLError as exc:
        raise InvalidInputError(f"--scheduler {address}: TLS failed: {exc.reason}; {hint}") from exc
    except OSError as exc:
        raise InvalidInputError(
            f"--scheduler {address}: cannot connect: {exc.strerror or exc}; {hint}"
        ) from exc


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
        InvalidInputError: ``scheduler`` is invalid, cannot be reached or is
            not a Dask scheduler (see :func:`probe_scheduler`).
    """
    import dask
    from distributed import Client, LocalCluster

    # distributed configures its loggers at import (INFO); the scheduler and
    # nannies of the embedded cluster run in this process, and what they say
    # (workers restarted, connections closed) is ours to report.
    for name in ("distributed", "bokeh", "tornado", "tornado.application"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    quiet = {"distributed.logging.distributed": "error"}
    if scheduler:
        probe_scheduler(scheduler)
        scheme, _, _ = check_scheduler(scheduler)
        timeouts = {"distributed.comm.timeouts.connect": f"{CONNECT_TIMEOUT:g}s"}
        try:
            with dask.config.set({**quiet, **timeouts}):
                client = Client(
                    scheduler.strip(), timeout=f"{CONNECT_TIMEOUT:g}s", security=_security(scheme)
                )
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
    _start_resource_tracker()
    with dask.config.set({**DASK_CONFIG, **quiet}):
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            host=HOST,
            # a free port on loopback (":0" would be every interface); a link is
            # printed only with bokeh
            dashboard_address=f"{HOST}:0",
            worker_dashboard_address=f"{HOST}:0",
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
        _end_worker_processes()


#: Grace a worker process gets to end after SIGTERM before it is killed [s].
WORKER_GRACE = 5.0


def _end_worker_processes() -> None:
    """End the embedded cluster's processes that its close left running.

    An interrupt while the cluster starts (a loaded machine: seconds) can leave
    a nanny's worker process running a planner; Python's exit would then wait
    for it (``multiprocessing`` joins its children) for as long as the planner
    runs. The runs it would finish are lost anyway: stored jobs are whole files.
    """
    import multiprocessing

    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(WORKER_GRACE)
        if child.is_alive():
            child.kill()
            child.join()


def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker ignoring SIGHUP, as it ignores SIGINT and SIGTERM.

    A terminal's hangup reaches its whole process group: the tracker would die
    of it and print tracebacks while the command's own cleanup runs.
    """
    from multiprocessing import resource_tracker

    if not hasattr(signal, "SIGHUP") or threading.current_thread() is not threading.main_thread():
        resource_tracker.ensure_running()
        return
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)  # inherited through exec
    try:
        resource_tracker.ensure_running()
    finally:
        signal.signal(signal.SIGHUP, previous)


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
