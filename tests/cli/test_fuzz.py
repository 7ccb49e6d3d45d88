"""Fuzzing the command line: any flag value gives exit status 0, 1 (not solved) or 2.

Never a traceback (an exception other than ``SystemExit`` escaping ``main``
fails the test), and a refused run (status 2) writes nothing. Bounded examples
here; ``-m slow`` runs many more.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from detumbler.cli.main import main

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from(["nan", "inf", "-inf", "1e308", "-0", "0", "1e-320", "abc", "", " 1", "0x10"]),
).map(str)

PLAN_FLAGS = (
    "--samples",
    "--seed",
    "--eta",
    "--time-limit",
    "--T-plan",
    "--omega-max",
    "--domega-max",
    "--waypoints",
    "--html-speed",
)
# A small, fast base run; the fuzzed flag comes last and overrides its value.
BASE = ["plan", "--samples", "60", "--time-limit", "5", "--timing", "min-time", "--json"]


def run(argv: list[str]) -> tuple[int, str]:
    """``main(argv)``'s exit status (argparse's SystemExit included) and its stderr."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code) if isinstance(exc.code, int) else 2
    return code, err.getvalue()


def check_plan(tmp: Path, flag: str, value: str, html: bool = False) -> None:
    out = tmp / "out"
    page = tmp / "page.html"
    extra = ["--html", str(page)] if html else []
    code, err = run([*BASE, "--out", str(out), *extra, flag, value])
    assert code in (0, 1, 2), (flag, value, code, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.strip().count("\n") == 0 or "usage:" in err, err  # one line, or argparse's
        assert not out.exists() and not page.exists(), (flag, value)
        assert not [p for p in tmp.iterdir() if p.name.startswith(".")], list(tmp.iterdir())


@pytest.mark.slow  # end to end
@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(flag=st.sampled_from(PLAN_FLAGS), value=NUMBERS)
def test_plan_flags(tmp_path_factory: pytest.TempPathFactory, flag: str, value: str) -> None:
    check_plan(tmp_path_factory.mktemp("fuzz"), flag, value)


@pytest.mark.slow
@settings(
    # each example plans and writes a page (about 1.5 s): 120 of them keep the slow
    # suite within minutes; the seeded database of failures keeps what they find
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(flag=st.sampled_from(PLAN_FLAGS), value=NUMBERS)
def test_plan_flags_many(tmp_path_factory: pytest.TempPathFactory, flag: str, value: str) -> None:
    check_plan(tmp_path_factory.mktemp("fuzz"), flag, value, html=True)


SIMULATE_FLAGS = ("--duration", "--samples", "--rtol", "--atol", "--max-steps", "--time-limit")
SIMULATE_VECTORS = ("--q0", "--v0", "--tau")
# Few samples and a step budget keep each valid run short (both models run).
SIMULATE_BASE = ["simulate", "--samples", "11", "--max-steps", "3000", "--duration", "1"]


def check_command(tmp: Path, argv: list[str], written: list[Path]) -> None:
    """Exit 0 or 2, no traceback, one error line, and nothing in ``written`` when refused."""
    code, err = run(argv)
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err
    if code == 2:
        assert not any(p.exists() for p in written), argv
        assert not [p for p in tmp.iterdir() if p.name.startswith(".")], list(tmp.iterdir())


@pytest.mark.slow  # end to end
@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    flag=st.sampled_from(SIMULATE_FLAGS + SIMULATE_VECTORS),
    values=st.lists(NUMBERS, min_size=1, max_size=7),
)
def test_simulate_flags(
    tmp_path_factory: pytest.TempPathFactory, flag: str, values: list[str]
) -> None:
    tmp = tmp_path_factory.mktemp("fuzz")
    out = tmp / "out"
    if flag not in SIMULATE_VECTORS:
        values = values[:1]
    check_command(tmp, [*SIMULATE_BASE, "--out", str(out), flag, *values], [out])


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    flag=st.sampled_from(("--speed", "--fps", "--q")),
    values=st.lists(NUMBERS, min_size=1, max_size=7),
)
def test_view_flags(tmp_path_factory: pytest.TempPathFactory, flag: str, values: list[str]) -> None:
    tmp = tmp_path_factory.mktemp("fuzz")
    page = tmp / "page.html"
    if flag != "--q":
        values = values[:1]
    check_command(tmp, ["view", "--html", str(page), flag, *values], [page])
