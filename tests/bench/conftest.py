"""Fixtures of the benchmark tests: a planner package that aborts its process on one run."""

from __future__ import annotations

import os
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

#: The run index at which :func:`aborting_planner`'s planner aborts.
ABORT_RUN = 1

_MODULE = f'''
"""A planner registered through the entry-point group that aborts on run {ABORT_RUN}."""

import os
import time

from detumbler_ompl.planners import FMTstar


class AbortingFMT(FMTstar):
    """FMTstar that kills its process (``os.abort``) on run {ABORT_RUN} of any query.

    The benchmark worker gives a planner with a ``seed`` attribute the seed
    1000 q + r for run r of query q.
    """

    def solve(self, ptc):
        if self.seed is not None and self.seed % 1000 == {ABORT_RUN}:
            os.abort()
        return super().solve(ptc)


class HangingFMT(FMTstar):
    """FMTstar that never returns from run {ABORT_RUN} of any query."""

    def solve(self, ptc):
        if self.seed is not None and self.seed % 1000 == {ABORT_RUN}:
            time.sleep(3600)
        return super().solve(ptc)
'''


@pytest.fixture
def aborting_planner(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> Iterator[Path]:
    """Install ``AbortingFMT`` and ``HangingFMT`` (``detumbler.planners`` entry points).

    The folder also goes on ``PYTHONPATH`` (first), so worker processes see it.

    Yields:
        The folder holding the module and its ``dist-info``.
    """
    root = tmp_path_factory.mktemp("abortplug")
    (root / "abortplug.py").write_text(textwrap.dedent(_MODULE))
    info = root / "abortplug-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: abortplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[detumbler.planners]\nAbortingFMT = abortplug:AbortingFMT\n"
        "HangingFMT = abortplug:HangingFMT\n"
    )
    monkeypatch.syspath_prepend(str(root))
    repo = Path(__file__).resolve().parents[2]
    paths = [str(root), str(repo / "src"), str(repo / "plugins"), os.environ.get("PYTHONPATH", "")]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in paths if p))
    from detumbler_ompl import registry

    registry.plugin_planners.cache_clear()  # entry points are read once per process
    yield root
    registry.plugin_planners.cache_clear()
