"""``detumbler plan --variant/--objective/--neighbourhood/--ordering/--termination``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from detumbler.cli.main import main
from detumbler.planning.bifmt import radius
from detumbler.planning.objectives import JacobianTrace
from detumbler.planning.problem import DeploymentProblem


def test_paper_variant_reports_the_papers_terms(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--variant", "paper", "--samples", "300", "--T-plan", "1200"]
    assert main([*argv, "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["variant"] == "paper" and r["objective"] == "jacobian-trace-eq10"
    assert r["free_volume_source"] == "exact"
    assert r["free_volume"] == pytest.approx(2 * math.pi**3)
    assert r["neighbours"] is None and r["radius"] == pytest.approx(
        radius(302, 3, 2 * math.pi**3, 0.2)
    )
    # the reported cost is J of the reported path with eq. (10)'s nine columns:
    # the six revolute columns' J plus 3 x the path length (three unit columns)
    path = np.array(r["path"])
    J = JacobianTrace.for_problem(DeploymentProblem.paper())
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    assert r["cost"] == pytest.approx(J.path_cost(path) + 3.0 * length, rel=1e-9)
    assert r["dt"] == pytest.approx(1200.0 / (r["waypoints"] + 1))
    assert r["dt_paper_N"] == pytest.approx(1200.0 / 301)
    assert main(argv) == 0
    text = capsys.readouterr().out
    for term in ("variant paper", "N = 300 samples", "ball r = ", "(exact)", "planning time",
                 "path [deg]     (45.0, 0.0, 180.0);", "T_plan         1200 s",
                 "dt, eq. (23)", "would give 3.987 s", "peak speed", "peak accel.",
                 "J = integral of tr(J J^T) ds, eq. (10)'s nine columns"):  # fmt: skip
        assert term in text


def test_ingredient_flags_reach_the_planner(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--samples", "300", "--T-plan", "1200", "--neighbourhood", "ball"]
    argv += ["--ordering", "cost"]
    assert main([*argv, "--termination", "first-meeting", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["settings"] == {
        "variant": "default",
        "neighbourhood": "ball",
        "ordering": "cost",
        "termination": "first-meeting",
    }
    assert r["radius"] is not None and r["free_volume_source"] == "estimate"
    assert r["objective"] == "length"
    assert main([*argv[:5], "--objective", "jacobian-trace", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["settings"]["ordering"] == "cost" and r["neighbours"] is not None
    J = JacobianTrace.for_problem(DeploymentProblem.paper())
    assert r["cost"] == pytest.approx(J.path_cost(np.array(r["path"])), rel=1e-12)


def test_starek_and_epsilon_stops_reach_the_planner(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--samples", "400", "--json"]
    assert main(argv) == 0
    exact = json.loads(capsys.readouterr().out)
    assert main([*argv, "--termination", "starek"]) == 0
    starek = json.loads(capsys.readouterr().out)
    assert starek["settings"]["termination"] == "starek" and starek["cost"] >= exact["cost"]
    assert main([*argv, "--epsilon", "0.2"]) == 0
    eps = json.loads(capsys.readouterr().out)
    assert eps["settings"]["epsilon"] == 0.2 and eps["cost"] <= 1.2 * exact["cost"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--variant", "paper", "--neighbourhood", "knn"],
         "--variant paper uses --neighbourhood ball, got --neighbourhood knn"),
        (["--variant", "paper", "--objective", "length"], "--variant paper uses --objective"),
        (["--variant", "paper", "--termination", "optimal"], "drop --termination"),
        (["--objective", "jacobian-trace", "--ordering", "cost-to-go"],
         "--objective jacobian-trace does not provide; use --ordering cost"),
        (["--planner", "RRTConnect", "--neighbourhood", "ball"],
         "--neighbourhood sets detumbler's own planners"),
        (["--planner", "RRTConnect", "--variant", "paper"], "--variant sets detumbler's own"),
        (["--objective", "time"], "invalid choice: 'time'"),
        (["--termination", "first"], "invalid choice: 'first'"),
        (["--epsilon", "-0.5"], "epsilon must be a number in [0, 1000]"),
        (["--epsilon", "nan"], "epsilon must be a number in [0, 1000]"),
        (["--termination", "starek", "--epsilon", "0.1"], "bounds the 'optimal' stop"),
        (["--variant", "paper", "--epsilon", "0.1"], "--variant paper uses --epsilon"),
    ],
)  # fmt: skip
def test_bad_combinations_are_refused_before_planning(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    message: str,
) -> None:
    import detumbler.cli.plan

    def no_planning(*args: object) -> None:
        raise AssertionError("planned before checking the options")

    monkeypatch.setattr(detumbler.cli.plan, "solve", no_planning)
    with pytest.raises(SystemExit) if "invalid choice" in message else _nothing():
        assert main(["plan", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


class _nothing:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


def test_help_says_what_the_flags_do(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "with knn it sets k = ceil(e (2 + eta)^d / d ln n)" in text
    assert "the paper's N is its sampling number" in text
    assert "first-meeting' = the first iteration where the trees meet" in text
    assert "{jacobian-trace,jacobian-trace-eq10,length,platform-disturbance}" in text


@pytest.mark.parametrize(
    "flags",
    [["--objective", "jacobian-trace"], ["--variant", "paper"]],
)
def test_robots_refuse_the_paper_arms_objectives(
    flags: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["plan", "--robot", "ur5", "--goal", "0", "-1", "1", "0", "0", "0", *flags])
    assert code == 2
    assert "with --urdf/--robot the objective is length or platform-disturbance" in (
        capsys.readouterr().err
    )
