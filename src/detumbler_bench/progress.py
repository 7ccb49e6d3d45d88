"""Progress of a benchmark run on stderr: a bar on a terminal, plain lines otherwise."""

from __future__ import annotations

import time
from typing import TextIO


class Progress:
    """Runs done of a total, failures and an ETA.

    On a terminal the line is redrawn in place (a carriage return); elsewhere (a log
    file, a CI job) a plain line is written every ``every`` seconds and at
    the end, so captured logs hold no control characters.

    Args:
        stream: where to write (``None``: nothing is written).
        name: what is running, first on each line.
        total: runs planned.
        done: runs already finished (a resumed run).
        every: seconds between plain lines.
    """

    def __init__(
        self, stream: TextIO | None, name: str, total: int, done: int = 0, every: float = 10.0
    ) -> None:
        self.stream = stream
        self.name = name
        self.total = total
        self.done = done
        self.failed = 0
        self.every = every
        self._start_done = done
        self._t0 = time.monotonic()
        self._last = -float("inf")
        isatty = getattr(stream, "isatty", None)
        self.tty = bool(isatty and isatty())

    def line(self) -> str:
        """The progress as text: ``NAME: D/T runs, F crashed, ETA ...``."""
        elapsed = time.monotonic() - self._t0
        new = self.done - self._start_done
        left = self.total - self.done
        eta = "?" if new <= 0 else _duration(elapsed / new * left)
        text = f"{self.done}/{self.total} runs, {self.failed} crashed, ETA {eta}"
        if self.tty:
            width = 30
            fill = int(width * self.done / max(self.total, 1))
            return f"{self.name}: [{'#' * fill}{'.' * (width - fill)}] {text}"
        return f"{self.name}: {text}"

    def update(self, done: int = 0, failed: int = 0, force: bool = False) -> None:
        """Count ``done`` more runs (``failed`` of them crashed) and show the progress."""
        self.done += done
        self.failed += failed
        if self.stream is None:
            return
        now = time.monotonic()
        if self.tty:
            self.stream.write("\r" + self.line())
        elif force or now - self._last >= self.every:
            self.stream.write(self.line() + "\n")
        else:
            return
        self._last = now
        self.stream.flush()

    def finish(self) -> None:
        """End the display (a newline after the bar; a last plain line)."""
        if self.stream is None:
            return
        if self.tty:
            self.stream.write("\r" + self.line() + "\n")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()


def _duration(seconds: float) -> str:
    seconds = max(0, round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
