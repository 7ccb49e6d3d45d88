"""The saved page in a real browser: headless Debian chromium draws the robot and plays.

The page holds the animation at ``#t=SECONDS`` (see :mod:`detumbler.viewer.page`),
and chromium runs on virtual time, so each screenshot shows a known moment
whatever the machine's speed. Skips only when no chromium binary exists.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from detumbler.cli.main import main
from detumbler.errors import InvalidInputError
from detumbler.viewer.screenshot import find_chromium, screenshot

pytestmark = pytest.mark.slow  # subprocess workers / a real browser

CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Debian's chromium is not installed (apt-get install chromium; .ci/run does this)",
)

T_PLAN = 600.0  # the paper's deployment time [s], plan's default
SPEED = 60.0  # 600 s of motion -> 10 s on the page

# Hue ranges [deg] of the URDF's colours under meshcat's lights (urdfgen.COLOURS).
HUES = {"platform gold": (35.0, 55.0), "panel blue": (205.0, 240.0), "brush orange": (10.0, 32.0)}
# Fewest pixels of each colour in a 1024 x 768 shot: the platform and panels
# cover about 20 000 pixels each, the thin brush about 150 when in view.
MIN_PIXELS = {"platform gold": 5000, "panel blue": 5000, "brush orange": 40}


def colour_masks(png: Path) -> dict[str, np.ndarray]:
    """Boolean masks ``(h, w)`` of pixels in each robot colour."""
    hsv = np.asarray(Image.open(png).convert("RGB").convert("HSV"), dtype=float)
    hue = hsv[..., 0] * 360.0 / 255.0
    vivid = (hsv[..., 1] > 0.5 * 255) & (hsv[..., 2] > 0.25 * 255)
    return {name: vivid & (hue >= lo) & (hue <= hi) for name, (lo, hi) in HUES.items()}


def plan_page(page: Path) -> Path:
    """The paper's deployment planned by Bi-FMT* and written by ``detumbler plan --html``.

    ``scripts/screenshot.py`` makes the README's picture with the same command
    and :func:`detumbler.viewer.screenshot.screenshot`.
    """
    argv = ["plan", "--samples", "300", "--html", str(page), "--html-speed", str(SPEED)]
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    if code != 0:
        raise AssertionError(f"detumbler {' '.join(argv)} exited {code}")
    return page


@pytest.fixture(scope="module")
def shots(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("browser")
    page = plan_page(tmp / "plan.html")
    # Between the start and goal ghosts, so no ghost tints the robot's colours.
    return {
        when: screenshot(page, tmp / f"{when}.png", t=frac * T_PLAN / SPEED, chromium=CHROMIUM)
        for when, frac in (("early", 0.3), ("late", 0.7))
    }


def test_the_robot_is_drawn_where_it_stands(shots: dict[str, Path]) -> None:
    for when, png in shots.items():
        masks = colour_masks(png)
        h, w = next(iter(masks.values())).shape
        # The camera looks at the robot: it fills the middle of the window...
        middle = (slice(int(0.05 * h), int(0.80 * h)), slice(int(0.2 * w), int(0.8 * w)))
        for name, mask in masks.items():
            count = int(mask[middle].sum())
            assert count >= MIN_PIXELS[name], f"{when}: {count} px of {name}"
        # ...and the corners are background, not a screen full of one colour.
        corner = np.zeros((h, w), dtype=bool)
        corner[: h // 8, : w // 8] = corner[-h // 8 :, : w // 8] = corner[-h // 8 :, -w // 8 :] = (
            True
        )
        assert not any(mask[corner].any() for mask in masks.values()), when


def test_two_animation_times_differ(shots: dict[str, Path]) -> None:
    a = np.asarray(Image.open(shots["early"]).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(shots["late"]).convert("RGB"), dtype=int)
    changed = np.abs(a - b).sum(axis=2) > 30
    assert changed.mean() > 0.005, f"only {changed.mean():.4%} of the pixels changed"


def test_same_time_gives_the_same_picture(shots: dict[str, Path], tmp_path: Path) -> None:
    page = next(iter(shots.values())).parent / "plan.html"
    again = screenshot(page, tmp_path / "again.png", t=0.3 * T_PLAN / SPEED, chromium=CHROMIUM)
    a = np.asarray(Image.open(shots["early"]).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(again).convert("RGB"), dtype=int)
    assert (np.abs(a - b).sum(axis=2) > 30).mean() < 0.001


def test_screenshot_rejects_bad_input(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="not a file"):
        screenshot(tmp_path / "missing.html", tmp_path / "x.png")
    (tmp_path / "p.html").write_text("<html></html>")
    with pytest.raises(InvalidInputError, match=">= 0"):
        screenshot(tmp_path / "p.html", tmp_path / "x.png", t=-1.0)
