"""Fuzzing the trajectory-file readers and writer (detumbler.viewer.motion).

Properties, over random bytes, text, CSV and JSON (headers, shapes, numbers
with NaN, inf and huge values, byte-order marks, line endings, deep nesting):

* :func:`load_motion` returns a valid :class:`JointMotion` or raises
  :class:`InvalidInputError`, never another exception;
* :func:`save_motion` then :func:`load_motion` gives the motion back bit for bit;
* a :func:`save_motion` that fails leaves no file behind.

Each property runs a bounded number of examples; the ``slow`` copies run many
more (``pytest -m slow``).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from detumbler.errors import InvalidInputError
from detumbler.viewer.motion import JointMotion, load_motion, save_motion

FAST = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])

BOM = b"\xef\xbb\xbf"
SUFFIXES = st.sampled_from([".csv", ".json", ".txt", ".JSON", ""])


def _fresh_dir() -> Path:
    # hypothesis runs many examples per test: a folder each, not pytest's tmp_path
    return Path(tempfile.mkdtemp(prefix="motion-fuzz-"))


def check_load(content: bytes, suffix: str) -> JointMotion | None:
    """Write ``content`` and load it: a valid motion, or InvalidInputError (None)."""
    folder = _fresh_dir()
    path = folder / f"traj{suffix}"
    path.write_bytes(content)
    try:
        motion = load_motion(path)
    except InvalidInputError as exc:
        assert str(exc)  # a message, and nothing else escapes
        event("refused: " + _reason(str(exc)))
        return None
    finally:
        path.unlink()
        folder.rmdir()
    assert motion.t.ndim == 1 and motion.t.shape[0] >= 1
    assert motion.q.shape == (motion.t.shape[0], 6)
    assert np.isfinite(motion.t).all() and np.isfinite(motion.q).all()
    assert np.all(motion.t[1:] > motion.t[:-1])
    event("loaded")
    return motion


def _reason(message: str) -> str:
    """The kind of refusal, for hypothesis' statistics (``--hypothesis-show-statistics``)."""
    for kind in (
        "empty file",
        "not finite",
        "strictly increasing",
        "nested too deeply",
        "not valid JSON",
        "must be a number",
        "one per header column",
        "time column",
        "valid: q1..q6",
        "cannot read",
        "must hold numbers",
        "expected an object",
        "6 joint angles",
    ):
        if kind in message:
            return kind
    return "other"


# --- strategies -----------------------------------------------------------------------------

NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(
        ["nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e999", "1e308", "5e-324",
         "", " ", "abc", "1_0", "0x10", "1,5", '"1"', "'1'", "\x00", "\u00a0", "\ufeff1",
         "1" * 400, "9" * 5000, "1" * 200_000, "-0", "+1", ".5", "5.", "1e", "e1", "--1"]
    ),
)  # fmt: skip
HEADER_NAMES = st.sampled_from(
    ["t", "time", "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q0", "joint_1", "joint_2",
     "joint_3", "joint_4", "joint_5", "joint_6", "joint_0", "joint7", "v1", "a1", "x", "",
     " t ", "T", "\ufefft", '"t"', "#t"]
)  # fmt: skip


VALID_HEADERS = st.sampled_from(
    [
        ["t", "q1", "q2", "q3"],
        ["t", "q1", "q2", "q3", "q4", "q5", "q6"],
        ["t", "q1", "q2", "q3", "v1", "v2", "v3", "a1", "a2", "a3"],  # plan --out
        ["time", "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"],
    ]
)
FINITE = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def tables(draw: Callable[..., Any]) -> tuple[list[str], list[list[str]]]:
    """A header and rows as text: usually a valid trajectory, then a few mutations."""
    if draw(st.integers(0, 3)):
        header = list(draw(VALID_HEADERS))
    else:
        header = draw(st.lists(HEADER_NAMES, min_size=0, max_size=9))
    times = sorted(draw(st.lists(FINITE, min_size=1, max_size=8, unique=True)))
    rows = [[repr(t)] + [repr(draw(FINITE)) for _ in header[1:]] for t in times]
    for _ in range(draw(st.integers(0, 3))):
        if not rows:
            break
        r = draw(st.integers(0, len(rows) - 1))
        c = draw(st.integers(0, max(len(rows[r]) - 1, 0)))
        mutation = draw(st.sampled_from(["value", "value", "drop", "add", "swap", "delete"]))
        if mutation == "value" and rows[r]:
            rows[r][c] = draw(NUMBER_TEXT)
        elif mutation == "drop" and rows[r]:
            del rows[r][c]
        elif mutation == "add":
            rows[r].insert(c, draw(NUMBER_TEXT))
        elif mutation == "swap" and len(rows) > 1:
            rows[0], rows[r] = rows[r], rows[0]
        elif mutation == "delete":
            del rows[r]
    return header, rows


@st.composite
def csv_files(draw: Callable[..., Any]) -> bytes:
    """CSV text of a table, with comments, blank lines, line endings and a BOM."""
    header, rows = draw(tables())
    lines = [",".join(header)] + [",".join(r) for r in rows]
    for _ in range(draw(st.integers(0, 2))):  # comments and blank lines anywhere
        lines.insert(draw(st.integers(0, len(lines))), draw(st.sampled_from(["# c", "", "  "])))
    newline = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    text = newline.join(lines) + draw(st.sampled_from(["", newline]))
    return (BOM if draw(st.booleans()) else b"") + text.encode("utf-8", "surrogatepass")


JSON_LEAVES = st.one_of(
    st.none(),
    st.booleans(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**400), 10**400),
    st.text(max_size=5),
)
JSON_VALUES = st.recursive(
    JSON_LEAVES,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner),
    max_leaves=20,
)


def _number(text: str) -> Any:
    """A table cell as a JSON value: a number where it parses, else the text."""
    try:
        return json.loads(text)
    except (ValueError, RecursionError):
        return text


@st.composite
def json_files(draw: Callable[..., Any]) -> bytes:
    """JSON documents: near-valid trajectories, arbitrary values, deep nesting."""
    kind = draw(st.sampled_from(["trajectory", "trajectory", "value", "deep"]))
    if kind == "deep":
        depth = draw(st.sampled_from([2, 3, 10, 500, 999, 1000, 5000, 100_000]))
        opener = draw(st.sampled_from(["[", '{"a":', '{"t": [0], "q": [']))
        closer = {"[": "]", '{"a":': "}", '{"t": [0], "q": [': "]"}[opener]
        text = opener * depth + "0" + closer * draw(st.sampled_from([0, depth]))
    else:
        if kind == "trajectory":
            header, rows = draw(tables())
            doc: Any = {
                "t": [_number(r[0]) for r in rows if r],
                "q": [[_number(x) for x in r[1:]] for r in rows],
            }
            if draw(st.booleans()):
                doc["joint_names"] = header[1:]
            for key in draw(st.lists(st.sampled_from(["t", "q", "joint_names"]), max_size=1)):
                doc[key] = draw(JSON_VALUES)  # one part replaced by anything
            if draw(st.booleans()):
                doc = {"status": "exact_solution", "trajectory": doc}
        else:
            doc = draw(JSON_VALUES)
        text = json.dumps(doc)  # NaN and Infinity as JSON's extension writes them
    return (BOM if draw(st.booleans()) else b"") + text.encode()


@st.composite
def motions(draw: Callable[..., Any]) -> JointMotion:
    """Valid motions: strictly increasing finite times, finite angles of any size."""
    finite = st.floats(allow_nan=False, allow_infinity=False)
    t = sorted(draw(st.lists(finite, min_size=1, max_size=20, unique=True)))
    cols = draw(st.sampled_from([3, 6]))
    q = draw(
        st.lists(st.lists(finite, min_size=cols, max_size=cols), min_size=len(t), max_size=len(t))
    )
    return JointMotion.from_arrays(np.array(t), np.array(q).reshape(len(t), cols))


# --- load: a motion or InvalidInputError ----------------------------------------------------


def _bytes_property(content: bytes, suffix: str) -> None:
    check_load(content, suffix)


def _text_property(text: str, bom: bool, suffix: str) -> None:
    check_load((BOM if bom else b"") + text.encode("utf-8", "surrogatepass"), suffix)


@FAST
@given(st.binary(max_size=300), SUFFIXES)
def test_random_bytes_load_or_raise_invalid_input(content: bytes, suffix: str) -> None:
    _bytes_property(content, suffix)


@FAST
@given(st.text(max_size=300), st.booleans(), SUFFIXES)
def test_random_text_loads_or_raises_invalid_input(text: str, bom: bool, suffix: str) -> None:
    _text_property(text, bom, suffix)


@FAST
@given(csv_files(), st.sampled_from([".csv", ".txt", ""]))
def test_csv_like_files_load_or_raise_invalid_input(content: bytes, suffix: str) -> None:
    check_load(content, suffix)


@FAST
@given(json_files(), st.sampled_from([".json", ".csv"]))
def test_json_like_files_load_or_raise_invalid_input(content: bytes, suffix: str) -> None:
    check_load(content, suffix)


# --- save then load is exact; a failed save leaves nothing ----------------------------------


def _round_trip(motion: JointMotion, suffix: str) -> None:
    folder = _fresh_dir()
    try:
        path = save_motion(folder / f"m{suffix}", motion)
        assert os.listdir(folder) == [path.name]  # no temporary file left beside it
        back = load_motion(path)
    finally:
        for name in os.listdir(folder):
            (folder / name).unlink()
        folder.rmdir()
    # bit for bit, so -0.0 stays -0.0 and no digit is lost
    assert back.t.tobytes() == motion.t.tobytes()
    assert back.q.tobytes() == motion.q.tobytes()


@FAST
@given(motions(), SUFFIXES)
def test_save_then_load_is_exact(motion: JointMotion, suffix: str) -> None:
    _round_trip(motion, suffix)


BAD_TARGETS = st.sampled_from(["missing-folder", "a-folder", "nul", "too-long", "read-only"])


def _failed_save(motion: JointMotion, target: str, suffix: str) -> None:
    if target == "read-only" and os.geteuid() == 0:
        target = "missing-folder"  # root writes anywhere: no read-only folder to test
    folder = _fresh_dir()
    (folder / "existing").mkdir()
    path = {
        "missing-folder": folder / "nope" / f"m{suffix}",
        "a-folder": folder / "existing",
        "nul": folder / f"m\0{suffix}",
        "too-long": folder / ("m" * 300 + suffix),
        "read-only": folder / "existing" / f"m{suffix}",
    }[target]
    if target == "read-only":
        (folder / "existing").chmod(0o500)
    try:
        with pytest.raises(InvalidInputError, match="cannot write trajectory file"):
            save_motion(path, motion)
        assert sorted(os.listdir(folder)) == ["existing"]
        assert os.listdir(folder / "existing") == []
    finally:
        (folder / "existing").chmod(0o700)
        (folder / "existing").rmdir()
        folder.rmdir()


@FAST
@given(motions(), BAD_TARGETS, SUFFIXES)
def test_a_failed_save_leaves_no_file(motion: JointMotion, target: str, suffix: str) -> None:
    _failed_save(motion, target, suffix)


def test_a_save_interrupted_before_the_rename_leaves_no_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(src: object, dst: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", refuse)
    motion = JointMotion.from_arrays([0.0, 1.0], [[0.0, 1.0, 0.0], [0.0, 1.0, math.pi / 4]])
    with pytest.raises(InvalidInputError, match="No space left on device"):
        save_motion(tmp_path / "m.csv", motion)
    assert list(tmp_path.iterdir()) == []


# --- the same properties, many more examples ------------------------------------------------


@pytest.mark.slow
@SLOW
@given(st.binary(max_size=2000), SUFFIXES)
def test_random_bytes_slow(content: bytes, suffix: str) -> None:
    _bytes_property(content, suffix)


@pytest.mark.slow
@SLOW
@given(st.text(max_size=2000), st.booleans(), SUFFIXES)
def test_random_text_slow(text: str, bom: bool, suffix: str) -> None:
    _text_property(text, bom, suffix)


@pytest.mark.slow
@SLOW
@given(csv_files(), st.sampled_from([".csv", ".txt", ""]))
def test_csv_like_files_slow(content: bytes, suffix: str) -> None:
    check_load(content, suffix)


@pytest.mark.slow
@SLOW
@given(json_files(), st.sampled_from([".json", ".csv"]))
def test_json_like_files_slow(content: bytes, suffix: str) -> None:
    check_load(content, suffix)


@pytest.mark.slow
@SLOW
@given(motions(), SUFFIXES)
def test_save_then_load_is_exact_slow(motion: JointMotion, suffix: str) -> None:
    _round_trip(motion, suffix)


@pytest.mark.slow
@SLOW
@given(motions(), BAD_TARGETS, SUFFIXES)
def test_a_failed_save_leaves_no_file_slow(motion: JointMotion, target: str, suffix: str) -> None:
    _failed_save(motion, target, suffix)
