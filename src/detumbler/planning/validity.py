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

Each strategy answers the three checks of every layer of the stack (a batch
:meth:`Validity.states_free`, one state :meth:`Validity.state_free`, straight
segments :meth:`Validity.segments_free`) on arguments the problem checked,
and explains why one state fails (:meth:`Validity.explain`), which the
problem turns into an :class:`~detumbler.errors.InvalidStateError` for an
invalid start or goal. :func:`bounded_states_free` is the problem's state
check: its bounds, then the strategy on the rows within them.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_flags, as_state, as_states, choice
from detumbler.errors import InvalidInputError
from detumbler.model.segments import Segments, segments_free_by_states
from detumbler.params import LOCKED_WRIST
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
    """A state validity strategy: states, one state, segments, and why a state fails.

    Box bounds are the problem's business; a strategy checks everything else,
    on arguments the problem checked.

    Attributes:
        name: short name, reported as ``DeploymentProblem.validity``.
        cheap: True when :meth:`states_free` is cheap and defined on every row
            (out of bounds or NaN), so that the problem checks all rows at once
            instead of only the in-bounds ones.
        constraint: what a valid state satisfies, as text, for
            :meth:`explain`'s default.
        dim: the state size the strategy takes (``None``: any).
    """

    name: ClassVar[str]
    cheap: ClassVar[bool] = False
    constraint: ClassVar[str]
    dim: int | None = None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        # A strategy written for the old name answers the new one.
        if "is_valid" in cls.__dict__ and "states_free" not in cls.__dict__:
            cls.states_free = cls.__dict__["is_valid"]  # type: ignore[method-assign]

    @abc.abstractmethod
    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row.

        Args:
            Q: ``(n, d)`` float array of configurations [rad], as the problem
                checked it (rows within the bounds, unless :attr:`cheap`).

        Returns:
            ``(n,)`` bool array.
        """

    def state_free(self, q: Sequence[float]) -> bool:
        """Validity of one state, for per-state callers (OMPL's planners).

        The default asks :meth:`states_free` about one row; strategies
        override it where a scalar path is cheaper.

        Args:
            q: ``d`` finite floats [rad], within the bounds.

        Returns:
            The row's flag.
        """
        return bool(self.states_free(np.asarray(q, dtype=float)[None, :])[0])

    def segments_free(
        self, segments: Segments, lower: NDArray[np.float64], upper: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Whether every state of each segment is within ``[lower, upper]`` and valid.

        The default checks the segments' states with
        :func:`bounded_states_free`, coarse to fine
        (:func:`~detumbler.model.segments.segments_free_by_states`).

        Args:
            segments: ``(m, d)`` segments, as the problem checked them.
            lower: ``(d,)`` lowest valid values [rad] (the bounds less the tolerance).
            upper: ``(d,)`` highest valid values [rad].

        Returns:
            ``(m,)`` bool array.
        """
        return segments_free_by_states(
            lambda P: bounded_states_free(self, P, lower, upper), segments
        )

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Old name of :meth:`states_free`; checks that ``Q`` is an ``(n, d)`` array."""
        return self.states_free(as_states("Q", Q, self.dim))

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
        if self.states_free(qv[None, :])[0]:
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
    dim = 3

    def __init__(self, tolerance: float = DEFAULT_TOLERANCE) -> None:
        self.tolerance = as_tolerance(tolerance)

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Eq. (28) with the tolerance for each row.

        Args:
            Q: ``(n, 3)`` float array of (q1, q2, q3) [rad]; NaN rows are invalid.

        Returns:
            ``(n,)`` bool array.
        """
        s = Q[:, 1] + Q[:, 2]
        tol = self.tolerance
        ok: NDArray[np.bool_] = (s >= -tol) & (s <= math.pi + tol)
        return ok

    def state_free(self, q: Sequence[float]) -> bool:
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

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Collision-free flags of each row.

        Args:
            Q: ``(n, dim)`` finite float array of states [rad], as the problem
                checked it; the locked wrist (eq. 26) is appended when ``dim``
                is 3.

        Returns:
            ``(n,)`` bool array.
        """
        return self.checker.states_free(self._full(Q))

    def segments_free(
        self, segments: Segments, lower: NDArray[np.float64], upper: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Whether each segment's states are all in bounds and collision-free.

        :meth:`~detumbler.model.collision.CollisionChecker.segments_free` on
        the full configurations (the locked wrist, eq. 26, appended when
        ``dim`` is 3, which keeps every interpolated state's image): one
        call for all segments, each stopping at its first colliding state.

        Args:
            segments: finite ``(m, dim)`` segments, as the problem checked them.
            lower: ``(dim,)`` lowest valid angles [rad].
            upper: ``(dim,)`` highest valid angles [rad].

        Returns:
            ``(m,)`` bool array.
        """
        if self.dim == 3:
            lower = np.concatenate([lower, _NO_BOUND_LO])
            upper = np.concatenate([upper, _NO_BOUND_HI])
        return self.checker.segments_free(
            segments.map_ends(self._full),
            np.ascontiguousarray(lower, dtype=float),
            np.ascontiguousarray(upper, dtype=float),
        )

    def state_free(self, q: Sequence[float]) -> bool:
        """Collision-free flag of one state: the kernel's scalar entry (or coal).

        Args:
            q: ``dim`` finite floats [rad]; the locked wrist (eq. 26) is
                appended when ``dim`` is 3.
        """
        if self.dim == 3:
            return self.checker.state_free((q[0], q[1], q[2], *LOCKED_WRIST))
        return self.checker.state_free(q)

    def _full(self, Q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Full C-contiguous ``(n, 6)`` configurations of finite ``(n, dim)`` float states."""
        if self.dim == 6:
            return np.ascontiguousarray(Q, dtype=float)
        out = np.empty((Q.shape[0], 6))
        out[:, :3] = Q
        out[:, 3:] = LOCKED_WRIST
        return out

    def __repr__(self) -> str:
        return (
            f"CollisionValidity(obstacles={list(self.obstacles)!r}, wrist={self.wrist!r}, "
            f"collision_backend={self.collision_backend!r})"
        )


_NO_BOUND_LO = np.full(3, -np.inf)
_NO_BOUND_HI = np.full(3, np.inf)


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

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """``fn(Q)`` as an ``(n,)`` bool array.

        Args:
            Q: ``(n, d)`` float array of states [rad], as the problem checked it.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``fn`` does not return one bool per row.
        """
        return as_flags("the validity function", self.fn(Q), Q.shape[0])

    def __repr__(self) -> str:
        return f"CustomValidity({self.fn!r})"


def bounded_states_free(
    strategy: Validity,
    Q: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Within ``[lower, upper]`` and valid under ``strategy``, for each row.

    A strategy that is not :attr:`~Validity.cheap` sees only the rows within
    the bounds (finite ones).

    Args:
        strategy: the validity strategy.
        Q: ``(n, d)`` float array [rad], as the problem checked it; NaN rows
            are out of bounds.
        lower: ``(d,)`` lowest valid values [rad].
        upper: ``(d,)`` highest valid values [rad].

    Returns:
        ``(n,)`` bool array.

    Raises:
        InvalidInputError: the strategy does not return one bool per state.
    """
    ok = (Q[:, 0] >= lower[0]) & (Q[:, 0] <= upper[0])
    for i in range(1, Q.shape[1]):
        ok &= (Q[:, i] >= lower[i]) & (Q[:, i] <= upper[i])
    label = strategy.name + " validity"
    if strategy.cheap:  # no need to skip out-of-bounds rows
        return ok & as_flags(label, strategy.states_free(Q), Q.shape[0])
    if np.any(ok):
        idx = np.flatnonzero(ok)
        ok[idx] = as_flags(label, strategy.states_free(Q[idx]), idx.size)
    return ok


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
