"""Results folders: what is refused before anything is written, the lock, overwrite."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from detumbler_ompl.bench import folder
from detumbler_ompl.bench.runner import run_experiment

from detumbler._output import MARKER
from detumbler.errors import InvalidInputError

PLAN = {"database": "paper", "variants": [{"name": "paper", "runs": 2}]}


def _snapshot(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _result(root: Path, plan: dict = PLAN) -> None:
    """A finished result as the runner leaves it: marker, a stored job, outputs."""
    root.mkdir(parents=True)
    folder.write_marker(root, plan, ["paper.db", "paper-q00.log", "results.md"])
    folder.store_job(root, "paper__q00__BFMT__r0000-0001", {"spec": {}, "status": "ok"})
    for name in ("paper.db", "paper-q00.log", "results.md"):
        (root / name).write_text(name)


def test_a_users_file_refuses_the_folder_in_every_mode(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    _result(root)
    (root / "notes.txt").write_text("mine")
    before = _snapshot(root)
    for mode in folder.MODES:
        with pytest.raises(InvalidInputError, match=r"did not write \(notes.txt\).*another --out"):
            folder.check(root, PLAN, mode)
    assert _snapshot(root) == before


def test_an_earlier_result_needs_resume_or_overwrite(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    _result(root)
    with pytest.raises(InvalidInputError, match="--resume to continue it, --overwrite"):
        folder.check(root, PLAN, "new")
    folder.check(root, PLAN, "resume")
    folder.check(root, PLAN, "overwrite")
    other = {"database": "paper", "variants": [{"name": "paper", "runs": 3}]}
    with pytest.raises(InvalidInputError, match="another plan"):
        folder.check(root, other, "resume")


def test_an_empty_or_new_folder_is_accepted(tmp_path: Path) -> None:
    folder.check(tmp_path / "new" / "paper", PLAN, "new")
    (tmp_path / "empty").mkdir()
    folder.check(tmp_path / "empty", PLAN, "new")
    assert not (tmp_path / "new").exists()


def test_committed_results_without_marker_count_as_detumblers(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    root.mkdir()
    for name in ("paper.db", "paper-q00.log", "results.md", "time.png", "jobs/q00-BFMT-r0.log"):
        (root / name).parent.mkdir(exist_ok=True)
        (root / name).write_text("x")
    assert folder.foreign(root) == []
    with pytest.raises(InvalidInputError, match="earlier run"):
        folder.check(root, PLAN, "new")
    (root / "paper.ods").write_text("a spreadsheet")
    assert folder.foreign(root) == ["paper.ods"]


def test_another_commands_output_set_is_not_ours(tmp_path: Path) -> None:
    root = tmp_path / "plan"
    root.mkdir()
    (root / MARKER).write_text(json.dumps({"files": ["path.csv"]}))
    (root / "path.csv").write_text("1,2")
    assert set(folder.foreign(root)) == {MARKER, "path.csv"}


def test_overwrite_removes_only_detumblers_files(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    _result(root)
    with folder.locked(root):
        folder.clear(root)
        assert sorted(p.name for p in root.iterdir()) == [folder.LOCK]
    assert root.is_dir() and list(root.iterdir()) == []  # it was there before: kept


def test_a_folder_in_use_is_refused_naming_the_holder(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    root.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        doc = {"pid": holder.pid, "host": socket.gethostname(), "since": "now", "command": "x y"}
        (root / folder.LOCK).write_text(json.dumps(doc))
        with pytest.raises(InvalidInputError, match=rf"in use .*pid {holder.pid} on .*x y"):
            folder.check(root, PLAN, "new")
        with pytest.raises(InvalidInputError, match="in use"), folder.locked(root):
            pass
    finally:
        holder.kill()
        holder.wait()
    # The holder is gone: its lock is stale and taken over.
    with folder.locked(root):
        assert json.loads((root / folder.LOCK).read_text())["pid"] != holder.pid
    assert not (root / folder.LOCK).exists()


def test_stored_jobs_are_whole_files(tmp_path: Path) -> None:
    folder.store_job(tmp_path, "a", {"spec": {"x": 1}})
    (tmp_path / folder.RUNS / ".a.json.123-abcd.tmp").write_text("{half")  # a killed write
    assert folder.finished_jobs(tmp_path) == {"a": {"spec": {"x": 1}}}
    assert folder.foreign(tmp_path) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"time_limit": math.nan}, "time_limit must be a finite number"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"runs": 0}, "runs must be an integer >= 1"),
        ({"samples": 1}, "samples must be an integer >= 2"),
        ({"jobs": 0}, "jobs must be an integer >= 1"),
        ({"planners": ["Dijkstra"]}, "unknown planner"),
        ({"scheduler": " "}, "empty address"),
    ],
)
def test_bad_arguments_fail_before_the_disk(tmp_path: Path, kwargs: dict, match: str) -> None:
    root = tmp_path / "out" / "paper"
    _result(root)
    before = _snapshot(root)
    with pytest.raises(InvalidInputError, match=match):
        run_experiment("paper", quick=True, out=tmp_path / "out", mode="overwrite", **kwargs)
    assert _snapshot(root) == before
    with pytest.raises(InvalidInputError, match=match):
        run_experiment("paper", quick=True, out=tmp_path / "new", **kwargs)
    assert not (tmp_path / "new").exists()


def test_quick_runs_do_not_default_to_the_committed_results() -> None:
    from detumbler.cli.benchmark import DEFAULT_OUT, check_arguments
    from detumbler.cli.main import build_parser

    parser = build_parser()
    quick = parser.parse_args(["benchmark", "paper", "--quick"])
    check_arguments(quick)
    full = parser.parse_args(["benchmark", "paper"])
    check_arguments(full)
    assert full.out == DEFAULT_OUT == "benchmarks/results"
    assert Path(quick.out) != Path(DEFAULT_OUT)
    assert Path(DEFAULT_OUT) not in Path(quick.out).parents


def test_cli_refuses_nan_and_both_modes(capsys: pytest.CaptureFixture[str]) -> None:
    from detumbler.cli.main import main

    assert main(["benchmark", "paper", "--time-limit", "nan", "--out", "/nonexistent/x"]) == 2
    assert "--time-limit must be a number" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["benchmark", "paper", "--resume", "--overwrite"])
    assert "not allowed with argument" in capsys.readouterr().err


@pytest.mark.slow  # the client tries to connect for 10 s
def test_an_unreachable_scheduler_is_refused_and_nothing_is_left(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="tcp://127.0.0.1:9: cannot connect"):
        run_experiment("paper", quick=True, out=tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["benchmark", "campaign"])
def test_cli_keeps_a_users_file_in_the_results_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    from detumbler.cli.main import main

    if command == "benchmark":
        argv, root = ["benchmark", "paper", "--quick", "--out", str(tmp_path)], tmp_path / "paper"
    else:
        campaign = tmp_path / "c.toml"
        campaign.write_text('[[experiments]]\nexperiment = "paper"\nquick = true\n')
        root = tmp_path / "results"
        argv = ["campaign", str(campaign), "--out", str(root)]
    root.mkdir()
    (root / "notes.txt").write_text("mine")
    for extra in ([], ["--overwrite"], ["--resume"]):
        assert main([*argv, *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "did not write (notes.txt)" in err[0], err
    assert [p.name for p in root.iterdir()] == ["notes.txt"]
    assert (root / "notes.txt").read_text() == "mine"


def test_the_scheduler_comes_from_the_flag_or_the_environment(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from detumbler.cli.benchmark import SCHEDULER_ENV, check_arguments
    from detumbler.cli.main import build_parser

    parser = build_parser()
    monkeypatch.setenv(SCHEDULER_ENV, "tcp://10.0.0.1:8786")
    args = parser.parse_args(["benchmark", "paper"])
    check_arguments(args)
    assert args.scheduler == "tcp://10.0.0.1:8786"
    args = parser.parse_args(["benchmark", "paper", "--scheduler", "tcp://h:1"])
    check_arguments(args)
    assert args.scheduler == "tcp://h:1"
    monkeypatch.delenv(SCHEDULER_ENV)
    args = parser.parse_args(["campaign", "c.toml"])
    assert args.scheduler is None and args.jobs == 1
    args = parser.parse_args(["benchmark", "paper", "--jobs", "0"])
    with pytest.raises(InvalidInputError, match="--jobs must be an integer >= 1"):
        check_arguments(args)
