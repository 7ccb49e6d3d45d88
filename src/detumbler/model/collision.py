"""Collision checking on the URDF's collision model with coal, through Pinocchio.

Checked pairs: every arm body (links, housings, brush) against the platform and
the panels, arm bodies against each other except the geometry pairs the SRDF
disables (adjacent, structural, or touching in the stowed pose, with MoveIt's
reasons: :func:`detumbler.model.urdfgen.build_srdf`), and every arm body
against the problem's extra obstacles.
Overlaps up to :data:`~detumbler.model.urdfgen.PENETRATION_TOLERANCE` count as
contact, not collision.

Backends (``backend=``): ``"coal"`` asks coal about every state;
``"kernel"`` asks the numba :class:`~detumbler.model.kernel.CollisionKernel`
first and coal only about the states it cannot decide (within about
:data:`~detumbler.model.kernel.DEFAULT_MARGIN` of the tolerance), so both give
coal's answer; ``"auto"`` (the default) is ``"kernel"`` wherever every checked
object is a primitive and every joint revolute, else ``"coal"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler._checks import as_matrix, as_vector, choice, positive
from detumbler.errors import InvalidInputError
from detumbler.model.kernel import (
    DEFAULT_MARGIN,
    FREE,
    UNCERTAIN,
    CollisionKernel,
    kernel_support,
)
from detumbler.model.primitives import CONTACT_GAP
from detumbler.model.robot import Robot, load_robot
from detumbler.model.urdfgen import PENETRATION_TOLERANCE


@dataclass(frozen=True)
class Box:
    """Box obstacle in the platform frame.

    Attributes:
        size: edge lengths along its own x, y, z [m].
        position: centre [m].
        rpy: roll, pitch, yaw [rad].
    """

    size: tuple[float, float, float]
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for s in as_vector("Box.size", self.size, 3):
            positive("Box.size entries", s)
        as_vector("Box.position", self.position, 3)
        as_vector("Box.rpy", self.rpy, 3)

    def shape(self) -> Any:
        """The coal shape."""
        import coal

        return coal.Box(*map(float, self.size))


@dataclass(frozen=True)
class Sphere:
    """Sphere obstacle in the platform frame.

    Attributes:
        radius: radius [m].
        position: centre [m].
    """

    radius: float
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        positive("Sphere.radius", self.radius)
        as_vector("Sphere.position", self.position, 3)

    def shape(self) -> Any:
        """The coal shape."""
        import coal

        return coal.Sphere(float(self.radius))


@dataclass(frozen=True)
class Cylinder:
    """Cylinder obstacle in the platform frame, axis along its own z.

    Attributes:
        radius: radius [m].
        length: length [m].
        position: centre [m].
        rpy: roll, pitch, yaw [rad].
    """

    radius: float
    length: float
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        positive("Cylinder.radius", self.radius)
        positive("Cylinder.length", self.length)
        as_vector("Cylinder.position", self.position, 3)
        as_vector("Cylinder.rpy", self.rpy, 3)

    def shape(self) -> Any:
        """The coal shape."""
        import coal

        return coal.Cylinder(float(self.radius), float(self.length))


Obstacle = Box | Sphere | Cylinder

BACKENDS = ("auto", "coal", "kernel")
"""Collision backends :class:`CollisionChecker` takes."""


def obstacle_placement(obstacle: Obstacle) -> Any:
    """``pin.SE3`` pose of an obstacle in the platform frame."""
    import pinocchio as pin

    R = pin.rpy.rpyToMatrix(*map(float, obstacle.rpy))
    return pin.SE3(R, np.asarray(obstacle.position, dtype=float))


#: How far the kernel's collision proofs erode each shape [m].
_KERNEL_EROSION = 0.5 * (PENETRATION_TOLERANCE + DEFAULT_MARGIN + CONTACT_GAP)


class CollisionChecker:
    """Batch collision checker for the arm's six joint angles.

    Args:
        robot: a fixed-base :class:`~detumbler.model.robot.Robot` (default: loaded).
        obstacles: extra obstacles placed in the platform frame.
        backend: ``"auto"``, ``"coal"`` or ``"kernel"`` (module docstring).

    Attributes:
        backend: the backend in use, ``"coal"`` or ``"kernel"``.
        kernel: the :class:`~detumbler.model.kernel.CollisionKernel`, or ``None``.
        checks: states checked so far.
        coal_checks: states of those that coal decided.

    Raises:
        InvalidInputError: a floating-base robot, an unknown backend, or
            ``backend="kernel"`` for geometry the kernel cannot represent
            (the message says which object or joint).
    """

    def __init__(
        self,
        robot: Robot | None = None,
        obstacles: Sequence[Obstacle] = (),
        backend: str = "auto",
    ) -> None:
        import pinocchio as pin

        choice("backend", backend, BACKENDS)

        self.robot = robot if robot is not None else load_robot("fixed")
        if self.robot.base != "fixed":
            raise InvalidInputError(
                f"CollisionChecker needs load_robot('fixed'), got base={self.robot.base!r}"
            )
        self.obstacles = tuple(obstacles)
        model = self.robot.model
        gmodel = self.robot.collision_model.copy()
        arm = [i for i, g in enumerate(gmodel.geometryObjects) if g.parentJoint > 0]
        for k, obstacle in enumerate(self.obstacles):
            geom = pin.GeometryObject(
                f"obstacle_{k}", 0, 0, obstacle_placement(obstacle), obstacle.shape()
            )
            index = gmodel.addGeometryObject(geom)
            for a in arm:
                gmodel.addCollisionPair(pin.CollisionPair(a, index))
        self._model = model
        self._data = model.createData()
        self._gmodel = gmodel
        self._gdata = pin.GeometryData(gmodel)
        for request in self._gdata.collisionRequests:
            request.security_margin = -PENETRATION_TOLERANCE
        self.checks = 0
        self.coal_checks = 0
        self.kernel: CollisionKernel | None = None
        self.backend = "coal"
        if backend != "coal":
            active = np.asarray(self._gdata.activeCollisionPairs, dtype=bool)
            pairs = [
                (int(p.first), int(p.second))
                for p, on in zip(gmodel.collisionPairs, active, strict=True)
                if on
            ]
            reason = kernel_support(model, gmodel, pairs, _KERNEL_EROSION)
            if reason is None:
                self.kernel = CollisionKernel(model, gmodel, pairs, PENETRATION_TOLERANCE)
                self.backend = "kernel"
            elif backend == "kernel":
                raise InvalidInputError(
                    f"backend='kernel' cannot check this model: {reason}; use 'coal' or 'auto'"
                )

    @property
    def geometry_model(self) -> Any:
        """The ``pin.GeometryModel`` checked, obstacles included."""
        return self._gmodel

    def in_collision(self, q: ArrayLike) -> bool:
        """True when configuration ``q`` ``(6,)`` [rad] collides."""
        qv = as_vector("q", q, 6)
        return not self.state_free(qv)

    def state_free(self, q: Sequence[float] | NDArray[np.float64]) -> bool:
        """True when one configuration is collision-free, without argument checks.

        The scalar entry for per-state callers (OMPL's planners): ``q`` must
        hold six finite angles [rad]; :meth:`in_collision` checks them.
        """
        import pinocchio as pin

        self.checks += 1
        if self.kernel is not None:
            code = self.kernel.classify_one(q)
            if code != UNCERTAIN:
                return code == FREE
        self.coal_checks += 1
        qv = np.asarray(q, dtype=float)
        return not pin.computeCollisions(
            self._model, self._data, self._gmodel, self._gdata, qv, True
        )

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """Names of the geometry pairs in collision at ``q`` (for diagnostics)."""
        import pinocchio as pin

        qv = as_vector("q", q, 6)
        pin.computeCollisions(self._model, self._data, self._gmodel, self._gdata, qv, False)
        names = [g.name for g in self._gmodel.geometryObjects]
        return [
            (names[p.first], names[p.second])
            for p, r in zip(self._gmodel.collisionPairs, self._gdata.collisionResults, strict=True)
            if r.isCollision()
        ]

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Collision-free flags of configurations.

        Args:
            Q: ``(n, 6)`` joint angles [rad] (a single ``(6,)`` row is accepted).

        Returns:
            ``(n,)`` bool array, True where collision-free.
        """
        Qm = as_matrix("Q", Q, 6)
        return self.free_unchecked(np.ascontiguousarray(Qm))

    def free_unchecked(self, Qm: NDArray[np.float64]) -> NDArray[np.bool_]:
        """:meth:`is_valid` of a finite C-contiguous ``(n, 6)`` float array, without checks."""
        self.checks += len(Qm)
        if self.kernel is None:
            return self._coal_free(Qm)
        codes = self.kernel.classify_unchecked(Qm)
        out = codes == FREE
        unsure = np.flatnonzero(codes == UNCERTAIN)
        if unsure.size:
            out[unsure] = self._coal_free(Qm[unsure])
        return out

    def segments_free(
        self,
        A: ArrayLike,
        B: ArrayLike,
        counts: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        include_start: bool = True,
        exact_end: bool = False,
    ) -> NDArray[np.bool_]:
        """Whether every interpolated state of each straight segment is free and in bounds.

        Segment ``i``'s states are ``A[i] + (j / n) (B[i] - A[i])`` for ``j
        = 0 .. n`` (``j = 1 .. n`` without the start), ``n = counts[i]``;
        with ``exact_end`` the last one is ``B[i]`` itself. The answer is
        :meth:`is_valid` on those states together with the bounds, but a
        segment stops at its first colliding state: the end first, then the
        start, then the interior coarse to fine
        (:func:`segment_order`), with either backend. The kernel hands a
        segment with undecided states and none colliding to
        :meth:`is_valid` whole.

        Args:
            A: ``(m, 6)`` segment starts [rad].
            B: ``(m, 6)`` segment ends [rad].
            counts: ``(m,)`` integer steps per segment, each >= 1.
            lower: ``(6,)`` lowest valid angles [rad] (``-inf`` for none).
            upper: ``(6,)`` highest valid angles [rad] (``inf`` for none).
            include_start: check ``j = 0`` too.
            exact_end: the end state is ``B[i]``, not the interpolation at 1.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: arrays of the wrong shapes, shapes that
                differ, non-finite segments, or a count below 1.
        """
        Am = np.ascontiguousarray(as_matrix("A", A, 6), dtype=float)
        Bm = np.ascontiguousarray(as_matrix("B", B, 6), dtype=float)
        if Am.shape != Bm.shape:
            raise InvalidInputError(f"A and B must have equal shapes, got {Am.shape}, {Bm.shape}")
        raw = np.asarray(counts)
        n = np.ascontiguousarray(raw.reshape(-1), dtype=np.int64)
        whole = np.issubdtype(raw.dtype, np.integer)
        if not whole or raw.ndim != 1 or n.shape[0] != Am.shape[0] or (n.size and n.min() < 1):
            raise InvalidInputError(
                f"counts must hold {Am.shape[0]} integers >= 1, got {np.asarray(counts)!r}"
            )
        if not (np.all(np.isfinite(Am)) and np.all(np.isfinite(Bm))):
            raise InvalidInputError("segment ends must be finite")
        lo = np.ascontiguousarray(lower, dtype=float)
        hi = np.ascontiguousarray(upper, dtype=float)
        if lo.shape != (6,) or hi.shape != (6,) or np.isnan(lo).any() or np.isnan(hi).any():
            raise InvalidInputError(
                f"lower and upper must be 6 numbers each (inf allowed, no NaN), got {lo!r}, {hi!r}"
            )
        return self.segments_free_unchecked(Am, Bm, n, lo, hi, include_start, exact_end)

    def segments_free_unchecked(
        self,
        Am: NDArray[np.float64],
        Bm: NDArray[np.float64],
        n: NDArray[np.int64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        include_start: bool,
        exact_end: bool,
    ) -> NDArray[np.bool_]:
        """:meth:`segments_free` without its argument checks.

        ``Am`` and ``Bm`` must be finite C-contiguous ``(m, 6)`` float
        arrays, ``n`` ``(m,)`` int64 counts >= 1, ``lo`` and ``hi`` ``(6,)``
        C-contiguous floats without NaN.
        """
        if self.kernel is not None:
            codes, checked = self.kernel.classify_segments(
                Am, Bm, n, lo, hi, include_start, exact_end
            )
            self.checks += checked
            out = codes == FREE
            for i in np.flatnonzero(codes == UNCERTAIN):
                S = segment_states(Am[i], Bm[i], int(n[i]), include_start, exact_end)
                inside = bool(np.all((S >= lo) & (S <= hi)))
                out[i] = inside and bool(self.is_valid(S).all())
            return out
        return np.array(
            [
                self._coal_segment_free(Am[i], Bm[i], int(n[i]), lo, hi, include_start, exact_end)
                for i in range(Am.shape[0])
            ],
            dtype=bool,
        )

    def _coal_segment_free(
        self,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        n: int,
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        include_start: bool,
        exact_end: bool,
    ) -> bool:
        """One segment with coal, in :func:`segment_order`, stopping at a collision."""
        import pinocchio as pin

        S = segment_states(a, b, n, include_start, exact_end)
        if not np.all((S >= lo) & (S <= hi)):
            return False
        first = 0 if include_start else 1
        model, data, gmodel, gdata = self._model, self._data, self._gmodel, self._gdata
        for j in segment_order(n, include_start):
            self.checks += 1
            self.coal_checks += 1
            if pin.computeCollisions(model, data, gmodel, gdata, S[j - first], True):
                return False
        return True

    def coal_is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Collision-free flags from coal alone, whatever the backend (the reference).

        Args:
            Q: ``(n, 6)`` joint angles [rad] (a single ``(6,)`` row is accepted).

        Returns:
            ``(n,)`` bool array, True where collision-free.
        """
        return self._coal_free(as_matrix("Q", Q, 6))

    def _coal_free(self, Qm: NDArray[np.float64]) -> NDArray[np.bool_]:
        import pinocchio as pin

        out = np.empty(len(Qm), dtype=bool)
        model, data, gmodel, gdata = self._model, self._data, self._gmodel, self._gdata
        for i, q in enumerate(Qm):
            out[i] = not pin.computeCollisions(model, data, gmodel, gdata, q, True)
        self.coal_checks += len(Qm)
        return out


def segment_states(
    a: NDArray[np.float64], b: NDArray[np.float64], n: int, include_start: bool, exact_end: bool
) -> NDArray[np.float64]:
    """States ``a + (j / n) (b - a)``, ``j = 0 (1 without the start) .. n`` (``b`` at ``n``)."""
    j = np.arange(0 if include_start else 1, n + 1)
    S = a + (j / n)[:, None] * (b - a)
    if exact_end:
        S[-1] = b
    return S


@lru_cache(maxsize=256)
def segment_order(n: int, include_start: bool) -> tuple[int, ...]:
    """The order in which :meth:`CollisionChecker.segments_free` checks a segment's states.

    The end ``n``, the start ``0`` (when included), then the interior coarse
    to fine: the multiples of the largest power of two below ``n``, then the
    odd multiples of each half of it, down to the odd numbers
    (:func:`~detumbler.model.primitives.classify_segments`, the same order).
    """
    order = [n] + ([0] if include_start else [])
    level = 1
    while 2 * level < n:
        level *= 2
    while level > 0:
        order.extend(range(level, n, 2 * level))
        level //= 2
    return tuple(order)
