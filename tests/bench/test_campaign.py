"""Campaign files: variants from lists, and the errors of a bad file."""

from __future__ import annotations

from pathlib import Path

import pytest

from detumbler.errors import InvalidInputError
from detumbler_bench.campaign import load, parse
from detumbler_bench.experiments import PLANNERS

CAMPAIGNS = Path(__file__).resolve().parents[2] / "benchmarks" / "campaigns"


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


def _entry(**values: object) -> dict:
    return {"experiments": [{"experiment": "paper", "quick": True, **values}]}


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        (_entry(runs=1_000_000_000), r"runs must be an integer in \[1, 100000\], got 1000000000"),
        (_entry(runs=10**40), r"runs must be an integer in \[1, 100000\], got a huge integer"),
        (_entry(runs=1e20), r"runs must be an integer .*got 1e\+20"),
        (_entry(samples=[1e20]), "samples must be an integer"),
        (_entry(samples=10**10), r"samples must be an integer in \[2, 1000000000\]"),
        (_entry(time_limit=1e9), r"time_limit must be a number of seconds in \(0, 1000000\]"),
        (_entry(time_limit=float("inf")), "time_limit must be a number of seconds"),
        (_entry(runs=[[[[1]]]]), "runs must be an integer .*got a list"),
        (_entry(name="x" * 300), "name 'xxxxxxxx.*\\.\\.\\.: use 1 to 64 of the ASCII letters"),
        (_entry(name="."), "name '.': use 1 to 64"),
        (_entry(name=".."), "name '..': use 1 to 64"),
        (_entry(name=".hidden"), "not starting with ."),
        (_entry(name="a/b"), "use 1 to 64"),
        (_entry(name="caf\u00e9"), "ASCII"),
        (_entry(name=""), "use 1 to 64"),
        (_entry(name=5), "name must be a string"),
        (_entry(experiment=["paper"]), "experiment must be the name of one"),
        (_entry(experiment="p" * 10_000), "experiment must be the name of one"),
        ({**_entry(), **{"k" * 10_000: 1}}, r"unknown keys \['kkkkk.*\.\.\.'\]"),
        ({"name": "..", **_entry()}, "campaign name '..'"),
        ({"name": "n" * 65, **_entry()}, "campaign name"),
        (
            _entry(samples=list(range(2, 1002)), runs=[1, 2]),
            "declares 2000 variants; .* at most 1000",
        ),
        (
            {"experiments": [{"experiment": "paper", "name": f"v{i}"} for i in range(20_000)]},
            "declares 20000 variants",
        ),
    ],
)
def test_campaign_values_are_bounded_like_benchmarks_flags(doc: dict, match: str) -> None:
    """The issue's probes: MemoryError, OverflowError, a 300-character name, '.', 1e9 s."""
    with pytest.raises(InvalidInputError, match=match) as info:
        parse(doc, "c")
    assert len(str(info.value)) < 400 and "\n" not in str(info.value)


def test_a_variant_name_of_the_most_characters_names_its_files(tmp_path: Path) -> None:
    from detumbler.cli.benchmark import MAX_NAME_LENGTH
    from detumbler_bench import folder, tasks
    from detumbler_bench.runner import make_jobs

    name, variants = parse(_entry(name="n" * MAX_NAME_LENGTH, planners=["InformedRRTstar"]), "c")
    for spec in make_jobs(variants):
        job = tasks.job_id(spec)
        folder.write_json(tmp_path / f"{job}.json", {})  # its temporary sibling is longer still
        assert (tmp_path / f"{job}.json").exists()


@pytest.mark.parametrize(
    "text",
    [
        "[[experiments]]\nexperiment = 'paper'\nsamples = " + "[" * 5000 + "]" * 5000 + "\n",
        "[[experiments]]\nexperiment = 'paper'\nruns = 1e400\n",
        "name = '\xe9'\n",
    ],
)
def test_a_hostile_file_is_one_line(tmp_path: Path, text: str) -> None:
    path = tmp_path / "c.toml"
    path.write_text(text, encoding="latin-1")
    with pytest.raises(InvalidInputError) as info:
        load(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_a_huge_file_or_a_device_is_not_read(tmp_path: Path) -> None:
    from detumbler_bench.campaign import MAX_FILE_BYTES

    huge = tmp_path / "huge.toml"
    with open(huge, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(InvalidInputError, match="more than 1000000 bytes"):
        load(huge)
    with pytest.raises(InvalidInputError, match="cannot read: not a regular file"):
        load("/dev/zero")


def test_benchmark_flags_have_the_same_bounds(capsys: pytest.CaptureFixture[str]) -> None:
    from detumbler.cli.main import main

    for flag, value in (("--runs", "1000000000"), ("--samples", "10000000000")):
        assert main(["benchmark", "paper", flag, value, "--out", "/nonexistent/x"]) == 2
        assert f"{flag} must be an integer in [" in capsys.readouterr().err
