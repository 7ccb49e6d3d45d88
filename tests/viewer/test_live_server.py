"""The live server: listening on 127.0.0.1 only, and gone when its owner ends.

Sockets are read from ``/proc/net/tcp`` and ``/proc/net/tcp6`` (LISTEN entries
whose inodes a process holds open), so no tool beyond Linux's /proc is needed.
"""

from __future__ import annotations

import os
import select
import signal
import socket
import struct
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import detumbler_ompl
import pytest

import detumbler
from detumbler.viewer.live_server import LiveServer
from detumbler.viewer.viewer import Viewer

pytestmark = pytest.mark.skipif(
    not Path("/proc/net/tcp").exists(), reason="reads listening sockets from Linux's /proc"
)

TIMEOUT = 300.0
"""Longest wait for a process to start or end [s], a safety net far above what a start
takes on a fully loaded machine; polls return as soon as it does."""

LISTEN = "0A"
"""State of a listening socket in /proc/net/tcp."""


def listening() -> dict[int, tuple[str, int]]:
    """Every listening TCP socket of this network namespace: inode -> (address, port)."""
    found = {}
    for name, family, words in (("tcp", socket.AF_INET, 1), ("tcp6", socket.AF_INET6, 4)):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] != LISTEN:
                continue
            host, port = fields[1].split(":")
            # The kernel prints the address as 32-bit words in host byte order.
            raw = struct.pack(
                f"={words}I", *(int(host[i : i + 8], 16) for i in range(0, 8 * words, 8))
            )
            found[int(fields[9])] = (socket.inet_ntop(family, raw), int(port, 16))
    return found


def socket_inodes(pid: int) -> set[int]:
    """Inodes of the sockets process ``pid`` holds open."""
    inodes = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    for fd in os.listdir(fd_dir):
        try:
            target = os.readlink(fd_dir / fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(int(target[len("socket:[") : -1]))
    return inodes


def listening_of(pid: int) -> dict[int, tuple[str, int]]:
    """The listening sockets of process ``pid``: inode -> (address, port)."""
    mine = socket_inodes(pid)
    return {inode: where for inode, where in listening().items() if inode in mine}


def children(pid: int) -> list[int]:
    """Processes whose parent is ``pid``."""
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(entry))
    return kids


def gone(pid: int) -> bool:
    """Whether process ``pid`` has exited (absent, or a zombie nobody has reaped yet)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state in ("Z", "X")


def poll(condition: Callable[[], bool], what: str, timeout: float = TIMEOUT) -> None:
    """Return once ``condition()`` holds; fail after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"after {timeout:g} s still not: {what}")
        time.sleep(0.02)


def assert_loopback_only(sockets: dict[int, tuple[str, int]]) -> None:
    """At least the web and zmq sockets, and every one on 127.0.0.1."""
    assert len(sockets) >= 2, sockets
    assert {address for address, _ in sockets.values()} == {"127.0.0.1"}, sockets


def kill_server(pid: int) -> None:
    """SIGKILL ``pid`` if it is still a meshcat server (a failed test must not leave one)."""
    try:
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        if not gone(pid) and (b"live_server" in cmdline or b"meshcat" in cmdline):
            os.kill(pid, signal.SIGKILL)
    except OSError:
        pass


def child_env() -> dict[str, str]:
    """The environment of a child ``python``: this copy of detumbler and its plugins."""
    paths = [str(Path(m.__file__).resolve().parents[1]) for m in (detumbler, detumbler_ompl)]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(paths))


def start(args: list[str], cwd: Path) -> subprocess.Popen[bytes]:
    """Start ``python ARGS`` with Ctrl-C at its default (a test runner may ignore it)."""
    return subprocess.Popen(
        [sys.executable, *args],
        cwd=cwd,
        env=child_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        bufsize=0,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def wait_for_line(proc: subprocess.Popen[bytes], text: str) -> str:
    """Read ``proc``'s stdout until a line contains ``text``; returns what was read."""
    assert proc.stdout is not None
    seen = b""
    deadline = time.monotonic() + TIMEOUT
    while text.encode() not in seen:
        left = deadline - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            pytest.fail(f"no {text!r} on stdout; got {seen.decode()!r}, status {proc.poll()}")
        ready, _, _ = select.select([proc.stdout], [], [], min(left, 0.5))
        if ready:
            seen += os.read(proc.stdout.fileno(), 4096)
    return seen.decode()


@pytest.fixture()
def server() -> Iterator[LiveServer]:
    """A started :class:`LiveServer`, killed at the end whatever the test did."""
    live = LiveServer()
    try:
        yield live
    finally:
        live.close()
        kill_server(live.process.pid)


def test_server_listens_on_loopback_only(server: LiveServer) -> None:
    sockets = listening_of(server.process.pid)
    assert_loopback_only(sockets)
    ports = {port for _, port in sockets.values()}
    assert server.web_url.startswith("http://127.0.0.1:") and server.web_url.endswith("/static/")
    assert int(server.web_url.split(":")[2].split("/")[0]) in ports
    assert server.zmq_url.startswith("tcp://127.0.0.1:")
    assert int(server.zmq_url.rsplit(":", 1)[1]) in ports


def test_close_ends_the_server_and_its_sockets(server: LiveServer) -> None:
    inodes = set(listening_of(server.process.pid))
    server.close()
    assert gone(server.process.pid) and not server.running
    assert not inodes & set(listening())
    server.close()  # twice is harmless


def test_server_ends_when_its_owner_is_killed(tmp_path: Path) -> None:
    # SIGKILL runs no handler and no atexit: only the server's own watch can end it.
    code = textwrap.dedent(
        """
        import threading
        from detumbler.viewer.live_server import LiveServer
        print(LiveServer().process.pid, flush=True)
        threading.Event().wait()
        """
    )
    owner = start(["-c", code], tmp_path)
    pid = 0
    try:
        pid = int(wait_for_line(owner, "\n"))
        assert_loopback_only(listening_of(pid))
        owner.kill()
        owner.wait(TIMEOUT)
        poll(lambda: gone(pid), f"server {pid} gone after its owner was killed")
    finally:
        owner.kill()
        owner.wait()
        kill_server(pid)


def test_viewer_close_ends_its_server() -> None:
    before = set(children(os.getpid()))
    viewer = Viewer(live=True)
    new = set(children(os.getpid())) - before
    try:
        assert len(new) == 1
        (pid,) = new
        assert_loopback_only(listening_of(pid))
        assert viewer.url is not None and viewer.url.startswith("http://127.0.0.1:")
    finally:
        viewer.close()
        for pid in new:
            kill_server(pid)
    assert all(gone(pid) for pid in new)
    assert viewer.url is None
    assert "<html" in viewer.html().lower()  # the page outlives the server


@pytest.mark.parametrize(
    ("signum", "status", "message"),
    [
        (signal.SIGTERM, 143, "detumbler view: terminated by SIGTERM"),
        (signal.SIGHUP, 129, "detumbler view: terminated by SIGHUP"),
        (signal.SIGINT, 130, "detumbler view: interrupted"),
    ],
)
def test_view_serves_on_loopback_and_stops_on_signal(
    tmp_path: Path, signum: int, status: int, message: str
) -> None:
    view = start(["-m", "detumbler", "view"], tmp_path)
    servers: list[int] = []
    try:
        out = wait_for_line(view, "press Ctrl-C to stop")
        assert "meshcat: http://127.0.0.1:" in out
        servers = children(view.pid)
        assert len(servers) == 1, servers
        sockets = listening_of(servers[0])
        assert_loopback_only(sockets)
        view.send_signal(signum)
        _, err = view.communicate(timeout=TIMEOUT)
        assert view.returncode == status
        assert err.decode().splitlines() == [message]
        # detumbler waited for its server before exiting: nothing left to poll for.
        assert gone(servers[0])
        assert not set(sockets) & set(listening())
        assert list(tmp_path.iterdir()) == []
    finally:
        view.kill()
        view.wait()
        for pid in servers:
            kill_server(pid)
