"""Planners by name: one registry for ``detumbler plan``, the benchmark and OMPL users."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from detumbler_ompl import registry
from detumbler_ompl._states import fill_state
from detumbler_ompl.problem import OMPLProblem

from detumbler.cli import plan as cli_plan
from detumbler.cli.main import main
from detumbler.errors import InvalidInputError
from detumbler.planning.bifmt import BiFMTStar, FMTStar
from detumbler_bench import runner


class StraightLine(ob.Planner):
    """A third-party planner: the straight segment when it is valid, else TIMEOUT."""

    def __init__(self, si: Any, samples: int = 0, seed: int | None = None) -> None:
        super().__init__(si, "StraightLine")

    def solve(self, ptc: Any) -> Any:  # noqa: ARG002 - OMPL's signature
        si = self.getSpaceInformation()
        problem = OMPLProblem(si, self.getProblemDefinition())
        if not problem.segments_free(problem.start[None], problem.goal[None])[0]:
            return ob.PlannerStatus(ob.PlannerStatus.TIMEOUT)
        path = og.PathGeometric(si)
        state = si.allocState()
        for q in (problem.start, problem.goal):
            path.append(fill_state(state, q))
        self.getProblemDefinition().addSolutionPath(path, False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)


class _EntryPoint:
    name = "StraightLine"

    def load(self) -> type:
        return StraightLine


@pytest.fixture
def third_party(monkeypatch: pytest.MonkeyPatch) -> None:
    """Register StraightLine in the ``detumbler.planners`` group, as a package would."""
    found = registry.plugin_planners()
    monkeypatch.setattr(
        registry, "plugin_planners", lambda: {**found, "StraightLine": _EntryPoint()}
    )


def test_every_ompl_name_is_an_ompl_planner() -> None:
    for name in registry.OMPL_PLANNERS:
        assert issubclass(getattr(og, name), ob.Planner), name


def test_names_are_listed_without_importing_ompl() -> None:
    code = (
        "import sys; from detumbler_ompl.registry import available_planners;"
        "names = available_planners();"
        "assert 'BiFMTstar' in names and 'BFMT' in names, names;"
        "assert 'ompl' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_native_planners_are_the_core_planners_and_registered() -> None:
    assert set(cli_plan.NATIVE) == {BiFMTStar.name, FMTStar.name}
    assert set(cli_plan.NATIVE) <= set(registry.available_planners())


def test_a_registered_planner_is_planned_with_by_name(
    third_party: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert "StraightLine" in cli_plan.planner_names()
    assert main(["plan", "--planner", "StraightLine", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "exact_solution" and out["planner"] == "StraightLine"
    # The paper's valid set is convex: the straight segment is optimal, pi sqrt(21) / 4.
    assert out["cost"] == pytest.approx(np.pi * np.sqrt(21.0) / 4.0, rel=1e-12)
    assert len(out["path"]) == 2


def test_unknown_planner_lists_every_registered_name(
    third_party: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", "--planner", "LazyPRMstar"]) == 2
    err = capsys.readouterr().err
    assert "unknown planner 'LazyPRMstar'" in err
    for name in registry.available_planners():
        assert name in err


def test_ompl_planner_json_is_not_mixed_with_ompl_messages(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # OMPL prints "Debug: RRTConnect: Planner range detected ..." unless silenced.
    argv = ["plan", "--planner", "RRTConnect", "--T-plan", "20000", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["planner"] == "RRTConnect"


def test_benchmark_takes_registered_names_beside_its_configured_labels(third_party: None) -> None:
    configs = runner._planner_configs(["BFMT", "StraightLine"])
    assert [c[0] for c in configs] == ["BFMT", "StraightLine"]
    assert configs[1] == ("StraightLine", "StraightLine", {})
    with pytest.raises(InvalidInputError, match="valid: .*StraightLine"):
        runner._planner_configs(["Nope"])
