"""Make ``docs/viewer.png``, the README's picture of the viewer.

It takes the browser test's path (``tests/test_viewer_browser.py``): the
paper's deployment planned and written by ``detumbler plan --html``, rendered
by :func:`detumbler.viewer.screenshot.screenshot` in headless chromium at a chosen
animation time. Run from the repository root::

    python scripts/screenshot.py            # writes docs/viewer.png
    python scripts/screenshot.py --html docs/viewer.html --at 0.5
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
from pathlib import Path

from detumbler.cli.main import main as detumbler
from detumbler.viewer.screenshot import screenshot

T_PLAN = 600.0  # the paper's deployment time [s], plan's default
SPEED = 60.0  # the page shows it in 10 s


def main(argv: list[str] | None = None) -> int:
    """Plan, write the page, take the screenshot; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/viewer.png"))
    parser.add_argument("--html", type=Path, help="also keep the page here")
    parser.add_argument("--at", type=float, default=0.55, help="animation fraction shown")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        page = args.html or Path(tmp) / "viewer.html"
        plan = ["plan", "--samples", "300", "--html", str(page), "--html-speed", str(SPEED)]
        with contextlib.redirect_stdout(io.StringIO()):
            code = detumbler(plan)
        if code != 0:
            print(f"detumbler {' '.join(plan)} exited {code}", file=sys.stderr)
            return code
        png = screenshot(page, args.out, t=args.at * T_PLAN / SPEED)
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
