"""The benchmark experiments are what they claim: valid queries, blocked segments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler_bench import experiments

FINE = 0.005  # [rad] judging step, 10x finer than the problems' motion checks


def _blocked(query: experiments.Query) -> bool:
    from detumbler.model.segments import segments_at_resolution

    a, b = query.start[None], query.goal[None]
    return not bool(segments_at_resolution(query.states_free, a, b, FINE)[0])


def test_paper_query_is_the_papers_with_the_straight_optimum() -> None:
    (q,) = experiments.get("paper").build(1, 0)
    np.testing.assert_allclose(q.start, [math.pi / 4, 0.0, math.pi])
    np.testing.assert_allclose(q.goal, [0.0, math.pi / 2, 0.0])
    assert q.optimum == pytest.approx(math.pi * math.sqrt(21) / 4)
    assert q.states_free(np.vstack([q.start, q.goal])).all() and not _blocked(q)


def test_paper_random_queries_are_valid_and_seeded() -> None:
    exp = experiments.get("paper-random")
    queries = exp.build(exp.queries, exp.seed)
    assert len(queries) == 20
    for q in queries:
        assert q.states_free(np.vstack([q.start, q.goal])).all()
        # The valid set is convex: the straight segment is valid and optimal.
        assert not _blocked(q)
        assert q.optimum == pytest.approx(np.linalg.norm(q.goal - q.start))
    again = exp.build(exp.queries, exp.seed)
    np.testing.assert_array_equal(queries[7].start, again[7].start)


def test_analytic_state_twin_agrees_with_the_batch_validity() -> None:
    (q,) = experiments.get("paper").build(1, 0)
    rng = np.random.default_rng(0)
    Q = rng.uniform(q.lower - 0.2, q.upper + 0.2, (3000, 3))
    # States on the boundaries, where the tolerance decides.
    Q[:500, 1] = rng.choice([0.0, math.pi, -1e-10, 1e-8], 500)
    Q[500:1000, 2] = rng.choice([0.0, math.pi], 500) - Q[500:1000, 1]
    want = q.states_free(Q)
    got = np.array([q.state_free(list(x)) for x in Q])
    np.testing.assert_array_equal(got, want)


def test_deck_mast_blocks_the_paper_segment_and_keeps_its_ends_valid() -> None:
    (q,) = experiments.get("deck-obstacle").build(1, 2)
    assert q.states_free(np.vstack([q.start, q.goal])).all()
    assert _blocked(q)
    assert q.base.segments_free(q.start[None], q.goal[None]).tolist() == [False]
    # Without the mast the same segment is collision-free: the mast blocks it.
    from detumbler.planning.problem import DeploymentProblem

    free = DeploymentProblem.paper(validity="collision")
    assert free.segments_free(q.start[None], q.goal[None]).tolist() == [True]


def test_deck_experiments_name_their_collision_backend() -> None:
    (kernel,) = experiments.get("deck-obstacle").build(1, 2)
    (coal,) = experiments.get("deck-obstacle-coal").build(1, 2)
    assert (kernel.collision_backend, coal.collision_backend) == ("kernel", "coal")
    assert "kernel" in experiments.get("deck-obstacle").description
    assert "coal" in experiments.get("deck-random-coal").description
    np.testing.assert_array_equal(kernel.start, coal.start)


def test_deck_random_queries_are_valid_and_blocked() -> None:
    exp = experiments.get("deck-random")
    queries = exp.build(exp.queries, exp.seed)
    assert len(queries) == 20
    for q in queries:
        assert q.states_free(np.vstack([q.start, q.goal])).all()
        assert _blocked(q)


def test_arm6_has_a_usable_valid_set_and_valid_queries() -> None:
    exp = experiments.get("arm6")
    queries = exp.build(exp.queries, exp.seed)
    q = queries[0]
    assert q.lower.shape == (6,)
    Q = np.random.default_rng(1).uniform(q.lower, q.upper, (400, 6))
    # 0.9 % while the SRDF kept the always-touching wrist-housing/brush pair
    assert q.states_free(Q).mean() > 0.2
    for q in queries:
        assert q.states_free(np.vstack([q.start, q.goal])).all()


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_arm_queries_are_valid_and_blocked(name: str) -> None:
    exp = experiments.get(name)
    queries = exp.build(exp.queries, exp.seed)
    assert len(queries) == exp.queries
    for q in queries:
        assert q.states_free(np.vstack([q.start, q.goal])).all()
        assert _blocked(q)
        assert q.base.segments_free(q.start[None], q.goal[None]).tolist() == [False]


@pytest.mark.parametrize("name", ["deck-obstacle", "deck-obstacle-coal", "arm6", "ur5", "panda"])
def test_collision_state_twin_agrees_with_the_batch_validity(name: str) -> None:
    exp = experiments.get(name)
    q = exp.build(exp.queries, exp.seed)[0]
    Q = np.random.default_rng(3).uniform(q.lower - 0.1, q.upper + 0.1, (150, q.lower.shape[0]))
    want = q.states_free(Q)
    assert 0 < want.sum() < len(want)
    np.testing.assert_array_equal([q.state_free(list(x)) for x in Q], want)


def test_ball6_is_the_sweeps_problem_with_its_scalar_twin() -> None:
    (q,) = experiments.get("ball6").build(1, 0)
    assert q.start.shape == (6,) and q.states_free(np.vstack([q.start, q.goal])).all()
    assert _blocked(q)  # the ball sits on the diagonal
    # The optimum goes around the ball: longer than the straight segment.
    assert q.optimum > np.linalg.norm(q.goal - q.start)
    X = np.random.default_rng(0).uniform(-0.1, 1.1, (2000, 6))
    batch = q.states_free(X)
    assert 0 < batch.sum() < len(X)
    assert [q.state_free(list(x)) for x in X] == batch.tolist()


def test_paper_disturbance_puts_three_objectives_on_the_same_queries() -> None:
    from detumbler_ompl.solver import setup_for

    from detumbler.planning.objectives import JacobianTrace, PlatformDisturbance

    exp = experiments.get("paper-disturbance")
    queries = exp.build(exp.queries, exp.seed)
    assert len(queries) == 63
    random = experiments.get("paper-random").build(20, 1)
    for k in range(21):
        trio = queries[3 * k : 3 * k + 3]
        assert [q.objective for q in trio] == ["length", "jacobian-trace", "platform-disturbance"]
        for q in trio:
            np.testing.assert_array_equal(q.start, trio[0].start)
            np.testing.assert_array_equal(q.goal, trio[0].goal)
        if k:
            np.testing.assert_array_equal(trio[0].start, random[k - 1].start)
    assert queries[0].optimum == pytest.approx(math.pi * math.sqrt(21) / 4)
    assert queries[1].optimum is None and queries[2].optimum is None
    cores = [setup_for(q).getOptimizationObjective() for q in queries[1:3]]
    assert isinstance(cores[0].core, JacobianTrace)
    assert isinstance(cores[1].core, PlatformDisturbance)
