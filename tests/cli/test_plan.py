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
    turn = out["platform_attitude_change"]
    assert 0.0 < turn["angle_deg"] < 180.0
    assert sum(x * x for x in turn["axis"]) == pytest.approx(1.0)
    assert out["platform_peak_rate"] > 0 and out["platform_peak_torque"] > 0


def test_platform_flags_reach_the_attitude_report(capsys: pytest.CaptureFixture[str]) -> None:
    from detumbler.dynamics.attitude import platform_attitude
    from detumbler.params import PAPER
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import time_path

    argv = ["plan", "--samples", "200", "--seed", "1", "--json"]
    assert main(argv) == 0
    paper = json.loads(capsys.readouterr().out)
    flags = ["--panel-offset", "2.4", "--platform-inertia-scale", "1.2"]
    assert main([*argv, *flags]) == 0
    moved = json.loads(capsys.readouterr().out)
    assert moved["path"] == paper["path"]  # the path is planned on joint length alone
    # the report is the attitude of that path on the robot the flags describe
    problem = DeploymentProblem.paper()
    traj = time_path(moved["path"], T_plan=600.0, problem=problem)
    params = PAPER.with_platform(inertia_scale=1.2, panel_offset=2.4)
    att = platform_attitude(traj, lift=problem.to_full, params=params)
    assert moved["platform_attitude_change"]["angle_deg"] == pytest.approx(
        math.degrees(att.angle), rel=1e-9
    )
    assert moved["platform_peak_rate"] < paper["platform_peak_rate"]  # a heavier platform
    assert main(["plan", "--panel-offset", "1.5"]) == 2
    assert "--panel-offset must be a finite number >= 1.8 m" in capsys.readouterr().err
    assert main(["plan", "--platform-inertia-scale", "0"]) == 2
    assert "--platform-inertia-scale must be a finite number > 0" in capsys.readouterr().err


def test_summary_and_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code = main(["plan", "--samples", "150", "--timing", "min-time", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "exact_solution" in text and "deg/s" in text
    names = {p.name for p in out.iterdir()}
    assert names == {
        ".detumbler-output",
        "plan.json",
        "path.csv",
        "path.png",
        "trajectory.csv",
        "trajectory.png",
        "torques.csv",
        "torques.png",
        "attitude.csv",
        "attitude.png",
    }
    assert (out / "path.png").read_bytes()[:4] == b"\x89PNG"
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t,q1,q2,q3,v1")
    assert json.loads((out / "plan.json").read_text())["duration"] < 600.0


def test_errors_write_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "never"
    assert main(["plan", "--samples", "100", "--T-plan", "-50", "--out", str(out)]) == 2
    assert "--T-plan [s] must be a finite number > 0, got -50" in capsys.readouterr().err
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


@pytest.mark.slow  # end to end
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


def test_plan_html_never_replaces_a_users_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The issue's probe: ``plan --samples 200 --html script.py`` replaced script.py."""
    script = tmp_path / "script.py"
    script.write_text("print('mine')\n")
    assert main(["plan", "--samples", "200", "--html", str(script)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the file exists and detumbler did not write it" in err[0], err
    assert script.read_text() == "print('mine')\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["script.py"]


def test_plan_html_replaces_a_page_it_wrote(tmp_path: Path) -> None:
    page = tmp_path / "plan.html"
    for _ in range(2):
        assert main(["plan", "--samples", "150", "--html", str(page)]) == 0
    assert '<meta name="generator" content="detumbler' in page.read_text()[:4096]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.html"]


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


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--T-plan", "0", "--T-plan [s] must be a finite number > 0, got 0.0"),
        ("--T-plan", "nan", "--T-plan [s] must be a finite number > 0, got nan"),
        ("--omega-max", "inf", "--omega-max [deg/s] must be a finite number > 0"),
        ("--domega-max", "-1", "--domega-max [deg/s^2] must be a finite number > 0"),
        ("--waypoints", "-1", "--waypoints must be an integer in [0, 100000]"),
        ("--samples", "1", "--samples must be an integer in [2, 1000000000]"),
        ("--samples", str(10**30), "--samples must be an integer in [2, 1000000000]"),
        ("--seed", "-1", "--seed must be an integer in [0, 2^63)"),
        ("--eta", "1e103", "--eta must be a finite number > 0 and <= 100"),
        ("--eta", "0", "--eta must be a finite number > 0"),
        ("--time-limit", "0", "--time-limit must be a number of seconds in (0, 1000000]"),
        ("--time-limit", "1e10", "--time-limit must be a number of seconds in (0, 1000000]"),
        ("--planner", "Nope", "--planner: unknown planner 'Nope'; valid: "),
    ],
)
def test_options_are_checked_before_planning_and_named_by_flag(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    flag: str,
    value: str,
    message: str,
) -> None:
    import detumbler.cli.plan

    def no_planning(*args: object) -> None:
        raise AssertionError("planned before checking the options")

    monkeypatch.setattr(detumbler.cli.plan, "solve", no_planning)
    assert main(["plan", flag, value]) == 2
    err = capsys.readouterr().err
    assert message in err and "T_plan" not in err and "Traceback" not in err


def test_an_infinite_time_limit_says_why_it_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    # OMPL's anytime planners would never return, and OMPL's clock overflows on
    # huge limits (RRTConnect then stops at once, unsolved), so inf is refused.
    assert main(["plan", "--time-limit", "inf"]) == 2
    err = capsys.readouterr().err
    assert "--time-limit must be finite, at most 1000000 s" in err
    assert "plan until the limit, so inf would never return" in err


@pytest.mark.parametrize("planner", ["BiFMTstar", "RRTConnect"])
def test_a_path_that_needs_a_longer_T_plan_is_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], planner: str
) -> None:
    out = tmp_path / "run"
    argv = ["plan", "--planner", planner, "--samples", "100", "--T-plan", "50", "--out", str(out)]
    assert main([*argv, "--json"]) == 1
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert report["status"] == "exact_solution" and report["timed"] is False
    assert len(report["path"]) >= 2 and report["min_T_plan"] > 50.0
    need = report["min_T_plan"]
    line = captured.err.strip()
    assert line.startswith("detumbler plan: path found but not timed:")
    assert f"--T-plan >= {need:.6g} s, got --T-plan 50" in line
    assert f"rerun with --T-plan {math.ceil(need)} or more" in line and "T_plan" not in line
    assert sorted(p.name for p in out.iterdir()) == [
        ".detumbler-output",
        "path.csv",
        "path.png",
        "plan.json",
    ]
    assert json.loads((out / "plan.json").read_text())["min_T_plan"] == need
    # the suggested --T-plan is enough
    argv[-3] = str(math.ceil(need))
    assert main([*argv, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["timed"] is True


def test_the_summary_of_an_untimed_path(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--samples", "100", "--T-plan", "50"]) == 1
    captured = capsys.readouterr()
    assert "exact_solution, not timed" in captured.out and "cost" in captured.out
    assert "duration" not in captured.out and "--T-plan >=" in captured.err


def test_objective_platform_disturbance(capsys: pytest.CaptureFixture[str]) -> None:
    from detumbler.planning.objectives import PlatformDisturbance
    from detumbler.planning.problem import DeploymentProblem

    argv = ["plan", "--samples", "200", "--json", "--objective", "platform-disturbance"]
    assert main([*argv, "--disturbance-weight", "2.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    reference = PlatformDisturbance.for_problem(DeploymentProblem.paper(), weight=2.5)
    assert out["cost"] == pytest.approx(reference.path_cost(out["path"]), rel=1e-9)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--disturbance-weight", "2"], "applies to --objective platform-disturbance only"),
        (["--objective", "platform-disturbance", "--disturbance-weight", "nan"], ">= 0"),
    ],
)
def test_bad_objective_options(
    extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", "--samples", "50", *extra]) == 2
    assert message in capsys.readouterr().err


def test_html_floating_page(tmp_path: Path) -> None:
    page = tmp_path / "floating.html"
    assert main(["plan", "--samples", "150", "--html", str(page), "--html-floating"]) == 0
    commands = read_page_commands(page.read_text())
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert "/robot/platform_0" in {a["path"] for a in anim["animations"]}


def test_the_papers_plan_imports_nothing_it_does_not_use(tmp_path: Path) -> None:
    """``detumbler plan`` loads no interpolation, k-d tree, plotting, cluster, OMPL or viewer."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from detumbler.cli.main import main\n"
        "assert main(['plan', '--samples', '200', '--json']) == 0\n"
        "heavy = ('scipy.interpolate', 'scipy.spatial', 'matplotlib', 'dask', 'distributed',"
        " 'ompl', 'meshcat')\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy or m.startswith(heavy)),"
        " file=sys.stderr)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=True
    )
    assert done.stderr.strip().splitlines()[-1] == "[]", done.stderr


def test_points_and_interpolation_flags(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--samples", "200", "--seed", "1", "--points", "path"]
    assert main([*argv, "--interpolation", "local-cubic", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["points"], out["interpolation"]) == ("path", "local-cubic")
    assert out["waypoints"] == min(len(out["path"]), 12) - 2
    # the trajectory starts at rest and passes through the path's vertices at the knots
    traj = out["trajectory"]
    assert traj["v"][0] == pytest.approx([0.0] * 3, abs=1e-15)
    per_step = (len(traj["t"]) - 1) // (out["waypoints"] + 1)
    knots = traj["q"][::per_step]
    assert all(any(k == pytest.approx(p, abs=1e-12) for p in out["path"]) for k in knots)
    assert out["max_velocity"] <= math.radians(0.5) and out["max_acceleration"] <= math.radians(5)
    assert main([*argv, "--timing", "min-time"]) == 0
    assert "interpolation  spline through" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["plan", "--interpolation", "quintic"])
    assert "invalid choice: 'quintic'" in capsys.readouterr().err
