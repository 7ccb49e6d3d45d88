"""Trajectory files and JointMotion: round trips and every kind of bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.params import LOCKED_WRIST, PAPER_GOAL, PAPER_START
from detumbler.viewer.motion import JointMotion, load_motion, save_motion

START3 = np.array(PAPER_START)
GOAL3 = np.array(PAPER_GOAL)


def straight(n: int = 11, T: float = 600.0) -> JointMotion:
    t = np.linspace(0.0, T, n)
    return JointMotion.from_arrays(t, START3 + (GOAL3 - START3) * (t / T)[:, None])


def test_three_columns_get_the_locked_wrist() -> None:
    m = straight()
    assert m.q.shape == (11, 6)
    np.testing.assert_array_equal(m.q[:, 3:], np.broadcast_to(LOCKED_WRIST, (11, 3)))
    assert m.duration == 600.0


def test_sample_interpolates_and_clamps() -> None:
    m = straight(n=3, T=2.0)
    q = m.sample([-1.0, 0.5, 1.0, 5.0])
    np.testing.assert_allclose(q[0], m.q[0])
    np.testing.assert_allclose(q[1], 0.5 * m.q[0] + 0.5 * m.q[1])
    np.testing.assert_allclose(q[2], m.q[1])
    np.testing.assert_allclose(q[3], m.q[2])


def test_arrays_are_read_only() -> None:
    m = straight()
    with pytest.raises(ValueError):
        m.q[0, 0] = 1.0


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_round_trip(tmp_path: Path, suffix: str) -> None:
    m = straight()
    path = save_motion(tmp_path / f"traj{suffix}", m)
    back = load_motion(path)
    np.testing.assert_array_equal(back.t, m.t)
    np.testing.assert_array_equal(back.q, m.q)


def test_csv_with_urdf_names_extra_columns_and_comments(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text(
        "# from a planner\n"
        "time,joint_1,joint_2,joint_3,v1,v2,v3\n"
        "0,0.1,0.2,0.3,0,0,0\n"
        "1,0.2,0.3,0.4,0,0,0\n"
    )
    m = load_motion(path)
    np.testing.assert_allclose(m.q[1], [0.2, 0.3, 0.4, *LOCKED_WRIST])


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("t,q1,q2\n0,1,2\n", "valid: q1..q6"),  # wrong joint count
        ("t,a,b,c,d,e,f\n0,1,2,3,4,5,6\n", "valid: q1..q6"),  # another robot's names
        ("t,q1,q2,q3,q4,q5,q6,q7\n0,1,2,3,4,5,6,7\n", "valid: q1..q6"),  # seven joints
        ("t,q2,q1,q3\n0,1,2,3\n", "in order"),  # wrong order
        ("q1,q2,q3\n1,2,3\n", "time column"),
        ("t,q1,q2,q3\n0,1,2\n", "one per header column"),
        ("t,q1,q2,q3\n", "at least one row"),
        ("t,q1,q2,q3\n0,1,x,3\n", "expected a number"),
        ("t,q1,q2,q3\n1,1,2,3\n0,1,2,3\n", "strictly increasing"),
        ("t,q1,q2,q3\n0,nan,2,3\n", "finite"),
        ("", "empty file"),
    ],
)
def test_bad_csv(tmp_path: Path, text: str, expect: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=expect):
        load_motion(path)


@pytest.mark.parametrize(
    ("doc", "expect"),
    [
        ([1, 2], "expected an object"),
        ({"t": [0, 1]}, "expected an object"),
        ({"t": [0, 1], "q": [[0, 1], [1, 2]]}, "6 joint angles"),
        ({"t": [0, 1], "q": [[0] * 6]}, r"shape \(2, 6\)"),
        ({"t": [0], "q": [[0] * 6], "joint_names": ["a"] * 6}, "valid: q1..q6"),
        ({"t": [0], "q": [[0] * 6], "joint_names": ["q1"]}, "one name per column"),
        ({"t": [0], "q": [["x"] * 6]}, "must hold n numbers"),
    ],
)
def test_bad_json(tmp_path: Path, doc: object, expect: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match=expect):
        load_motion(path)


def test_plan_out_files(tmp_path: Path) -> None:
    """The two shapes 'detumbler plan --out' writes: trajectory.csv and plan.json."""
    csv_path = tmp_path / "trajectory.csv"
    csv_path.write_text(
        "t,q1,q2,q3,v1,v2,v3,a1,a2,a3\n0,0.785,0,3.14,0,0,0,0,0,0\n600,0,1.57,0,0,0,0,0,0,0\n"
    )
    json_path = tmp_path / "plan.json"
    json_path.write_text(
        json.dumps(
            {
                "status": "exact_solution",
                "path": [[0.785, 0, 3.14], [0, 1.57, 0]],
                "trajectory": {"t": [0, 600], "q": [[0.785, 0, 3.14], [0, 1.57, 0]]},
            }
        )
    )
    for path in (csv_path, json_path):
        m = load_motion(path)
        assert m.duration == 600.0
        np.testing.assert_allclose(m.q[-1], [0, 1.57, 0, *LOCKED_WRIST])


def test_a_path_without_times(tmp_path: Path) -> None:
    path = tmp_path / "path.csv"
    path.write_text("q1,q2,q3\n0,0,0\n1,1,1\n")
    with pytest.raises(InvalidInputError, match="give trajectory.csv"):
        load_motion(path)


def test_invalid_json_text(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(InvalidInputError, match="not valid JSON"):
        load_motion(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="cannot read trajectory file"):
        load_motion(tmp_path / "nope.csv")


def test_from_arrays_rejects_other_shapes() -> None:
    with pytest.raises(InvalidInputError, match=r"\(n, 6\) or \(n, 3\)"):
        JointMotion.from_arrays([0.0, 1.0], np.zeros((2, 7)))
    with pytest.raises(InvalidInputError, match="shape"):
        JointMotion(np.zeros((2, 2)), np.zeros((2, 6)))


def test_unwritable_path_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="does not exist"):
        save_motion(tmp_path / "missing" / "t.csv", straight())
    assert not (tmp_path / "missing").exists()
    with pytest.raises(InvalidInputError, match="is a folder"):
        save_motion(tmp_path, straight())
    assert list(tmp_path.iterdir()) == []


def test_densify_keeps_the_waypoints() -> None:
    from detumbler.viewer.motion import densify

    Q = np.array([[0.0] * 6, [1.0] * 6, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])
    dense = densify(Q, per_segment=4)
    assert dense.shape == (9, 6)
    np.testing.assert_allclose(dense[::4], Q)
    np.testing.assert_allclose(dense[1], 0.25 * Q[1])


def test_time_span_and_sample_arm_of_a_trajectory_object() -> None:
    from detumbler.viewer.motion import sample_arm, time_span

    class Timed:
        t = np.array([5.0, 15.0])
        duration = 10.0

        def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            q = np.outer((t - 5.0) / 10.0, GOAL3 - START3) + START3
            return q, np.zeros_like(q)

    assert time_span(Timed()) == (5.0, 10.0)
    q = sample_arm(Timed(), np.array([5.0, 15.0]))
    np.testing.assert_allclose(q, [[*START3, *LOCKED_WRIST], [*GOAL3, *LOCKED_WRIST]])
    assert time_span(straight()) == (0.0, 600.0)
    with pytest.raises(InvalidInputError, match="duration"):
        time_span(type("Bad", (), {"duration": -1.0, "sample": None})())


# --- hardening (issue 9, items 4 and 9) ----------------------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_a_utf8_byte_order_mark_is_skipped(tmp_path: Path, suffix: str) -> None:
    """Before: the CSV header's first name kept the BOM (no time column); JSON refused it."""
    path = tmp_path / f"bom{suffix}"
    m = straight(n=3)
    save_motion(path, m)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    np.testing.assert_array_equal(load_motion(path).q, m.q)


def test_a_file_over_max_bytes_is_refused_before_reading(tmp_path: Path) -> None:
    from detumbler.viewer.motion import DEFAULT_MAX_BYTES

    path = save_motion(tmp_path / "t.csv", straight())
    size = path.stat().st_size
    assert load_motion(path, max_bytes=size).t.shape == (11,)
    with pytest.raises(InvalidInputError) as info:
        load_motion(path, max_bytes=size - 1)
    assert str(info.value) == (
        f"trajectory file {path} is {size} bytes, over the limit max_bytes = {size - 1} bytes; "
        "give a shorter trajectory, or a larger max_bytes"
    )
    huge = tmp_path / "huge.csv"
    with open(huge, "wb") as f:
        f.truncate(DEFAULT_MAX_BYTES + 1)  # sparse: nothing is written, nothing must be read
    with pytest.raises(InvalidInputError, match=r"about a million knots"):
        load_motion(huge)
    for bad in (0, -1, 1.5, True, "1000"):
        with pytest.raises(InvalidInputError, match="max_bytes must be an integer >= 1"):
            load_motion(path, max_bytes=bad)  # type: ignore[arg-type]


def test_a_device_or_a_pipe_is_not_read() -> None:
    """Before: /dev/zero was read until memory ran out, later 2 GB of it before refusal."""
    for device in ("/dev/zero", "/dev/urandom"):
        with pytest.raises(InvalidInputError, match="it is a pipe, socket or device, not a reg"):
            load_motion(device)


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "trajectory.csv"
    os.mkfifo(fifo)
    with pytest.raises(InvalidInputError, match="not a regular file"):
        load_motion(fifo)


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="no /proc")
def test_an_error_never_repeats_the_files_text(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Before: ``view --trajectory /proc/self/environ`` printed the whole environment."""
    monkeypatch.setenv("DETUMBLER_TEST_SECRET", "hunter2-s3cret")
    with pytest.raises(InvalidInputError) as info:
        load_motion("/proc/self/environ")
    assert "hunter2" not in str(info.value) and "line 1: expected a header line" in str(info.value)
    secret = "hunter2-s3cret"
    cases = {
        "a.csv": f"root:{secret}:19000:0:99999:7:::\n",  # /etc/shadow's first line
        "b.csv": f"t,q1,q2,{secret}\n0,1,2,3\n",
        "c.csv": f"t,q1,q2,q3\n0,1,{secret},3\n",
        "d.csv": f"t,q1,q2,q3\n0,1,2\n{secret}\n",
        "e.json": json.dumps({"t": [0], "q": [[secret] * 6]}),
        "f.json": json.dumps({"t": [0], "q": [[0] * 6], "joint_names": [secret] * 6}),
        "g.json": json.dumps({"t": [0], "q": [[0] * 6], "joint_names": secret}),
        "h.json": '{"t": [0], "q": ' + secret + "}",
        "i.csv": secret.encode("utf-16").decode("latin-1"),
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text, encoding="latin-1" if name == "i.csv" else "utf-8")
        with pytest.raises(InvalidInputError) as info:
            load_motion(path)
        assert secret not in str(info.value) and "hunter" not in str(info.value), name
    with pytest.raises(InvalidInputError, match=r"line 2, column 3 \(q2\): expected a number"):
        load_motion(tmp_path / "c.csv")
    with pytest.raises(InvalidInputError, match=r"joint columns \['q1', 'q2'\] do not fit"):
        load_motion(tmp_path / "b.csv")


@pytest.mark.parametrize(
    "text", ["[" * 100_000, '{"t": [0], "q": ' + "[" * 100_000 + "]" * 100_000 + "}"]
)
def test_deep_json_is_a_clear_error(tmp_path: Path, text: str) -> None:
    """Before: RecursionError."""
    path = tmp_path / "deep.json"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match="JSON nested too deeply to read"):
        load_motion(path)


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("# c\nt,q1,q2,q3\n0,0,1,0\n\n1,0,nan,0\n", "line 5: q2 = nan is not finite"),
        ("t,q1,q2,q3\r\n0,0,1,0\r\n1,0,1e999,0\r\n", "line 3: q2 = inf is not finite"),
        ("t,q1,q2,q3\n-inf,0,1,0\n", "line 2: t = -inf is not finite"),
        ("t,q1,q2,q3,v1\n0,0,1,0,nan\n", None),  # an ignored column may hold anything
        ("t,q1,q2,q3\n0,0,1,0\n2,0,1,0\n1,0,1,0\n", "line 4: motion times must be strictly"),
        ("t,q1,q2,q3\n0,0,1,0\n1,0,1\n", "line 3: expected 4 values"),
        ("t,q1,q2,q3\n0,0,1,0\n1,0,one,0\n", "line 3, column 3 (q2): expected a number"),
        ("t,q1,q2,q3\n" + "1" * 200_000 + ",0,1,0\n", "line 2: not CSV: field larger"),
    ],
)
def test_bad_values_name_the_file_and_the_line(
    tmp_path: Path, text: str, expect: str | None
) -> None:
    """Before: 'motion times and angles must be finite' with no row; csv.Error leaked."""
    path = tmp_path / "bad.csv"
    path.write_text(text)
    if expect is None:
        assert load_motion(path).t.shape == (1,)
        return
    with pytest.raises(InvalidInputError) as info:
        load_motion(path)
    assert str(info.value).startswith(f"trajectory file {path}: {expect}")


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        (
            '{"t": [0, 1, 2], "q": [[0, 1, 0], [0, 1, 0], [Infinity, 1, 0]]}',
            "row 3 of 't' and 'q': q1 = inf",
        ),
        ('{"t": [0, NaN], "q": [[0, 1, 0], [0, 1, 0]]}', "row 2 of 't' and 'q': t = nan"),
        ('{"t": [' + "1" * 5000 + '], "q": [[0, 1, 0]]}', "not valid JSON: a number is too long"),
        ('{"t": [' + "1" * 400 + '], "q": [[0, 1, 0]]}', "'t' must hold n numbers"),
    ],
)
def test_bad_json_values_name_the_row(tmp_path: Path, text: str, expect: str) -> None:
    """Before: no row named; an integer of 5000 (400) digits leaked ValueError (OverflowError)."""
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(InvalidInputError) as info:
        load_motion(path)
    assert str(info.value).startswith(f"trajectory file {path}: {expect}")


def test_odd_paths_are_invalid_input(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="cannot read trajectory file"):
        load_motion(tmp_path / "a\0b.csv")
    with pytest.raises(InvalidInputError, match="cannot read trajectory file"):
        load_motion(tmp_path)
    with pytest.raises(InvalidInputError, match="NUL character"):
        save_motion(tmp_path / "a\0b.csv", straight())
    with pytest.raises(InvalidInputError, match="cannot write trajectory file .*too long"):
        save_motion(tmp_path / ("m" * 300 + ".csv"), straight())
    assert list(tmp_path.iterdir()) == []


def test_motion_arrays_must_hold_numbers_of_the_documented_shape() -> None:
    with pytest.raises(InvalidInputError, match="motion times must be an array of real numbers"):
        JointMotion(np.array(["0", "1"]), np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match="joint angles must be an array of numbers"):
        JointMotion.from_arrays([0.0, 1.0], [[0.0] * 3, [0.0] * 2])
    with pytest.raises(InvalidInputError, match=r"one time or an \(m,\) array of times"):
        straight().sample([[0.0], [1.0]])
    assert straight().sample(1.0).shape == (1, 6)
