"""``detumbler simulate``: end to end into a temporary folder, and bad arguments."""

import json
from pathlib import Path

import numpy as np
import pytest

from detumbler.cli.main import main
from detumbler.cli.simulate import FILES

SHORT = ["--duration", "0.5", "--samples", "11"]


def test_writes_every_file_and_reports_the_deviation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run" / "fixed"  # parents are created
    assert main(["simulate", *SHORT, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "largest deviation:" in text and "Pinocchio ABA, fixed base" in text
    assert sorted(p.name for p in out.iterdir()) == sorted([*FILES, ".detumbler-output"])
    for name in FILES:
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = np.loadtxt(out / "hand.csv", delimiter=",", skiprows=1)
    assert table.shape == (11, 13)
    assert np.allclose(table[0, 1:7], np.deg2rad([0, 0, 0, 90, 90, 0]), atol=0.0)
    summary = json.loads((out / "simulation.json").read_text())
    assert summary["settings"]["duration_s"] == 0.5
    assert summary["max_deviation"]["q_deg"] < 1e-8
    assert np.array_equal(np.array(summary["hand"]["q_rad"]), table[:, 1:7])


def test_floating_base_adds_the_platform_pose(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["simulate", *SHORT, "--base", "floating", "--tau", "1", "0", "0", "0", "0", "0"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "platform reaction: floating vs fixed base differ by up to" in text
    summary = json.loads((tmp_path / "simulation.json").read_text())
    assert summary["max_deviation"]["q_deg"] < 1e-8  # hand floating vs Pinocchio floating
    assert summary["floating_vs_fixed_q_deg"] > 1e-6
    header = (tmp_path / "pinocchio.csv").read_text().splitlines()[0].split(",")
    assert len(header) == 13 + 13 and header[13] == "base_x_m"


def test_without_out_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", *SHORT]) == 0
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [
        ["--duration", "-1"],
        ["--duration", "0"],
        ["--q0", "1", "2", "3"],
        ["--tau", "x", "0", "0", "0", "0", "0"],
        ["--base", "wobbly"],
        ["--samples", "1"],
        ["--rtol", "0"],
    ],
)
def test_bad_arguments_exit_with_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate", *argv])
    assert exc.value.code == 2
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--duration", "abc"], "argument --duration: expected a finite number > 0, got 'abc'"),
        (["--duration", "inf"], "argument --duration: expected a finite number > 0, got 'inf'"),
        (["--rtol", "x"], "argument --rtol: expected a finite number > 0, got 'x'"),
        (
            ["--samples", "many"],
            "argument --samples: expected an integer in [2, 10000000], got 'many'",
        ),
        (["--samples", "1"], "argument --samples: expected an integer in [2, 10000000], got '1'"),
    ],
)
def test_bad_numbers_are_named_by_their_flag(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "_positive_float" not in err and "invalid" not in err


def test_non_finite_angle_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", *SHORT, "--q0", "nan", "0", "0", "0", "0", "0"]) == 2
    assert "q0 must be finite" in capsys.readouterr().err


def test_unwritable_out_fails_before_simulating_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["simulate", *SHORT, "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "is not a folder" in err and "largest deviation" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_failed_write_leaves_no_partial_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real_write = Path.write_bytes
    calls = []

    def flaky(self: Path, data: bytes) -> int:
        calls.append(self.name)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real_write(self, data)

    monkeypatch.setattr(Path, "write_bytes", flaky)
    assert main(["simulate", *SHORT, "--out", str(tmp_path)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_runaway_run_stops_at_the_step_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # v0 = 1e12 deg/s: the integrator would creep for hours; the budget ends it.
    argv = ["simulate", "--v0", "1e12", "0", "0", "0", "0", "0", "--max-steps", "2000"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "max_nfev = 2000" in err
    assert "\r" not in err  # no progress frames when stderr is not a terminal
    assert list(tmp_path.iterdir()) == []


def test_a_duration_it_cannot_finish_is_refused_from_its_pace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # before: 74 s of integration (the whole 100 000-evaluation budget), then the refusal
    argv = ["simulate", "--duration", "1e12", "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "after 1000 right-hand-side evaluations: at its pace so far the run would need" in err
    assert "over max_nfev = 100000" in err
    assert list(tmp_path.iterdir()) == []


def test_sample_and_step_counts_are_bounded(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["--samples", str(10**12)], ["--max-steps", "0"], ["--time-limit", "-1"]):
        with pytest.raises(SystemExit) as exc:
            main(["simulate", *argv])
        assert exc.value.code == 2
        assert f"argument {argv[0]}: expected" in capsys.readouterr().err
