"""The benchmark scripts' problems: start and goal valid, the two validities one set."""

from __future__ import annotations

import numpy as np
import pytest

from detumbler_bench.ball import BallProblem
from detumbler_bench.problems import PROBLEMS


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_batch_and_scalar_validity_define_the_same_set(name: str) -> None:
    p = PROBLEMS[name]()
    assert p.name == name
    rng = np.random.default_rng(0)
    span = p.upper - p.lower
    Q = p.lower - 0.1 * span + 1.2 * span * rng.random((2000, p.lower.size))
    batch = p.states_free(Q)
    assert batch.any() and not batch.all()  # the draws see both sides
    assert batch.tolist() == [p.state_free(q.tolist()) for q in Q]
    assert p.states_free(np.stack([p.start, p.goal])).all()
    if name != "paper":  # an obstacle on the straight segment, as the docstring says
        assert not p.segments_free(p.start[None], p.goal[None])[0]


def test_the_6d_ball_is_the_ball_problem() -> None:
    p, ball = PROBLEMS["ball6"](), BallProblem()
    for mine, theirs in ((p.lower, ball.lower), (p.upper, ball.upper), (p.start, ball.start)):
        assert np.array_equal(mine, theirs)
    assert np.array_equal(p.goal, ball.goal) and p.resolution == ball.resolution
