"""Types reach the user: mypy sees detumbler's classes through the lazy exports, not Any."""

from __future__ import annotations

from pathlib import Path

import pytest
from mypy import api

SNIPPET = """
import detumbler
import detumbler_ompl

reveal_type(detumbler.BiFMTStar)
reveal_type(detumbler.DeploymentProblem.paper().states_free)
reveal_type(detumbler.load_robot)
reveal_type(detumbler_ompl.solve)
"""


@pytest.mark.slow
def test_mypy_sees_the_public_types(tmp_path: Path) -> None:
    source = tmp_path / "snippet.py"
    source.write_text(SNIPPET)
    out, err, status = api.run(
        [str(source), "--cache-dir", str(tmp_path / "cache"), "--ignore-missing-imports"]
    )
    notes = [line for line in out.splitlines() if "Revealed type" in line]
    assert len(notes) == 4, out + err
    assert "-> detumbler.planning.bifmt.BiFMTStar" in notes[0]
    assert "numpy.bool" in notes[1]
    assert "-> detumbler.model.robot.Robot" in notes[2]
    assert "-> detumbler.protocol.PlanResult" in notes[3]
    assert not any('"Any"' in n for n in notes)
