"""The Dask engine: the embedded cluster on loopback only; a named scheduler checked first."""

from __future__ import annotations

import socket
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from detumbler.cli.main import main
from detumbler.errors import InvalidInputError
from detumbler_bench import engine

#: Safety net for the probes below; each ends at its own timeout long before.
SHORT = 0.5


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("ucx://127.0.0.1:8786", "scheme ucx:// not supported; valid: tcp://HOST:PORT, or tls://"),
        ("ws://127.0.0.1:8786", "scheme ws:// not supported"),
        ("127.0.0.1:8786", "no scheme; valid: tcp://HOST:PORT"),
        ("tcp://127.0.0.1", "needs a host and a port 1-65535"),
        ("tcp://:8786", "needs a host and a port"),
        ("tcp://host:99999", "needs a host and a port"),
        ("tls://127.0.0.1:8786", "tls:// needs Dask's TLS settings, a CA file and a client"),
    ],
)
def test_a_bad_scheduler_address_is_refused_in_one_line(address: str, message: str) -> None:
    with pytest.raises(InvalidInputError) as info:
        engine.check_scheduler(address)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_valid_addresses() -> None:
    import dask

    assert engine.check_scheduler("tcp://127.0.0.1:8786") == ("tcp", "127.0.0.1", 8786)
    assert engine.check_scheduler("tcp://[::1]:8786") == ("tcp", "::1", 8786)
    tls = {"distributed.comm.tls.ca-file": "ca.pem", "distributed.comm.tls.client.cert": "c.pem"}
    with dask.config.set(tls):
        assert engine.check_scheduler("tls://sched.example:8786")[0] == "tls"


def test_the_default_timeout_is_within_ten_seconds() -> None:
    assert 0 < engine.CONNECT_TIMEOUT <= 10.0


@pytest.fixture()
def silent() -> Iterator[str]:
    """A loopback listener that accepts connections (in the kernel) and never says a word."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        yield f"tcp://127.0.0.1:{s.getsockname()[1]}"


class _Http(BaseHTTPRequestHandler):
    def do_GET(self) -> None:  # pragma: no cover - only if a client sends a request
        self.send_response(200)
        self.end_headers()

    def log_message(self, *args: object) -> None:
        pass


@pytest.fixture()
def http() -> Iterator[str]:
    """An HTTP server on loopback: it waits for a request, as Dask's peer would not."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Http)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture()
def talker() -> Iterator[str]:
    """A loopback server that greets every connection with an HTTP error line."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)

    def serve() -> None:
        while True:
            try:
                conn, _ = s.accept()
            except OSError:
                return
            with conn:
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{s.getsockname()[1]}"
    finally:
        s.close()


def test_a_silent_peer_times_out(silent: str) -> None:
    with pytest.raises(InvalidInputError, match=f"no Dask scheduler greeted within {SHORT:g} s"):
        engine.probe_scheduler(silent, timeout=SHORT)


def test_an_http_server_is_refused(http: str) -> None:
    with pytest.raises(InvalidInputError, match="no Dask scheduler greeted"):
        engine.probe_scheduler(http, timeout=SHORT)


def test_a_peer_speaking_another_protocol_is_refused_without_reading_its_length(
    talker: str,
) -> None:
    # "HTTP/1.1" read as Dask's frame length is 3.5 EiB: Dask tried to allocate it.
    with pytest.raises(InvalidInputError, match="the peer is not a Dask scheduler") as info:
        engine.probe_scheduler(talker, timeout=30.0)
    assert "\n" not in str(info.value)


def test_nothing_listening_is_refused() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    with pytest.raises(InvalidInputError, match="cannot connect: Connection refused"):
        engine.probe_scheduler(f"tcp://127.0.0.1:{port}", timeout=SHORT)


def test_connect_refuses_before_dask_reads_from_the_peer(
    talker: str, silent: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT", SHORT)
    for address in (talker, silent):
        with pytest.raises(InvalidInputError, match="--scheduler"):
            with engine.connect(1, address):
                pytest.fail("connected")


def test_the_cli_refuses_a_bad_scheduler_in_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path, http: str
) -> None:
    base = ["benchmark", "paper", "--quick", "--out", f"{tmp_path}/out"]
    assert main([*base, "--scheduler", "ucx://127.0.0.1:8786"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("detumbler benchmark: error: --scheduler ucx://") and err.count("\n") == 1
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT", SHORT)
    assert main([*base, "--scheduler", http]) == 2
    err = capsys.readouterr().err
    assert "no Dask scheduler greeted" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def _listening(pids: set[int]) -> set[tuple[str, int]]:
    import psutil

    out = set()
    for pid in pids:
        for c in psutil.Process(pid).net_connections(kind="inet"):
            if c.status == psutil.CONN_LISTEN:
                out.add((c.laddr.ip, c.laddr.port))
    return out


@pytest.mark.slow
def test_the_embedded_cluster_listens_on_loopback_only() -> None:
    psutil = pytest.importorskip("psutil")
    me = psutil.Process()
    before = _listening({me.pid})
    with engine.connect(1) as eng:
        pids = {me.pid, *(p.pid for p in me.children(recursive=True))}
        sockets = _listening(pids) - before
        scheduler = eng.cluster.scheduler
        assert scheduler.address.startswith("tcp://127.0.0.1:")
        ports = {port for _, port in sockets}
        # the scheduler, its HTTP server, a nanny, a worker and its HTTP server
        assert len(sockets) >= 4, sockets
        assert {s.port for s in scheduler.services.values()} <= ports
        assert {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets
        info = eng.client.scheduler_info()
        for address, worker in info["workers"].items():
            assert address.startswith("tcp://127.0.0.1:")
            assert worker["nanny"].startswith("tcp://127.0.0.1:")
        engine.probe_scheduler(scheduler.address, timeout=30.0)  # a real one greets


def _sleep_forever() -> None:
    import time

    time.sleep(3600)


def test_worker_processes_a_cluster_leaves_are_ended(monkeypatch: pytest.MonkeyPatch) -> None:
    """An interrupt during the cluster's start left a worker running, and the exit waited."""
    import multiprocessing

    monkeypatch.setattr(engine, "WORKER_GRACE", 30.0)
    ctx = multiprocessing.get_context("fork")  # the target need not be importable
    child = ctx.Process(target=_sleep_forever)
    child.start()
    child.join(0.2)
    assert child.is_alive() and child in multiprocessing.active_children()
    engine._end_worker_processes()
    assert not child.is_alive() and multiprocessing.active_children() == []
