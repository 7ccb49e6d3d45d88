"""The benchmark framework as a package of its own: shipped, and Dask optional."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

from detumbler.cli.main import main
from detumbler.errors import BenchmarkError
from detumbler_bench import engine
from detumbler_bench.runner import run_experiment

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[2]


def test_every_package_of_the_tree_is_shipped() -> None:
    """``pip install .`` (not editable) installs what pyproject lists: every package of the tree."""
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    found = set()
    for top, folder in setuptools["package-dir"].items():
        for init in (REPO / folder).rglob("__init__.py"):
            parts = init.parent.relative_to(REPO / folder).parts
            found.add(".".join((top, *parts)))
    assert "detumbler_bench" in found and "detumbler_ompl" in found
    assert found == listed


def test_the_core_never_imports_dask() -> None:
    core = REPO / "src" / "detumbler"
    for path in core.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            roots = {name.split(".")[0] for name in names}
            assert not roots & {"dask", "distributed"}, f"{path} imports Dask; only detumbler_bench"


@pytest.fixture
def no_dask(monkeypatch: pytest.MonkeyPatch) -> None:
    """Dask as if not installed (``import dask`` raises, ``find_spec`` gives None)."""
    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)


def test_without_dask_benchmark_says_what_to_install_and_writes_nothing(
    no_dask: None, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    assert main(["benchmark", "paper", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (
        "detumbler benchmark: error: benchmarks run on Dask, and dask and distributed are "
        f"not installed: {engine.INSTALL_BENCH}\n"
    )
    assert engine.INSTALL_BENCH == 'pip install "detumbler[bench]"'
    assert not out.exists()


def test_without_dask_campaign_says_what_to_install_and_writes_nothing(
    no_dask: None, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    file = tmp_path / "tiny.toml"
    file.write_text('name = "tiny"\n[[experiments]]\nexperiment = "paper"\nquick = true\n')
    out = tmp_path / "out"
    assert main(["campaign", str(file), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("detumbler campaign: error: benchmarks run on Dask")
    assert err.endswith(f"{engine.INSTALL_BENCH}\n") and err.count("\n") == 1
    assert not out.exists()


def test_without_dask_the_runner_refuses_before_touching_the_folder(
    no_dask: None, tmp_path: Path
) -> None:
    with pytest.raises(BenchmarkError, match=r"detumbler\[bench\]"):
        run_experiment("paper", quick=True, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()
