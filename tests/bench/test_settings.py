"""Benchmark planners are compared fairly: same k, same explicit motion resolution."""

from __future__ import annotations

import math

import numpy as np
import pytest
from detumbler_ompl.registry import make_planner
from detumbler_ompl.solver import setup_for

from detumbler.errors import InvalidInputError
from detumbler.planning.bifmt import nearest_count
from detumbler.planning.options import BiFMTOptions
from detumbler_bench import experiments, settings

OMPL_FMT_FAMILY = ("FMT", "BFMT")


def _ompl_k(n: int, d: int, rm: float) -> int:
    """OMPL's FMT.cpp / BFMT.cpp ``solve()``: ``ceil(pow(2 rm, d) * (e / d) * log(n))``."""
    return math.ceil(math.pow(2.0 * rm, d) * (math.e / d) * math.log(n))


@pytest.fixture(scope="module")
def paper_si():
    (q,) = experiments.get("paper").build(1, 0)
    ss = setup_for(q)
    return ss.getSpaceInformation()


@pytest.mark.parametrize(("n", "d"), [(1002, 3), (10002, 3), (1002, 6), (100002, 7)])
def test_every_fmt_family_planner_has_our_neighbour_count(paper_si, n: int, d: int) -> None:
    ours = nearest_count(n, d, BiFMTOptions().eta)
    seen = []
    for label, name, config in experiments.PLANNERS:
        if name in OMPL_FMT_FAMILY:
            # the planner as the benchmark worker builds it, read back from OMPL
            planner = make_planner(name, paper_si, samples=1000, **config)
            assert planner.getNearestK(), label
            k = _ompl_k(n, d, planner.getRadiusMultiplier())
        elif name in settings.OUR_FMT_PLANNERS and config.get("k_nearest", True):
            k = nearest_count(n, d, config.get("eta", BiFMTOptions().eta))
        else:
            continue
        assert k == ours, label
        assert settings.neighbourhood(name, config, d, n)[0] == ours, label
        seen.append(label)
    assert {"FMT", "BFMT", "BiFMTstar", "FMTstar"} <= set(seen)


def test_bfmt_default_sees_fewer_neighbours(paper_si) -> None:
    # OMPL's own default, read from the planner, is what the table reports without a setting.
    default_rm = make_planner("BFMT", paper_si).getRadiusMultiplier()
    assert default_rm == pytest.approx(settings.OMPL_DEFAULT_RADIUS_MULTIPLIER["BFMT"])
    k, how = settings.neighbourhood("BFMT", {}, 3, 1002)
    assert k == _ompl_k(1002, 3, default_rm) < nearest_count(1002, 3, 0.2)
    assert how == "rm 1"


@pytest.mark.parametrize("name", ["paper", "deck-obstacle", "ball6"])
def test_every_planner_checks_motions_at_the_querys_resolution(name: str) -> None:
    from detumbler_ompl.problem import OMPLProblem

    exp = experiments.get(name, quick=True)
    (q,) = exp.build(1, exp.seed)
    ss = setup_for(q)
    si = ss.getSpaceInformation()
    space = si.getStateSpace()
    # OMPL's motion validator (FMT, BFMT, ...) and our adapter read the same segment
    assert space.getLongestValidSegmentLength() == pytest.approx(q.resolution, rel=1e-12)
    assert OMPLProblem(si, ss.getProblemDefinition()).resolution == pytest.approx(q.resolution)


def test_a_query_without_a_resolution_is_refused() -> None:
    class NoResolution:
        lower = np.zeros(2)
        upper = np.ones(2)

        def states_free(self, q):
            return np.ones(len(q), dtype=bool)

    with pytest.raises(InvalidInputError, match="resolution"):
        experiments.Query(NoResolution(), np.zeros(2), np.ones(2))


def test_settings_table_states_k_resolution_and_termination() -> None:
    table = settings.rows(experiments.PLANNERS, 3, 1000, 0.05)
    by = {r["planner"]: r for r in table}
    k = nearest_count(1002, 3, 0.2)
    assert by["BFMT"]["k"] == by["FMT"]["k"] == by["BiFMTstar"]["k"] == k
    assert by["BFMT"]["termination"].startswith("OPTIMALITY")
    assert by["BiFMTstar-paper"]["termination"] == "first-meeting"
    assert by["BiFMTstar-paper"]["k"] is None  # the eq. (20) ball
    assert by["RRTstar"]["k"] is None
    assert {r["resolution"] for r in table} == {0.05}
    text = settings.markdown(table, "t")
    assert f"| BFMT | {k} | rm 1.1 | 0.05 | OPTIMALITY" in text
