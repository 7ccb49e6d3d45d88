"""``detumbler.output``: output folders written as a set, single files whole, bad paths early.

The helpers sit behind every ``--out DIR`` and ``--html FILE`` of the command
line, so their tests live here with the commands'.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from detumbler import output
from detumbler.errors import InvalidInputError
from detumbler.output import (
    MARKER,
    check_folder,
    check_folder_path,
    check_writable,
    staged,
    write_folder,
    write_text,
)

HAS_PROC = Path("/proc/self").is_dir()


def listing(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative name to content)."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def test_the_set_is_written_with_its_marker(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b" / "run"  # parents are created
    written = write_folder(out, {"x.csv": b"1", "sub/y.png": b"2"})
    assert written == [out / "sub/y.png", out / "x.csv"]
    files = listing(out)
    assert files["x.csv"] == b"1" and files["sub/y.png"] == b"2"
    marker = json.loads(files[MARKER])
    assert marker["files"] == ["sub/y.png", "x.csv"] and "detumbler" in marker["written_by"]
    assert sorted(p.name for p in out.parent.iterdir()) == ["run"]  # no temporary folder


def test_a_rerun_replaces_the_whole_set(tmp_path: Path) -> None:
    out = tmp_path / "run"
    write_folder(out, {"plan.json": b"old", "trajectory.csv": b"old", "torques.csv": b"old"})
    write_folder(out, {"plan.json": b"new"})
    assert listing(out).keys() == {"plan.json", MARKER}
    assert (out / "plan.json").read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failure_while_writing_keeps_the_previous_set(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    write_folder(out, {"a": b"old a", "b": b"old b"})
    before = listing(out)
    real = Path.write_bytes
    calls: list[str] = []

    def flaky(self: Path, data: bytes) -> int:
        calls.append(self.name)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", flaky)
    with pytest.raises(InvalidInputError, match="No space left on device"):
        write_folder(out, {"a": b"new a", "b": b"new b", "c": b"new c"})
    assert listing(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failure_between_the_renames_puts_the_previous_set_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    write_folder(out, {"a": b"old"})
    before = listing(out)
    real = os.replace
    calls: list[tuple[str, str]] = []

    def flaky(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        calls.append((Path(src).name, Path(dst).name))
        if len(calls) == 2:  # run -> aside went through; now the new set -> run
            raise KeyboardInterrupt
        real(src, dst)

    monkeypatch.setattr(output.os, "replace", flaky)
    with pytest.raises(KeyboardInterrupt):
        write_folder(out, {"a": b"new"})
    assert calls[0][0] == "run" and calls[1][1] == "run" and calls[2] == (calls[0][1], "run")
    assert listing(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failed_first_run_leaves_no_folder_at_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def full(self: Path, data: bytes) -> int:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_bytes", full)
    with pytest.raises(InvalidInputError, match="nothing was written"):
        write_folder(tmp_path / "new" / "deeper" / "run", {"a": b"1"})
    assert list(tmp_path.iterdir()) == []  # the parents made for it are gone too


def test_a_folder_with_the_users_files_is_refused_and_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    with pytest.raises(InvalidInputError, match=r"did not write \(notes.txt\).*move them out"):
        write_folder(out, {"plan.json": b"{}"})
    assert listing(out) == {"notes.txt": b"keep me"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_a_file_added_to_an_earlier_set_is_not_deleted(tmp_path: Path) -> None:
    out = tmp_path / "run"
    write_folder(out, {"plan.json": b"{}"})
    (out / "notes.txt").write_text("added later")
    with pytest.raises(InvalidInputError, match="notes.txt"):
        check_folder(out)
    with pytest.raises(InvalidInputError, match="notes.txt"):
        write_folder(out, {"plan.json": b"[]"})
    assert (out / "notes.txt").read_text() == "added later"


def test_a_corrupt_marker_does_not_count_as_ours(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / MARKER).write_text("not json")
    (out / "plan.json").write_text("{}")
    with pytest.raises(InvalidInputError, match="did not write"):
        write_folder(out, {"plan.json": b"[]"})


def test_an_empty_existing_folder_is_fine(tmp_path: Path) -> None:
    out = tmp_path / "empty"
    out.mkdir()
    write_folder(out, {"a": b"1"})
    assert listing(out).keys() == {"a", MARKER}


def test_the_folder_gets_the_usual_permissions(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    try:
        write_folder(tmp_path / "run", {"a": b"1"})
    finally:
        os.umask(umask)
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o755
    assert (tmp_path / "run" / "a").stat().st_mode & 0o777 == 0o644


def test_leftovers_of_killed_runs_are_removed(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    dead = int(done.stdout)
    stale = tmp_path / f".run.tmp-{dead}-0123abcd"
    stale.mkdir()
    (stale / "plan.json").write_text("half")
    live = tmp_path / f".run.tmp-{os.getppid()}-0123abcd"  # another run, still writing
    live.mkdir()
    write_folder(tmp_path / "run", {"a": b"1"})
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "run"]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: "", "the path is empty"),
        (lambda d: str(d / "file"), "is a file, not a folder"),
        (lambda d: str(d / "file" / "sub"), "exists and is not a folder"),
        (lambda d: "nul\0here", "NUL"),
    ],
)
def test_bad_folder_paths(tmp_path: Path, make: object, message: str) -> None:
    (tmp_path / "file").write_text("x")
    path = make(tmp_path)  # type: ignore[operator]
    for check in (check_folder, check_folder_path):
        with pytest.raises(InvalidInputError, match=message):
            check(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.skipif(not HAS_PROC, reason="needs Linux's /proc, where nothing can be created")
def test_a_folder_that_cannot_be_created(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="cannot create folders in /proc"):
        check_folder("/proc/x/run")
    with pytest.raises(InvalidInputError, match="cannot write HTML page /proc/x.html"):
        check_writable("/proc/x.html", "HTML page")


def test_the_current_folder_and_links_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    for path in (".", "..", str(here)):
        with pytest.raises(InvalidInputError, match="current folder"):
            check_folder(path)
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    with pytest.raises(InvalidInputError, match="symbolic link"):
        check_folder(tmp_path / "link")
    assert check_folder_path(tmp_path / "link") == tmp_path / "link"  # benchmark's kind


def test_a_staged_file_is_renamed_only_when_the_block_succeeds(tmp_path: Path) -> None:
    page = tmp_path / "page.html"
    page.write_text("old")
    with pytest.raises(RuntimeError), staged(page, b"new"):
        raise RuntimeError("the folder write failed")
    assert page.read_text() == "old" and list(tmp_path.iterdir()) == [page]
    with staged(page, b"new"):
        assert page.read_text() == "old"
    assert page.read_text() == "new" and list(tmp_path.iterdir()) == [page]
    assert write_text(page, "newer").read_text() == "newer"


def test_names_must_stay_inside_the_folder(tmp_path: Path) -> None:
    for name in ("../escape", "/abs", MARKER, ""):
        with pytest.raises(InvalidInputError, match="not a relative path"):
            write_folder(tmp_path / "run", {name: b"x"})
    assert list(tmp_path.iterdir()) == []


SIGNED = b'<meta name="generator" content="detumbler'


def test_a_signed_write_replaces_only_a_file_holding_the_signature(tmp_path: Path) -> None:
    target = tmp_path / "page.html"
    target.write_text("my own notes")
    for call in (
        lambda: write_text(target, "<html>", "HTML page", SIGNED),
        lambda: check_writable(target, "HTML page", SIGNED),
    ):
        with pytest.raises(InvalidInputError, match="exists and detumbler did not write it"):
            call()
    assert target.read_text() == "my own notes"
    target.unlink()
    write_text(target, SIGNED.decode() + ' 1">one', "HTML page", SIGNED)  # a new file
    write_text(target, SIGNED.decode() + ' 2">two', "HTML page", SIGNED)  # ours: replaced
    assert target.read_text().endswith("two")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]
    # Beyond the first SIGNED_SPAN bytes the signature does not count.
    target.write_text("x" * output.SIGNED_SPAN + SIGNED.decode())
    with pytest.raises(InvalidInputError, match="did not write it"):
        check_writable(target, "HTML page", SIGNED)


def test_a_file_that_appears_before_the_rename_is_not_replaced(tmp_path: Path) -> None:
    target = tmp_path / "page.html"
    with pytest.raises(InvalidInputError, match="did not write it"):
        with staged(target, SIGNED + b">new", "HTML page", SIGNED):
            target.write_text("written meanwhile by the user")
    assert target.read_text() == "written meanwhile by the user"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]


def test_a_signed_write_refuses_what_is_not_a_regular_file(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.html"
    os.mkfifo(fifo)  # reading it would block: it is not opened for reading
    with pytest.raises(InvalidInputError, match="exists and it is not a regular file"):
        check_writable(fifo, "HTML page", SIGNED)
    link = tmp_path / "link.html"
    (tmp_path / "notes.txt").write_text("mine")
    link.symlink_to(tmp_path / "notes.txt")
    with pytest.raises(InvalidInputError, match="did not write it"):
        write_text(link, SIGNED.decode(), "HTML page", SIGNED)
    assert (tmp_path / "notes.txt").read_text() == "mine" and link.is_symlink()


def test_a_marker_that_is_not_a_regular_file_is_not_read(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    os.mkfifo(out / MARKER)
    with pytest.raises(InvalidInputError, match="did not write"):
        check_folder(out)
