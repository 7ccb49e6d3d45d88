"""Writing output files whole or not at all, and refusing bad output paths early.

A single file (:func:`write_text`, :func:`staged`) goes through a hidden
temporary sibling that is renamed over the target. A folder of files
(:func:`write_folder`, ``--out DIR``) is written as a set: every file goes into
a hidden temporary folder beside ``DIR``, which then replaces ``DIR`` by
rename, so ``DIR`` always holds one run's files, never a mix of two. A
folder is only replaced when it is empty or when its marker file
(:data:`MARKER`) shows that detumbler wrote everything in it: a user's own
files are never removed. Likewise a single file is only replaced when it
carries a signature of detumbler's (``signed``: the generator tag
:data:`PAGE_SIGNATURE` of an HTML page); a missing target is created without
replacing a file that appears meanwhile.

:func:`check_writable` and :func:`check_folder` raise the same errors before
any work, so a command fails before it plans or simulates anything.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import json
import os
import re
import secrets
import shutil
import stat
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import ParamSpec, TypeVar

from detumbler.errors import InvalidInputError

#: The file that marks a folder as a set written by :func:`write_folder`; it
#: lists the set's files, so a folder holding anything else is not replaced.
MARKER = ".detumbler-output"

#: The start of the generator tag in the head of every HTML page detumbler
#: writes (``<meta name="generator" content="detumbler VERSION">``): an
#: existing file is replaced by a page only when it carries it.
PAGE_SIGNATURE = '<meta name="generator" content="detumbler'
#: Where a signature must be: the first bytes of the file.
SIGNED_SPAN = 4096
#: The most bytes of a folder's marker that are read.
MAX_MARKER_BYTES = 64 * 2**20

_FILE_HINT = "give a file path in an existing, writable folder"

_P = ParamSpec("_P")
_R = TypeVar("_R")


def _os_errors_refused(default: str) -> Callable[[Callable[_P, _R]], Callable[_P, _R]]:
    """Turn the OS's refusals of a path (name too long, a loop of links) into input errors.

    Args:
        default: what the path is when the call does not say (its second
            argument, ``what`` or ``flag``).
    """

    def wrap(check: Callable[_P, _R]) -> Callable[_P, _R]:
        @functools.wraps(check)
        def checked(*args: _P.args, **kwargs: _P.kwargs) -> _R:
            try:
                return check(*args, **kwargs)
            except OSError as exc:
                path = str(args[0] if args else kwargs.get("path", ""))
                label = args[1] if len(args) > 1 else kwargs.get("what", kwargs.get("flag"))
                shown = repr(path[:80]) + ("..." if len(path) > 80 else "")
                raise InvalidInputError(
                    f"cannot write {label or default} {shown}: {exc.strerror or exc}; "
                    "give a shorter path in an existing, writable folder"
                ) from exc

        return checked

    return wrap


@_os_errors_refused("output file")
def check_writable(
    path: str | Path, what: str = "output file", signed: bytes | None = None
) -> Path:
    """Fail early when ``path`` cannot be written as a file.

    Besides the permission bits, this creates and removes a hidden probe file
    beside ``path``: only that tells a folder where nothing can be created
    (``/proc``, a read-only mount, any folder for root) from a writable one.

    Args:
        path: the file to be written later.
        what: what the file is, for the message.
        signed: when given, an existing ``path`` is refused unless it is a
            regular file holding these bytes in its first :data:`SIGNED_SPAN`
            bytes (a file detumbler wrote).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: ``path`` is empty or a folder, its folder is
            missing or not writable, or (with ``signed``) it is a file
            detumbler did not write.
    """
    if not str(path):
        raise InvalidInputError(f"cannot write {what}: the path is empty; {_FILE_HINT}")
    if "\0" in str(path):
        raise InvalidInputError(f"cannot write {what} {str(path)!r}: it holds a NUL character")
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise InvalidInputError(f"cannot write {what} {p}: it is a folder; {_FILE_HINT}")
    if not parent.is_dir():
        raise InvalidInputError(
            f"cannot write {what} {p}: folder {parent} does not exist; {_FILE_HINT}"
        )
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InvalidInputError(f"cannot write {what} {p}: permission denied; {_FILE_HINT}")
    probe = parent / f".{p.name}.{os.getpid()}-{secrets.token_hex(4)}.probe"
    try:
        with open(probe, "x"):
            pass
        probe.unlink()
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write {what} {p}: {exc.strerror or exc}; {_FILE_HINT}"
        ) from exc
    if signed is not None:
        check_replaceable(p, what, signed)
    return p


def read_head(path: Path, limit: int) -> bytes:
    """The first ``limit`` bytes of regular file ``path`` (a FIFO or a device is not opened).

    Raises:
        OSError: ``path`` cannot be read, or is not a regular file (``EINVAL``).
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.EINVAL, "not a regular file", str(path))
        chunks = []
        left = limit
        while left > 0:
            chunk = os.read(fd, left)
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def check_replaceable(path: str | Path, what: str, signed: bytes) -> None:
    """Refuse an existing ``path`` that detumbler did not write; a missing one is fine.

    Args:
        path: the file to be replaced.
        what: what the file is, for the message.
        signed: the bytes a file detumbler wrote holds in its first
            :data:`SIGNED_SPAN` bytes.

    Raises:
        InvalidInputError: ``path`` exists and is not a regular file holding
            ``signed`` near its start (or cannot be read to tell).
    """
    p = Path(path)
    if not os.path.lexists(p):
        return
    try:
        head = read_head(p, SIGNED_SPAN)
    except OSError as exc:
        why = "it is not a regular file" if exc.errno == errno.EINVAL else exc.strerror
        raise InvalidInputError(
            f"cannot write {what} {p}: the path exists and {why or exc}; detumbler replaces "
            "only files it wrote: give a new file name"
        ) from exc
    if signed not in head:
        raise InvalidInputError(
            f"cannot write {what} {p}: the file exists and detumbler did not write it; "
            "detumbler replaces only files it wrote: give a new file name (or move the file away)"
        )


@contextlib.contextmanager
def staged(
    path: str | Path, data: bytes, what: str = "output file", signed: bytes | None = None
) -> Iterator[Path]:
    """Write ``data`` beside ``path`` now; rename it into place when the block succeeds.

    Use it to make a file part of a larger all-or-nothing write: when the
    ``with`` block raises, the temporary file is removed and ``path`` is left
    as it was.

    Args:
        path: the file to write.
        data: its content.
        what: what the file is, for messages.
        signed: when given, an existing ``path`` is replaced only when it
            holds these bytes near its start (see :func:`check_replaceable`),
            checked again at the moment of the rename; a missing ``path`` is
            created by a link that never replaces a file made meanwhile.

    Yields:
        The temporary file (renamed to ``path`` on leaving the block).

    Raises:
        InvalidInputError: the path cannot be written, or is a file detumbler
            did not write (message says why).
    """
    p = check_writable(path, what, signed)
    parent = p.parent if str(p.parent) else Path(".")
    # A sibling temporary file, opened like any new file (the umask applies),
    # then renamed over the target: readers never see a partial file.
    tmp = parent / f".{p.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        try:
            with open(tmp, "xb") as f:
                f.write(data)
            yield tmp
            _install(tmp, p, what, signed)
        finally:
            tmp.unlink(missing_ok=True)
    except OSError as exc:
        raise InvalidInputError(f"cannot write {what} {p}: {exc}; {_FILE_HINT}") from exc


def _install(tmp: Path, p: Path, what: str, signed: bytes | None) -> None:
    """Rename ``tmp`` to ``p``; with ``signed``, never over a file detumbler did not write."""
    if signed is None:
        os.replace(tmp, p)
        return
    if not os.path.lexists(p):
        try:
            os.link(tmp, p)  # fails if a file appeared at p since the check
            return
        except FileExistsError:
            pass
        except OSError as exc:
            if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EXDEV, errno.EMLINK):
                raise
            # no hard links here (some network or FAT mounts): rename after the check
    check_replaceable(p, what, signed)
    os.replace(tmp, p)


def write_text(
    path: str | Path, text: str, what: str = "output file", signed: bytes | None = None
) -> Path:
    """Write ``text`` to ``path`` through a temporary file, so no half file is left.

    Args:
        path: the file to write.
        text: its content (written as UTF-8).
        what: what the file is, for messages.
        signed: replace an existing file only when it holds these bytes near
            its start (see :func:`staged`).

    Returns:
        The path written.

    Raises:
        InvalidInputError: the path cannot be written, or is a file detumbler
            did not write (message says why).
    """
    with staged(path, text.encode("utf-8"), what, signed):
        pass
    return Path(path)


def check_page(path: str | Path) -> Path:
    """:func:`check_writable` for an HTML page: an existing file must be a page of detumbler's.

    Raises:
        InvalidInputError: see :func:`check_writable`.
    """
    return check_writable(path, "HTML page", PAGE_SIGNATURE.encode())


def write_page(path: str | Path, html: str) -> Path:
    """Write the HTML page ``html`` to ``path``, whole, never over a file detumbler did not write.

    Returns:
        The path written.

    Raises:
        InvalidInputError: see :func:`write_text`.
    """
    return write_text(path, html, "HTML page", PAGE_SIGNATURE.encode())


@_os_errors_refused("--out")
def check_folder_path(path: str | Path, flag: str = "--out") -> Path:
    """Fail early when ``path`` cannot be created as a folder, or written into.

    Unlike :func:`check_folder` this accepts any existing folder: it is for
    outputs that go into subfolders of their own (``benchmark --out``).

    Args:
        path: the folder to be written later.
        flag: the command-line flag it came from, for the message.

    Returns:
        ``path`` as an absolute :class:`~pathlib.Path` (symbolic links kept).

    Raises:
        InvalidInputError: ``path`` is empty, is or lies under a file, or
            lies where no folder can be created.
    """
    out = _folder_path(path, flag)
    _probe_folder(out if out.is_dir() else _existing_ancestor(out), path, flag)
    return out


@_os_errors_refused("--out")
def check_folder(path: str | Path, flag: str = "--out") -> Path:
    """Fail early when :func:`write_folder` could not write the set at ``path``.

    Args:
        path: the output folder.
        flag: the command-line flag it came from, for the message.

    Returns:
        ``path`` as an absolute :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: ``path`` is empty, is or lies under a file, lies
            where no folder can be created, is a symbolic link, is or holds
            the current folder, or holds files that detumbler did not write.
    """
    out = _folder_path(path, flag)
    if out.is_symlink():
        raise InvalidInputError(
            f"{flag} {path}: is a symbolic link; give the folder it points to, "
            f"{os.path.realpath(out)}"
        )
    real, cwd = Path(os.path.realpath(out)), Path.cwd().resolve()
    if real == cwd or real in cwd.parents:
        raise InvalidInputError(
            f"{flag} {path}: is the current folder or holds it; the run replaces the folder "
            "as a whole, so give a folder path such as run"
        )
    # The set is made beside the folder, then renamed into its place.
    _probe_folder(_existing_ancestor(out.parent), path, flag)
    if out.is_dir():
        _refuse_foreign(out, path, flag)
    return out


def write_folder(path: str | Path, files: Mapping[str, bytes], flag: str = "--out") -> list[Path]:
    """Write ``files`` as the whole content of folder ``path``, all or nothing.

    The files go into a hidden temporary folder beside ``path`` with
    :data:`MARKER`, which then takes the place of ``path`` by rename: a
    missing or empty ``path`` is replaced in one step; an earlier set is moved
    aside first and removed after. When anything fails, the temporary folder
    and any parent folders made for it are removed and an earlier set stays
    as it was. Leftover temporary folders of killed runs (their process is
    gone) are removed on the way.

    Args:
        path: the output folder (its parents are created).
        files: relative file name (``/`` for subfolders) to content.
        flag: the command-line flag the folder came from, for messages.

    Returns:
        The paths written, inside ``path``.

    Raises:
        InvalidInputError: ``path`` cannot be written, holds files detumbler
            did not write, a name is not a relative path inside it, or the
            write failed (the message carries the system's reason).
    """
    out = check_folder(path, flag)
    names = sorted(files)
    for name in names:
        rel = Path(name)
        if not name or rel.is_absolute() or ".." in rel.parts or name == MARKER:
            raise InvalidInputError(f"output file name {name!r} is not a relative path in {out}")
    created: list[Path] = []
    tmp: Path | None = None
    done = False
    try:
        created = _make_parents(out.parent)
        _remove_leftovers(out)
        tmp = _new_sibling(out, "tmp")
        for name in names:
            target = tmp / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(files[name])
        (tmp / MARKER).write_bytes(_marker(names))
        _swap_in(tmp, out, path, flag)
        done = True
    except OSError as exc:
        raise InvalidInputError(
            f"{flag} {path}: cannot write: {exc.strerror or exc}; nothing was written"
        ) from exc
    finally:
        if not done:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            for folder in reversed(created):
                with contextlib.suppress(OSError):
                    folder.rmdir()
    return [out / name for name in names]


def _folder_path(path: str | Path, flag: str) -> Path:
    """``path`` as an absolute path, unless it is empty or a file is in its way."""
    if not str(path):
        raise InvalidInputError(f"{flag}: the path is empty; give a folder path such as run")
    if "\0" in str(path):
        raise InvalidInputError(f"{flag} {str(path)!r}: a path cannot hold a NUL character")
    out = Path(os.path.abspath(path))
    if out.exists() and not out.is_dir():
        raise InvalidInputError(
            f"{flag} {path}: is a file, not a folder; give a folder path (a new one is created)"
        )
    ancestor = _existing_ancestor(out)
    if not ancestor.is_dir():
        raise InvalidInputError(
            f"{flag} {path}: {ancestor} exists and is not a folder; "
            "give a folder path whose parents are folders"
        )
    return out


def _existing_ancestor(path: Path) -> Path:
    """``path`` itself if it exists, else its nearest parent that does."""
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe_folder(folder: Path, path: str | Path, flag: str) -> None:
    """Create and remove a hidden folder in ``folder``, or raise saying why not."""
    probe = folder / f".detumbler-probe-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise InvalidInputError(
            f"{flag} {path}: cannot create folders in {folder}: {exc.strerror or exc}; "
            "give a folder path in a writable place"
        ) from exc


def _marker(names: list[str]) -> bytes:
    from detumbler import __version__

    doc = {
        "written_by": f"detumbler {__version__}",
        "note": "the next run with this folder as output replaces the folder as a whole",
        "files": names,
    }
    return (json.dumps(doc, indent=1) + "\n").encode()


def _entries(folder: Path) -> set[str]:
    """Relative paths of everything inside ``folder`` (files, links and folders)."""
    found: set[str] = set()
    for root, dirs, filenames in os.walk(folder):
        base = Path(root).relative_to(folder)
        found.update((base / name).as_posix() for name in (*dirs, *filenames))
    return found


def _expected(names: list[str]) -> set[str]:
    """The entries a set of ``names`` makes: the files and their subfolders."""
    expected = {MARKER}
    for name in names:
        rel = Path(name)
        expected.add(rel.as_posix())
        expected.update(p.as_posix() for p in rel.parents if str(p) != ".")
    return expected


def _foreign(out: Path) -> list[str]:
    """What in folder ``out`` detumbler did not write (empty list: safe to replace)."""
    entries = _entries(out)
    if not entries:
        return []
    try:
        data = read_head(out / MARKER, MAX_MARKER_BYTES + 1)
        if len(data) > MAX_MARKER_BYTES:
            return sorted(entries)
        doc = json.loads(data.decode("utf-8"))
        names = [str(n) for n in doc["files"]]
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return sorted(entries)
    return sorted(entries - _expected(names))


def _refuse_foreign(out: Path, path: str | Path, flag: str) -> None:
    foreign = _foreign(out)
    if foreign:
        shown = ", ".join(foreign[:5])
        if len(foreign) > 5:
            shown += f" and {len(foreign) - 5} more"
        raise InvalidInputError(
            f"{flag} {path}: the folder holds files detumbler did not write ({shown}) and "
            "the run would replace it as a whole; move them out, or give a new folder, an "
            "empty one, or one an earlier detumbler run wrote"
        )


def _swap_in(tmp: Path, out: Path, path: str | Path, flag: str) -> None:
    """Put folder ``tmp`` in the place of ``out``; an earlier set is moved aside, then removed."""
    if not out.exists() or not any(out.iterdir()):
        try:
            os.replace(tmp, out)  # POSIX rename also replaces an empty folder
            return
        except OSError:
            if not out.exists():
                raise
    # Checked again here, at the moment of replacing: files may have appeared
    # since the command started.
    _refuse_foreign(out, path, flag)
    aside = _new_sibling(out, "old")
    os.replace(out, aside)
    try:
        os.replace(tmp, out)
    except BaseException:
        os.replace(aside, out)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _new_sibling(out: Path, kind: str) -> Path:
    """Create an empty hidden folder beside ``out``; its name carries our process id.

    ``os.mkdir`` (not ``tempfile.mkdtemp``, which makes it private) so that the
    folder gets the user's usual permissions once it is renamed to ``out``.
    """
    while True:
        sibling = out.parent / f".{out.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}"
        try:
            sibling.mkdir()
            return sibling
        except FileExistsError:
            continue


def _remove_leftovers(out: Path) -> None:
    """Remove temporary folders beside ``out`` that killed runs of ours left behind."""
    pattern = re.compile(rf"\.{re.escape(out.name)}\.(tmp|old)-(\d+)-[0-9a-f]{{8}}")
    for sibling in out.parent.iterdir():
        match = pattern.fullmatch(sibling.name)
        if match is None or not sibling.is_dir() or sibling.is_symlink():
            continue
        # Name and a dead process make it ours: a run killed while writing its
        # set (tmp) or between its two renames (old, the set it replaced).
        pid = int(match.group(2))
        if pid != os.getpid() and not pid_alive(pid):
            shutil.rmtree(sibling, ignore_errors=True)


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (one we may not signal counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those created, outermost first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    created = []
    try:
        for f in reversed(missing):
            f.mkdir()
            created.append(f)
    except OSError:
        for f in reversed(created):
            with contextlib.suppress(OSError):
                f.rmdir()
        raise
    return created
