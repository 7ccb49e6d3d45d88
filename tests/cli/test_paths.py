"""Output paths of every command: refused before any work in one line, written as a set.

Each bad path must give exit status 2 and one ``error:`` line that says what
would be valid, with nothing planned, simulated or written first: the work
itself is replaced by a function that fails the test if it is reached.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from detumbler.cli.main import main
from detumbler.output import MARKER

HAS_PROC = Path("/proc/self").is_dir()
SIM = ["simulate", "--duration", "0.5", "--samples", "11"]
PLAN = ["plan", "--samples", "120"]


def _no_work(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("the command started its work before checking its paths")


@pytest.fixture()
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make planning, simulating, benchmarking and building a scene fail the test."""
    import detumbler.cli.plan
    import detumbler.dynamics.simulation
    import detumbler.viewer.viewer
    import detumbler_bench.runner

    monkeypatch.setattr(detumbler.cli.plan, "solve", _no_work)
    monkeypatch.setattr(detumbler.dynamics.simulation, "simulate", _no_work)
    monkeypatch.setattr(detumbler_bench.runner, "run_experiment", _no_work)
    monkeypatch.setattr(detumbler.viewer.viewer, "Viewer", _no_work)


def one_error_line(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    """The single stderr line of a refused command; it must hold every needle."""
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert ": error: " in lines[0]
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


BAD_OUT = [
    pytest.param(lambda d: "", "--out: the path is empty; give a folder path", id="empty"),
    pytest.param(lambda d: str(d / "afile"), "is a file, not a folder", id="a-file"),
    pytest.param(
        lambda d: str(d / "afile" / "run"), "exists and is not a folder", id="under-a-file"
    ),
    pytest.param(
        lambda d: str(d / "theirs"), "did not write (notes.txt)", id="a-folder-of-the-users"
    ),
    pytest.param(
        lambda d: "/proc/x",
        "cannot create folders in /proc",
        id="uncreatable",
        marks=pytest.mark.skipif(not HAS_PROC, reason="needs Linux's /proc"),
    ),
]


def _scene(tmp_path: Path) -> list[str]:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "theirs").mkdir()
    (tmp_path / "theirs" / "notes.txt").write_text("keep")
    return sorted(p.name for p in tmp_path.rglob("*"))


@pytest.mark.parametrize("command", [PLAN, SIM])
@pytest.mark.parametrize(("make", "message"), BAD_OUT)
def test_bad_out_is_refused_before_any_work(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    no_work: None,
    command: list[str],
    make: Any,
    message: str,
) -> None:
    before = _scene(tmp_path)
    assert main([*command, "--out", make(tmp_path)]) == 2
    one_error_line(capsys, "--out", message)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


@pytest.mark.parametrize(("make", "message"), BAD_OUT[:3] + BAD_OUT[4:])
def test_bad_benchmark_out_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_work: None, make: Any, message: str
) -> None:
    before = _scene(tmp_path)
    assert main(["benchmark", "paper", "--quick", "--out", make(tmp_path)]) == 2
    one_error_line(capsys, "--out", message)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_the_current_folder_is_not_an_out(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    no_work: None,
) -> None:
    monkeypatch.chdir(tmp_path)
    for command in (PLAN, SIM):
        assert main([*command, "--out", "."]) == 2
        one_error_line(capsys, "--out .: is the current folder", "such as run")
    assert list(tmp_path.iterdir()) == []


BAD_HTML = [
    pytest.param(lambda d: "", "the path is empty", id="empty"),
    pytest.param(lambda d: str(d), "it is a folder", id="a-folder"),
    pytest.param(lambda d: str(d / "no" / "page.html"), "does not exist", id="no-folder"),
    pytest.param(
        lambda d: "/proc/x",
        "cannot write HTML page /proc/x",
        id="unwritable",
        marks=pytest.mark.skipif(not HAS_PROC, reason="needs Linux's /proc"),
    ),
]


@pytest.mark.parametrize(("make", "message"), BAD_HTML)
def test_bad_html_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_work: None, make: Any, message: str
) -> None:
    html = make(tmp_path)
    out = tmp_path / "ok"
    assert main([*PLAN, "--out", str(out), "--html", html]) == 2
    one_error_line(capsys, message, "give a file path in an existing, writable folder")
    assert main(["view", "--html", html]) == 2
    one_error_line(capsys, message)
    assert list(tmp_path.iterdir()) == []


def test_html_may_not_clash_with_the_set(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_work: None
) -> None:
    out = tmp_path / "run"
    assert main([*PLAN, "--out", str(out), "--html", str(out / "plan.json")]) == 2
    one_error_line(capsys, "would overwrite plan.json of --out", "deployment.html")
    assert main([*PLAN, "--out", str(out), "--html", str(out)]) == 2
    one_error_line(capsys, "is the --out folder")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # end to end
def test_a_page_inside_out_is_part_of_the_set(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)  # as README.md runs it, in a fresh folder
    assert main([*PLAN, "--out", "run", "--html", "run/deployment.html"]) == 0
    names = set(json.loads((tmp_path / "run" / MARKER).read_text())["files"])
    assert {"deployment.html", "plan.json", "trajectory.csv"} <= names
    assert (tmp_path / "run" / "deployment.html").read_text().startswith("<")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_timed_out_rerun_leaves_no_stale_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main([*PLAN, "--out", str(out)]) == 0
    assert (out / "trajectory.csv").exists() and (out / "torques.csv").exists()
    assert main([*PLAN, "--out", str(out), "--time-limit", "1e-9"]) == 1
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "path.csv", "path.png", "plan.json"]
    assert json.loads((out / "plan.json").read_text())["status"] == "timeout"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failing_plan_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import detumbler.cli._plan_output

    def broken(*args: Any, **kwargs: Any) -> bytes:
        raise OSError(28, "No space left on device")

    out, page = tmp_path / "run", tmp_path / "page.html"
    monkeypatch.setattr(detumbler.cli._plan_output, "_figure_torques", broken)
    with pytest.raises(OSError):
        main([*PLAN, "--out", str(out), "--html", str(page)])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # end to end
def test_a_page_outside_out_waits_for_the_set(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import detumbler.output

    real = detumbler.output._swap_in

    def full(*args: Any) -> None:
        raise OSError(28, "No space left on device")

    out, page = tmp_path / "run", tmp_path / "page.html"
    monkeypatch.setattr(detumbler.output, "_swap_in", full)
    assert main([*PLAN, "--out", str(out), "--html", str(page)]) == 2
    one_error_line(capsys, "No space left on device", "nothing was written")
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(detumbler.output, "_swap_in", real)
    assert main([*PLAN, "--out", str(out), "--html", str(page)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html", "run"]


@pytest.mark.slow  # end to end
def test_a_simulate_rerun_replaces_the_set(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sim"
    assert main([*SIM, "--out", str(out)]) == 0
    first = (out / "simulation.json").read_text()
    assert main([*SIM, "--out", str(out), "--duration", "0.25"]) == 0
    assert (out / "simulation.json").read_text() != first
    assert json.loads((out / MARKER).read_text())["files"] == sorted(
        p.name for p in out.iterdir() if p.name != MARKER
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim"]


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "--samples", "60", "--out", "{long}"],
        ["plan", "--samples", "60", "--html", "{long}.html"],
        ["simulate", "--out", "{long}"],
        ["view", "--html", "{long}.html"],
        ["view", "--trajectory", "{long}.csv", "--html", "page.html"],
        ["benchmark", "paper", "--quick", "--out", "{long}"],
    ],
)
def test_a_name_too_long_is_one_line_not_a_traceback(
    argv: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    long = "a" * 300  # over the 255-byte name limit of Linux file systems
    assert main([a.replace("{long}", long) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too long" in err.lower()
    assert list(tmp_path.iterdir()) == []
