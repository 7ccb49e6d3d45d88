"""State validity of the deployment problem, as strategy objects.

A :class:`~detumbler.planning.problem.DeploymentProblem` checks its box bounds
itself and asks one :class:`Validity` strategy about the rest:

* :class:`AnalyticValidity`: the paper's simplification of collision avoidance
  on the subspace (q1, q2, q3) with the wrist locked, eqs. (26)-(29);
* :class:`CollisionValidity`: collision checking of the arm against the
  platform, the panels, itself and any extra obstacles
  (:class:`~detumbler.model.collision.CollisionChecker`, imported on first use
  so that analytic problems never load coal or Pinocchio), by the numba
  kernel where the geometry is primitive and coal otherwise
  (``collision_backend``);
* :class:`CustomValidity`: a user's batch function ``(n, d) -> (n,)`` bools.

Each strategy checks a batch (:meth:`Validity.is_valid`) and explains why one
state fails (:meth:`Validity.explain`), which the problem turns into an
:class:`~detumbler.errors.InvalidStateError` for an invalid start or goal.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler._checks import as_flags, as_state, as_states, choice
from detumbler.errors import InvalidInputError
from detumbler.params import LOCKED_WRIST, lock_wrist
from detumbler.protocol import BatchValidity

if TYPE_CHECKING:
    from detumbler.model.collision import CollisionChecker, Obstacle
    from detumbler.model.robot import Robot

#: Default validity tolerance [rad]: the paper start lies on the boundary of eq. (29).
DEFAULT_TOLERANCE = 1e-9


def as_tolerance(value: float) -> float:
    """Return a validity tolerance [rad] as a float.

    Args:
        value: slack on bounds and constraints [rad].

    Returns:
        ``value`` as a float.

    Raises:
        InvalidInputError: ``value`` is not a finite number >= 0.
    """
    tol = float(value)
    if not math.isfinite(tol) or tol < 0.0:
        raise InvalidInputError(f"tolerance must be a finite number >= 0, got {value!r}")
    return tol


@dataclass(frozen=True)
class Violation:
    """Why one state is invalid, in the terms of :class:`~detumbler.errors.InvalidStateError`.

    Attributes:
        constraint: the violated constraint, as text (``"collision-free"``).
        value: the offending value, as text (``"q2+q3 = 3.2"``).
    """

    constraint: str
    value: str


class Validity(abc.ABC):
    """A state validity strategy: a batch check and an explanation of a failure.

    Box bounds are the problem's business; a strategy checks everything else.

    Attributes:
        name: short name, reported as ``DeploymentProblem.validity``.
        cheap: True when :meth:`is_valid` is cheap and defined on every row
            (out of bounds or NaN), so that the problem checks all rows at once
            instead of only the in-bounds ones.
        constraint: what a valid state satisfies, as text, for
            :meth:`explain`'s default.
    """

    name: ClassVar[str]
    cheap: ClassVar[bool] = False
    constraint: ClassVar[str]

    @abc.abstractmethod
    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Validity of each row.

        Args:
            Q: ``(n, d)`` array of configurations [rad]; a single state is
                ``(1, d)`` here (the problem's ``is_valid`` also takes ``(d,)``).

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, d)`` array.
        """

    def state_valid(self, q: Sequence[float]) -> bool:
        """Validity of one state, for per-state callers (OMPL's planners).

        The default asks :meth:`is_valid` about one row; strategies override
        it where a scalar path is cheaper.

        Args:
            q: ``d`` finite floats [rad], unchecked.

        Returns:
            The row's flag.
        """
        return bool(self.is_valid(np.asarray(q, dtype=float)[None, :])[0])

    def explain(self, q: ArrayLike) -> Violation | None:
        """Why ``q`` is invalid, or ``None`` when it is valid.

        Args:
            q: one configuration, ``(d,)`` [rad].

        Returns:
            A :class:`Violation` naming :attr:`constraint` and listing ``q``,
            or ``None``.

        Raises:
            InvalidInputError: ``q`` is not one ``(d,)`` state.
        """
        qv = as_state("q", q)
        if self.is_valid(qv[None, :])[0]:
            return None
        return Violation(self.constraint, f"q = {np.round(qv, 6).tolist()} is invalid")


class AnalyticValidity(Validity):
    """The paper's validity on (q1, q2, q3) with the wrist locked, eqs. (27)-(29).

    With the box bounds ``0 <= q2 <= pi`` (eq. 29) the problem already checks,
    a state is valid when ``0 <= q2 + q3 <= pi`` (eq. 28); ``-2 q2 <= q3`` of
    eq. (27) then holds automatically.

    Args:
        tolerance: slack on eq. (28) [rad], >= 0.

    Attributes:
        tolerance: slack on eq. (28) [rad].

    Raises:
        InvalidInputError: ``tolerance`` is negative or not finite.
    """

    name = "analytic"
    cheap = True
    constraint = "0 <= q2+q3 <= pi (eq. 28)"

    def __init__(self, tolerance: float = DEFAULT_TOLERANCE) -> None:
        self.tolerance = as_tolerance(tolerance)

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Eq. (28) with the tolerance for each row.

        Args:
            Q: ``(n, 3)`` array of (q1, q2, q3) [rad]; NaN rows are invalid.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, 3)`` array.
        """
        Qm = as_states("Q", Q, 3)
        s = Qm[:, 1] + Qm[:, 2]
        tol = self.tolerance
        ok: NDArray[np.bool_] = (s >= -tol) & (s <= math.pi + tol)
        return ok

    def state_valid(self, q: Sequence[float]) -> bool:
        """Eq. (28) with the tolerance for one state ``(q1, q2, q3)`` [rad], in plain Python."""
        s = q[1] + q[2]
        return -self.tolerance <= s <= math.pi + self.tolerance

    def explain(self, q: ArrayLike) -> Violation | None:
        """Why ``q`` ``(3,)`` [rad] violates eq. (28), giving ``q2 + q3``; ``None`` if valid.

        Raises:
            InvalidInputError: ``q`` is not one ``(3,)`` state.
        """
        qv = as_state("q", q, 3)
        s = qv[1] + qv[2]
        if -self.tolerance <= s <= math.pi + self.tolerance:
            return None
        return Violation(self.constraint, f"q2+q3 = {s:.6g}")

    def __repr__(self) -> str:
        return f"AnalyticValidity(tolerance={self.tolerance!r})"


class CollisionValidity(Validity):
    """Collision checking of the arm, through Pinocchio: numba kernel or coal.

    Checks the arm against the platform, the panels, itself and ``obstacles``
    (:class:`~detumbler.model.collision.CollisionChecker`). With the wrist
    locked, states are (q1, q2, q3) and the wrist (0, pi/2, 0) of eq. (26) is
    appended before checking.

    Args:
        robot: fixed-base robot model; default ``detumbler.load_robot()``.
        obstacles: extra ``Box``/``Sphere``/``Cylinder`` obstacles in the
            platform frame.
        wrist: ``"locked"`` (states ``(3,)``) or ``"free"`` (states ``(6,)``).
        collision_backend: ``"auto"`` (the kernel where every checked object
            is a primitive, else coal), ``"kernel"`` or ``"coal"``. The kernel
            hands the states it cannot decide to coal, so both agree with coal.

    Attributes:
        obstacles: the extra obstacles, a tuple.
        wrist: ``"locked"`` or ``"free"``.
        dim: state dimension, 3 or 6.
        checker: the underlying
            :class:`~detumbler.model.collision.CollisionChecker`.

    Raises:
        InvalidInputError: unknown ``wrist`` or ``collision_backend``, a robot
            that is not fixed-base, or ``"kernel"`` for non-primitive geometry.
    """

    name = "collision"
    constraint = "collision-free"

    def __init__(
        self,
        robot: Robot | None = None,
        obstacles: Sequence[Obstacle] = (),
        wrist: str = "locked",
        collision_backend: str = "auto",
    ) -> None:
        self.wrist = choice("wrist", wrist, ("locked", "free"))
        self.dim = 3 if self.wrist == "locked" else 6
        self.obstacles = tuple(obstacles)
        from detumbler.model.collision import CollisionChecker  # lazy: coal is heavy

        if robot is None:
            from detumbler.model.robot import load_robot

            robot = load_robot()
        self.checker: CollisionChecker = CollisionChecker(
            robot, obstacles=self.obstacles, backend=collision_backend
        )

    @property
    def robot(self) -> Robot:
        """The robot model checked."""
        return self.checker.robot

    @property
    def collision_backend(self) -> str:
        """The backend in use: ``"kernel"`` or ``"coal"``."""
        return self.checker.backend

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Collision-free flags of each row.

        Args:
            Q: ``(n, dim)`` array of states [rad].

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, dim)`` array.
        """
        Qm = as_states("Q", Q, self.dim)
        full = lock_wrist(Qm) if self.dim == 3 else Qm
        return np.asarray(self.checker.is_valid(full), dtype=bool)

    def is_valid_unchecked(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """:meth:`is_valid` of a finite ``(n, dim)`` float array, without its checks."""
        full = _append_wrist(Q) if self.dim == 3 else np.ascontiguousarray(Q, dtype=float)
        return self.checker.free_unchecked(full)

    def segments_valid(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        counts: NDArray[np.int64],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        include_start: bool = True,
        exact_end: bool = False,
    ) -> NDArray[np.bool_]:
        """Whether each segment's interpolated states are all in bounds and collision-free.

        :meth:`~detumbler.model.collision.CollisionChecker.segments_free`
        on the full configurations (the locked wrist, eq. 26, appended when
        ``dim`` is 3): one call for all segments, each stopping at its first
        colliding state.

        Args:
            A: ``(m, dim)`` segment starts [rad].
            B: ``(m, dim)`` segment ends [rad].
            counts: ``(m,)`` steps per segment, each >= 1.
            lower: ``(dim,)`` lowest valid angles [rad].
            upper: ``(dim,)`` highest valid angles [rad].
            include_start: check the start states too.
            exact_end: the last state of segment ``i`` is ``B[i]`` itself.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: arrays of the wrong shapes, non-finite
                segments, or counts that are not integers >= 1.
        """
        Am = as_states("A", A, self.dim)
        Bm = as_states("B", B, self.dim)
        lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if self.dim == 3:
            Am, Bm = lock_wrist(Am), lock_wrist(Bm)
            lo = np.concatenate([lo, np.full(3, -np.inf)])
            hi = np.concatenate([hi, np.full(3, np.inf)])
        return self.checker.segments_free(Am, Bm, counts, lo, hi, include_start, exact_end)

    def segments_valid_unchecked(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        counts: NDArray[np.int64],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        include_start: bool,
        exact_end: bool,
    ) -> NDArray[np.bool_]:
        """:meth:`segments_valid` without its argument checks, for the problem's motion checks.

        ``A`` and ``B`` must be finite ``(m, dim)`` float arrays, ``counts``
        ``(m,)`` int64 values >= 1, ``lower`` and ``upper`` ``(dim,)`` floats.
        """
        if self.dim == 3:
            A, B = _append_wrist(A), _append_wrist(B)
            lower = np.concatenate([lower, _NO_BOUND_LO])
            upper = np.concatenate([upper, _NO_BOUND_HI])
        return self.checker.segments_free_unchecked(
            np.ascontiguousarray(A),
            np.ascontiguousarray(B),
            counts,
            np.ascontiguousarray(lower, dtype=float),
            np.ascontiguousarray(upper, dtype=float),
            include_start,
            exact_end,
        )

    def state_valid(self, q: Sequence[float]) -> bool:
        """Collision-free flag of one state: the kernel's scalar entry (or coal).

        Args:
            q: ``dim`` finite floats [rad], unchecked; the locked wrist
                (eq. 26) is appended when ``dim`` is 3.
        """
        if self.dim == 3:
            return self.checker.state_free((q[0], q[1], q[2], *LOCKED_WRIST))
        return self.checker.state_free(q)

    def __repr__(self) -> str:
        return (
            f"CollisionValidity(obstacles={list(self.obstacles)!r}, wrist={self.wrist!r}, "
            f"collision_backend={self.collision_backend!r})"
        )


_NO_BOUND_LO = np.full(3, -np.inf)
_NO_BOUND_HI = np.full(3, np.inf)


def _append_wrist(Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``lock_wrist`` for a checked ``(n, 3)`` float array, without its checks."""
    out = np.empty((Q.shape[0], 6))
    out[:, :3] = Q
    out[:, 3:] = LOCKED_WRIST
    return out


class CustomValidity(Validity):
    """A user's batch validity function.

    Args:
        fn: batch validity, ``(n, d)`` array [rad] -> ``(n,)`` bools.

    Attributes:
        fn: the wrapped function.

    Raises:
        InvalidInputError: ``fn`` is not callable.
    """

    name = "custom"
    constraint = "the validity function"

    def __init__(self, fn: BatchValidity) -> None:
        if not callable(fn):
            raise InvalidInputError(f"CustomValidity needs a callable, got {fn!r}")
        self.fn = fn

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """``fn(Q)`` as an ``(n,)`` bool array.

        Args:
            Q: ``(n, d)`` array of states [rad], passed to ``fn`` as floats.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, d)`` array, or ``fn``
                does not return one bool per row.
        """
        Qm = as_states("Q", Q)
        return as_flags("the validity function", self.fn(Qm), Qm.shape[0])

    def __repr__(self) -> str:
        return f"CustomValidity({self.fn!r})"


def make_validity(
    validity: str | Validity | BatchValidity,
    *,
    wrist: str = "locked",
    obstacles: Sequence[Obstacle] = (),
    tolerance: float = DEFAULT_TOLERANCE,
    robot: Robot | None = None,
    collision_backend: str = "auto",
) -> Validity:
    """The validity strategy of a deployment problem, by name, function or instance.

    Args:
        validity: ``"analytic"``, ``"collision"``, a batch function
            ``(n, d) -> (n,)`` bools (wrapped in :class:`CustomValidity`), or a
            :class:`Validity` instance (returned once checked against the
            other arguments).
        wrist: the problem's wrist, ``"locked"`` or ``"free"``.
        obstacles: extra obstacles for ``"collision"`` (ignored by functions).
        tolerance: the problem's tolerance [rad].
        robot: robot model for ``"collision"``; default ``detumbler.load_robot()``.
        collision_backend: ``"auto"``, ``"kernel"`` or ``"coal"`` for
            ``"collision"`` (:class:`CollisionValidity`); anything but
            ``"auto"`` needs ``validity="collision"``.

    Returns:
        A :class:`Validity`.

    Raises:
        InvalidInputError: an unknown name or backend; analytic validity with
            a free wrist, with obstacles or with another tolerance; a backend
            other than ``"auto"`` without ``validity="collision"``; a
            :class:`CollisionValidity` with another wrist, or given together
            with ``obstacles``, ``robot`` or a backend.
    """
    choice("collision_backend", collision_backend, ("auto", "coal", "kernel"))
    if collision_backend != "auto" and not (
        validity == "collision" or isinstance(validity, CollisionValidity)
    ):
        raise InvalidInputError(
            f"collision_backend={collision_backend!r} needs validity='collision', "
            f"got validity={validity!r}"
        )
    if isinstance(validity, Validity):
        checker = validity
    elif callable(validity):
        return CustomValidity(validity)
    elif choice("validity", validity, ("analytic", "collision")) == "analytic":
        checker = AnalyticValidity(tolerance)
    else:
        return CollisionValidity(robot, obstacles, wrist=wrist, collision_backend=collision_backend)
    if isinstance(checker, AnalyticValidity):
        if wrist != "locked":
            raise InvalidInputError(
                "analytic validity (eqs. 27-29) needs wrist='locked'; "
                "use validity='collision' with wrist='free'"
            )
        if obstacles:
            raise InvalidInputError("obstacles need validity='collision'")
        if checker.tolerance != tolerance:
            raise InvalidInputError(
                f"AnalyticValidity has tolerance={checker.tolerance!r}, "
                f"the problem tolerance={tolerance!r}; give equal ones"
            )
    elif isinstance(checker, CollisionValidity):
        if checker.wrist != wrist:
            raise InvalidInputError(
                f"CollisionValidity has wrist={checker.wrist!r}, "
                f"the problem wrist={wrist!r}; give equal ones"
            )
        if obstacles or robot is not None or collision_backend != "auto":
            raise InvalidInputError(
                "give obstacles, robot and collision_backend to CollisionValidity, "
                "not to DeploymentProblem"
            )
    return checker
