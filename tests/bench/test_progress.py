"""Progress on stderr: a bar on a terminal, plain lines in a log."""

from __future__ import annotations

import io

from detumbler_bench.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_plain_lines_no_carriage_returns() -> None:
    log = io.StringIO()
    bar = Progress(log, "paper", total=10, done=2, every=3600.0)
    bar.update(force=True)
    for _ in range(4):
        bar.update(2, failed=1)  # within `every`: no line
    bar.finish()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert lines[0] == "paper: 2/10 runs, 0 crashed, ETA ?"
    assert lines[-1].startswith("paper: 10/10 runs, 4 crashed, ETA 0 s")
    assert len(lines) == 2


def test_a_terminal_gets_one_redrawn_bar() -> None:
    tty = _Terminal()
    bar = Progress(tty, "paper", total=4)
    bar.update(1)
    bar.update(3)
    bar.finish()
    text = tty.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")
    frames = text.strip("\n").split("\r")[1:]
    assert frames[0].startswith("paper: [#######.") and "1/4 runs" in frames[0]
    assert "[" + "#" * 30 + "] 4/4 runs, 0 crashed" in frames[-1]


def test_no_stream_writes_nothing() -> None:
    bar = Progress(None, "paper", total=3)
    bar.update(3)
    bar.finish()
    assert bar.done == 3 and bar.line().startswith("paper: 3/3 runs")
