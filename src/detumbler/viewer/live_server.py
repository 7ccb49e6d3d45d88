"""meshcat's server in a child process that listens on 127.0.0.1 only.

``meshcat.servers.zmqserver`` binds its zmq socket to 127.0.0.1 but serves the
page on every interface (``0.0.0.0`` and ``::``), and the child it starts
outlives its parent whenever that parent ends without running ``atexit``
(SIGTERM, SIGHUP, SIGKILL). :class:`LiveServer` starts the same server
(``python -m detumbler.viewer.live_server``) with both sockets on 127.0.0.1,
and the child ends by itself when its parent ends, however it ends: it watches
its stdin, a pipe that only the parent holds open.

Importing this module imports neither meshcat nor tornado; the child does.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any

from detumbler.errors import DetumblerError

HOST = "127.0.0.1"
"""The only address the server listens on."""

CLOSE_TIMEOUT = 5.0
"""Seconds :meth:`LiveServer.close` waits for the child before killing it [s]."""


class LiveServer:
    """meshcat's zmq/web server in a child process, on 127.0.0.1 only.

    Starting blocks until the child listens. Use :meth:`close` (or ``with``)
    to stop it; it also stops by itself when this process ends.

    Attributes:
        process: the child process.
        zmq_url: address of its zmq socket (``tcp://127.0.0.1:PORT``).
        web_url: address of its page (``http://127.0.0.1:PORT/static/``).

    Raises:
        DetumblerError: the child exited before it listened (the message
            carries its error output).
    """

    def __init__(self) -> None:
        # Import paths of this copy of detumbler and of meshcat go first, so the
        # child runs the same code whatever its working directory (as meshcat's
        # own launcher does for meshcat).
        import meshcat

        paths = [str(Path(p).resolve().parents[1]) for p in (__file__, meshcat.__file__)]
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        self._errors = tempfile.TemporaryFile()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "detumbler.viewer.live_server"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._errors,
            env=env,
            # Its own session: a terminal's Ctrl-C or hang-up reaches this
            # process only, which then closes the server in order.
            start_new_session=True,
        )
        try:
            assert self.process.stdout is not None
            line = self.process.stdout.readline()
            self.process.stdout.close()
            if not line:
                self.process.wait()
                self._errors.seek(0)
                detail = self._errors.read().decode(errors="replace").strip()
                raise DetumblerError(
                    f"meshcat's server exited with status {self.process.returncode} before "
                    f"listening on {HOST}: {detail.splitlines()[-1] if detail else 'no output'}"
                )
            urls = json.loads(line)
        except BaseException:
            self.close()
            raise
        self.zmq_url: str = urls["zmq_url"]
        self.web_url: str = urls["web_url"]

    @property
    def running(self) -> bool:
        """Whether the child process is still alive."""
        return self.process.poll() is None

    def close(self, timeout: float = CLOSE_TIMEOUT) -> None:
        """Stop the child and wait until it has exited (killed after ``timeout`` [s]).

        Closing twice is harmless.
        """
        if self.process.stdin is not None and not self.process.stdin.closed:
            self.process.stdin.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._errors.close()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _serve() -> None:
    """Run the server in this (child) process until stdin reaches its end."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge with its web server on :data:`HOST` instead of every interface."""

        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs: Any) -> Any:
                return listen(port, address=HOST, **kwargs)

            # meshcat picks the port by calling app.listen(port) until one is free.
            app.listen = listen_on_host
            return app

    # zmq's address comes from host; the web address from make_app above.
    bridge = LoopbackBridge(host=HOST)

    def watch_parent() -> None:
        # stdin is a pipe only the parent writes to: its end means the parent
        # has gone (closed us, or died). Nothing here needs flushing.
        while sys.stdin.buffer.read(4096):
            pass
        os._exit(0)

    threading.Thread(target=watch_parent, name="watch-parent", daemon=True).start()
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    # The parent reads one line; later prints (meshcat's, tornado's) go to stderr.
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    bridge.run()


if __name__ == "__main__":
    _serve()
