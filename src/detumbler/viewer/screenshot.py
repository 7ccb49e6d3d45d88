"""Screenshots of a saved viewer page with headless Debian ``chromium``.

The flags are the ones known to render WebGL here (DESIGN.md, "meshcat").
Chromium's virtual time (``--virtual-time-budget``) lets the page load and
render without waiting on the wall clock, and ``page.html#t=SECONDS`` holds
the animation at a chosen time (:mod:`detumbler.viewer.page`), so a
screenshot does not depend on how fast the machine is.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from detumbler.errors import BrowserError, InvalidInputError

CHROMIUM_NAMES = ("chromium", "chromium-browser")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of the ``chromium`` binary, ``None`` when none is installed."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    page: str | Path,
    png: str | Path,
    t: float | None = None,
    size: tuple[int, int] = (1024, 768),
    budget_ms: int = 3000,
    timeout_s: float = 120.0,
    chromium: str | None = None,
) -> Path:
    """Render ``page`` headless and write a PNG.

    Args:
        page: a page written by :meth:`detumbler.viewer.viewer.Viewer.save_html`.
        png: the PNG to write.
        t: animation time on the page [s] to hold; ``None`` for the page's
            own (playing) state.
        size: window width and height [px].
        budget_ms: virtual time the page gets to load and render [ms].
        timeout_s: wall-clock limit for the browser [s].
        chromium: the browser binary (default: :func:`find_chromium`).

    Returns:
        The PNG's path.

    Raises:
        InvalidInputError: ``page`` is not a file, or ``t`` is negative.
        BrowserError: no chromium, or it failed or timed out.
    """
    page_path = Path(page).resolve()
    if not page_path.is_file():
        raise InvalidInputError(f"page {page_path} is not a file; save one with Viewer.save_html")
    if t is not None and not t >= 0.0:
        raise InvalidInputError(f"animation time t must be >= 0 [s], got {t}")
    binary = chromium or find_chromium()
    if binary is None:
        raise BrowserError(f"no chromium found (looked for {', '.join(CHROMIUM_NAMES)})")
    out = Path(png).resolve()
    out.unlink(missing_ok=True)  # a stale PNG must not pass for a new one
    url = page_path.as_uri() + (f"#t={t:.6f}" if t is not None else "")
    with tempfile.TemporaryDirectory(prefix="detumbler-chromium-") as profile:
        cmd = [
            binary,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(budget_ms)}",
            f"--screenshot={out}",
            url,
        ]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired as exc:
            raise BrowserError(f"chromium took longer than {timeout_s} s on {url}") from exc
    if proc.returncode != 0 or not out.is_file():
        tail = "\n".join(proc.stderr.splitlines()[-5:])
        raise BrowserError(f"chromium exited {proc.returncode} without writing {out}:\n{tail}")
    return out
