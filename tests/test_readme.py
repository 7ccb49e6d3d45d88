"""The READMEs' code blocks run as written (in a fresh folder, in order).

A block preceded by ``<!-- not run by tests/test_readme.py: REASON -->`` is
skipped (the install commands, which ``.ci/run`` itself runs). In bash blocks
``.venv/bin/`` means the interpreter's own folder, so the commands use the
environment the tests run in. Python blocks of one README share a namespace,
like a notebook.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
READMES = ("README.md", "plugins/detumbler_ompl/README.md")
SKIP = "<!-- not run by tests/test_readme.py:"
BLOCK = re.compile(r"(?P<before>[^\n]*)\n```(?P<lang>bash|python)\n(?P<code>.*?)\n```", re.S)


def blocks(readme: str) -> list[tuple[str, str]]:
    """``(language, code)`` of every block of ``readme`` that the tests run."""
    text = (ROOT / readme).read_text()
    return [
        (m["lang"], m["code"]) for m in BLOCK.finditer(text) if not m["before"].startswith(SKIP)
    ]


def test_the_readmes_have_runnable_blocks() -> None:
    langs = [lang for readme in READMES for lang, _ in blocks(readme)]
    assert langs.count("python") >= 4 and langs.count("bash") >= 1


def test_ci_runs_the_readmes_test_commands() -> None:
    """``.ci/run`` runs both test commands of README.md's first block, as written."""
    first = re.search(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(), re.S)
    assert first is not None
    commands = [line for line in first[1].splitlines() if line and not line.startswith("#")]
    tests = [c for c in commands if "pytest" in c]
    assert len(tests) == 2  # the fast suite (with its set-up) and the slow one
    ci = (ROOT / ".ci" / "run").read_text().replace("pip install -q ", "pip install ")
    for command in tests:
        assert command in ci.splitlines(), command


@pytest.mark.slow
@pytest.mark.parametrize("readme", READMES)
def test_readme_blocks_run_as_written(
    readme: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    bindir = str(Path(sys.executable).parent) + os.sep
    namespace: dict[str, object] = {"__name__": "__readme__"}
    for lang, code in blocks(readme):
        if lang == "bash":
            script = code.replace(".venv/bin/", bindir)
            done = subprocess.run(
                ["bash", "-euo", "pipefail", "-c", script],
                capture_output=True,
                text=True,
                timeout=300,
                check=False,
            )
            assert done.returncode == 0, f"{readme} block failed:\n{code}\n{done.stderr[-3000:]}"
        else:
            exec(compile(code, f"{readme} block", "exec"), namespace)  # noqa: S102


TREE_ENTRY = re.compile(r"^(?P<indent>(?:[│ ]   )*)[├└]── (?P<names>.*)$")


def layout_tree() -> set[str]:
    """The paths of the modules and folders README.md's layout tree names."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Layout\n\n```\n(.*?)\n```", text, re.S)
    assert block is not None, "README.md has no layout tree"
    folders: list[str] = []
    paths = set()
    for line in block[1].splitlines():
        m = TREE_ENTRY.match(line)
        if m is None:
            continue
        depth = len(m["indent"]) // 4
        del folders[depth:]
        names = []
        for word in m["names"].split():
            if not word.endswith((".py", "/")):
                break
            names.append(word)
        for name in names:
            paths.add("/".join([*folders, name.rstrip("/")]))
        if len(names) == 1 and names[0].endswith("/"):
            folders.append(names[0].rstrip("/"))
    return paths


def test_the_readme_layout_is_the_tree() -> None:
    listed = layout_tree()
    modules = {
        p.relative_to(ROOT).as_posix()
        for top in ("src", "plugins")
        for p in (ROOT / top).rglob("*.py")
        if p.name != "__init__.py" and "__pycache__" not in p.parts
    }
    assert modules - listed == set(), "modules the layout tree does not list"
    named = {p for p in listed if p.endswith(".py")}
    assert {p for p in named if not (ROOT / p).is_file()} == set(), "listed, not there"
    folders = listed - named
    assert {p for p in folders if not (ROOT / p).is_dir()} == set(), "folders not there"
