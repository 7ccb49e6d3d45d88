"""Timed joint motions as the viewer reads them: arrays and trajectory files.

A :class:`JointMotion` is knot times ``t`` ``(n,)`` [s] and the arm's six joint
angles ``q`` ``(n, 6)`` [rad]. A motion in the planning subspace (q1, q2, q3)
is completed with the locked wrist (q4, q5, q6) = (0, pi/2, 0), eq. (26).

Trajectory files (what :func:`load_motion` reads, :func:`save_motion` writes):

- **CSV**: a header line, then one row per knot. Column ``t`` (or ``time``)
  holds the time [s]; the joint columns are ``q1`` ... ``q6`` (or the URDF's
  ``joint_1`` ... ``joint_6``), all six or just ``q1, q2, q3``. Angles are in
  [rad]. Another joint-like column (``q7``, ``joint_0``) is an error; other
  columns (velocities ``v1``..., accelerations ``a1``...) are ignored; lines
  starting with ``#`` are comments.
- **JSON**: an object with ``"t"`` (list of n times [s]) and ``"q"`` (n lists
  of 6 or 3 angles [rad]); optional ``"joint_names"`` naming the columns of
  ``"q"`` as above; other keys are ignored. Such an object may also sit under
  the key ``"trajectory"`` (as in ``plan.json``).

``detumbler plan --out DIR`` writes ``DIR/trajectory.csv``
(``t,q1,q2,q3,v1,...,a3``) and ``DIR/plan.json``; both read here.

Files are regular files (not a pipe or a device), UTF-8 (a byte-order mark is
skipped) and at most ``max_bytes`` long (:data:`DEFAULT_MAX_BYTES`, about a
million knots), which is checked before anything is read. Times must be finite
and strictly increasing; the motion starts at ``t[0]``. Angles must be finite;
they are not held to joint bounds here (the viewer shows any angle, and a
motion may turn a joint past pi). An error names the file and where the
problem is: the line and column (1-based) of a CSV file, the row (1-based) of
a JSON one. It never repeats the file's text (a file given by mistake may hold
secrets): only the format's own names (``t``, ``q1`` ...) and parsed numbers.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import stat
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_numbers, as_times
from detumbler.errors import InvalidInputError
from detumbler.model.robot import ARM_JOINTS
from detumbler.output import write_text
from detumbler.params import lock_wrist

_JOINT_LIKE = re.compile(r"^(q|joint_?)\d+$")
"""Column names that name a joint (of this robot or another): all must fit the arm."""
_SHORT_NAMES = tuple(f"q{j}" for j in range(1, 7))
#: Default size limit of a trajectory file [bytes]: a million knots of
#: ``trajectory.csv`` (t, q1..q3, v1..v3, a1..a3, about 200 bytes a row), far
#: beyond any real trajectory (tens to hundreds of knots).
DEFAULT_MAX_BYTES = 200_000_000
_GIVE = (
    "give a CSV or JSON file written by 'detumbler plan --out' or in the format of "
    "detumbler.viewer.motion"
)
_VALID_NAMES = (
    "q1..q6 or joint_1..joint_6: all six in order, or the first three "
    "(the wrist is then locked at (0, pi/2, 0), eq. 26)"
)


def _joint_index(name: str) -> int | None:
    """Index 0..5 of a joint column name, ``None`` if it names no arm joint."""
    key = name.strip()
    if key in _SHORT_NAMES:
        return _SHORT_NAMES.index(key)
    if key in ARM_JOINTS:
        return ARM_JOINTS.index(key)
    return None


def _shown_name(name: str, k: int) -> str:
    """A column's name as an error may show it: the format's own names only, else its number."""
    key = name.strip()
    if key in ("t", "time") or (len(key) <= 12 and _JOINT_LIKE.match(key)):
        return key
    return f"column {k + 1}"


def _check_joint_names(names: Sequence[str], source: str) -> int:
    """Check that ``names`` are q1..q6 or q1..q3 in order; return their count."""
    idx = [_joint_index(n) for n in names]
    if idx not in (list(range(6)), list(range(3))):
        shown = [_shown_name(n, k) for k, n in enumerate(names)]
        raise InvalidInputError(
            f"{source}: joint columns {shown} do not fit this robot's arm; valid: {_VALID_NAMES}"
        )
    return len(idx)


@dataclass(frozen=True)
class JointMotion:
    """Knot times and joint angles of a timed arm motion.

    Attributes:
        t: knot times, ``(n,)`` array [s], strictly increasing.
        q: joint angles of the six arm joints at the knots, ``(n, 6)`` array [rad].
        joint_names: the URDF names of the six columns of ``q``.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    joint_names: tuple[str, ...] = field(default=ARM_JOINTS)

    def __post_init__(self) -> None:
        t = np.array(as_numbers("motion times", self.t))
        q = np.array(as_numbers("motion joint angles", self.q))
        if t.ndim != 1 or t.shape[0] < 1:
            raise InvalidInputError(f"motion times must have shape (n,) with n >= 1, got {t.shape}")
        if q.ndim != 2 or q.shape != (t.shape[0], 6):
            raise InvalidInputError(
                f"motion joint angles must have shape ({t.shape[0]}, 6) to match "
                f"{t.shape[0]} times, got {q.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
            raise InvalidInputError("motion times and angles must be finite (no NaN or inf)")
        late = t[1:] <= t[:-1]  # not np.diff: t[k+1] - t[k] may overflow
        if np.any(late):
            k = int(np.argmax(late))
            raise InvalidInputError(
                f"motion times must be strictly increasing; t[{k}] = {t[k]:.6g} "
                f"is followed by t[{k + 1}] = {t[k + 1]:.6g}"
            )
        if tuple(self.joint_names) != ARM_JOINTS:
            raise InvalidInputError(
                f"motion joint names {list(self.joint_names)} do not match the arm's "
                f"{list(ARM_JOINTS)}"
            )
        t.setflags(write=False)
        q.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    @classmethod
    def from_arrays(cls, t: ArrayLike, q: ArrayLike) -> JointMotion:
        """Build a motion from times ``(n,)`` [s] and angles ``(n, 6)`` or ``(n, 3)`` [rad].

        Three columns are (q1, q2, q3); the wrist is locked at (0, pi/2, 0), eq. (26).

        Raises:
            InvalidInputError: wrong shapes, non-finite values, times not increasing.
        """
        Q = as_numbers("joint angles", q)
        if Q.ndim == 2 and Q.shape[1] == 3:
            Q = lock_wrist(Q)
        elif Q.ndim != 2 or Q.shape[1] != 6:
            raise InvalidInputError(
                f"joint angles must have shape (n, 6) or (n, 3) (q1, q2, q3 with the "
                f"wrist locked), got {Q.shape}"
            )
        return cls(as_numbers("motion times", t), Q)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def sample(self, times: ArrayLike) -> NDArray[np.float64]:
        """Joint angles at ``times`` [s] (clamped to the knots), linear between knots.

        Args:
            times: ``(m,)`` array of times [s] on the motion's clock, or one
                time (then ``m = 1``).

        Returns:
            ``(m, 6)`` array [rad].

        Raises:
            InvalidInputError: ``times`` is not a time or an ``(m,)`` array of times.
        """
        ts = as_times("times", times)
        return np.stack([np.interp(ts, self.t, self.q[:, j]) for j in range(6)], axis=1)


class TimedMotion(Protocol):
    """A timed motion the viewer can play.

    A :class:`JointMotion`, a :class:`detumbler.planning.trajectory.Trajectory`
    or any object like them.

    ``sample(t)`` takes ``(m,)`` times [s] and returns ``(m, 6)`` or ``(m, 3)``
    joint angles [rad] (three: q1, q2, q3 with the wrist locked, eq. 26), or a
    tuple starting with them (``q, v, a``). Knot times ``t`` are optional: the
    clock starts at ``t[0]`` when they exist, else at 0.
    """

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        ...

    def sample(
        self, t: NDArray[np.float64], /
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], ...]:
        """Joint angles (or ``(q, ...)``) at times ``t`` [s]."""
        ...


def _read_csv(text: str, source: str) -> JointMotion:
    # (line number, text) of the lines that hold data: errors name the line
    numbered = [
        (i, ln)
        for i, ln in enumerate(text.splitlines(), 1)
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not numbered:
        raise InvalidInputError(f"{source}: empty file; expected a header line t,q1,...,q6")
    rows, lines = _csv_rows(numbered, source)
    header = [h.strip() for h in rows[0]]
    time_cols = [i for i, h in enumerate(header) if h in ("t", "time")]
    if len(time_cols) != 1:
        raise InvalidInputError(
            f"{source}: line {lines[0]}: expected a header line t,q1,...,q6 with exactly one "
            f"time column 't' (or 'time'), got {len(time_cols)} among {len(header)} columns; "
            "a path without times (path.csv) cannot be animated, give trajectory.csv"
        )
    joint_cols = [i for i, h in enumerate(header) if _JOINT_LIKE.match(h)]
    _check_joint_names([header[i] for i in joint_cols], source)
    body, body_lines = rows[1:], lines[1:]
    if not body:
        raise InvalidInputError(
            f"{source}: expected at least one row of {len(header)} values (one per header "
            "column) after the header, got none"
        )
    for row, line in zip(body, body_lines, strict=True):
        if len(row) != len(header):
            raise InvalidInputError(
                f"{source}: line {line}: expected {len(header)} values (one per header "
                f"column), got {len(row)}"
            )
    data = _csv_numbers(body, body_lines, header, source)
    cols = [time_cols[0], *joint_cols]
    _check_rows(data[:, cols], [header[i] for i in cols], [f"line {n}" for n in body_lines], source)
    return _motion(data[:, time_cols[0]], data[:, joint_cols], source)


def _csv_rows(numbered: list[tuple[int, str]], source: str) -> tuple[list[list[str]], list[int]]:
    """CSV rows of the data lines, and the (last) line number of each."""
    reader = csv.reader(ln for _, ln in numbered)
    rows: list[list[str]] = []
    lines: list[int] = []
    try:
        for row in reader:
            rows.append(row)
            lines.append(numbered[reader.line_num - 1][0])
    except csv.Error as exc:
        line = numbered[max(reader.line_num, 1) - 1][0]
        raise InvalidInputError(f"{source}: line {line}: not CSV: {exc}") from exc
    return rows, lines


def _csv_numbers(
    body: list[list[str]], lines: list[int], header: list[str], source: str
) -> NDArray[np.float64]:
    values: list[list[float]] = []
    for row, line in zip(body, lines, strict=True):
        try:
            values.append([float(x) for x in row])
        except ValueError:
            k = next(k for k, x in enumerate(row) if not _is_float(x))
            name = _shown_name(header[k], k)
            where = f"column {k + 1}" + (f" ({name})" if not name.startswith("column") else "")
            raise InvalidInputError(
                f"{source}: line {line}, {where}: expected a number (every value must be one)"
            ) from None
    return np.array(values, dtype=float)


def _is_float(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _check_rows(
    values: NDArray[np.float64], names: Sequence[str], rows: Sequence[str], source: str
) -> None:
    """Finite values and increasing times (column 0), naming the row of the first bad one."""
    finite = np.isfinite(values)
    if not finite.all():
        k, j = np.argwhere(~finite)[0]
        raise InvalidInputError(
            f"{source}: {rows[k]}: {names[j]} = {float(values[k, j])!r} is not finite; times and "
            "joint angles must be finite numbers"
        )
    t = values[:, 0]
    late = t[1:] <= t[:-1]
    if np.any(late):
        k = int(np.argmax(late)) + 1
        raise InvalidInputError(
            f"{source}: {rows[k]}: motion times must be strictly increasing; "
            f"{names[0]} = {t[k]:.6g} follows {names[0]} = {t[k - 1]:.6g}"
        )


def _read_json(text: str, source: str) -> JointMotion:
    try:
        doc: Any = json.loads(text)
    except RecursionError:
        raise InvalidInputError(
            f"{source}: JSON nested too deeply to read; a trajectory needs 3 levels: an "
            "object holding 't' and the rows of 'q'"
        ) from None
    except json.JSONDecodeError as exc:  # its message names a place, not the text
        raise InvalidInputError(
            f"{source}: not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None
    except ValueError:  # an integer of over 4300 digits
        raise InvalidInputError(f"{source}: not valid JSON: a number is too long") from None
    if isinstance(doc, dict) and "q" not in doc and isinstance(doc.get("trajectory"), dict):
        doc = doc["trajectory"]  # plan.json of 'detumbler plan --out'
    if not isinstance(doc, dict) or "t" not in doc or "q" not in doc:
        raise InvalidInputError(
            f"{source}: expected an object with 't' (n times [s]) and 'q' (n rows of 6 or 3 "
            "joint angles [rad])"
        )
    try:
        t = np.asarray(doc["t"], dtype=float)
        q = np.asarray(doc["q"], dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(
            f"{source}: 't' must hold n numbers and 'q' n rows of numbers (times [s], "
            "angles [rad]); a value there is not a number"
        ) from None
    if q.ndim != 2 or q.shape[1] not in (3, 6):
        raise InvalidInputError(
            f"{source}: 'q' must be n rows of 6 joint angles (or 3: q1, q2, q3), got shape "
            f"{q.shape}"
        )
    names = doc.get("joint_names")
    if names is not None:
        if not isinstance(names, list) or len(names) != q.shape[1]:
            got = f"a list of {len(names)}" if isinstance(names, list) else type(names).__name__
            raise InvalidInputError(
                f"{source}: 'joint_names' must list one name per column of 'q' "
                f"({q.shape[1]}), got {got}"
            )
        _check_joint_names([str(n) for n in names], source)
    if t.ndim == 1 and t.shape[0] == q.shape[0]:
        rows = [f"row {k} of 't' and 'q'" for k in range(1, t.shape[0] + 1)]
        _check_rows(np.column_stack([t, q]), ["t", *_SHORT_NAMES[: q.shape[1]]], rows, source)
    return _motion(t, q, source)


def _motion(t: NDArray[np.float64], q: NDArray[np.float64], source: str) -> JointMotion:
    try:
        return JointMotion.from_arrays(t, q)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{source}: {exc}") from exc


def load_motion(path: str | Path, *, max_bytes: int = DEFAULT_MAX_BYTES) -> JointMotion:
    """Read a trajectory file (CSV or JSON, see the module docstring).

    Args:
        path: a ``.csv`` or ``.json`` file, UTF-8 (a byte-order mark is
            skipped); other suffixes are read as CSV unless the text starts
            with ``{``.
        max_bytes: the largest file read [bytes], an integer >= 1; a larger
            one is refused before it is read (default
            :data:`DEFAULT_MAX_BYTES`, about 10 million knots).

    Returns:
        The :class:`JointMotion`.

    Raises:
        InvalidInputError: the file is missing, unreadable, not UTF-8, larger
            than ``max_bytes``, or its columns, shape or values do not
            describe this robot's six-joint arm (a value that is not finite,
            or a time not after the one before, is named with its line, 1-based,
            in a CSV file and its row in a JSON one).
    """
    p = Path(path)
    limit = _max_bytes(max_bytes)
    data = _read_bytes(p, limit)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InvalidInputError(
            f"cannot read trajectory file {p}: line {line}: not UTF-8 text (byte "
            f"{exc.start + 1} of the file); {_GIVE}"
        ) from None
    source = f"trajectory file {p}"
    if p.suffix.lower() == ".json" or text.lstrip().startswith("{"):
        return _read_json(text, source)
    return _read_csv(text, source)


def _max_bytes(value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInputError(f"max_bytes must be an integer >= 1, got {value!r}")
    return int(value)


def _read_bytes(p: Path, limit: int) -> bytes:
    """The file's bytes: refused by size before reading; never more than ``limit + 1`` read."""
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer.
        with open(p, "rb", opener=lambda f, flags: os.open(f, flags | os.O_NONBLOCK)) as f:
            st = os.fstat(f.fileno())
            regular = stat.S_ISREG(st.st_mode)
            too_big = regular and st.st_size > limit
            # /proc files report size 0: read one byte past the limit all the same
            data = f.read(limit + 1) if regular and not too_big else b""
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        raise InvalidInputError(f"cannot read trajectory file {p}: {exc}; {_GIVE}") from exc
    if not regular:
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a pipe, socket or device"
        raise InvalidInputError(
            f"cannot read trajectory file {p}: it is {kind}, not a regular file; {_GIVE}"
        )
    if too_big or len(data) > limit:
        size = f"{st.st_size} bytes" if too_big else f"more than {limit} bytes"
        scale = (
            " (about a million knots, far more than a trajectory needs)"
            if limit == DEFAULT_MAX_BYTES
            else ""
        )
        raise InvalidInputError(
            f"trajectory file {p} is {size}, over the limit max_bytes = {limit} bytes{scale}; "
            "give a shorter trajectory, or a larger max_bytes"
        )
    return data


def save_motion(path: str | Path, motion: JointMotion) -> Path:
    """Write ``motion`` as CSV (``t,q1,...,q6``) or, for a ``.json`` path, JSON.

    The file is written whole or not at all.

    Args:
        path: the file to write; ``.json`` (any case) gives JSON, anything
            else CSV. :func:`load_motion` reads it back exactly.
        motion: the motion.

    Returns:
        The path written.

    Raises:
        InvalidInputError: the path cannot be written (nothing is left behind).
    """
    p = Path(path)
    if "\0" in str(p):  # the OS would refuse it with a ValueError, not an OSError
        raise InvalidInputError(
            f"cannot write trajectory file {str(p)!r}: a path cannot hold a NUL character"
        )
    if p.suffix.lower() == ".json":
        text = json.dumps(
            {"joint_names": list(_SHORT_NAMES), "t": motion.t.tolist(), "q": motion.q.tolist()}
        )
    else:
        lines = ["t," + ",".join(_SHORT_NAMES)]
        lines += [
            ",".join(repr(float(x)) for x in (ti, *qi))
            for ti, qi in zip(motion.t, motion.q, strict=True)
        ]
        text = "\n".join(lines) + "\n"
    try:
        return write_text(p, text, what="trajectory file")
    except OSError as exc:  # from checking the path first (a name too long), before writing
        raise InvalidInputError(
            f"cannot write trajectory file {p}: {exc.strerror or exc}; give a file path in "
            "an existing, writable folder"
        ) from exc


def time_span(trajectory: TimedMotion) -> tuple[float, float]:
    """Start time and duration [s] of a motion (a :class:`JointMotion` or a trajectory).

    A trajectory is any object with ``duration`` [s] and ``sample(t)``; its
    clock starts at ``t[0]`` when it has knot times ``t``, else at 0.

    Raises:
        InvalidInputError: neither, or a duration that is not finite and >= 0.
    """
    if isinstance(trajectory, JointMotion):
        return float(trajectory.t[0]), trajectory.duration
    if not hasattr(trajectory, "sample") or not hasattr(trajectory, "duration"):
        raise InvalidInputError(
            f"cannot play {type(trajectory).__name__}: give a detumbler.viewer.motion.JointMotion "
            "or a trajectory with 'duration' and 'sample(t)'"
        )
    duration = float(trajectory.duration)
    if not math.isfinite(duration) or duration < 0.0:
        raise InvalidInputError(f"trajectory duration must be finite and >= 0, got {duration}")
    knots = getattr(trajectory, "t", None)
    start = float(np.asarray(knots).reshape(-1)[0]) if knots is not None else 0.0
    return start, duration


def sample_arm(trajectory: TimedMotion, ts: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arm angles of a motion at times ``ts`` ``(m,)`` [s].

    ``trajectory.sample(t)`` may return the angles or a tuple starting with
    them (``q, v, a``); three columns get the locked wrist, eq. (26).

    Returns:
        ``(m, 6)`` array [rad].

    Raises:
        InvalidInputError: the samples are not ``(m, 6)`` or ``(m, 3)``.
    """
    if isinstance(trajectory, JointMotion):
        return trajectory.sample(ts)
    out = trajectory.sample(ts)
    q = np.asarray(out[0] if isinstance(out, tuple) else out, dtype=float)
    if q.ndim != 2 or q.shape[0] != ts.shape[0] or q.shape[1] not in (3, 6):
        raise InvalidInputError(
            f"trajectory.sample(t) must give ({ts.shape[0]}, 6) or ({ts.shape[0]}, 3) joint "
            f"angles for {ts.shape[0]} times, got shape {q.shape}"
        )
    if q.shape[1] == 3:
        q = lock_wrist(q)
    return q


def densify(Q: NDArray[np.float64], per_segment: int = 20) -> NDArray[np.float64]:
    """Points along the straight joint-space segments of a path.

    Args:
        Q: ``(k, 6)`` waypoints [rad].
        per_segment: points per segment (its start included, its end not).

    Returns:
        ``((k - 1) * per_segment + 1, 6)`` array [rad]; ``Q`` itself when ``k < 2``.
    """
    if Q.shape[0] < 2:
        return Q
    s = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    inner = (Q[:-1, None, :] + s[None, :, None] * (Q[1:] - Q[:-1])[:, None, :]).reshape(-1, 6)
    return np.vstack([inner, Q[-1:]])
