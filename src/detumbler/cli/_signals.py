"""Signals that end a command in order: raised as exceptions, so cleanup code runs.

Python raises ``KeyboardInterrupt`` on SIGINT but simply dies on SIGTERM and
SIGHUP, skipping ``finally`` blocks (a live viewer's server then outlives the
command). :func:`raise_on` turns each into an exception in the main thread,
once: the signal is ignored from then on, so a second Ctrl-C cannot break the
cleanup the first one started.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterable, Iterator
from types import FrameType


class Terminated(KeyboardInterrupt):
    """The command got SIGTERM or SIGHUP: asked from outside to stop, like Ctrl-C.

    Not a :class:`~detumbler.errors.DetumblerError`: like ``KeyboardInterrupt``
    it must pass every ``except Exception`` and run every cleanup written for
    Ctrl-C on its way to :func:`detumbler.cli.main.main`, which reports it.

    Args:
        signum: the signal's number.

    Attributes:
        signum: the signal's number.
        exit_code: the shell's status for a command ended by it, 128 + ``signum``.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        self.exit_code = 128 + signum

    def __str__(self) -> str:
        return f"terminated by {signal.Signals(self.signum).name}"


def _raise_once(signum: int, frame: FrameType | None) -> None:
    signal.signal(signum, signal.SIG_IGN)
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


@contextlib.contextmanager
def raise_on(signums: Iterable[int]) -> Iterator[None]:
    """While inside, each signal of ``signums`` raises once in the main thread.

    SIGINT raises ``KeyboardInterrupt``, any other :class:`Terminated`; the
    signal is then ignored until the block ends, when every previous handler
    is restored. A signal already ignored on entry stays ignored (``nohup``,
    a shell's background job); outside the main thread nothing changes.

    Args:
        signums: signal numbers (``signal.SIGINT``, ``signal.SIGTERM``, ...).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in signums}
    try:
        for s, handler in previous.items():
            if handler is not signal.SIG_IGN:
                signal.signal(s, _raise_once)
        yield
    finally:
        for s, handler in previous.items():
            # None: set outside Python; nothing to restore to but the default.
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
