"""The arm-deployment planning problem of the paper's section 4.2.

:class:`DeploymentProblem` satisfies :class:`~detumbler.protocol.PlanningProblem`.
It checks its box bounds and leaves the rest of validity to a strategy from
:mod:`detumbler.planning.validity`, chosen by name or given:

* ``"analytic"``: :class:`~detumbler.planning.validity.AnalyticValidity`, the
  paper's simplification of collision avoidance on the subspace (q1, q2, q3)
  with the wrist locked, eqs. (26)-(29);
* ``"collision"``: :class:`~detumbler.planning.validity.CollisionValidity`,
  collision checking of the arm against the platform, the panels, itself and
  any extra obstacles (coal and Pinocchio are imported on first use), by the
  numba kernel or coal (``collision_backend``);
* any callable mapping an ``(n, dim)`` array to ``(n,)`` bools, wrapped in a
  :class:`~detumbler.planning.validity.CustomValidity`;
* a :class:`~detumbler.planning.validity.Validity` instance.

Its space (bounds, tolerance, resolution) and query (start, goal) come from
:class:`~detumbler.planning.box_problem.BoxProblem`, with the three checks
(``states_free``, ``state_free``, ``segments_free``). Motions are checked by
interpolating each segment at ``resolution`` [rad]
(:mod:`detumbler.model.segments`), so the same check serves non-convex validity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_states, choice, positive
from detumbler.errors import InvalidStateError
from detumbler.model.segments import COARSE_STRIDE, Segments, segments_at_resolution
from detumbler.params import (
    PAPER_DOMEGA_MAX,
    PAPER_GOAL,
    PAPER_OMEGA_MAX,
    PAPER_START,
    lock_wrist,
)
from detumbler.planning.box_problem import BoxProblem
from detumbler.planning.validity import (
    DEFAULT_TOLERANCE,
    AnalyticValidity,
    CollisionValidity,
    Validity,
    as_tolerance,
    bounded_states_free,
    make_validity,
)
from detumbler.protocol import BatchValidity

if TYPE_CHECKING:
    from detumbler.model.collision import Obstacle
    from detumbler.model.robot import Robot

__all__ = [
    "COARSE_STRIDE",
    "DEFAULT_RESOLUTION",
    "DEFAULT_TOLERANCE",
    "DeploymentProblem",
    "segments_valid",
]

#: Default motion-check resolution [rad]: the largest step between checked states
#: (about half of OMPL's default 1 % of the space extent, 0.094 rad here).
DEFAULT_RESOLUTION = 0.05

_NAMES = ("q1", "q2", "q3", "q4", "q5", "q6")

#: Old name of :func:`detumbler.model.segments.segments_at_resolution`.
segments_valid = segments_at_resolution


class DeploymentProblem(BoxProblem):
    """Single-query deployment problem: start, goal, box bounds and validity.

    Attributes:
        start: start configuration, ``(dim,)`` array [rad].
        goal: goal configuration, ``(dim,)`` array [rad].
        lower: lower box bounds, ``(dim,)`` array [rad].
        upper: upper box bounds, ``(dim,)`` array [rad].
        dim: 3 with the wrist locked (q1, q2, q3), 6 with it free.
        wrist: ``"locked"`` or ``"free"``.
        obstacles: extra obstacles in the platform frame, a tuple.
        tolerance: slack on bounds and on eqs. (27)-(29) [rad]; a state is
            valid when it violates none by more than this.
        resolution: largest step between states checked along a motion [rad].
        velocity_limits: ``(dim,)`` joint speed bounds [rad/s], the paper's
            0.5 deg/s, eq. (25); :func:`~detumbler.planning.trajectory.time_path`
            uses them by default.
        acceleration_limits: ``(dim,)`` joint acceleration bounds [rad/s^2],
            the paper's 5 deg/s^2.
    """

    def __init__(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        *,
        validity: str | Validity | BatchValidity = "analytic",
        wrist: str = "locked",
        obstacles: Sequence[Obstacle] = (),
        tolerance: float = DEFAULT_TOLERANCE,
        resolution: float = DEFAULT_RESOLUTION,
        robot: Robot | None = None,
        collision_backend: str = "auto",
    ) -> None:
        """Build and check a problem.

        Args:
            start: start configuration, ``(dim,)`` [rad].
            goal: goal configuration, ``(dim,)`` [rad].
            validity: ``"analytic"`` (eqs. 27-29, wrist locked only),
                ``"collision"`` (coal, through :mod:`detumbler.model.collision`),
                a batch function ``(n, dim) -> (n,)`` bools, or a
                :class:`~detumbler.planning.validity.Validity` strategy.
            wrist: ``"locked"`` at (0, pi/2, 0), eq. (26), giving the subspace
                (q1, q2, q3) with q1, q3 in [-pi, pi] and q2 in [0, pi];
                ``"free"`` gives all six joints in [-pi, pi].
            obstacles: extra ``Box``/``Sphere``/``Cylinder`` obstacles in the
                platform frame (``validity="collision"`` only; a
                :class:`~detumbler.planning.validity.CollisionValidity` brings
                its own).
            tolerance: validity slack [rad], >= 0.
            resolution: motion-check step [rad], > 0.
            robot: robot model for ``validity="collision"``; default
                ``detumbler.load_robot()``.
            collision_backend: for ``validity="collision"``: ``"auto"`` (the
                numba kernel where every checked object is a primitive, else
                coal), ``"kernel"`` or ``"coal"``; both agree with coal
                (:mod:`detumbler.model.collision`).

        Raises:
            InvalidInputError: unknown names, NaN, wrong shapes, analytic
                validity with a free wrist, obstacles with analytic validity,
                a strategy that does not fit the other arguments
                (:func:`~detumbler.planning.validity.make_validity`).
            InvalidStateError: start or goal outside the bounds or invalid; the
                message names the violated constraint and its value.
        """
        self.wrist = choice("wrist", wrist, ("locked", "free"))
        tol = as_tolerance(tolerance)
        step = positive("resolution", resolution)
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        pi = math.pi
        if self.wrist == "locked":
            self._set_box(np.array([-pi, 0.0, -pi]), np.array([pi, pi, pi]), tol, step)
        else:
            self._set_box(np.full(6, -pi), np.full(6, pi), tol, step)
        self._validity = make_validity(
            validity,
            wrist=self.wrist,
            obstacles=self.obstacles,
            tolerance=tol,
            robot=robot,
            collision_backend=collision_backend,
        )
        if isinstance(self._validity, CollisionValidity):
            self.obstacles = self._validity.obstacles
        self.velocity_limits = np.full(self.dim, PAPER_OMEGA_MAX)
        self.acceleration_limits = np.full(self.dim, PAPER_DOMEGA_MAX)
        self._set_query(start, goal)

    @classmethod
    def paper(
        cls,
        validity: str | Validity | BatchValidity = "analytic",
        **kwargs: Any,
    ) -> DeploymentProblem:
        """The paper's query, section 4.2: start (pi/4, 0, pi), goal (0, pi/2, 0).

        With ``wrist="free"`` the locked wrist values (0, pi/2, 0) are appended.

        Args:
            validity: as in the constructor.
            **kwargs: other constructor keywords.

        Returns:
            A :class:`DeploymentProblem`.
        """
        start, goal = np.array(PAPER_START), np.array(PAPER_GOAL)
        if kwargs.get("wrist", "locked") == "free":
            start, goal = lock_wrist(start), lock_wrist(goal)
        return cls(start, goal, validity=validity, **kwargs)

    @property
    def validity(self) -> str:
        """Name of the validity strategy: ``"analytic"``, ``"collision"`` or ``"custom"``."""
        return self._validity.name

    @property
    def collision_backend(self) -> str | None:
        """``"kernel"`` or ``"coal"`` for collision validity, else ``None``."""
        if isinstance(self._validity, CollisionValidity):
            return self._validity.collision_backend
        return None

    @property
    def validity_checker(self) -> Validity:
        """The validity strategy (:mod:`detumbler.planning.validity`)."""
        return self._validity

    def _states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """In bounds and valid under :attr:`validity_checker`, for checked rows."""
        return bounded_states_free(self._validity, Q, self._lo, self._hi)

    def _state_free(self, q: Sequence[float]) -> bool:
        """The strategy's one-state check (collision validity: the kernel's scalar entry)."""
        return self._validity.state_free(q)

    def _segments_free(self, segments: Segments) -> NDArray[np.bool_]:
        """The strategy's segment check of checked segments.

        Collision validity checks all segments in one call, each stopping at
        its first invalid state; other strategies check the states in one or
        two batches, coarse to fine.
        """
        return self._validity.segments_free(segments, self._lo, self._hi)

    def free_volume(self) -> float | None:
        """Exact Lebesgue measure of the valid part of the box, mu(X_free) of eq. (20) [rad^3].

        Known for analytic validity only: the box times eq. (28) with its
        tolerance is the q1 range times a polygon in (q2, q3), the rectangle
        ``[0, pi] x [-pi, pi]`` cut by ``-tol <= q2 + q3 <= pi + tol``
        (``2 pi^3`` at zero tolerance, half the box). The box bounds' own
        tolerance is left out: the planner samples inside the box.

        Returns:
            The volume, or ``None`` for collision or custom validity.
        """
        checker = self._validity
        if not isinstance(checker, AnalyticValidity):
            return None
        tol = checker.tolerance
        rectangle = [
            (self.lower[1], self.lower[2]),
            (self.upper[1], self.lower[2]),
            (self.upper[1], self.upper[2]),
            (self.lower[1], self.upper[2]),
        ]
        # half-planes a q2 + b q3 <= c of eq. (28)
        polygon = _clip(rectangle, (-1.0, -1.0, tol))
        polygon = _clip(polygon, (1.0, 1.0, math.pi + tol))
        return float(self.upper[0] - self.lower[0]) * _area(polygon)

    def to_full(self, Q: ArrayLike) -> NDArray[np.float64]:
        """Full 6-joint configurations: ``(n, dim) -> (n, 6)`` [rad].

        With the wrist locked, (q4, q5, q6) = (0, pi/2, 0) is appended, eq. (26).

        Args:
            Q: ``(n, dim)`` array [rad], or one ``(dim,)`` configuration
                (then ``n = 1``).

        Returns:
            ``(n, 6)`` array [rad], a new array.

        Raises:
            InvalidInputError: ``Q`` has another shape.
        """
        Q = as_states("Q", Q, self.dim, single=True)
        if self.dim == 6:
            return Q.copy()
        return lock_wrist(Q)

    def _check_state(self, name: str, q: NDArray[np.float64]) -> None:
        tol = self.tolerance
        for i in range(self.dim):
            lo, hi = self.lower[i], self.upper[i]
            if not lo - tol <= q[i] <= hi + tol:
                bound = f"{_angle(lo)} <= {_NAMES[i]} <= {_angle(hi)}"
                raise InvalidStateError(name, bound, f"{_NAMES[i]} = {q[i]:.6g}")
        violation = self._validity.explain(q)
        if violation is not None:
            raise InvalidStateError(name, violation.constraint, violation.value)

    def __repr__(self) -> str:
        return (
            f"DeploymentProblem(start={self.start.tolist()}, goal={self.goal.tolist()}, "
            f"validity={self.validity!r}, wrist={self.wrist!r})"
        )


def _angle(x: float) -> str:
    """Format a bound, spelling multiples of pi/2 as such ("-pi", "pi/2")."""
    k = 2.0 * x / math.pi
    if abs(k - round(k)) < 1e-12:
        return {0: "0", 1: "pi/2", -1: "-pi/2", 2: "pi", -2: "-pi"}.get(round(k), f"{x:.6g}")
    return f"{x:.6g}"


def _clip(
    polygon: list[tuple[float, float]], half_plane: tuple[float, float, float]
) -> list[tuple[float, float]]:
    """The convex ``polygon`` (vertices in order) cut to ``a x + b y <= c`` (Sutherland-Hodgman)."""
    a, b, c = half_plane
    out: list[tuple[float, float]] = []
    for i, p in enumerate(polygon):
        q = polygon[(i + 1) % len(polygon)]
        fp, fq = a * p[0] + b * p[1] - c, a * q[0] + b * q[1] - c
        if fp <= 0.0:
            out.append(p)
        if fp * fq < 0.0:
            s = fp / (fp - fq)
            out.append((p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])))
    return out


def _area(polygon: list[tuple[float, float]]) -> float:
    """Area of a simple polygon from its vertices in order (shoelace formula)."""
    n = len(polygon)
    twice = sum(
        polygon[i][0] * polygon[(i + 1) % n][1] - polygon[(i + 1) % n][0] * polygon[i][1]
        for i in range(n)
    )
    return abs(twice) / 2.0
