"""OMPL log patching and merging: settings, run columns, the merged header."""

from __future__ import annotations

from pathlib import Path

import pytest

from detumbler.errors import BenchmarkError
from detumbler_bench import logs


def _job_log(planner: str, start: str, seed: int, runs: int, spent: float) -> str:
    """A log as ``Benchmark.saveResultsToFile`` writes it, one planner, cut short."""
    lines = [
        "OMPL version 2.0.1",
        "Experiment paper-q00",
        "0 experiment properties",
        "Running on host",
        f"Starting at {start}",
        "<<<|",
        "Properties of the state space 'RealVectorSpace0'",
        "",
        "Properties of benchmarked planners:",
        f"Planner {planner} specs:",
        "Multithreaded:                 No",
        "Reports approximate solutions: No",
        "Can optimize solutions:        No",
        "Aware of the following parameters:",
        "|>>>",
        "<<<|",
        "cpu",
        "|>>>",
        f"{seed} is the random seed",
        "0.05 seconds per run",
        "4096 MB per run",
        f"{runs} runs per planner",
        f"{spent} seconds spent to collect the data",
        "1 enum type",
        "status|Unknown status|Timeout|Exact solution|Crash",
        "1 planners",
        f"geometric_{planner}",
        "1 common properties",
        "valid_segment_count_factor = 1",
        "4 properties for each run",
        "graph motions INTEGER",
        "graph states INTEGER",
        "solved BOOLEAN",
        "status ENUM",
        f"{runs} runs",
        *["0; 0; 1; 2; "] * runs,
        ".",
    ]
    return "\n".join(lines) + "\n"


def _parse(tmp_path: Path, name: str, text: str) -> logs.Log:
    path = tmp_path / name
    path.write_text(text)
    return logs.parse(path)


def test_settings_are_sorted_common_properties_and_columns_are_set(tmp_path: Path) -> None:
    log = _parse(tmp_path, "a.log", _job_log("BiFMTstar", "2026-01-01 10:00:00", 5, 2, 0.5))
    block = log.planners[0]
    block.set_common({"samples": "200", "eta": "0.2"})
    assert block.common == ["eta = 0.2", "samples = 200", "valid_segment_count_factor = 1"]
    block.set_column("graph states", ["202", "202"])
    block.set_column("graph motions", ["150", ""])
    assert block.runs == ["150; 202; 1; 2; ", "; 202; 1; 2; "]
    again = _parse(tmp_path, "b.log", log.text())
    assert again.planners[0].runs == block.runs
    with pytest.raises(BenchmarkError, match="no run property 'memory'"):
        block.set_column("memory", ["1", "1"])
    with pytest.raises(BenchmarkError, match="1 values"):
        block.set_column("graph states", ["202"])


def test_merged_header_describes_every_job(tmp_path: Path) -> None:
    jobs = [
        _parse(tmp_path, "a.log", _job_log("FMT", "2026-01-01 10:00:05", 11, 2, 0.25)),
        _parse(tmp_path, "b.log", _job_log("BiFMTstar", "2026-01-01 10:00:01", 22, 1, 0.5)),
        _parse(tmp_path, "c.log", _job_log("BiFMTstar", "2026-01-01 10:00:02", 33, 1, 0.125)),
    ]
    merged = logs.merge(jobs, {"FMT": 0, "BiFMTstar": 0}, ["BiFMTstar", "FMT"], seed=7)
    header = merged.header
    assert "Starting at 2026-01-01 10:00:01" in header
    assert "7 is the random seed" in header
    assert "2 runs per planner" in header  # not the run split's 1
    assert "0.875 seconds spent to collect the data" in header
    setup = "\n".join(header[header.index("<<<|") + 1 : header.index("|>>>")])
    assert "Planner FMT specs:" in setup and "Planner BiFMTstar specs:" in setup
    assert "FMT 11; BiFMTstar 22, 33" in setup
    assert [len(b.runs) for b in merged.planners] == [2, 2]
    assert setup.count("Planner BiFMTstar specs:") == 1
