"""Options validated, memory bounded before allocation, the time limit honoured while sampling."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from detumbler.cli.main import main
from detumbler.errors import InvalidInputError
from detumbler.planning import budget
from detumbler.planning.bifmt import BiFMTStar, FMTStar, nearest_count
from detumbler.planning.problem import DeploymentProblem
from detumbler.protocol import PlanStatus


@pytest.mark.parametrize(
    ("setting", "value"),
    [
        ("samples", None),
        ("samples", math.nan),
        ("samples", math.inf),
        ("samples", 10**30),
        ("samples", 1.5),
        ("samples", "1000"),
        ("seed", math.nan),
        ("seed", -1),
        ("eta", None),
        ("eta", "abc"),
        ("eta", math.inf),
        ("balanced", "no"),
        ("k_nearest", 1),
        ("heuristic", None),
    ],
)
def test_every_bad_setting_is_an_invalid_input_error(setting: str, value: object) -> None:
    with pytest.raises(InvalidInputError, match=setting):
        BiFMTStar(**{setting: value})  # type: ignore[arg-type]
    planner = BiFMTStar()
    with pytest.raises(InvalidInputError, match=setting):
        setattr(planner, setting, value)


def test_only_start_and_goal_valid_is_a_failure() -> None:
    # Validity that accepts just the two ends: no sample survives, the straight
    # segment between them is blocked, so there is no path (and no division by zero).
    base = DeploymentProblem.paper()
    ends = np.vstack([base.start, base.goal])

    def only_ends(Q: np.ndarray) -> np.ndarray:
        return (np.abs(Q[:, None, :] - ends[None, :, :]).max(axis=2) < 1e-12).any(axis=1)

    problem = DeploymentProblem(base.start, base.goal, validity=only_ends)
    for cls in (BiFMTStar, FMTStar):
        result = cls(samples=50).plan(problem)
        assert result.status is PlanStatus.FAILURE
        assert result.stats.samples == 0


@pytest.mark.parametrize("objective", ["length", "jacobian-trace"])
def test_memory_is_checked_before_allocating(
    monkeypatch: pytest.MonkeyPatch, objective: str
) -> None:
    """Path length pools its rows (1/32 of n k up front); other objectives price all n k."""
    gib = 2**30
    monkeypatch.setattr(budget, "available_bytes", lambda: gib)
    with pytest.raises(InvalidInputError, match="largest sample count that fits is about") as err:
        BiFMTStar(samples=10**8, objective=objective).plan(DeploymentProblem.paper())
    largest = int(str(err.value).split("about ")[-1].split()[0])
    share = 32 if objective == "length" else 1

    def need(m: int) -> int:
        n = m + 2
        k = min(nearest_count(n, 3, 0.2), n - 1)
        return budget.planner_bytes(n, 3, -(-k // share), 2)

    assert need(largest) <= gib < need(largest + 1)
    assert (10**6 if share == 32 else 10**5) < largest < 10**7


def test_cli_refuses_a_sample_count_that_cannot_fit(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(budget, "available_bytes", lambda: 2**30)
    assert main(["plan", "--samples", "10000000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "GiB" in err and "largest sample count" in err


def test_the_stop_request_reaches_the_sampling() -> None:
    calls = []

    def stop() -> bool:
        calls.append(None)
        return len(calls) > 1  # let the first poll pass, then stop

    result = BiFMTStar(samples=2_000_000).plan(DeploymentProblem.paper(), should_stop=stop)
    assert result.status is PlanStatus.TIMEOUT
    # stopped after the first sampling batch, long before 2e6 samples were drawn
    assert result.stats.state_checks <= 65536 + 2


def test_small_plans_do_not_read_the_machines_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    def unreadable() -> int:
        raise AssertionError("available_bytes read for a plan below ALWAYS_FITS")

    monkeypatch.setattr(budget, "available_bytes", unreadable)
    need = budget.planner_bytes(1002, 3, min(nearest_count(1002, 3, 0.2), 1001), 2)
    assert need <= budget.ALWAYS_FITS
    assert BiFMTStar(samples=1000).plan(DeploymentProblem.paper()).solved
    # one above the floor asks the machine (and is refused by it)
    monkeypatch.setattr(budget, "available_bytes", lambda: budget.ALWAYS_FITS)
    with pytest.raises(InvalidInputError, match="GiB are available"):
        BiFMTStar(samples=10**6).plan(DeploymentProblem.paper())


def test_the_address_space_limit_bounds_the_memory_available(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    resource = pytest.importorskip("resource")
    limits = {resource.RLIMIT_AS: 3 * 2**30, resource.RLIMIT_DATA: resource.RLIM_INFINITY}
    monkeypatch.setattr(resource, "getrlimit", lambda which: (limits[which], limits[which]))
    monkeypatch.setattr(budget, "_status", lambda: {"VmSize:": 2**30, "VmData:": 2**29})
    monkeypatch.setattr(budget, "_free_bytes", lambda: 64 * 2**30)
    assert budget.address_space_room() == 2 * 2**30
    assert budget.available_bytes() == 2 * 2**30
    limits[resource.RLIMIT_DATA] = 2**30  # ulimit -d: what the data segment has left
    assert budget.available_bytes() == 2**29
    monkeypatch.setattr(budget, "_free_bytes", lambda: 2**28)
    assert budget.available_bytes() == 2**28  # the machine's free memory, when less
    limits = dict.fromkeys(limits, resource.RLIM_INFINITY)
    assert budget.address_space_room() is None


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmSize from /proc")
def test_plan_under_ulimit_v_is_refused_up_front(tmp_path: Path) -> None:
    # Before: MemAvailable alone was read, 40e6 samples (13 GiB) accepted, MemoryError after 101 s.
    import resource

    limit = 2 * 2**30  # ulimit -v 2097152: room for the imports, not for the graph

    def limited() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    proc = subprocess.run(
        [sys.executable, "-m", "detumbler", "plan", "--samples", "40000000"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        preexec_fn=limited,
        timeout=300,  # a safety net: the refusal comes before any planning
    )
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert "under this process's memory limit (ulimit -v / -d)" in proc.stderr
    assert list(tmp_path.iterdir()) == []
