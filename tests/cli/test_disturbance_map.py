"""``detumbler disturbance-map``: writes a tagged PNG, never a file it did not write."""

from __future__ import annotations

from pathlib import Path

import pytest

from detumbler.cli.disturbance_map import SOFTWARE_TAG
from detumbler.cli.main import main

FAST = ["--resolution", "9", "--samples", "100"]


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
        (["--resolution", "2"], "--resolution"),
        (["--q1", "nan"], "--q1"),
        (["--disturbance-weight", "-1"], "--disturbance-weight"),
        (["--samples", "1"], "--samples"),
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
