"""Make ``docs/viewer.png``, the README's picture of the viewer.

It takes the browser test's path (``tests/test_viewer_browser.py``): a page
written by :func:`detumbler.viewer.write_plan_page`, rendered by
:func:`detumbler.screenshot.screenshot` in headless chromium at a chosen
animation time. Run from the repository root::

    python scripts/screenshot.py            # writes docs/viewer.png
    python scripts/screenshot.py --html docs/viewer.html --at 0.5
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from detumbler.motion import LOCKED_WRIST, JointMotion
from detumbler.screenshot import screenshot
from detumbler.viewer import write_plan_page

START3 = np.array([math.pi / 4, 0.0, math.pi])
GOAL3 = np.array([0.0, math.pi / 2, 0.0])
T_PLAN = 600.0
SPEED = 60.0


def to_full(Q: np.ndarray) -> np.ndarray:
    """(q1, q2, q3) rows with the wrist locked, eq. (26)."""
    Q = np.asarray(Q, dtype=float).reshape(-1, 3)
    return np.hstack([Q, np.broadcast_to(LOCKED_WRIST, (Q.shape[0], 3))])


def paper_page(path: Path) -> Path:
    """The paper query's deployment: the straight joint-space segment (its optimum)."""
    t = np.linspace(0.0, T_PLAN, 61)
    s = 0.5 - 0.5 * np.cos(math.pi * t / T_PLAN)  # rest to rest
    motion = JointMotion.from_arrays(t, START3 + (GOAL3 - START3) * s[:, None])
    problem = SimpleNamespace(start=START3, goal=GOAL3, to_full=to_full, obstacles=())
    return write_plan_page(path, problem, None, motion, speed=SPEED)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/viewer.png"))
    parser.add_argument("--html", type=Path, help="also keep the page here")
    parser.add_argument("--at", type=float, default=0.55, help="animation fraction shown")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        page = paper_page(args.html or Path(tmp) / "viewer.html")
        png = screenshot(page, args.out, t=args.at * T_PLAN / SPEED)
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
