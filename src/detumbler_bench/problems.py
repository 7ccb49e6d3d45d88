"""Problems of the planner benchmark scripts, each with a batch and a scalar validity.

``PROBLEMS[name]()`` gives a :class:`Problem`: the core's protocol (``states_free``
and ``segments_free`` on arrays, ``segments_free`` by
:func:`~detumbler.model.segments.segments_at_resolution` at ``resolution``) and
``state_free`` (one state, plain Python, for OMPL's per-state checker).
Both validities define the same set.

- ``paper``: the paper query, analytic validity (eqs. 27-29), 0.05 rad.
- ``cylinder``: the paper query with a cylinder in configuration space
  (axis along q1, radius 0.5 rad, through the straight segment's middle),
  so the straight line is blocked.
- ``ball6``: [0, 1]^6 minus a ball of radius 0.35 at the centre, corner to
  corner, resolution 0.01 (the N sweep's problem,
  :class:`~detumbler_bench.ball.BallProblem`, also the experiment ``ball6``).
- ``floor-plan``: a 2-D floor plan in pixels (1300 x 800), three 20-pixel
  walls with alternate gaps (a zig-zag corridor), one-pixel resolution.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from detumbler.model.segments import segments_at_resolution
from detumbler.planning.problem import DeploymentProblem


@dataclass
class Problem:
    """A benchmark problem: the core's protocol and a scalar state check."""

    name: str
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    resolution: float
    batch: Callable[[NDArray[np.float64]], NDArray[np.bool_]]
    state_free: Callable[[list[float]], bool]

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Batch validity of the rows of ``Q``."""
        return self.batch(np.asarray(Q, dtype=float))

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Batch validity of the segments ``A[i] -> B[i]`` at ``resolution``."""
        return segments_at_resolution(self.states_free, A, B, self.resolution)


def _paper(cylinder: bool) -> Problem:
    base = DeploymentProblem.paper()
    tol = base.tolerance
    lo, hi = base.lower - tol, base.upper + tol
    centre = 0.5 * (base.start + base.goal)  # the straight segment's middle
    c2, c3, r = float(centre[1]), float(centre[2]), 0.5
    lo_l, hi_l = lo.tolist(), hi.tolist()

    def batch(Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        s = Q[:, 1] + Q[:, 2]
        ok = np.all((Q >= lo) & (Q <= hi), axis=1) & (s >= -tol) & (s <= math.pi + tol)
        if cylinder:
            ok &= (Q[:, 1] - c2) ** 2 + (Q[:, 2] - c3) ** 2 > r * r
        return ok

    def scalar(q: list[float]) -> bool:
        q1, q2, q3 = q[0], q[1], q[2]
        if not (lo_l[0] <= q1 <= hi_l[0] and lo_l[1] <= q2 <= hi_l[1] and lo_l[2] <= q3 <= hi_l[2]):
            return False
        if not -tol <= q2 + q3 <= math.pi + tol:
            return False
        return not cylinder or (q2 - c2) ** 2 + (q3 - c3) ** 2 > r * r

    name = "cylinder" if cylinder else "paper"
    return Problem(name, base.lower, base.upper, base.start, base.goal, 0.05, batch, scalar)


def _ball6() -> Problem:
    from detumbler_bench.ball import BallProblem

    ball = BallProblem()
    return Problem(
        "ball6", ball.lower, ball.upper, ball.start, ball.goal, ball.resolution,
        ball.states_free, ball.state_free,
    )  # fmt: skip


#: The floor plan's walls, (x0, y0, x1, y1) [pixels]: gaps alternately at the top and bottom.
WALLS = ((300.0, 0.0, 320.0, 680.0), (600.0, 120.0, 620.0, 800.0), (900.0, 0.0, 920.0, 680.0))


def _floor_plan() -> Problem:
    walls = np.array(WALLS)

    def batch(Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok = np.all((Q >= 0.0) & (Q <= [1300.0, 800.0]), axis=1)
        for x0, y0, x1, y1 in walls:
            ok &= ~((Q[:, 0] >= x0) & (Q[:, 0] <= x1) & (Q[:, 1] >= y0) & (Q[:, 1] <= y1))
        return ok

    def scalar(q: list[float]) -> bool:
        x, y = q[0], q[1]
        if not (0.0 <= x <= 1300.0 and 0.0 <= y <= 800.0):
            return False
        for x0, y0, x1, y1 in WALLS:
            if x0 <= x <= x1 and y0 <= y <= y1:
                return False
        return True

    return Problem(
        "floor-plan", np.zeros(2), np.array([1300.0, 800.0]), np.array([50.0, 50.0]),
        np.array([1250.0, 750.0]), 1.0, batch, scalar,
    )  # fmt: skip


PROBLEMS: dict[str, Callable[[], Problem]] = {
    "paper": lambda: _paper(False),
    "cylinder": lambda: _paper(True),
    "ball6": _ball6,
    "floor-plan": _floor_plan,
}
