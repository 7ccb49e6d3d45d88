"""Campaign files: variants from lists, and the errors of a bad file."""

from __future__ import annotations

from pathlib import Path

import pytest
from detumbler_ompl.bench.campaign import load, parse
from detumbler_ompl.bench.experiments import PLANNERS

from detumbler.errors import InvalidInputError

CAMPAIGNS = Path(__file__).resolve().parents[4] / "benchmarks" / "campaigns"


def test_lists_give_one_variant_per_combination() -> None:
    doc = {
        "defaults": {"planners": ["BFMT"], "runs": 2},
        "experiments": [
            {"experiment": "paper", "samples": [100, 200], "time_limit": [0.5, 1.0]},
            {"experiment": "paper", "name": "long", "time_limit": 3},
        ],
    }
    name, variants = parse(doc, "study")
    assert name == "study"
    assert [v.name for v in variants] == [
        "paper-N100-t0.5",
        "paper-N100-t1",
        "paper-N200-t0.5",
        "paper-N200-t1",
        "long",
    ]
    assert [(v.experiment.samples, v.experiment.time_limit) for v in variants[:2]] == [
        (100, 0.5),
        (100, 1.0),
    ]
    assert all(v.experiment.runs == 2 and [p[0] for p in v.planners] == ["BFMT"] for v in variants)
    assert variants[-1].experiment.samples == 1000  # the paper experiment's own N


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        ({}, r"at least one \[\[experiments\]\]"),
        ({"experiments": [{"runs": 2}]}, "experiment = NAME is missing"),
        ({"experiments": [{"experiment": "moon"}]}, r"experiments\[0\].*valid: paper"),
        ({"experiments": [{"experiment": "paper", "sample": 5}]}, r"unknown keys \['sample'\]"),
        ({"experiments": [{"experiment": "paper", "time_limit": "fast"}]}, "time_limit must"),
        ({"experiments": [{"experiment": "paper", "samples": []}]}, "samples is an empty list"),
        ({"experiments": [{"experiment": "paper", "planners": ["X"]}]}, "unknown planner 'X'"),
        ({"experiments": [{"experiment": "paper"}] * 2}, "variants named twice: paper"),
        ({"name": "a b", "experiments": [{"experiment": "paper"}]}, "letters, digits"),
        ({"nme": "x", "experiments": [{"experiment": "paper"}]}, r"unknown keys \['nme'\]"),
    ],
)
def test_a_bad_campaign_is_refused_naming_the_entry(doc: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        parse(doc, "c")


def test_an_unreadable_or_malformed_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="cannot read"):
        load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[experiments]\n")
    with pytest.raises(InvalidInputError, match="not valid TOML"):
        load(bad)


def test_the_committed_campaigns_load() -> None:
    runs = {}
    for path in sorted(CAMPAIGNS.glob("*.toml")):
        name, variants = load(path)
        runs[name] = sum(v.runs() for v in variants)
    assert runs["resume-1000"] == 1000
    # the six experiments of the README's tables, every planner of the experiments
    assert runs["tables"] == len(PLANNERS) * (1 * 50 + 20 * 10 + 1 * 20 + 20 * 5 + 5 * 2 + 5 * 2)
    assert runs["sweep"] == 2 * 4 * (7 * 3 + 2 * 1)
