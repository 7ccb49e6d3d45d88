"""Writing output files whole or not at all."""

from __future__ import annotations

import os
from pathlib import Path

from detumbler.errors import InvalidInputError


def check_writable(path: str | Path, what: str = "output file") -> Path:
    """Fail early when ``path`` cannot be written as a file.

    Args:
        path: the file to be written later.
        what: what the file is, for the message.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: the parent folder is missing or not writable, or
            ``path`` is a folder.
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    hint = "give a file path in an existing, writable folder"
    if p.is_dir():
        raise InvalidInputError(f"cannot write {what} {p}: it is a folder; {hint}")
    if not parent.is_dir():
        raise InvalidInputError(f"cannot write {what} {p}: folder {parent} does not exist; {hint}")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InvalidInputError(f"cannot write {what} {p}: permission denied; {hint}")
    return p


def write_text(path: str | Path, text: str, what: str = "output file") -> Path:
    """Write ``text`` to ``path`` through a temporary file, so no half file is left.

    Returns:
        The path written.

    Raises:
        InvalidInputError: the path cannot be written (message says why).
    """
    p = check_writable(path, what)
    parent = p.parent if str(p.parent) else Path(".")
    # A sibling temporary file, opened like any new file (the umask applies),
    # then renamed over the target: readers never see a partial file.
    tmp = parent / f".{p.name}.{os.getpid()}.tmp"
    try:
        try:
            with open(tmp, "x", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, p)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write {what} {p}: {exc}; give a file path in an existing, writable folder"
        ) from exc
    return p
