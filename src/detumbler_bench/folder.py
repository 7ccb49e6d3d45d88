"""The results folder of a benchmark or campaign: refusals, lock, finished jobs.

A results folder is detumbler's only as far as its marker
(:data:`detumbler.output.MARKER`) says so: the marker names the plan that
fills the folder and lists every file the run wrote there, each listed
*before* it is written (:class:`Record`). The folder holds the marker, the
lock of the run in progress, one JSON file per finished job in ``runs/``
(written atomically as the job finishes, so an interrupted run loses nothing
that finished), and the outputs rebuilt from them (merged OMPL logs, the
Planner Arena database, ``results.md``, plots).

Anything the marker does not list, whatever its name, makes every command
refuse the folder (:func:`foreign`); so does a folder without a marker that
holds anything. detumbler never deletes a file it did not write: a folder
holding an earlier result is only continued (``resume``) or replaced
(``overwrite``, which removes the listed files and nothing else) when asked.

The lock is a file held with ``flock``: the kernel releases it when its
holder ends, however it ends, so a lock left by a killed run is simply taken
over, by exactly one of the runs that try at once.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import logging
import os
import re
import secrets
import shutil
import socket
import stat
import sys
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from detumbler.errors import BenchmarkError, InvalidInputError
from detumbler.output import MARKER, MAX_MARKER_BYTES, check_folder_path, pid_alive, read_head

log = logging.getLogger(__name__)

#: The lock file of the run writing into the folder (names its holder).
LOCK = ".detumbler-lock"
#: Finished jobs, one JSON file each.
RUNS = "runs"
#: What the marker says the folder is.
KIND = "detumbler benchmark results"
#: The most bytes of a lock file that are read (it names one process).
_MAX_LOCK_BYTES = 64 * 2**10
#: The temporary sibling :func:`write_json` writes before its rename.
_TMP = re.compile(r"\.(?P<name>.+)\.\d+-[0-9a-f]{8}\.tmp")
#: What a lock file of ours starts with (a holder record), when it holds anything.
_LOCK_START = b'{"pid"'

MODES = ("new", "resume", "overwrite")

#: The locks this process holds: lock path -> open file descriptor.
_HELD: dict[str, int] = {}


def _entries(folder: Path) -> list[str]:
    found: list[str] = []
    for root, dirs, files in os.walk(folder):
        base = Path(root).relative_to(folder)
        found += [(base / name).as_posix() for name in (*dirs, *files)]
    return sorted(found)


def read_marker(folder: Path) -> dict[str, Any] | None:
    """The folder's marker if detumbler's benchmark runner wrote it, else ``None``."""
    try:
        data = read_head(folder / MARKER, MAX_MARKER_BYTES + 1)
        if len(data) > MAX_MARKER_BYTES:
            return None
        doc = json.loads(data.decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or doc.get("kind") != KIND:
        return None
    files, building = doc.get("files", []), doc.get("building", [])
    for names in (files, building):
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            return None
    return doc


def _listed(marker: dict[str, Any]) -> tuple[set[str], set[str]]:
    return set(marker.get("files", [])), set(marker.get("building", []))


def _ours(folder: Path, entry: str, files: set[str], building: set[str], parents: set[str]) -> bool:
    """Whether ``entry`` of ``folder`` is one the marker lists (or a part of one)."""
    path = folder / entry
    if path.is_symlink():
        return False  # detumbler writes no links
    if entry in (MARKER, LOCK):
        return True
    if entry in files:
        return path.is_file()
    if entry in parents or entry in building:
        return path.is_dir()
    if any(entry.startswith(b + "/") for b in building):
        return True  # inside a build folder made by mkdir, which only our run fills
    match = _TMP.fullmatch(path.name)
    if match is not None:  # a killed atomic write of a listed file
        target = (Path(entry).parent / match["name"]).as_posix().removeprefix("./")
        return path.is_file() and (target in files or target == MARKER)
    return False


def foreign(folder: Path) -> list[str]:
    """What in ``folder`` detumbler's benchmark runner cannot prove it wrote (sorted).

    An entry is detumbler's only when the folder's marker lists it (a
    folder holding a listed file, the temporary sibling of a listed file, a
    listed build folder and what it holds), or it is the marker or the
    lock. A folder whose entries are all reported is left out of the list
    (its files name it).
    """
    if not folder.is_dir():
        return []
    marker = read_marker(folder)
    entries = _entries(folder)
    if marker is None:
        alien = [e for e in entries if e != LOCK]
    else:
        files, building = _listed(marker)
        parents = {p.as_posix() for f in files for p in Path(f).parents if str(p) != "."}
        alien = [e for e in entries if not _ours(folder, e, files, building, parents)]
    return sorted(e for e in alien if not any(a.startswith(e + "/") for a in alien))


def holds_result(folder: Path) -> bool:
    """True when ``folder`` holds files of an earlier benchmark run."""
    return folder.is_dir() and any(e != LOCK for e in _entries(folder))


def _shown(names: list[str]) -> str:
    return ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def check(folder: Path, plan: dict[str, Any], mode: str, flag: str = "--out") -> None:
    """Refuse ``folder`` before anything is written, saying what would be valid.

    Args:
        folder: the results folder.
        plan: the run's plan (JSON-able); a resumed folder must hold the same.
        mode: ``"new"`` (the folder must be new or empty), ``"resume"`` or
            ``"overwrite"``.
        flag: the flag the folder came from, for messages.

    Raises:
        InvalidInputError: the folder cannot be written, holds files its
            marker does not list (named in the message), holds a result and
            ``mode`` is ``new``, or holds another plan's result and ``mode``
            is ``resume``.
    """
    if mode not in MODES:
        raise InvalidInputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    check_folder_path(folder, flag)
    if folder.is_dir():
        _refuse_if_locked(folder, flag)
    alien = foreign(folder)
    if alien:
        why = (
            "no detumbler marker"
            if read_marker(folder) is None
            else f"its marker {MARKER} does not list them"
        )
        raise InvalidInputError(
            f"{flag} {folder}: holds files detumbler did not write ({_shown(alien)}): {why}; "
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
        "lock": "flock",  # its holder holds an flock on the file while it runs
    }


def _holder_of(data: bytes) -> dict[str, Any] | None:
    """The holder a lock file's bytes name; ``None`` when they name none (empty, cut short)."""
    try:
        doc = json.loads(data.decode("utf-8"))
    except (ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) else None


def _lock_is_ours(data: bytes) -> bool:
    """Whether a lock file holding ``data`` is one detumbler wrote (a cut-short one too)."""
    return not data or data.startswith(_LOCK_START)


def _in_use(folder: Path, flag: str, holder: dict[str, Any] | None) -> InvalidInputError:
    if holder is None:
        who = "its lock file names no holder yet"
    else:
        who = (
            f"pid {holder.get('pid')} on {holder.get('host')}, since {holder.get('since')}: "
            f"{holder.get('command')}"
        )
    return InvalidInputError(
        f"{flag} {folder}: in use by another detumbler run ({who}); wait for it to "
        f"end or give another {flag}"
    )


def _not_a_lock(lock: Path, flag: str, why: str) -> InvalidInputError:
    return InvalidInputError(
        f"{flag} {lock.parent}: {lock.name} {why}, so detumbler cannot tell whether "
        f"a run uses the folder; move it away, or give another {flag}"
    )


def _old_holder_alive(holder: dict[str, Any] | None) -> bool:
    """Whether a lock written by a detumbler before flock names a live process here."""
    if holder is None or holder.get("lock") == "flock":
        return False
    pid = holder.get("pid")
    return (
        holder.get("host") == socket.gethostname()
        and isinstance(pid, int)
        and not isinstance(pid, bool)
        and pid != os.getpid()
        and pid_alive(pid)
    )


def _refuse_if_locked(folder: Path, flag: str) -> None:
    """Raise naming the holder when a live run holds the folder's lock."""
    lock = folder / LOCK
    if str(lock) in _HELD:
        return  # this process holds it
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise _not_a_lock(lock, flag, f"cannot be read ({exc.strerror or exc})") from exc
    try:
        data = _lock_bytes(fd, lock, flag)
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            raise _in_use(folder, flag, _holder_of(data)) from None
        if _old_holder_alive(_holder_of(data)):
            raise _in_use(folder, flag, _holder_of(data))
    finally:
        os.close(fd)  # also drops the shared flock


def _lock_bytes(fd: int, lock: Path, flag: str) -> bytes:
    """What lock file ``fd`` holds; raises unless detumbler wrote it."""
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        raise _not_a_lock(lock, flag, "is not a regular file")
    data = os.pread(fd, _MAX_LOCK_BYTES + 1, 0)
    if len(data) > _MAX_LOCK_BYTES or not _lock_is_ours(data):
        raise _not_a_lock(lock, flag, "is not a lock file of detumbler's")
    return data


def _take(lock: Path, flag: str) -> int:
    """Take the lock file ``lock`` (flock, exclusive); returns its descriptor.

    Whoever holds the flock on the file that is at ``lock`` holds the lock:
    a file left by a run that ended (killed, or its disk full) is taken over
    in place, and of several runs that try at once exactly one gets it.
    """
    folder = lock.parent
    while True:
        flags = os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK
        try:
            try:
                fd, existed = os.open(lock, flags), True
            except FileNotFoundError:
                try:
                    fd, existed = os.open(lock, flags | os.O_CREAT | os.O_EXCL, 0o644), False
                except FileExistsError:
                    continue
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise _not_a_lock(lock, flag, "is a symbolic link") from exc
            raise _not_a_lock(lock, flag, f"cannot be opened ({exc.strerror or exc})") from exc
        try:
            data = _lock_bytes(fd, lock, flag)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise _in_use(folder, flag, _holder_of(data)) from None
            try:
                same = os.stat(lock, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # its holder removed it as we opened it: try the new one
                os.close(fd)
                continue
            data = os.pread(fd, _MAX_LOCK_BYTES + 1, 0)  # as it is now that we hold it
            holder = _holder_of(data)
            if _old_holder_alive(holder):
                raise _in_use(folder, flag, holder)
            if existed:
                gone = (
                    f"it names pid {holder.get('pid')} on {holder.get('host')}"
                    if holder
                    else "it is empty or cut short, as a full disk leaves it"
                )
                log.warning(
                    "%s %s: taking over a stale lock (%s): no run holds it", flag, folder, gone
                )
            return fd
        except BaseException:
            os.close(fd)
            raise


@contextlib.contextmanager
def locked(folder: Path, flag: str = "--out") -> Iterator[None]:
    """Hold the folder's lock while inside; refuse when another run holds it.

    The folder (and its parents) are created; those created are removed
    again when the block leaves them empty. A lock whose holder has ended
    (killed, or its write cut short by a full disk) is taken over.

    Raises:
        InvalidInputError: another live run holds the lock (the message
            names it), or the lock file is not detumbler's.
        BenchmarkError: the lock cannot be written (a full disk); nothing
            was stored.
    """
    missing = []
    p = folder
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK
    try:
        fd = _take(lock, flag)
        try:
            try:
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(_holder()).encode(), 0)
            except OSError as exc:
                raise BenchmarkError(
                    f"{flag} {folder}: cannot write its lock {LOCK}: {exc.strerror or exc}; "
                    "nothing was stored: make room and run again"
                ) from exc
            _HELD[str(lock)] = fd
            try:
                yield
            finally:
                del _HELD[str(lock)]
        finally:
            # Removed while still held: a run that opened it meanwhile sees another file.
            with contextlib.suppress(OSError):
                lock.unlink()
            os.close(fd)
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
    except OSError as exc:
        if exc.filename is None:  # a failed write or close names no file: name the target
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    finally:
        tmp.unlink(missing_ok=True)


def clear(folder: Path) -> None:
    """Remove detumbler's files from ``folder`` (``overwrite``); nothing else is touched.

    Call inside :func:`locked` after :func:`check`. Only what the marker
    lists goes (the marker last); folders go only when that leaves them
    empty, the build folders the marker lists with what they hold.
    """
    marker = read_marker(folder)
    if marker is None:
        return
    files, building = _listed(marker)
    parents = {p.as_posix() for f in files for p in Path(f).parents if str(p) != "."}
    for entry in sorted(_entries(folder), key=lambda e: (-e.count("/"), e)):
        if entry in (MARKER, LOCK) or not _ours(folder, entry, files, building, parents):
            continue
        path = folder / entry
        if entry in building:
            shutil.rmtree(path, ignore_errors=True)
        elif path.is_dir():
            with contextlib.suppress(OSError):
                path.rmdir()  # only when empty: what is left in it is not ours
        elif not any(entry.startswith(b + "/") for b in building):
            path.unlink(missing_ok=True)
    (folder / MARKER).unlink(missing_ok=True)


@dataclass
class Record:
    """The marker of a folder being written: each file is listed before it is written.

    Attributes:
        folder: the results folder.
        plan: the run's plan (JSON-able).
        files: the files listed (relative paths, ``/``-separated).
        building: build folders listed (everything in them is the run's).
    """

    folder: Path
    plan: dict[str, Any]
    files: set[str] = field(default_factory=set)
    building: set[str] = field(default_factory=set)

    @classmethod
    def of(cls, folder: Path, plan: dict[str, Any]) -> Record:
        """The record of ``folder``, continuing what its marker lists."""
        marker = read_marker(folder)
        if marker is None:
            return cls(folder, plan)
        files, building = _listed(marker)
        return cls(folder, plan, files, building)

    def add(self, names: Iterable[str]) -> None:
        """List ``names`` (files about to be written), writing the marker if they are new."""
        new = set(names) - self.files
        if new:
            self.files |= new
            self.write()

    def write(self) -> None:
        """Write the marker (atomically)."""
        from detumbler import __version__

        doc = {
            "kind": KIND,
            "written_by": f"detumbler {__version__}",
            "plan": self.plan,
            "files": sorted(self.files),
            "building": sorted(self.building),
        }
        write_json(self.folder / MARKER, doc)

    def prune(self) -> None:
        """List only the files that exist (and no build folder); write the marker."""
        self.files = {f for f in self.files if (self.folder / f).is_file()}
        self.building = {b for b in self.building if (self.folder / b).exists()}
        self.write()


def write_marker(folder: Path, plan: dict[str, Any], files: list[str]) -> None:
    """Write the marker: this folder is detumbler's, for ``plan``, with ``files``."""
    Record(folder, plan, set(files)).write()


def store_job(folder: Path, job_id: str, doc: dict[str, Any], record: Record | None = None) -> None:
    """Store one finished job's result as ``runs/JOB_ID.json`` (atomically).

    With ``record``, the file is listed in the marker first.
    """
    name = f"{RUNS}/{job_id}.json"
    if record is not None:
        record.add([name])
    (folder / RUNS).mkdir(exist_ok=True)
    write_json(folder / name, doc)


def finished_jobs(folder: Path) -> dict[str, dict[str, Any]]:
    """The finished jobs stored in ``folder``, by job id (unreadable files skipped).

    Only the files its marker lists count.
    """
    marker = read_marker(folder)
    listed = _listed(marker)[0] if marker else set()
    out: dict[str, dict[str, Any]] = {}
    for path in sorted((folder / RUNS).glob("*.json")):
        if f"{RUNS}/{path.name}" not in listed or path.is_symlink():
            continue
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
