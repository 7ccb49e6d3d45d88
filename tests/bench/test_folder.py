"""Results folders: what is refused before anything is written, the lock, overwrite."""

from __future__ import annotations

import errno
import json
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from detumbler.errors import InvalidInputError
from detumbler.output import MARKER
from detumbler_bench import folder
from detumbler_bench.runner import run_experiment

PLAN = {"database": "paper", "variants": [{"name": "paper", "runs": 2}]}


def _snapshot(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _result(root: Path, plan: dict = PLAN) -> folder.Record:
    """A finished result as the runner leaves it: marker, a stored job, outputs."""
    root.mkdir(parents=True)
    record = folder.Record(root, plan)
    record.add(["paper.db", "paper-q00.log", "results.md"])
    folder.store_job(root, "paper__q00__BFMT__r0000-0001", {"spec": {}, "status": "ok"}, record)
    for name in ("paper.db", "paper-q00.log", "results.md"):
        (root / name).write_text(name)
    return record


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


def test_result_names_without_a_marker_are_not_ours(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    root.mkdir()
    for name in ("paper.db", "paper-q00.log", "results.md", "time.png", "jobs/q00-BFMT-r0.log"):
        (root / name).parent.mkdir(exist_ok=True)
        (root / name).write_text("x")
    before = _snapshot(root)
    expected = ["jobs/q00-BFMT-r0.log", "paper-q00.log", "paper.db", "results.md", "time.png"]
    assert folder.foreign(root) == expected
    for mode in folder.MODES:
        with pytest.raises(
            InvalidInputError, match=r"did not write \(jobs/q00.*\): no detumbler marker"
        ):
            folder.check(root, PLAN, mode)
    assert _snapshot(root) == before


def test_a_file_the_marker_does_not_list_is_not_ours_whatever_its_name(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    _result(root)
    for name in ("runs/mine.json", "paper-q01.log", "runs/.mine.json.1-0123abcd.tmp", "time.png"):
        (root / name).write_text("mine")
    before = _snapshot(root)
    alien = ["paper-q01.log", "runs/.mine.json.1-0123abcd.tmp", "runs/mine.json", "time.png"]
    assert folder.foreign(root) == alien
    for mode in folder.MODES:
        with pytest.raises(
            InvalidInputError, match=r"runs/mine.json.*\): its marker .* does not list"
        ):
            folder.check(root, PLAN, mode)
    with folder.locked(root):
        folder.clear(root)  # even when called without check: only the listed files go
    assert sorted(_snapshot(root)) == sorted(alien)
    assert _snapshot(root) == {k: v for k, v in before.items() if k in alien}


def test_a_listed_name_that_is_a_link_or_a_folder_is_not_ours(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    _result(root)
    (root / "results.md").unlink()
    (root / "results.md").symlink_to(tmp_path / "elsewhere.md")
    (root / "paper.db").unlink()
    (root / "paper.db").mkdir()
    assert folder.foreign(root) == ["paper.db", "results.md"]


def test_the_temporary_files_of_a_killed_write_of_a_listed_file_are_ours(tmp_path: Path) -> None:
    root = tmp_path / "paper"
    record = _result(root)
    (root / "runs" / ".paper__q00__BFMT__r0000-0001.json.123-abcdef01.tmp").write_text("{half")
    (root / f".{MARKER}.123-abcdef01.tmp").write_text("{half")
    build = root / ".build-123-abcdef01"
    record.building.add(build.name)
    record.write()
    (build / "sub").mkdir(parents=True)
    (build / "sub" / "paper.db").write_text("half")
    assert folder.foreign(root) == []
    with folder.locked(root):
        folder.clear(root)
    assert sorted(p.name for p in root.iterdir()) == []


def test_each_stored_job_is_listed_before_it_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "paper"
    record = _result(root)
    write = folder.write_json

    def cut(path: Path, doc: object) -> None:
        if path.parent.name == folder.RUNS:
            (path.parent / f".{path.name}.99999-abcdef01.tmp").write_text("{ha")  # killed here
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        write(path, doc)

    monkeypatch.setattr(folder, "write_json", cut)
    with pytest.raises(OSError, match="No space left"):
        folder.store_job(root, "paper__q00__BFMT__r0001-0002", {"spec": {}}, record)
    assert "runs/paper__q00__BFMT__r0001-0002.json" in folder.read_marker(root)["files"]
    assert folder.foreign(root) == []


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
    record = folder.Record(tmp_path, PLAN)
    folder.store_job(tmp_path, "a", {"spec": {"x": 1}}, record)
    (tmp_path / folder.RUNS / ".a.json.123-abcdef01.tmp").write_text("{half")  # a killed write
    assert folder.finished_jobs(tmp_path) == {"a": {"spec": {"x": 1}}}
    assert folder.foreign(tmp_path) == []
    (tmp_path / folder.RUNS / "b.json").write_text('{"spec": {}}')  # not listed: not a job
    assert folder.finished_jobs(tmp_path) == {"a": {"spec": {"x": 1}}}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"time_limit": math.nan}, r"time_limit must be a number of seconds in \(0, "),
        ({"time_limit": -1.0}, "time_limit"),
        ({"runs": 0}, r"runs must be an integer in \[1, "),
        ({"samples": 1}, r"samples must be an integer in \[2, "),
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


SMALL = '[[experiments]]\nexperiment = "paper"\nquick = true\nruns = 1\nplanners = ["BFMT"]\n'


@pytest.mark.parametrize(
    ("files", "named"),
    [
        (
            {"results.md": "notes", "customers.db": "x", "jobs/a.json": "{}"},
            "customers.db, jobs/a.json, results.md",
        ),
        ({"runs/mine.json": "mine"}, "runs/mine.json"),
    ],
)
@pytest.mark.parametrize("mode", ["--overwrite", "--resume"])
def test_the_issues_probes_keep_the_users_files(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    files: dict[str, str],
    named: str,
    mode: str,
) -> None:
    """``campaign small.toml --out legacy --overwrite`` removed customers.db and jobs/."""
    from detumbler.cli.main import main

    campaign = tmp_path / "small.toml"
    campaign.write_text(SMALL)
    root = tmp_path / "legacy"
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    before = _snapshot(root)
    assert main(["campaign", str(campaign), "--out", str(root), mode]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"did not write ({named}): no detumbler marker" in err[0], err
    assert _snapshot(root) == before


def _try_lock(root: Path, start: object, attempted: object, results: object, trials: int) -> None:
    """In a child process: each trial, try to take the lock when told, hold it until all tried."""
    try:
        for trial in range(trials):
            start.wait()  # type: ignore[attr-defined]
            try:
                with folder.locked(root):
                    results.put((trial, os.getpid()))  # type: ignore[attr-defined]
                    attempted.wait()  # type: ignore[attr-defined]  # the others try meanwhile
            except InvalidInputError:
                attempted.wait()  # type: ignore[attr-defined]
            start.wait()  # type: ignore[attr-defined]  # the holder has let go
    finally:
        os._exit(0)


def _dead_pid() -> int:
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    return int(done.stdout)


def test_three_runs_taking_over_one_stale_lock_give_one_holder(tmp_path: Path) -> None:
    """The issue's race: 14 of 100 trials had two holders at once."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    trials, n = 24, 3
    start = ctx.Barrier(n + 1, timeout=120)  # safety nets only: each wait is for the others
    attempted = ctx.Barrier(n, timeout=120)
    results = ctx.Queue()
    root = tmp_path / "paper"
    root.mkdir()
    host = socket.gethostname()
    dead = _dead_pid()
    stale = [
        b"",  # a write cut off by a full disk
        json.dumps({"pid": dead, "host": host, "since": "x", "command": "y"}).encode(),
        b'{"pid": 12',
        json.dumps({"pid": dead, "host": host, "lock": "flock"}).encode(),
    ]
    children = [
        ctx.Process(target=_try_lock, args=(root, start, attempted, results, trials))
        for _ in range(n)
    ]
    for child in children:
        child.start()
    try:
        for trial in range(trials):
            (root / folder.LOCK).write_bytes(stale[trial % len(stale)])
            start.wait()  # go
            start.wait()  # all have tried, the holder has let go
            assert not (root / folder.LOCK).exists()
    finally:
        for child in children:
            child.join(timeout=120)
    holders: dict[int, list[int]] = {}
    while not results.empty():
        trial, pid = results.get(timeout=10)
        holders.setdefault(trial, []).append(pid)
    assert {t: len(p) for t, p in holders.items()} == dict.fromkeys(range(trials), 1)


def test_an_empty_or_cut_short_lock_is_taken_over_saying_so(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    for data in (b"", b'{"pid": 4'):
        (tmp_path / folder.LOCK).write_bytes(data)
        folder.check(tmp_path, PLAN, "new")
        with caplog.at_level("WARNING"), folder.locked(tmp_path):
            assert json.loads((tmp_path / folder.LOCK).read_text())["pid"] == os.getpid()
        assert "taking over a stale lock (it is empty or cut short" in caplog.text
        assert not (tmp_path / folder.LOCK).exists()
        caplog.clear()


def test_a_held_lock_is_refused_even_before_its_holder_wrote_it(tmp_path: Path) -> None:
    import fcntl

    lock = tmp_path / folder.LOCK
    with open(lock, "wb") as f:
        fcntl.flock(f, fcntl.LOCK_EX)  # another run, between taking and writing its lock
        with pytest.raises(InvalidInputError, match="in use .*names no holder yet"):
            folder.check(tmp_path, PLAN, "new")
        with pytest.raises(InvalidInputError, match="in use"), folder.locked(tmp_path):
            pass
    assert lock.read_bytes() == b""


@pytest.mark.parametrize("data", [b"my notes", b"\x00\x01binary"])
def test_a_users_file_named_like_the_lock_is_refused_and_kept(tmp_path: Path, data: bytes) -> None:
    lock = tmp_path / folder.LOCK
    lock.write_bytes(data)
    with pytest.raises(
        InvalidInputError, match="is not a lock file of detumbler's, so .* move it away"
    ):
        folder.check(tmp_path, PLAN, "new")
    with pytest.raises(InvalidInputError, match="not a lock file"), folder.locked(tmp_path):
        pass
    assert lock.read_bytes() == data


def test_a_full_disk_while_writing_the_lock_is_one_error_and_leaves_no_lock(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from detumbler.errors import BenchmarkError

    def full(fd: int, data: bytes, offset: int) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(folder.os, "pwrite", full)
    root = tmp_path / "new" / "paper"
    with (
        pytest.raises(
            BenchmarkError,
            match=r"cannot write its lock .*No space left on device; "
            "nothing was stored",
        ),
        folder.locked(root),
    ):
        pass
    monkeypatch.undo()
    assert not (tmp_path / "new").exists()
    with folder.locked(tmp_path):
        pass


def test_a_full_disk_mid_run_is_one_line_saying_what_is_stored(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The issue's 2 MB tmpfs filling mid-run gave a raw traceback (exit 1)."""
    from detumbler.cli.main import main
    from detumbler_bench import runner

    write = folder.write_json
    stored: list[str] = []

    def full_after_one(path: Path, doc: object) -> None:
        if path.parent.name == folder.RUNS and stored:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        write(path, doc)
        if path.parent.name == folder.RUNS:
            stored.append(path.name)

    def execute(todo: list[dict], store: object, *args: object) -> dict[str, int]:
        for spec in todo:  # what the workers would return, one job after the other
            store({"spec": spec, "status": "ok", "log": "", "side": {"runs": []}})  # type: ignore[operator]
        return {}

    monkeypatch.setattr(folder, "write_json", full_after_one)
    monkeypatch.setattr(runner, "_execute", execute)
    campaign = tmp_path / "small.toml"
    campaign.write_text(SMALL.replace('["BFMT"]', '["BFMT", "RRTConnect"]'))
    root = tmp_path / "out"
    assert main(["campaign", str(campaign), "--out", str(root)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "cannot write runs/paper__q00__RRTConnect" in err[0]
    assert "No space left on device; 1 of 2 runs are stored there" in err[0]
    assert "rerun with --resume to continue" in err[0]
    monkeypatch.undo()
    # What was stored is whole, the folder is ours and unlocked, and --resume takes it.
    assert [p.name for p in (root / folder.RUNS).iterdir()] == stored
    assert folder.foreign(root) == [] and not (root / folder.LOCK).exists()
    marker = folder.read_marker(root)
    assert marker is not None
    folder.check(root, marker["plan"], "resume")
    assert len(folder.finished_jobs(root)) == 1


def test_the_committed_results_carry_their_marker() -> None:
    """``benchmark EXPERIMENT --overwrite`` may replace the committed tables, nothing else."""
    results = Path(__file__).resolve().parents[2] / "benchmarks" / "results"
    marked = sorted(p.parent.name for p in results.glob(f"*/{MARKER}"))
    assert marked == ["arm6", "deck-obstacle", "deck-random", "paper", "paper-random", "ur5"]
    for name in marked:
        root = results / name
        assert folder.foreign(root) == [], name
        folder.check(root, {}, "overwrite")
        with pytest.raises(InvalidInputError, match="earlier run"):
            folder.check(root, {}, "new")
