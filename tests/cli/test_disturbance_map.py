"""``detumbler disturbance-map``: writes a tagged PNG, never a file it did not write."""

from __future__ import annotations

from pathlib import Path

import pytest

from detumbler.cli.disturbance_map import SOFTWARE_TAG
from detumbler.cli.main import main

FAST = ["--grid", "9", "--samples", "100"]


@pytest.mark.slow  # end to end
def test_writes_and_rewrites_its_own_png(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "map.png"
    assert main(["disturbance-map", "--out", str(out), *FAST]) == 0
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG") and SOFTWARE_TAG.encode() in data[:4096]
    assert main(["disturbance-map", "--out", str(out), *FAST, "--q1", "30"]) == 0
    assert out.read_bytes() != data
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]  # no temporary files left


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--grid", "2"], "--grid must be in [3, 1001] grid points, got 2"),
        (["--resolution", "2"], "--grid must be in [3, 1001] grid points, got 2"),
        (["--q1", "nan"], "--q1"),
        (["--disturbance-weight", "-1"], "--disturbance-weight"),
        (["--samples", "1"], "--samples must be an integer in [2, 1000000000], got 1"),
    ],
)
def test_bad_options(
    tmp_path: Path, args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "map.png"
    assert main(["disturbance-map", "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_refuses_a_file_it_did_not_write(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "photo.png"
    out.write_bytes(b"\x89PNG\r\n\x1a\n user's own picture")
    assert main(["disturbance-map", "--out", str(out), *FAST]) == 2
    assert "the file exists and detumbler did not write it" in capsys.readouterr().err
    assert out.read_bytes() == b"\x89PNG\r\n\x1a\n user's own picture"
    assert main(["disturbance-map", "--out", str(tmp_path / "map.txt"), *FAST]) == 2
    assert main(["disturbance-map", "--out", str(tmp_path / "nofolder" / "m.png"), *FAST]) == 2


def test_resolution_is_a_hidden_alias_of_grid(capsys: pytest.CaptureFixture[str]) -> None:
    """The former ``--resolution`` (grid points, not plan's motion step [rad]) still works."""
    import argparse

    from detumbler.cli.main import add_command

    parser = argparse.ArgumentParser()
    add_command(parser.add_subparsers(), "disturbance-map")
    args = parser.parse_args(["disturbance-map", "--out", "m.png", "--resolution", "9"])
    assert args.grid == 9
    assert parser.parse_args(["disturbance-map", "--out", "m.png"]).grid == 61
    with pytest.raises(SystemExit):
        parser.parse_args(["disturbance-map", "--help"])
    help_text = capsys.readouterr().out
    assert "--grid" in help_text and "--resolution" not in help_text
