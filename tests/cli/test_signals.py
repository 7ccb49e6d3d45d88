"""Ctrl-C, SIGTERM and SIGHUP: one line, the shell's exit status, nothing half-written.

A live ``view`` on each signal is tested with its server's sockets in
``tests/viewer/test_live_server.py``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType
from typing import Any

import detumbler_ompl
import pytest

import detumbler
import detumbler.cli.simulate
from detumbler.cli._signals import Terminated, raise_on
from detumbler.cli.main import main

TIMEOUT = 300.0
"""Longest wait for a command to get going or to end [s]; polls return as soon as it does."""


@pytest.fixture()
def guarded() -> Iterator[list[int]]:
    """SIGTERM, SIGHUP and SIGINT recorded in a list: a missing handler cannot end pytest."""
    got: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        got.append(signum)

    signums = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)
    previous = {s: signal.signal(s, record) for s in signums}
    try:
        yield got
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def test_a_signal_raises_once_then_is_ignored(guarded: list[int]) -> None:
    outer = signal.getsignal(signal.SIGTERM)
    with raise_on([signal.SIGTERM, signal.SIGHUP]):
        with pytest.raises(Terminated) as caught:
            signal.raise_signal(signal.SIGTERM)
        assert caught.value.signum == signal.SIGTERM
        assert caught.value.exit_code == 143
        assert str(caught.value) == "terminated by SIGTERM"
        signal.raise_signal(signal.SIGTERM)  # a repeat cannot break the cleanup
        with pytest.raises(Terminated, match="SIGHUP"):
            signal.raise_signal(signal.SIGHUP)
    assert signal.getsignal(signal.SIGTERM) is outer
    assert guarded == []


def test_sigint_raises_keyboard_interrupt(guarded: list[int]) -> None:
    with raise_on([signal.SIGINT]), pytest.raises(KeyboardInterrupt) as caught:
        signal.raise_signal(signal.SIGINT)
    assert type(caught.value) is KeyboardInterrupt
    assert guarded == []


def test_an_ignored_signal_stays_ignored(guarded: list[int]) -> None:
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
    with raise_on([signal.SIGHUP]):
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
        signal.raise_signal(signal.SIGHUP)
    assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN


def run_main(argv: list[str]) -> int:
    """``main(argv)``, failing the test (not ending pytest) if ``KeyboardInterrupt`` escapes."""
    try:
        return main(argv)
    except KeyboardInterrupt:
        pytest.fail("KeyboardInterrupt escaped detumbler.cli.main.main")


def test_keyboard_interrupt_in_a_command(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(detumbler.cli.simulate, "run", interrupted)
    assert run_main(["simulate"]) == 130
    assert capsys.readouterr().err == "detumbler simulate: interrupted\n"


# -- an interrupt while writing: os.replace into the test's folder raises ------------


def _at_publish(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, action: Callable[[], None]
) -> None:
    """Run ``action`` instead of every publishing step into ``tmp_path``.

    A file is published by renaming its temporary copy over it (``os.replace``)
    or, where no file may be replaced, by linking it there (``os.link``).
    """
    for name in ("replace", "link"):
        original = getattr(os, name)

        def publish(src: Any, dst: Any, *args: Any, _original: Any = original, **kw: Any) -> None:
            if Path(dst).resolve().is_relative_to(tmp_path.resolve()):
                action()
            _original(src, dst, *args, **kw)

        monkeypatch.setattr(os, name, publish)


@pytest.fixture()
def interrupt_writes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Make every rename or link into ``tmp_path`` raise ``KeyboardInterrupt``; returns it."""

    def interrupt() -> None:
        raise KeyboardInterrupt

    _at_publish(tmp_path, monkeypatch, interrupt)
    return tmp_path


def leftovers(folder: Path) -> list[str]:
    """Files, and temporary (dot) entries of any kind, under ``folder``."""
    return sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() or p.name.startswith(".")
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "--out", "{tmp}/out"],
        ["plan", "--html", "{tmp}/page.html"],
        ["simulate", "--duration", "0.1", "--samples", "3", "--out", "{tmp}/out"],
        ["view", "--html", "{tmp}/page.html"],
    ],
    ids=["plan-out", "plan-html", "simulate-out", "view-html"],
)
def test_an_interrupt_while_writing_leaves_no_file(
    interrupt_writes: Path, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    command = argv[0]
    assert run_main([a.format(tmp=interrupt_writes) for a in argv]) == 130
    assert capsys.readouterr().err == f"detumbler {command}: interrupted\n"
    assert leftovers(interrupt_writes) == []


# -- Ctrl-C while a command works ---------------------------------------------------


def cpu_seconds(pid: int) -> float:
    """CPU time process ``pid`` has used so far [s] (user + system)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def poll(condition: Callable[[], bool], what: str) -> None:
    """Return once ``condition()`` holds; fail after :data:`TIMEOUT`."""
    deadline = time.monotonic() + TIMEOUT
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"after {TIMEOUT:g} s still not: {what}")
        time.sleep(0.02)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads CPU time from /proc")
@pytest.mark.parametrize(
    ("argv", "busy"),
    [
        # Start-up (imports, loading the compiled planner) takes about 1.2 s of CPU
        # and this plan (sampling, wavefront) about 1.5 more; 1.8 s lands in the planner.
        (["plan", "--samples", "1000000", "--out", "{tmp}/out", "--html", "{tmp}/p.html"], 1.8),
        # Start-up about 0.6 s; the simulation about 20 s.
        (["simulate", "--duration", "1000", "--out", "{tmp}/out"], 1.5),
    ],
    ids=["plan", "simulate"],
)
def test_ctrl_c_while_working(tmp_path: Path, argv: list[str], busy: float) -> None:
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    paths = [str(Path(m.__file__).resolve().parents[1]) for m in (detumbler, detumbler_ompl)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "detumbler", *(a.format(tmp=tmp_path) for a in argv)],
        cwd=cwd,
        env=dict(os.environ, PYTHONPATH=os.pathsep.join(paths)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # A test runner may ignore Ctrl-C; the command must see it as a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        poll(
            lambda: proc.poll() is not None or cpu_seconds(proc.pid) >= busy,
            f"{argv[0]} busy for {busy} s of CPU",
        )
        assert proc.poll() is None, "finished before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=TIMEOUT)
        assert proc.returncode == 130, (proc.returncode, err.decode()[-2000:])
        assert err.decode().splitlines() == [f"detumbler {argv[0]}: interrupted"]
        assert [p.name for p in tmp_path.iterdir()] == ["cwd"]
        assert list(cwd.iterdir()) == []
    finally:
        proc.kill()
        proc.wait()


# -- SIGTERM and SIGHUP end every command as Ctrl-C does ---------------------------


@pytest.fixture()
def terminate_writes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, guarded: list[int]) -> Path:
    """Deliver SIGTERM at every rename or link into ``tmp_path`` (it is not done)."""

    def terminate() -> None:
        signal.raise_signal(signal.SIGTERM)  # main's handler raises here
        pytest.fail("SIGTERM did not end the command")

    _at_publish(tmp_path, monkeypatch, terminate)
    return tmp_path


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "--out", "{tmp}/out"],
        ["plan", "--html", "{tmp}/page.html"],
        ["simulate", "--duration", "0.1", "--samples", "3", "--out", "{tmp}/out"],
        ["view", "--html", "{tmp}/page.html"],
    ],
    ids=["plan-out", "plan-html", "simulate-out", "view-html"],
)
def test_sigterm_while_writing_leaves_no_file(
    terminate_writes: Path, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    # Before: only SIGINT was handled; SIGTERM killed the command by its default action.
    command = argv[0]
    assert run_main([a.format(tmp=terminate_writes) for a in argv]) == 143
    assert capsys.readouterr().err == f"detumbler {command}: terminated by SIGTERM\n"
    assert leftovers(terminate_writes) == []
    assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL  # the test's own is back


def start(tmp_path: Path, argv: list[str], new_group: bool = False) -> subprocess.Popen[str]:
    """``python -m detumbler ARGV`` in ``tmp_path/cwd``, stderr piped, Ctrl-C as in a terminal.

    ``new_group``: in a session and process group of its own (its pid), as a terminal's job.
    """
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    paths = [str(Path(m.__file__).resolve().parents[1]) for m in (detumbler, detumbler_ompl)]
    return subprocess.Popen(
        [sys.executable, "-m", "detumbler", *(a.format(tmp=tmp_path) for a in argv)],
        cwd=cwd,
        env=dict(os.environ, PYTHONPATH=os.pathsep.join(paths)),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        start_new_session=new_group,
    )


def wait_for_line(proc: subprocess.Popen[str], ready: str) -> list[str]:
    """The child's stderr lines up to the first containing ``ready``.

    A watchdog kills the child after :data:`TIMEOUT` (a safety net only): the
    read then ends and the test fails.
    """
    assert proc.stderr is not None
    watchdog = threading.Timer(TIMEOUT, proc.kill)
    watchdog.start()
    lines: list[str] = []
    try:
        for line in proc.stderr:
            lines.append(line.rstrip("\n"))
            if ready in line:
                return lines
    finally:
        watchdog.cancel()
    pytest.fail(f"no line with {ready!r} before the command ended: {lines[-20:]}")


URDF = Path(__file__).resolve().parents[1] / "data" / "planar.urdf"


@pytest.mark.parametrize(
    ("argv", "ready", "signum"),
    [
        # The planar arm's states are checked one by one through Pinocchio and coal:
        # sampling alone takes seconds after the line.
        (
            ["-v", "plan", "--urdf", str(URDF), "--goal", "1", "0", "--samples", "400000",
             "--html", "{tmp}/p.html"],
            "BiFMTStar: sampling 400000 states",
            signal.SIGTERM,
        ),
        (
            ["-v", "simulate", "--duration", "1000", "--out", "{tmp}/out"],
            "simulating: t =",
            signal.SIGHUP,
        ),
    ],
    ids=["plan-sigterm", "simulate-sighup"],
)  # fmt: skip
def test_sigterm_and_sighup_while_working(
    tmp_path: Path, argv: list[str], ready: str, signum: int
) -> None:
    proc = start(tmp_path, argv)
    try:
        wait_for_line(proc, ready)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=TIMEOUT)
        name = signal.Signals(signum).name
        assert proc.returncode == 128 + signum, err[-2000:]
        assert err.splitlines()[-1:] == [f"detumbler {argv[1]}: terminated by {name}"], err
        assert "Traceback" not in err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["cwd"]
        assert list((tmp_path / "cwd").iterdir()) == []
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow  # a Dask cluster of worker processes
@pytest.mark.xfail(
    strict=False,
    reason="known bug, open: a signal that lands while distributed's GCDiagnosis gc callback "
    "runs raises Terminated inside it, where Python ignores exceptions ('Exception ignored "
    "in: GCDiagnosis._gc_callback'), and the benchmark runs on (seen once in three clean-clone "
    "runs of .ci/run); the signal handler must not lose a signal that is swallowed",
)
@pytest.mark.parametrize(
    ("signum", "group"),
    [(signal.SIGTERM, False), (signal.SIGHUP, False), (signal.SIGHUP, True)],
    ids=["sigterm", "sighup", "sighup-to-the-group"],
)
def test_a_signal_ends_a_benchmark_and_releases_its_lock(
    tmp_path: Path, signum: int, group: bool
) -> None:
    # Before: killed by the default action, a stale lock and a leaked-semaphore warning.
    # A terminal's hangup goes to the whole process group (workers, resource tracker).
    argv = ["benchmark", "paper", "--quick", "--out", "{tmp}/b", "--planners", "RRTstar",
            "--time-limit", "600"]  # fmt: skip
    proc = start(tmp_path, argv, new_group=group)
    try:
        wait_for_line(proc, "running on local cluster of 1 workers")
        if group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=TIMEOUT)
        assert proc.returncode == 128 + signum, err[-2000:]
        name = signal.Signals(signum).name
        assert err.splitlines()[-1:] == [f"detumbler benchmark: terminated by {name}"], err
        assert "leaked" not in err and "Traceback" not in err, err
        assert not list(tmp_path.rglob(".detumbler-lock"))
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow  # a Dask cluster of worker processes
def test_sigterm_ends_a_campaign_and_releases_its_lock(tmp_path: Path) -> None:
    toml = tmp_path / "c.toml"
    toml.write_text(
        'name = "c"\n[defaults]\nquick = true\nplanners = ["RRTstar"]\ntime_limit = 600\n'
        '[[experiments]]\nexperiment = "paper"\n'
    )
    proc = start(tmp_path, ["campaign", str(toml), "--out", "{tmp}/c"])
    try:
        wait_for_line(proc, "running on local cluster of 1 workers")
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=TIMEOUT)
        assert proc.returncode == 143, err[-2000:]
        assert err.splitlines()[-1:] == ["detumbler campaign: terminated by SIGTERM"], err
        assert not list(tmp_path.rglob(".detumbler-lock"))
    finally:
        proc.kill()
        proc.wait()


def test_a_reader_that_leaves_ends_the_command_quietly(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``detumbler plan | head -3``: the pipe closes under the summary; no traceback."""

    class Closed:
        def write(self, text: str) -> int:
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self) -> None:
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["plan", "--samples", "100"]) == 128 + signal.SIGPIPE
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("signum", [None, signal.SIGTERM])
def test_an_interrupt_a_library_wraps_is_still_an_interrupt(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], signum: int | None
) -> None:
    """Ctrl-C inside numba's cache loader comes out as SystemError from KeyboardInterrupt."""
    import detumbler.cli.plan

    def loading(*args: Any, **kwargs: Any) -> None:
        try:
            if signum is None:
                raise KeyboardInterrupt
            signal.raise_signal(signum)  # main's handler raises Terminated here
        except KeyboardInterrupt as exc:
            raise SystemError("<function _numba_unpickle> returned a result") from exc

    monkeypatch.setattr(detumbler.cli.plan, "solve", loading)
    code = main(["plan", "--samples", "100"])
    err = capsys.readouterr().err
    if signum is None:
        assert (code, err) == (130, "detumbler plan: interrupted\n")
    else:
        assert (code, err) == (143, "detumbler plan: terminated by SIGTERM\n")


def test_a_system_error_of_its_own_is_not_taken_for_an_interrupt(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import detumbler.cli.plan

    def broken(*args: Any, **kwargs: Any) -> None:
        raise SystemError("a real bug")

    monkeypatch.setattr(detumbler.cli.plan, "solve", broken)
    with pytest.raises(SystemError, match="a real bug"):
        main(["plan", "--samples", "100"])
