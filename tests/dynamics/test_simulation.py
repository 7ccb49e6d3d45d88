"""simulate(): hand-derived vs Pinocchio, energy balance, options and bad input."""

import dataclasses

import numpy as np
import pytest

from detumbler.dynamics.lagrangian import LagrangianArm
from detumbler.dynamics.simulation import SimulationResult, simulate
from detumbler.errors import InvalidInputError

Q0 = np.deg2rad([0.0, 0.0, 0.0, 90.0, 90.0, 0.0])
V0 = np.zeros(6)
TAU = np.full(6, 0.1)
DURATION = 2.0  # the paper runs 10 s; the CLI test and the benchmark cover that


@pytest.fixture(scope="module")
def hand() -> SimulationResult:
    return simulate(Q0, V0, TAU, DURATION, "hand")


def test_hand_model_matches_pinocchio_aba(hand: SimulationResult) -> None:
    pin_res = simulate(Q0, V0, TAU, DURATION, "pinocchio")
    assert np.array_equal(hand.t, pin_res.t)
    # Both integrated at rtol 1e-10 / atol 1e-12; right-hand sides agree to ~1e-13.
    assert np.abs(hand.q - pin_res.q).max() < 1e-8
    assert np.abs(hand.v - pin_res.v).max() < 1e-8


def test_public_names() -> None:
    import detumbler

    assert detumbler.simulate is simulate and detumbler.SimulationResult is SimulationResult
    assert detumbler.LagrangianArm is LagrangianArm
    assert detumbler.FloatingLagrangianArm.__module__ == "detumbler.dynamics.lagrangian_floating"


def test_result_layout_and_settings(hand: SimulationResult) -> None:
    assert hand.t.shape == (201,) and hand.q.shape == hand.v.shape == (201, 6)
    assert hand.t[0] == 0.0 and hand.t[-1] == DURATION
    assert np.array_equal(hand.q[0], Q0) and np.array_equal(hand.v[0], V0)
    assert hand.base_q is None and hand.base_v is None
    assert (hand.model, hand.base, hand.method) == ("hand", "fixed", "DOP853")
    assert (hand.rtol, hand.atol) == (1e-10, 1e-12) and hand.nfev > 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        hand.model = "pinocchio"  # type: ignore[misc]


def test_work_of_constant_torque_equals_kinetic_energy(hand: SimulationResult) -> None:
    # dT/dt = tau . v, so with constant tau and no gravity T(t) = tau . (q(t) - q0).
    arm = LagrangianArm()
    for q, v in zip(hand.q[::20], hand.v[::20], strict=True):
        assert abs(arm.kinetic_energy(q, v) - TAU @ (q - Q0)) < 1e-9


def test_callable_torque_and_sample_times() -> None:
    def brake(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return -2.0 * v

    times = np.linspace(0.0, 1.0, 11)
    res = simulate(Q0, np.full(6, 0.2), brake, 1.0, "pinocchio", t_eval=times)
    assert np.array_equal(res.t, times)
    speeds = np.linalg.norm(res.v, axis=1)
    assert np.all(np.diff(speeds) < 0.0)  # damping only removes energy


def test_hand_floating_model_matches_pinocchio_floating() -> None:
    v0 = np.array([0.1, -0.2, 0.3, 0.1, 0.2, -0.1])  # moving arm: non-zero platform twist
    hand = simulate(Q0, v0, TAU, DURATION, "hand", "floating")
    ref = simulate(Q0, v0, TAU, DURATION, "pinocchio", "floating")
    assert hand.base_q is not None and ref.base_q is not None
    assert hand.base_v is not None and ref.base_v is not None
    assert np.abs(hand.q - ref.q).max() < 1e-8
    assert np.abs(hand.v - ref.v).max() < 1e-8
    assert np.abs(hand.base_q - ref.base_q).max() < 1e-8
    assert np.abs(hand.base_v - ref.base_v).max() < 1e-8
    assert np.abs(ref.base_v[0]).max() > 1e-3


def test_floating_result_carries_the_base() -> None:
    res = simulate(Q0, V0, TAU, 0.5, "pinocchio", "floating", t_eval=[0.0, 0.25, 0.5])
    assert res.base_q is not None and res.base_v is not None
    assert res.base_q.shape == (3, 7) and res.base_v.shape == (3, 6)
    assert np.allclose(np.linalg.norm(res.base_q[:, 3:], axis=1), 1.0, atol=1e-14)
    assert np.array_equal(res.base_q[0], [0, 0, 0, 0, 0, 0, 1])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"q0": [0.0] * 5}, "q0 must be a vector of length 6"),
        ({"v0": [0.0] * 5 + [np.nan]}, "v0 must be finite"),
        ({"tau": [0.1] * 7}, "tau must be a vector of length 6"),
        ({"tau": lambda t, q, v: [0.1] * 3}, r"tau\(t, q, v\) must be a vector of length 6"),
        ({"duration": 0.0}, "duration must be a finite number > 0"),
        ({"duration": -1.0}, "duration must be a finite number > 0"),
        ({"duration": np.inf}, "duration must be a finite number > 0"),
        ({"model": "adams"}, "unknown model 'adams'; valid: hand, pinocchio"),
        ({"base": "wobbly"}, "unknown base 'wobbly'; valid: fixed, floating"),
        ({"method": "Euler"}, "unknown method 'Euler'; valid: DOP853, RK45, Radau, LSODA"),
        ({"rtol": 0.0}, "rtol must be a finite number > 0"),
        ({"atol": -1e-9}, "atol must be a finite number > 0"),
        ({"platform_scale": 10.0}, "platform_scale applies to base='floating' only"),
        ({"t_eval": [0.0, 2.0]}, r"t_eval must lie within \[0, duration\]"),
        ({"t_eval": [0.5, 0.2]}, "strictly increasing"),
        ({"t_eval": []}, "non-empty"),
        ({"max_nfev": 0}, "max_nfev must be an integer >= 1"),
        ({"max_nfev": 1.5}, "max_nfev must be an integer >= 1"),
        ({"max_nfev": True}, "max_nfev must be an integer >= 1"),
        ({"time_limit": 0.0}, r"time_limit must be a number > 0 \[s\] or None"),
        ({"time_limit": np.nan}, "time_limit must be a number > 0"),
        ({"time_limit": "abc"}, "time_limit must be a number > 0"),
        ({"progress": "bar"}, r"progress must be a callable progress\(t, nfev\) or None"),
    ],
)
def test_bad_input_names_what_is_valid(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"q0": Q0, "v0": V0, "tau": TAU, "duration": 1.0, "model": "hand"}
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=message):
        simulate(**args)  # type: ignore[arg-type]


def test_integrator_failure_is_a_simulation_error() -> None:
    from detumbler.dynamics.simulation import SimulationError

    def singular(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        raise np.linalg.LinAlgError("Singular matrix")

    with pytest.raises(SimulationError, match="integration failed: Singular matrix"):
        simulate(Q0, V0, singular, 1.0, "pinocchio")

    # A tolerance below double precision: the integrator gives up before the
    # first output time, so its solution holds no times at all.
    with (
        np.errstate(all="ignore"),
        pytest.raises(SimulationError, match=r"integration failed at t = \S+ s of 1 s: Required"),
    ):
        simulate(Q0, V0, TAU, 1.0, "pinocchio", atol=2.4e-259)


# --- bounded runs (issue 9, item 4) --------------------------------------------------------


def test_the_papers_run_stays_well_inside_the_budget() -> None:
    from detumbler.dynamics.simulation import DEFAULT_MAX_NFEV

    res = simulate(Q0, V0, TAU, 10.0, "pinocchio", t_eval=np.linspace(0.0, 10.0, 1001))
    assert res.nfev < DEFAULT_MAX_NFEV / 100  # 335 measured; 8 732 for 100 s


@pytest.mark.parametrize(
    "kwargs",
    [{"v0": np.full(6, 1e12)}, {"tau": np.full(6, 1e12)}, {"duration": 1e12}],
    ids=["v0", "tau", "duration"],
)
def test_a_huge_input_is_refused_early_and_says_what_to_change(kwargs: dict[str, object]) -> None:
    """Before: each ran for minutes (hours for the hand model), then spent the whole budget."""
    from detumbler.dynamics.simulation import PROGRESS_EVERY
    from detumbler.errors import SimulationError

    args: dict[str, object] = {"q0": Q0, "v0": V0, "tau": TAU, "duration": 10.0}
    args.update(kwargs)
    evaluations: list[int] = []
    with pytest.raises(SimulationError) as info:
        simulate(
            **args,  # type: ignore[arg-type]
            model="pinocchio",
            max_nfev=50_000,
            progress=lambda t, n: evaluations.append(n),
        )
    message = str(info.value)
    # refused at the first projection, not after the 50 000 evaluations of the budget
    assert evaluations == [PROGRESS_EVERY]
    assert message.startswith(
        f"simulation stopped after {PROGRESS_EVERY} right-hand-side evaluations: at its pace "
        "so far the run would need about "
    )
    assert "over max_nfev = 50000" in message and "raise max_nfev" in message
    assert "of duration = " in message
    assert "give smaller v0, tau or duration, looser rtol/atol" in message


def test_a_run_within_its_projected_budget_is_not_refused_early() -> None:
    # the paper's run over 100 s: about 8 700 evaluations, projected from the first 1000
    res = simulate(Q0, V0, TAU, 100.0, "pinocchio", max_nfev=20_000)
    assert 1000 < res.nfev < 20_000


def test_the_budget_still_ends_a_run_whose_pace_drops(monkeypatch: pytest.MonkeyPatch) -> None:
    import detumbler.dynamics.simulation as simulation
    from detumbler.errors import SimulationError

    # no projection before the budget ends: the plain limit of max_nfev evaluations
    monkeypatch.setattr(simulation, "PROGRESS_EVERY", 10**9)
    with pytest.raises(SimulationError, match="after max_nfev = 5000 right-hand-side evaluations"):
        simulate(Q0, np.full(6, 1e12), TAU, 10.0, "pinocchio", max_nfev=5000)


@pytest.mark.parametrize("method", ["DOP853", "RK45", "Radau", "LSODA"])
def test_the_wall_time_limit(method: str) -> None:
    from detumbler.errors import SimulationError

    # refused by the projection of its wall time, or by the limit itself on a slow machine
    with pytest.raises(SimulationError, match=r"time_limit = 0\.2\b"):
        simulate(
            Q0, np.full(6, 1e12), TAU, 10.0, "pinocchio", method=method,
            max_nfev=10**30, time_limit=0.2,
        )  # fmt: skip
    assert simulate(Q0, V0, TAU, 1.0, "pinocchio", method=method, time_limit=60.0).nfev > 0


def test_progress_is_reported_by_callback_and_log(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    import detumbler.dynamics.simulation as simulation

    monkeypatch.setattr(simulation, "LOG_EVERY", 0.0)
    calls: list[tuple[float, int]] = []
    with caplog.at_level("INFO", logger="detumbler.dynamics.simulation"):
        res = simulate(Q0, V0, TAU, 100.0, "pinocchio", progress=lambda t, n: calls.append((t, n)))
    assert [n for _, n in calls] == list(range(1000, res.nfev + 1, 1000))
    times = [t for t, _ in calls]
    assert times == sorted(times) and 0.0 < times[0] and times[-1] <= 100.0
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("simulating:")]
    assert len(lines) == len(calls) and lines[0].startswith("simulating: t = ")
    assert "of 100 s after 1000 evaluations" in lines[0]


def test_a_progress_callback_may_stop_the_run() -> None:
    class Stop(Exception):
        pass

    def stop(t: float, nfev: int) -> None:
        raise Stop

    with pytest.raises(Stop):
        simulate(Q0, V0, TAU, 100.0, "pinocchio", progress=stop)
