"""``detumbler view``: page output, live mode, and clear errors that write nothing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from detumbler.cli.main import main
from detumbler.viewer.motion import JointMotion, save_motion
from detumbler.viewer.page import read_page_commands


@pytest.fixture()
def trajectory(tmp_path: Path) -> Path:
    t = np.linspace(0.0, 300.0, 7)
    start, goal = np.array([math.pi / 4, 0.0, math.pi]), np.array([0.0, math.pi / 2, 0.0])
    motion = JointMotion.from_arrays(t, start + (goal - start) * (t / 300.0)[:, None])
    return save_motion(tmp_path / "trajectory.csv", motion)


def test_html_page_with_animation(
    trajectory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "view.html"
    code = main(["view", "--trajectory", str(trajectory), "--speed", "30", "--html", str(out)])
    assert code == 0
    assert "shown in 10.0 s" in capsys.readouterr().out
    commands = read_page_commands(out.read_text())
    assert any(c["type"] == "set_animation" for c in commands)


@pytest.mark.parametrize("robot", [False, True])
def test_view_html_never_replaces_a_users_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], robot: bool
) -> None:
    """The issue's probe: ``view --html mine.html`` replaced the user's page."""
    mine = tmp_path / "mine.html"
    mine.write_text("<html><body>my notes</body></html>")
    extra = ["--robot", "ur5"] if robot else ["--q", "0", "90", "0", "0", "90", "0"]
    assert main(["view", *extra, "--html", str(mine)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the file exists and detumbler did not write it" in err[0], err
    assert mine.read_text() == "<html><body>my notes</body></html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.html"]


def test_view_html_replaces_a_page_it_wrote(tmp_path: Path) -> None:
    out = tmp_path / "robot.html"
    for q in ("0", "45"):
        assert main(["view", "--q", q, "90", "0", "0", "90", "0", "--html", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.html"]


def test_robot_only_page(tmp_path: Path) -> None:
    out = tmp_path / "robot.html"
    assert main(["view", "--q", "0", "90", "0", "0", "90", "0", "--html", str(out)]) == 0
    commands = read_page_commands(out.read_text())
    assert not any(c["type"] == "set_animation" for c in commands)


def test_live_prints_a_local_url(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", "--no-wait"]) == 0
    assert "meshcat: http://127.0.0.1:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--speed", "0"], "--speed must be a finite number > 0"),
        (["--speed", "-2"], "--speed must be a finite number > 0"),
        (["--fps", "0"], "--fps must be a finite number > 0"),
    ],
)
def test_bad_numbers(
    trajectory: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    extra: list[str],
    message: str,
) -> None:
    out = tmp_path / "view.html"
    assert main(["view", "--trajectory", str(trajectory), "--html", str(out), *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_trajectory_for_another_robot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "seven.csv"
    bad.write_text("t,q1,q2,q3,q4,q5,q6,q7\n0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0\n")
    out = tmp_path / "view.html"
    assert main(["view", "--trajectory", str(bad), "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert "do not fit this robot's arm" in err and "valid: q1..q6" in err
    assert not out.exists()


def test_unwritable_html(
    trajectory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "missing" / "view.html"
    assert main(["view", "--trajectory", str(trajectory), "--html", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.parent.exists()


def test_plan_on_the_spot_with_trees(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "planned.html"
    argv = ["view", "--plan", "--samples", "150", "--show-trees", "--html", str(out)]
    assert main(argv) == 0
    assert "exact_solution" in capsys.readouterr().out
    commands = read_page_commands(out.read_text())
    layers = {c["path"].split("/")[1] for c in commands if c["type"] == "set_object"}
    assert {"trees", "samples", "start_pose", "goal_pose", "tip_path"} <= layers
    assert any(c["type"] == "set_animation" for c in commands)
    visible = [c for c in commands if c["type"] == "set_property" and c["path"] == "/trees"]
    assert visible[-1]["value"] is True


def test_plan_and_trajectory_together(trajectory: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", "--plan", "--trajectory", str(trajectory), "--no-wait"]) == 2
    assert "not both" in capsys.readouterr().err


@pytest.mark.slow
def test_reads_what_plan_out_writes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["plan", "--samples", "150", "--out", str(out)]) == 0
    for name in ("trajectory.csv", "plan.json"):
        page = tmp_path / f"{name}.html"
        assert main(["view", "--trajectory", str(out / name), "--html", str(page)]) == 0
        assert any(c["type"] == "set_animation" for c in read_page_commands(page.read_text()))
    page = tmp_path / "path.html"
    assert main(["view", "--trajectory", str(out / "path.csv"), "--html", str(page)]) == 2
    assert not page.exists()


@pytest.mark.parametrize(
    ("q", "named"),
    [
        (["181", "0", "0", "0", "0", "0"], "q1 = 181"),
        (["0", "0", "0", "0", "0", "-200"], "q6 = -200"),
        (["0", "nan", "0", "0", "0", "0"], "q2 = nan"),
    ],
)
def test_q_outside_the_joint_bounds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], q: list[str], named: str
) -> None:
    out = tmp_path / "robot.html"
    assert main(["view", "--q", *q, "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--q: {named} deg outside the joint bounds" in err
    assert "[-180, 180] deg ([-pi, pi] rad)" in err
    assert not out.exists()


def test_q_on_the_joint_bounds_is_shown(tmp_path: Path) -> None:
    out = tmp_path / "robot.html"
    assert main(["view", "--q", "180", "-180", "0", "0", "0", "0", "--html", str(out)]) == 0
    assert out.exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--samples", "500"], "--samples needs --plan"),
        (["--show-trees"], "--show-trees needs --plan"),
        (
            ["--show-trees", "--samples", "5", "--T-plan", "9"],
            "--show-trees, --samples, --T-plan need",
        ),
        (["--samples", "1000"], "--samples needs --plan"),  # the default value, given
    ],
)
def test_planning_options_need_plan(
    trajectory: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    extra: list[str],
    message: str,
) -> None:
    out = tmp_path / "view.html"
    assert main(["view", "--trajectory", str(trajectory), "--html", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "add --plan, or leave them out" in err
    assert not out.exists()


def test_planning_options_with_plan_are_checked_before_planning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import detumbler.cli.plan

    def no_planning(*args: object) -> None:
        raise AssertionError("planned before checking the options")

    monkeypatch.setattr(detumbler.cli.plan, "solve", no_planning)
    out = tmp_path / "planned.html"
    assert main(["view", "--plan", "--T-plan", "-1", "--html", str(out)]) == 2
    assert "--T-plan [s] must be a finite number > 0" in capsys.readouterr().err
    assert not out.exists()


def test_a_planned_path_that_needs_a_longer_T_plan_names_the_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "planned.html"
    assert main(["view", "--plan", "--samples", "100", "--T-plan", "50", "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert "needs --T-plan >= " in err and "got --T-plan 50; rerun with --T-plan" in err
    assert "T_plan" not in err and not out.exists()
