"""Fixtures of the viewer tests: a straight deployment motion in the paper's subspace."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from detumbler.params import PAPER_GOAL, PAPER_START
from detumbler.viewer.motion import JointMotion


@pytest.fixture(scope="session")
def straight_motion() -> Callable[..., JointMotion]:
    """``straight_motion(T=600.0, n=13)``: a :class:`JointMotion` from the paper's start
    to its goal (q1, q2, q3; wrist locked) in ``T`` [s] over ``n`` equally spaced knots.
    """
    start, goal = np.array(PAPER_START), np.array(PAPER_GOAL)

    def make(T: float = 600.0, n: int = 13) -> JointMotion:
        t = np.linspace(0.0, T, n)
        return JointMotion.from_arrays(t, start + (goal - start) * (t / T)[:, None])

    return make
