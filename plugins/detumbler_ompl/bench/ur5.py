"""The UR5 from example-robot-data as a planning problem (not our robot).

Collision checking goes through Pinocchio + coal on the UR5's collision
meshes, with the pairs its SRDF disables removed, plus a pillar in the
workspace so that straight segments can be blocked.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import ModelError


def example_robot_data_file(suffix: str) -> Path:
    """Path of the example-robot-data file whose name ends with ``suffix``.

    Raises:
        ModelError: the distribution is not installed or lacks the file.
    """
    try:
        files = importlib.metadata.distribution("example-robot-data").files or []
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError("example-robot-data is not installed") from exc
    for f in files:
        if str(f).endswith(suffix):
            return Path(str(f.locate()))
    raise ModelError(f"example-robot-data has no file ending in {suffix!r}")


class UR5Problem:
    """UR5 self-collision + pillar problem on [-pi, pi]^6 (PlanningProblem).

    Args:
        pillar: (x, y, z, size_x, size_y, size_z) of a box obstacle [m] in the
            UR5 base frame; ``None`` for none.

    Attributes:
        start, goal, lower, upper: ``(6,)`` arrays [rad]; ``start`` and
            ``goal`` default to two valid configurations and are meant to be
            replaced per query.
        resolution: motion-check step [rad].
    """

    def __init__(self, pillar: tuple[float, ...] | None = (0.45, 0.0, 0.4, 0.1, 0.1, 0.8)) -> None:
        import coal
        import pinocchio as pin

        urdf = example_robot_data_file("ur_description/urdf/ur5_robot.urdf")
        srdf = example_robot_data_file("ur_description/srdf/ur5.srdf")
        share = urdf.parents[4]  # meshes are package://example-robot-data/robots/...
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.geom = pin.buildGeomFromUrdf(
            self.model, str(urdf), pin.COLLISION, package_dirs=[str(share)]
        )
        self.geom.addAllCollisionPairs()
        pin.removeCollisionPairs(self.model, self.geom, str(srdf))
        if pillar is not None:
            x, y, z, sx, sy, sz = pillar
            obj = pin.GeometryObject(
                "pillar", 0, pin.SE3(np.eye(3), np.array([x, y, z])), coal.Box(sx, sy, sz)
            )
            pid = self.geom.addGeometryObject(obj)
            for i, g in enumerate(self.geom.geometryObjects):
                if i != pid and g.parentJoint > 1:  # links moved by joint 2 onwards
                    self.geom.addCollisionPair(pin.CollisionPair(i, pid))
        self._pin = pin
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.geom)
        self.lower = -np.pi * np.ones(6)
        self.upper = np.pi * np.ones(6)
        self.start = np.array([0.0, -1.57, 1.2, 0.0, 0.0, 0.0])
        self.goal = np.array([1.5, -1.0, 1.0, 0.0, 0.0, 0.0])
        self.resolution = 0.05

    def is_valid(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Collision-free rows of an ``(n, 6)`` array; ``(n,)`` bools."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        pin = self._pin
        out = np.empty(Q.shape[0], dtype=bool)
        for i, q in enumerate(Q):
            out[i] = not pin.computeCollisions(
                self.model, self.data, self.geom, self.gdata, q, True
            )
        return out

    def motions_valid(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Segments checked every ``resolution`` rad; ``(m,)`` bools."""
        out = np.empty(len(A), dtype=bool)
        for k, (a, b) in enumerate(zip(A, B, strict=True)):
            n = max(2, int(np.ceil(np.linalg.norm(b - a) / self.resolution)) + 1)
            out[k] = bool(self.is_valid(np.linspace(a, b, n)).all())
        return out


def load(**kwargs: Any) -> UR5Problem:
    """A :class:`UR5Problem` (keywords as its constructor)."""
    return UR5Problem(**kwargs)
