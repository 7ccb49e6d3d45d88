"""``detumbler plan`` end to end on small N."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from detumbler.cli.main import main
from detumbler.viewer.page import read_page_commands


def test_json_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--samples", "200", "--seed", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("status", "cost", "planning_time", "path", "duration", "max_velocity"):
        assert key in out
    assert out["status"] == "exact_solution"
    assert out["cost"] >= math.pi * math.sqrt(21) / 4 - 1e-9
    assert out["duration"] == pytest.approx(600.0)
    assert out["max_velocity"] <= math.radians(0.5) and out["max_acceleration"] <= math.radians(5)
    traj = out["trajectory"]
    assert len(traj["t"]) == len(traj["q"]) and traj["t"][-1] == pytest.approx(600.0)
    assert out["path"][0] == pytest.approx([math.pi / 4, 0.0, math.pi])


def test_summary_and_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code = main(["plan", "--samples", "150", "--timing", "min-time", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "exact_solution" in text and "deg/s" in text
    names = {p.name for p in out.iterdir()}
    assert names == {
        "plan.json",
        "path.csv",
        "path.png",
        "trajectory.csv",
        "trajectory.png",
        "torques.csv",
        "torques.png",
    }
    assert (out / "path.png").read_bytes()[:4] == b"\x89PNG"
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t,q1,q2,q3,v1")
    assert json.loads((out / "plan.json").read_text())["duration"] < 600.0


def test_errors_write_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "never"
    assert main(["plan", "--samples", "100", "--T-plan", "50", "--out", str(out)]) == 2
    assert "need T_plan >=" in capsys.readouterr().err
    assert not out.exists()
    assert main(["plan", "--planner", "Nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown planner 'Nope'" in err and "BiFMTstar" in err and "RRTConnect" in err
    assert main(["plan", "--samples", "1"]) == 2
    assert "samples" in capsys.readouterr().err
    assert main(["plan", "--eta", "-1"]) == 2
    assert main(["plan", "--omega-max", "-0.5"]) == 2
    assert "--omega-max [deg/s] must be a finite number > 0, got -0.5" in capsys.readouterr().err


def test_fmtstar(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--planner", "FMTstar", "--samples", "100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "exact_solution"


def test_collision_validity(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--validity", "collision", "--samples", "100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "exact_solution"


def test_ompl_planner_through_the_plugin(capsys: pytest.CaptureFixture[str]) -> None:
    # OMPL's planners draw from OMPL's process-wide RNG, so RRTConnect's path
    # depends on what ran before in this process; a generous T_plan keeps the
    # timing step from rejecting a long (unsimplified) path.
    argv = ["plan", "--planner", "RRTConnect", "--samples", "200", "--T-plan", "20000"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "exact_solution" and out["planner"] == "RRTConnect"


def test_plan_writes_the_page(tmp_path: Path) -> None:
    page = tmp_path / "plan.html"
    assert main(["plan", "--samples", "150", "--html", str(page), "--html-speed", "60"]) == 0
    (anim,) = [c for c in read_page_commands(page.read_text()) if c["type"] == "set_animation"]
    clip = anim["animations"][0]["clip"]
    assert clip["tracks"][0]["keys"][-1]["time"] / clip["fps"] == pytest.approx(10.0)


def test_plan_html_errors_come_before_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    page = tmp_path / "missing" / "plan.html"
    assert main(["plan", "--samples", "150", "--html", str(page)]) == 2
    assert "does not exist" in capsys.readouterr().err
    page = tmp_path / "plan.html"
    assert main(["plan", "--samples", "150", "--html", str(page), "--html-speed", "0"]) == 2
    assert "--html-speed must be a finite number > 0" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
