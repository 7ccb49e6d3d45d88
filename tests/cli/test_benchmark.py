"""``detumbler benchmark`` / ``campaign`` flags: ``--jobs`` against the cores, ``--scheduler``."""

from __future__ import annotations

import argparse
import os

import pytest

from detumbler.cli import benchmark
from detumbler.cli.main import main


@pytest.fixture()
def two_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    """This process may run on two cores (its CPU affinity), whatever the machine has."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 64)


def test_jobs_above_the_cores_are_warned_in_one_line(
    two_cores: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert benchmark.usable_cores() == 2
    benchmark.warn_jobs(argparse.Namespace(jobs=16, scheduler=None, command="campaign"))
    err = capsys.readouterr().err
    assert err == (
        "detumbler campaign: warning: --jobs 16 starts more workers than the 2 cores this "
        "process may use; runs share cores, so their times grow\n"
    )
    for jobs, scheduler in ((2, None), (16, "tcp://127.0.0.1:8786")):
        benchmark.warn_jobs(argparse.Namespace(jobs=jobs, scheduler=scheduler, command="x"))
    assert capsys.readouterr().err == ""


def test_a_refused_command_prints_its_error_only(
    two_cores: None, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["benchmark", "paper", "--quick", "--jobs", "16", "--time-limit", "-1"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--time-limit must be" in err
