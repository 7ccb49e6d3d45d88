"""The results folder of a benchmark or campaign: refusals, lock, finished jobs.

A results folder holds only what detumbler writes: the marker
(:data:`detumbler._output.MARKER`, naming the plan that fills the folder and
the files it produced), the lock of the run in progress, one JSON file per
finished job in ``runs/`` (written atomically as the job finishes, so an
interrupted run loses nothing that finished), and the outputs rebuilt from
them (merged OMPL logs, the Planner Arena database, ``results.md``, plots).

Anything else in the folder makes every command refuse it: detumbler never
deletes a file it did not write. A folder holding an earlier result is only
continued (``resume``) or replaced (``overwrite``, which removes detumbler's
own files and nothing else) when asked.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
import socket
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from detumbler._output import MARKER, check_folder_path, pid_alive
from detumbler.errors import InvalidInputError

#: The lock file of the run writing into the folder (names its holder).
LOCK = ".detumbler-lock"
#: Finished jobs, one JSON file each.
RUNS = "runs"
#: What the marker says the folder is.
KIND = "detumbler benchmark results"
#: Names of a result written before the marker existed (the committed ones).
_LEGACY = re.compile(r"[\w.+-]+(-q\d\d\.log|\.db)|results\.md|(time|cost|success|progress)\.png")
_LEGACY_JOBS = re.compile(r"jobs(/[\w.+-]+\.(log|json))?")
_OURS = re.compile(rf"{RUNS}(/[\w.+-]+\.json|/\.[\w.+-]+\.tmp)?|\.build-\d+-[0-9a-f]{{8}}(/.*)?")

MODES = ("new", "resume", "overwrite")


def _entries(folder: Path) -> list[str]:
    found: list[str] = []
    for root, dirs, files in os.walk(folder):
        base = Path(root).relative_to(folder)
        found += [(base / name).as_posix() for name in (*dirs, *files)]
    return sorted(found)


def read_marker(folder: Path) -> dict[str, Any] | None:
    """The folder's marker if detumbler's benchmark runner wrote it, else ``None``."""
    try:
        doc = json.loads((folder / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("kind") == KIND else None


def foreign(folder: Path) -> list[str]:
    """What in ``folder`` detumbler's benchmark runner did not write (sorted)."""
    if not folder.is_dir():
        return []
    marker = read_marker(folder)
    outputs = set(marker.get("files", [])) if marker else set()
    out = []
    for entry in _entries(folder):
        if entry in (MARKER, LOCK) and (marker or entry == LOCK):
            continue
        if entry in outputs or _OURS.fullmatch(entry):
            continue
        if marker is None and (_LEGACY.fullmatch(entry) or _LEGACY_JOBS.fullmatch(entry)):
            continue  # a result of detumbler before the marker (benchmarks/results/)
        out.append(entry)
    if marker is None and (folder / MARKER).exists():
        out.append(MARKER)  # another command's set (plan --out), not ours to replace
    return sorted(set(out))


def holds_result(folder: Path) -> bool:
    """True when ``folder`` holds files of an earlier benchmark run."""
    return folder.is_dir() and any(e != LOCK for e in _entries(folder))


def check(folder: Path, plan: dict[str, Any], mode: str, flag: str = "--out") -> None:
    """Refuse ``folder`` before anything is written, saying what would be valid.

    Args:
        folder: the results folder.
        plan: the run's plan (JSON-able); a resumed folder must hold the same.
        mode: ``"new"`` (the folder must be new or empty), ``"resume"`` or
            ``"overwrite"``.
        flag: the flag the folder came from, for messages.

    Raises:
        InvalidInputError: the folder cannot be written, holds files
            detumbler did not write, holds a result and ``mode`` is ``new``,
            or holds another plan's result and ``mode`` is ``resume``.
    """
    if mode not in MODES:
        raise InvalidInputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    check_folder_path(folder, flag)
    if folder.is_dir():
        _refuse_if_locked(folder, flag)
    alien = foreign(folder)
    if alien:
        shown = ", ".join(alien[:5]) + (f" and {len(alien) - 5} more" if len(alien) > 5 else "")
        raise InvalidInputError(
            f"{flag} {folder}: holds files detumbler did not write ({shown}); "
            f"detumbler writes only into a new folder or its own results: give another {flag}"
        )
    if not holds_result(folder):
        return
    if mode == "new":
        raise InvalidInputError(
            f"{flag} {folder}: holds the results of an earlier run; add --resume to continue "
            f"it, --overwrite to replace detumbler's files there, or give another {flag}"
        )
    marker = read_marker(folder)
    if mode == "resume" and (marker is None or marker.get("plan") != plan):
        raise InvalidInputError(
            f"{flag} {folder}: holds the results of another plan (other experiments, runs, "
            "time limits, N or planners), which --resume cannot continue; use --overwrite "
            f"or give another {flag}"
        )


def _holder() -> dict[str, Any]:
    return {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])[:300],
    }


def _refuse_if_locked(folder: Path, flag: str) -> None:
    """Raise naming the holder when a live run holds the folder's lock."""
    try:
        holder = json.loads((folder / LOCK).read_text())
    except FileNotFoundError:
        return
    except (OSError, ValueError):
        holder = {}
    pid, host = holder.get("pid"), holder.get("host")
    if host == socket.gethostname() and isinstance(pid, int):
        if pid == os.getpid() or not pid_alive(pid):
            return  # ours, or its holder was killed (a stale lock)
    raise InvalidInputError(
        f"{flag} {folder}: in use by another detumbler run (pid {pid} on {host}, "
        f"since {holder.get('since')}: {holder.get('command')}); wait for it to "
        f"end or give another {flag}"
    )


@contextlib.contextmanager
def locked(folder: Path, flag: str = "--out") -> Iterator[None]:
    """Hold the folder's lock while inside; refuse when another run holds it.

    The folder (and its parents) are created; those created are removed
    again when the block leaves them empty. A lock whose holder is gone (same
    host, no such process) is taken over.

    Raises:
        InvalidInputError: another live run holds the lock; the message names it.
    """
    missing = []
    p = folder
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK
    try:
        for _ in range(3):
            try:
                fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                _refuse_if_locked(folder, flag)
                lock.unlink(missing_ok=True)  # its holder was killed
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(_holder(), f)
            break
        else:
            raise InvalidInputError(f"{flag} {folder}: cannot take its lock {lock}")
        try:
            yield
        finally:
            lock.unlink(missing_ok=True)
    finally:
        for p in missing:  # innermost first
            with contextlib.suppress(OSError):
                p.rmdir()


def write_json(path: Path, doc: Any) -> None:
    """Write ``doc`` as JSON to ``path`` atomically (temporary sibling, then rename)."""
    tmp = path.parent / f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        tmp.write_text(json.dumps(doc))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def clear(folder: Path) -> None:
    """Remove detumbler's files from ``folder`` (``overwrite``); nothing else is touched.

    Call inside :func:`locked` after :func:`check`: what :func:`foreign`
    lists is left in place.
    """
    keep = set(foreign(folder)) | {LOCK}
    for entry in sorted(_entries(folder), key=lambda e: -e.count("/")):
        if entry in keep or any(k.startswith(entry + "/") for k in keep):
            continue
        path = folder / entry
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def write_marker(folder: Path, plan: dict[str, Any], files: list[str]) -> None:
    """Write the marker: this folder is detumbler's, for ``plan``, with ``files``."""
    from detumbler import __version__

    doc = {"kind": KIND, "written_by": f"detumbler {__version__}", "plan": plan, "files": files}
    write_json(folder / MARKER, doc)


def store_job(folder: Path, job_id: str, doc: dict[str, Any]) -> None:
    """Store one finished job's result as ``runs/JOB_ID.json`` (atomically)."""
    (folder / RUNS).mkdir(exist_ok=True)
    write_json(folder / RUNS / f"{job_id}.json", doc)


def finished_jobs(folder: Path) -> dict[str, dict[str, Any]]:
    """The finished jobs stored in ``folder``, by job id (unreadable files skipped)."""
    out: dict[str, dict[str, Any]] = {}
    for path in sorted((folder / RUNS).glob("*.json")):
        try:
            out[path.stem] = json.loads(path.read_text())
        except (OSError, ValueError):
            continue  # only a rename makes these files: cannot be half-written
    return out


def publish(folder: Path, build: Path, names: list[str]) -> None:
    """Move the files ``names`` from folder ``build`` into ``folder``, each by rename.

    ``results.md`` goes last, so it appears only with the database it describes.
    """
    for name in sorted(names, key=lambda n: n == "results.md"):
        os.replace(build / name, folder / name)
