"""The core imports without ompl or meshcat."""

import subprocess
import sys


def test_core_import_does_not_touch_ompl_or_meshcat() -> None:
    code = (
        "import sys, detumbler;"
        "import detumbler.protocol, detumbler.errors;"
        "import detumbler.model.robot, detumbler.model.collision;"
        "import detumbler.viewer.motion, detumbler.cli.main, detumbler.cli.view;"
        "detumbler.cli.main.build_parser();"
        "bad = [m for m in ('ompl', 'meshcat', 'detumbler.viewer.viewer') if m in sys.modules];"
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
