"""The 6-D box minus a ball of the N sweep (``benchmarks/sweep.py``, experiment ``ball6``)."""

from __future__ import annotations

import math

import numpy as np

from detumbler.model.segments import segments_at_resolution


class BallProblem:
    """[0, 1]^6 minus a ball at the centre (PlanningProblem), corner to corner."""

    def __init__(self, d: int = 6, radius: float = 0.35, resolution: float = 0.01) -> None:
        self.lower, self.upper = np.zeros(d), np.ones(d)
        self.start, self.goal = np.full(d, 0.1), np.full(d, 0.9)
        self.centre = np.full(d, 0.5)
        self.radius = radius
        self.resolution = resolution
        dist = float(np.linalg.norm(self.goal - self.start))
        # Around the ball: two tangent segments and the arc between them.
        h = float(np.linalg.norm(self.start - self.centre))
        t = math.sqrt(h * h - radius * radius)
        self.optimum = 2 * t + radius * (math.pi - 2 * math.acos(radius / h))
        assert self.optimum > dist

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        """Batch validity: inside the box and strictly outside the ball.

        Args:
            Q: states ``(n, d)``.

        Returns:
            ``(n,)`` bools.
        """
        Q = np.asarray(Q, dtype=float)
        inside = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        return inside & (np.sum((Q - self.centre) ** 2, axis=1) > self.radius**2)

    def state_free(self, q: list[float]) -> bool:
        """Plain-Python validity of one state, for OMPL's per-state checker.

        Hard-codes the unit box and its centre (0.5, ..., 0.5): the same set as
        :meth:`states_free`, one state ``(d,)`` at a time.
        """
        r2 = 0.0
        for x in q:
            if not 0.0 <= x <= 1.0:
                return False
            r2 += (x - 0.5) * (x - 0.5)
        return r2 > self.radius * self.radius

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Check segments ``A[i] -> B[i]`` at ``resolution`` (:mod:`detumbler.model.segments`).

        Args:
            A: segment starts ``(m, d)``.
            B: segment ends ``(m, d)``.

        Returns:
            ``(m,)`` bools, True where every checked state is valid.
        """
        return segments_at_resolution(self.states_free, A, B, self.resolution)
