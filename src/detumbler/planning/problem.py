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

Motions are checked by interpolating each segment at ``resolution`` [rad]
(:func:`segments_valid`), so the same check serves non-convex validity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from detumbler._checks import as_flags, as_state, as_states, as_vector, choice, positive
from detumbler.errors import InvalidInputError, InvalidStateError
from detumbler.params import (
    PAPER_DOMEGA_MAX,
    PAPER_GOAL,
    PAPER_OMEGA_MAX,
    PAPER_START,
    lock_wrist,
)
from detumbler.planning.validity import (
    DEFAULT_TOLERANCE,
    AnalyticValidity,
    CollisionValidity,
    Validity,
    as_tolerance,
    make_validity,
)
from detumbler.protocol import BatchValidity

if TYPE_CHECKING:
    from detumbler.model.collision import Obstacle
    from detumbler.model.robot import Robot

__all__ = ["DEFAULT_RESOLUTION", "DEFAULT_TOLERANCE", "DeploymentProblem", "segments_valid"]

#: Default motion-check resolution [rad]: the largest step between checked states
#: (about half of OMPL's default 1 % of the space extent, 0.094 rad here).
DEFAULT_RESOLUTION = 0.05

_NAMES = ("q1", "q2", "q3", "q4", "q5", "q6")


#: Stride of the coarse pass of :func:`segments_valid` [steps].
COARSE_STRIDE = 8


def segments_valid(
    is_valid: BatchValidity,
    A: ArrayLike,
    B: ArrayLike,
    resolution: float,
) -> NDArray[np.bool_]:
    """Check straight segments ``A[i] -> B[i]`` by interpolation, in one batch.

    Each segment is split into ``ceil(|B - A| / resolution)`` equal steps and
    every step end (both endpoints included) is checked by ``is_valid``. Long
    segments (:data:`COARSE_STRIDE` steps or more on average) are checked
    coarse to fine, in two calls: first every :data:`COARSE_STRIDE`-th state
    and the ends, then the other states of the segments still valid, so a
    blocked segment costs a fraction of its states. The verdicts are those of
    checking every state.

    Args:
        is_valid: batch state validity, ``(n, d) -> (n,)`` bools.
        A: segment starts, ``(m, d)`` array [rad].
        B: segment ends, ``(m, d)`` array [rad], the shape of ``A``.
        resolution: largest step between checked states [rad], > 0.

    Returns:
        ``(m,)`` bool array, True where every checked state is valid.

    Raises:
        InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, their
            shapes differ, ``resolution`` is not > 0, or ``is_valid`` does not
            return one bool per state.
    """
    A, B = _segments(A, B, None)
    resolution = positive("resolution", resolution)
    if A.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    A = np.ascontiguousarray(A)
    B = np.ascontiguousarray(B)
    steps = np.maximum(np.ceil(np.linalg.norm(B - A, axis=1) / resolution), 1.0).astype(np.int64)
    offsets = np.zeros(steps.shape[0] + 1, dtype=np.int64)
    np.cumsum(steps + 1, out=offsets[1:])
    P = _interpolate_from(A, B, steps, offsets, 0, False)
    m, total = A.shape[0], P.shape[0]
    if total < (COARSE_STRIDE + 1) * m:
        ok = as_flags("is_valid", is_valid(P), total)
        return np.logical_and.reduceat(ok, offsets[:-1])
    seg = np.repeat(np.arange(m), steps + 1)
    j = np.arange(total) - offsets[seg]
    coarse = (j % COARSE_STRIDE == 0) | (j == steps[seg])
    first = np.flatnonzero(coarse)
    ok_first = as_flags("is_valid", is_valid(P[first]), first.size)
    valid = np.bincount(seg[first[~ok_first]], minlength=m) == 0
    rest = np.flatnonzero(~coarse & valid[seg])
    if rest.size:
        ok_rest = as_flags("is_valid", is_valid(P[rest]), rest.size)
        valid &= np.bincount(seg[rest[~ok_rest]], minlength=m) == 0
    return valid


def _segments(
    A: ArrayLike, B: ArrayLike, dim: int | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Segment starts and ends as two ``(m, dim)`` float arrays of one shape."""
    Am = as_states("A", A, dim)
    Bm = as_states("B", B, Am.shape[1])
    if Am.shape != Bm.shape:
        raise InvalidInputError(
            f"A and B must have equal shapes (m, {Am.shape[1]}), got {Am.shape} and {Bm.shape}"
        )
    return Am, Bm


@njit(cache=True)
def _interpolate_from(A, B, steps, offsets, first, exact_end):  # type: ignore[no-untyped-def]
    """States ``A[i] + j / steps[i] (B[i] - A[i])``, ``j = first..steps[i]``, stacked.

    With ``exact_end`` row ``steps[i]`` is ``B[i]`` itself.
    """
    d = A.shape[1]
    P = np.empty((offsets[-1], d))
    for i in range(A.shape[0]):
        k = steps[i]
        for j in range(first, k + 1):
            s = j / k
            r = offsets[i] + j - first
            for c in range(d):
                if exact_end and j == k:
                    P[r, c] = B[i, c]
                else:
                    P[r, c] = A[i, c] + s * (B[i, c] - A[i, c])
    return P


class DeploymentProblem:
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
        self.dim = 3 if self.wrist == "locked" else 6
        tol = self.tolerance = as_tolerance(tolerance)
        self.resolution = positive("resolution", resolution)
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        pi = math.pi
        if self.wrist == "locked":
            self.lower = np.array([-pi, 0.0, -pi])
            self.upper = np.array([pi, pi, pi])
        else:
            self.lower = np.full(6, -pi)
            self.upper = np.full(6, pi)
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
        self.start = as_vector("start", start, self.dim)
        self.goal = as_vector("goal", goal, self.dim)
        self._check_state("start", self.start)
        self._check_state("goal", self.goal)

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

    def in_bounds(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Box-bound check (with ``tolerance``) of each state.

        Args:
            Q: ``(n, dim)`` array of configurations [rad], or one ``(dim,)``
                configuration (then ``n = 1``). NaN rows are out of bounds.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape.
        """
        return self._in_bounds(as_states("Q", Q, self.dim, single=True))

    def _in_bounds(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        tol = self.tolerance
        ok = (Q[:, 0] >= self.lower[0] - tol) & (Q[:, 0] <= self.upper[0] + tol)
        for i in range(1, self.dim):
            ok &= (Q[:, i] >= self.lower[i] - tol) & (Q[:, i] <= self.upper[i] + tol)
        return ok

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Validity of each row: in bounds and valid under :attr:`validity_checker`.

        Args:
            Q: ``(n, dim)`` array of configurations [rad], or one ``(dim,)``
                configuration (then ``n = 1``). NaN rows are invalid.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape (nothing is reshaped:
                ``(n, 2 dim)`` or ``(dim, n)`` is an error), or the strategy
                does not return one bool per state.
        """
        Q = as_states("Q", Q, self.dim, single=True)
        ok = self._in_bounds(Q)
        checker = self._validity
        if checker.cheap:  # no need to skip out-of-bounds rows
            return ok & as_flags(checker.name + " validity", checker.is_valid(Q), Q.shape[0])
        if np.any(ok):
            idx = np.flatnonzero(ok)
            if isinstance(checker, CollisionValidity):  # rows in bounds are finite
                ok[idx] = checker.is_valid_unchecked(Q[idx])
            else:
                ok[idx] = as_flags(checker.name + " validity", checker.is_valid(Q[idx]), idx.size)
        return ok

    def is_valid_state(self, q: Sequence[float]) -> bool:
        """Validity of one state, the scalar twin of :meth:`is_valid`.

        For per-state callers such as OMPL's planners (through
        ``detumbler_ompl``): the bounds in plain Python, then the strategy's
        :meth:`~detumbler.planning.validity.Validity.state_valid` (collision
        validity: the kernel's scalar entry), with none of the batch path's
        array checks.

        Args:
            q: ``dim`` floats [rad]; NaN is invalid.

        Returns:
            True when ``is_valid(q)`` is.
        """
        tol = self.tolerance
        for x, lo, hi in zip(q, self.lower, self.upper, strict=True):
            if not lo - tol <= x <= hi + tol:
                return False
        return self._validity.state_valid(q)

    def motions_valid(self, A: ArrayLike, B: ArrayLike) -> NDArray[np.bool_]:
        """Validity of straight segments ``A[i] -> B[i]`` at ``resolution``.

        Args:
            A: ``(m, dim)`` segment starts [rad] (for one segment, see
                :meth:`motion_valid`).
            B: ``(m, dim)`` segment ends [rad].

        Returns:
            ``(m,)`` bool array (see :func:`segments_valid`).

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, dim)`` array, or
                their shapes differ.
        """
        Am, Bm = _segments(A, B, self.dim)
        if not isinstance(self._validity, CollisionValidity):
            return segments_valid(self.is_valid, Am, Bm, self.resolution)
        norms = np.linalg.norm(Bm - Am, axis=1)
        steps = np.maximum(np.ceil(norms / self.resolution), 1.0).astype(np.int64)
        return self._motions_at(Am, Bm, steps, True, False)

    def motions_valid_at(
        self,
        A: ArrayLike,
        B: ArrayLike,
        counts: ArrayLike,
        include_start: bool = True,
        exact_end: bool = False,
    ) -> NDArray[np.bool_]:
        """Validity of straight segments at given step counts.

        Segment ``i`` is valid when :meth:`is_valid` holds at every state
        ``A[i] + (j / n) (B[i] - A[i])``, ``n = counts[i]``, ``j = 0 .. n``
        (``j = 1 .. n`` without the start; with ``exact_end`` the last state
        is ``B[i]`` itself, as OMPL's motion validator checks it).
        :meth:`motions_valid` is this at ``ceil(|B - A| / resolution)``
        steps. Collision validity checks all segments in one call of
        :meth:`~detumbler.planning.validity.CollisionValidity.segments_valid`,
        each stopping at its first invalid state; other strategies check
        every state in one batch.

        Args:
            A: ``(m, dim)`` segment starts [rad].
            B: ``(m, dim)`` segment ends [rad].
            counts: ``(m,)`` integer steps per segment, each >= 1.
            include_start: check the start states too.
            exact_end: the last state is ``B[i]``, not the interpolation at 1.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, dim)`` array,
                their shapes differ, or ``counts`` is not ``m`` integers >= 1.
        """
        Am, Bm = _segments(A, B, self.dim)
        raw = np.asarray(counts)
        if (
            raw.shape != (Am.shape[0],)
            or not np.issubdtype(raw.dtype, np.integer)
            or (raw.size and raw.min() < 1)
        ):
            raise InvalidInputError(f"counts must be {Am.shape[0]} integers >= 1, got {raw!r}")
        n = np.ascontiguousarray(raw, dtype=np.int64)
        return self._motions_at(Am, Bm, n, include_start, exact_end)

    def _motions_at(
        self,
        Am: NDArray[np.float64],
        Bm: NDArray[np.float64],
        n: NDArray[np.int64],
        include_start: bool,
        exact_end: bool,
    ) -> NDArray[np.bool_]:
        """:meth:`motions_valid_at` on checked arrays (``n`` int64, each >= 1)."""
        checker = self._validity
        if isinstance(checker, CollisionValidity):
            tol = self.tolerance
            return checker.segments_valid_unchecked(
                Am, Bm, n, self.lower - tol, self.upper + tol, include_start, exact_end
            )
        if Am.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        first = 0 if include_start else 1
        offsets = np.zeros(n.shape[0] + 1, dtype=np.int64)
        np.cumsum(n + 1 - first, out=offsets[1:])
        P = _interpolate_from(
            np.ascontiguousarray(Am), np.ascontiguousarray(Bm), n, offsets, first, exact_end
        )
        ok = self.is_valid(P)
        return np.logical_and.reduceat(ok, offsets[:-1])

    def motion_valid(self, a: ArrayLike, b: ArrayLike) -> bool:
        """Validity of one straight segment ``a -> b`` at ``resolution``.

        Args:
            a: segment start, ``(dim,)`` [rad].
            b: segment end, ``(dim,)`` [rad].

        Returns:
            True when every checked state is valid.

        Raises:
            InvalidInputError: ``a`` or ``b`` is not a ``(dim,)`` state.
        """
        av, bv = as_state("a", a, self.dim), as_state("b", b, self.dim)
        return bool(self.motions_valid(av[None, :], bv[None, :])[0])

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
