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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_matrix, as_vector, choice, positive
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
from detumbler.model.segments import Segments, visiting_order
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


def _kernel_erosion(tolerance: float) -> float:
    """How far the kernel's collision proofs erode each shape at ``tolerance`` [m]."""
    return 0.5 * (tolerance + DEFAULT_MARGIN + CONTACT_GAP)


class CollisionChecker:
    """Batch collision checker of a robot's configurations: three checks, two backends.

    :meth:`states_free` (a batch), :meth:`state_free` (one state) and
    :meth:`segments_free` (straight segments, each stopping at its first
    colliding state) answer alike with either backend; they take their
    arguments as a problem checked them (:meth:`in_collision` and
    :meth:`coal_states_free` check theirs).

    Args:
        robot: a fixed-base :class:`~detumbler.model.robot.Robot` (default: loaded).
        obstacles: extra obstacles placed in the platform frame.
        backend: ``"auto"``, ``"coal"`` or ``"kernel"`` (module docstring).

    Attributes:
        backend: the backend in use, ``"coal"`` or ``"kernel"``.
        kernel: the :class:`~detumbler.model.kernel.CollisionKernel`, or ``None``.
        nq: configuration size.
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
        gmodel = self.robot.collision_model.copy()
        arm = [i for i, g in enumerate(gmodel.geometryObjects) if g.parentJoint > 0]
        for k, obstacle in enumerate(self.obstacles):
            geom = pin.GeometryObject(
                f"obstacle_{k}", 0, 0, obstacle_placement(obstacle), obstacle.shape()
            )
            index = gmodel.addGeometryObject(geom)
            for a in arm:
                gmodel.addCollisionPair(pin.CollisionPair(a, index))
        self._setup(self.robot.model, gmodel, PENETRATION_TOLERANCE, backend)

    @classmethod
    def for_geometry(
        cls, model: Any, geometry_model: Any, padding: float = 0.0, backend: str = "auto"
    ) -> CollisionChecker:
        """A checker of any Pinocchio model and its collision model, pairs set.

        Args:
            model: the ``pin.Model``.
            geometry_model: its ``pin.GeometryModel``, obstacles and collision
                pairs included (used as it is, not copied).
            padding: collision margin [m], >= 0: geometries closer than this
                collide. The kernel checks only at zero padding (it proves
                penetration depths, not distances).
            backend: ``"auto"``, ``"coal"`` or ``"kernel"``.

        Returns:
            A :class:`CollisionChecker` whose :attr:`robot` is ``None``.

        Raises:
            InvalidInputError: an unknown backend, or ``"kernel"`` for geometry
                or padding the kernel cannot check.
        """
        choice("backend", backend, BACKENDS)
        checker = cls.__new__(cls)
        checker.robot = None  # type: ignore[assignment]
        checker.obstacles = ()
        if padding > 0.0 and backend == "kernel":
            raise InvalidInputError(
                f"backend='kernel' cannot check padding={padding!r} m; use 'coal' or 'auto'"
            )
        checker._setup(model, geometry_model, -padding, "coal" if padding > 0.0 else backend)
        return checker

    def _setup(self, model: Any, gmodel: Any, tolerance: float, backend: str) -> None:
        """Coal's data and, unless ``backend`` is ``"coal"``, the kernel where it can check.

        ``tolerance`` [m]: penetration up to it is contact (negative: a padding).
        """
        import pinocchio as pin

        self.nq = int(model.nq)
        self._model = model
        self._data = model.createData()
        self._gmodel = gmodel
        self._gdata = pin.GeometryData(gmodel)
        for request in self._gdata.collisionRequests:
            request.security_margin = -tolerance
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
            reason = kernel_support(model, gmodel, pairs, _kernel_erosion(tolerance))
            if reason is None:
                self.kernel = CollisionKernel(model, gmodel, pairs, tolerance)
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
        """True when configuration ``q`` ``(nq,)`` [rad] collides (``q`` is checked)."""
        qv = as_vector("q", q, self.nq)
        return not self.state_free(qv)

    def state_free(self, q: Sequence[float] | NDArray[np.float64]) -> bool:
        """True when one configuration is collision-free.

        The scalar entry for per-state callers (OMPL's planners): ``q`` must
        hold ``nq`` finite angles [rad]; :meth:`in_collision` checks them.
        """
        import pinocchio as pin

        self.checks += 1
        if self.kernel is not None:
            code = self.kernel.classify_state(q)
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

        qv = as_vector("q", q, self.nq)
        pin.computeCollisions(self._model, self._data, self._gmodel, self._gdata, qv, False)
        names = [g.name for g in self._gmodel.geometryObjects]
        return [
            (names[p.first], names[p.second])
            for p, r in zip(self._gmodel.collisionPairs, self._gdata.collisionResults, strict=True)
            if r.isCollision()
        ]

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Collision-free flags of configurations.

        Args:
            Q: ``(n, nq)`` finite C-contiguous float array of joint angles
                [rad], as the problem checked it.

        Returns:
            ``(n,)`` bool array, True where collision-free.
        """
        self.checks += len(Q)
        if self.kernel is None:
            return self._coal_free(Q)
        codes = self.kernel.classify_states(Q)
        out = codes == FREE
        unsure = np.flatnonzero(codes == UNCERTAIN)
        if unsure.size:
            out[unsure] = self._coal_free(Q[unsure])
        return out

    def is_valid(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Old name of :meth:`states_free`, checking ``Q`` (``(n, nq)`` or one ``(nq,)`` row)."""
        return self.states_free(np.ascontiguousarray(as_matrix("Q", Q, self.nq)))

    def segments_free(
        self,
        segments: Segments,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
    ) -> NDArray[np.bool_]:
        """Whether every state of each straight segment is free and in bounds.

        The answer is :meth:`states_free` on the segments' states
        (:class:`~detumbler.model.segments.Segments`) together with the
        bounds, but a segment stops at its first colliding state, visited in
        :func:`~detumbler.model.segments.visiting_order` with either backend.
        The kernel hands a segment with undecided states and none colliding
        to :meth:`states_free` whole.

        Args:
            segments: finite ``(m, nq)`` segments, as the problem checked them.
            lower: ``(nq,)`` C-contiguous lowest valid angles [rad] (``-inf`` for none).
            upper: ``(nq,)`` C-contiguous highest valid angles [rad] (``inf`` for none).

        Returns:
            ``(m,)`` bool array.
        """
        if self.kernel is not None:
            codes, checked = self.kernel.classify_segments(segments, lower, upper)
            self.checks += checked
            out = codes == FREE
            for i in np.flatnonzero(codes == UNCERTAIN):
                S = segments.segment(int(i))
                inside = bool(np.all((S >= lower) & (S <= upper)))
                out[i] = inside and bool(self.states_free(S).all())
            return out
        return np.array(
            [self._coal_segment_free(segments, i, lower, upper) for i in range(len(segments))],
            dtype=bool,
        )

    def _coal_segment_free(
        self, segments: Segments, i: int, lo: NDArray[np.float64], hi: NDArray[np.float64]
    ) -> bool:
        """Segment ``i`` with coal, in :func:`visiting_order`, stopping at a collision."""
        import pinocchio as pin

        S = segments.segment(i)
        if not np.all((S >= lo) & (S <= hi)):
            return False
        first = segments.first
        model, data, gmodel, gdata = self._model, self._data, self._gmodel, self._gdata
        for j in visiting_order(int(segments.counts[i]), segments.include_start):
            self.checks += 1
            self.coal_checks += 1
            if pin.computeCollisions(model, data, gmodel, gdata, S[j - first], True):
                return False
        return True

    def coal_states_free(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Collision-free flags from coal alone, whatever the backend (the reference).

        Args:
            Q: ``(n, nq)`` joint angles [rad] (a single ``(nq,)`` row is accepted).

        Returns:
            ``(n,)`` bool array, True where collision-free.
        """
        return self._coal_free(as_matrix("Q", Q, self.nq))

    #: Old name of :meth:`coal_states_free`.
    coal_is_valid = coal_states_free

    def _coal_free(self, Qm: NDArray[np.float64]) -> NDArray[np.bool_]:
        import pinocchio as pin

        out = np.empty(len(Qm), dtype=bool)
        model, data, gmodel, gdata = self._model, self._data, self._gmodel, self._gdata
        for i, q in enumerate(Qm):
            out[i] = not pin.computeCollisions(model, data, gmodel, gdata, q, True)
        self.coal_checks += len(Qm)
        return out
