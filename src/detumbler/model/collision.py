"""Collision checking on the URDF's collision model with coal, through Pinocchio.

Checked pairs: every arm body (links, housings, brush) against the platform and
the panels, arm bodies against each other except the geometry pairs the SRDF
disables (adjacent, structural, or touching in the stowed pose, with MoveIt's
reasons: :func:`detumbler.model.urdfgen.build_srdf`), and every arm body
against the problem's extra obstacles.
Overlaps up to :data:`~detumbler.model.urdfgen.PENETRATION_TOLERANCE` count as
contact, not collision.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler._checks import as_matrix, as_vector, positive
from detumbler.errors import InvalidInputError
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


def obstacle_placement(obstacle: Obstacle) -> Any:
    """``pin.SE3`` pose of an obstacle in the platform frame."""
    import pinocchio as pin

    R = pin.rpy.rpyToMatrix(*map(float, obstacle.rpy))
    return pin.SE3(R, np.asarray(obstacle.position, dtype=float))


class CollisionChecker:
    """Batch collision checker for the arm's six joint angles.

    Args:
        robot: a fixed-base :class:`~detumbler.model.robot.Robot` (default: loaded).
        obstacles: extra obstacles placed in the platform frame.
    """

    def __init__(self, robot: Robot | None = None, obstacles: Sequence[Obstacle] = ()) -> None:
        import pinocchio as pin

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

    @property
    def geometry_model(self) -> Any:
        """The ``pin.GeometryModel`` checked, obstacles included."""
        return self._gmodel

    def in_collision(self, q: ArrayLike) -> bool:
        """True when configuration ``q`` ``(6,)`` [rad] collides."""
        import pinocchio as pin

        self.checks += 1
        qv = as_vector("q", q, 6)
        return bool(
            pin.computeCollisions(self._model, self._data, self._gmodel, self._gdata, qv, True)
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
        import pinocchio as pin

        Qm = as_matrix("Q", Q, 6)
        out = np.empty(len(Qm), dtype=bool)
        model, data, gmodel, gdata = self._model, self._data, self._gmodel, self._gdata
        for i, q in enumerate(Qm):
            out[i] = not pin.computeCollisions(model, data, gmodel, gdata, q, True)
        self.checks += len(Qm)
        return out
