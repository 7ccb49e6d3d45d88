"""The core imports without ompl or meshcat."""

import subprocess
import sys
from pathlib import Path


def test_core_import_does_not_touch_ompl_or_meshcat() -> None:
    code = (
        "import sys, detumbler;"
        "import detumbler.protocol, detumbler.errors;"
        "import detumbler.model.robot, detumbler.model.collision;"
        "import detumbler.viewer.motion, detumbler.cli.main, detumbler.cli.view;"
        "detumbler.cli.main.build_parser();"
        "heavy = ('ompl', 'meshcat', 'detumbler.viewer.viewer', 'detumbler.viewer.plan_page');"
        "bad = [m for m in heavy if m in sys.modules];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_unknown_attribute_raises() -> None:
    import detumbler

    try:
        detumbler.does_not_exist  # noqa: B018
    except AttributeError as exc:
        assert "does_not_exist" in str(exc)
    else:
        raise AssertionError("expected AttributeError")


def _imported_modules(path: Path) -> set[str]:
    """Top-level names of every module a source file imports (at any depth)."""
    import ast

    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_only_viewer_imports_meshcat_and_only_plugins_import_ompl() -> None:
    import detumbler

    core = Path(detumbler.__file__).parent
    viewer = core / "viewer"
    files = sorted(core.rglob("*.py"))
    assert len(files) > 20  # the scan sees the whole core
    for path in files:
        roots = {name.split(".")[0] for name in _imported_modules(path)}
        assert "ompl" not in roots, f"{path} imports ompl; only plugins/ may"
        if viewer not in path.parents:
            assert "meshcat" not in roots, f"{path} imports meshcat; only detumbler/viewer/ may"


def test_export_maps_match_all() -> None:
    import detumbler_ompl

    import detumbler

    for package in (detumbler, detumbler_ompl):
        assert sorted(package.__all__) == sorted(package._EXPORTS)
        for name in package.__all__:
            assert getattr(package, name) is not None


def test_every_exception_lives_in_errors_and_is_exported() -> None:
    import ast
    import inspect

    import detumbler_ompl

    import detumbler
    import detumbler_bench
    from detumbler import errors

    roots = [Path(m.__file__).parent for m in (detumbler, detumbler_ompl, detumbler_bench)]
    for root in roots:
        for path in root.rglob("*.py"):
            if path == Path(errors.__file__):
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ClassDef):
                    bases = {ast.unparse(b) for b in node.bases}
                    assert not any(b.endswith(("Error", "Exception")) for b in bases), (
                        f"{path}: exception {node.name} belongs in detumbler/errors.py"
                    )
    defined = [
        c for _, c in inspect.getmembers(errors, inspect.isclass) if c.__module__ == errors.__name__
    ]
    assert len(defined) >= 10
    for cls in defined:
        assert issubclass(cls, errors.DetumblerError)
        assert getattr(detumbler, cls.__name__) is cls


def test_version_is_defined_once() -> None:
    import importlib.metadata

    import detumbler
    from detumbler.cli.main import main

    assert importlib.metadata.version("detumbler") == detumbler.__version__
    assert importlib.metadata.metadata("detumbler")["License-Expression"] == "BSD-3-Clause"
    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    else:
        raise AssertionError("--version should exit")


def test_each_subpackage_docstring_names_its_modules() -> None:
    import importlib

    src = Path(__file__).resolve().parents[1] / "src" / "detumbler"
    for name in ("planning",):  # the package that lists its modules
        doc = importlib.import_module(f"detumbler.{name}").__doc__ or ""
        modules = {p.stem for p in (src / name).glob("*.py") if p.stem != "__init__"}
        assert {m for m in modules if f"detumbler.{name}.{m}`" not in doc} == set(), name
