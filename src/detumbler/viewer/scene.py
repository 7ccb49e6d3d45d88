"""meshcat geometry for the robot's shapes, the obstacles, lines and points.

This module imports meshcat; only :mod:`detumbler.viewer.viewer` imports it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import meshcat.geometry as mg
import numpy as np
from numpy.typing import NDArray

from detumbler.errors import InvalidInputError
from detumbler.model.collision import Box, Cylinder, Obstacle, Sphere

RGBA = tuple[float, float, float, float]

START_COLOUR: RGBA = (0.30, 0.90, 0.35, 0.35)
GOAL_COLOUR: RGBA = (0.85, 0.30, 0.90, 0.35)
TIP_PATH_COLOUR: RGBA = (0.0, 0.95, 0.95, 1.0)
OBSTACLE_COLOUR: RGBA = (0.85, 0.10, 0.10, 0.55)
TREE_COLOURS: tuple[RGBA, ...] = ((0.55, 0.95, 0.55, 0.8), (0.95, 0.55, 0.95, 0.8))
SAMPLE_COLOUR: RGBA = (1.0, 1.0, 1.0, 1.0)
BACKGROUND = ((0.10, 0.11, 0.16), (0.0, 0.0, 0.02))
"""Top and bottom colours of the background (dark: the robot is in orbit)."""

CAMERA_TARGET = (0.0, 0.0, 1.5)
CAMERA_EYE = (4.0, 2.5, 2.9)
"""Camera position and the point it looks at, in the platform frame [m]."""

_Y_TO_Z = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


class ZCylinder(mg.Cylinder):
    """A meshcat cylinder along its local z axis (meshcat's own is along y), like URDF's."""

    def intrinsic_transform(self) -> NDArray[np.float64]:
        """Rotation taking three.js's y-axis cylinder onto z, ``(4, 4)``."""
        return _Y_TO_Z


def colour_int(rgba: Sequence[float]) -> int:
    """``0xRRGGBB`` from an RGB(A) tuple with entries in [0, 1]."""
    r, g, b = (min(255, max(0, int(round(float(c) * 255)))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def phong(rgba: Sequence[float]) -> Any:
    """A meshcat Phong material of that colour; alpha < 1 makes it translucent."""
    alpha = float(rgba[3]) if len(rgba) > 3 else 1.0
    if alpha < 1.0:
        # depthWrite off keeps translucent ghosts from hiding what lies behind them.
        return mg.MeshPhongMaterial(
            color=colour_int(rgba), opacity=alpha, transparent=True, depthWrite=False
        )
    return mg.MeshPhongMaterial(color=colour_int(rgba))


def shape_geometry(shape: Any, name: str = "shape") -> Any:
    """Meshcat geometry of a coal primitive (``Box``, ``Cylinder``, ``Sphere``, ``Capsule``).

    Raises:
        InvalidInputError: another coal type; the message lists the valid ones.
    """
    import coal

    if isinstance(shape, coal.Box):
        return mg.Box((2.0 * np.asarray(shape.halfSide)).tolist())
    if isinstance(shape, (coal.Cylinder, coal.Capsule)):
        return ZCylinder(2.0 * float(shape.halfLength), float(shape.radius))
    if isinstance(shape, coal.Sphere):
        return mg.Sphere(float(shape.radius))
    raise InvalidInputError(
        f"cannot draw {name}: coal {type(shape).__name__}; valid: Box, Cylinder, Capsule, Sphere"
    )


def obstacle_geometry(obstacle: Obstacle) -> Any:
    """Meshcat geometry of a :mod:`detumbler.model.collision` obstacle (in its own frame).

    Raises:
        InvalidInputError: not a ``Box``, ``Sphere`` or ``Cylinder``.
    """
    if isinstance(obstacle, Box):
        return mg.Box([float(s) for s in obstacle.size])
    if isinstance(obstacle, Sphere):
        return mg.Sphere(float(obstacle.radius))
    if isinstance(obstacle, Cylinder):
        return ZCylinder(float(obstacle.length), float(obstacle.radius))
    raise InvalidInputError(
        f"cannot draw obstacle {obstacle!r}; valid: detumbler.model.collision Box, Sphere, Cylinder"
    )


def polyline(points: NDArray[np.float64], rgba: Sequence[float]) -> Any:
    """A meshcat line through ``points`` ``(n, 3)`` [m]."""
    geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
    return mg.Line(geometry, mg.LineBasicMaterial(color=colour_int(rgba)))


def segments(starts: NDArray[np.float64], ends: NDArray[np.float64], rgba: Sequence[float]) -> Any:
    """Meshcat line segments ``starts[i] -> ends[i]``, both ``(m, 3)`` [m]."""
    pts = np.empty((2 * starts.shape[0], 3), dtype=np.float32)
    pts[0::2] = starts
    pts[1::2] = ends
    geometry = mg.PointsGeometry(np.ascontiguousarray(pts.T))
    material = mg.LineBasicMaterial(
        color=colour_int(rgba), opacity=float(rgba[3]) if len(rgba) > 3 else 1.0
    )
    return mg.LineSegments(geometry, material)


def points(xyz: NDArray[np.float64], rgba: Sequence[float], size: float = 0.04) -> Any:
    """Meshcat points at ``xyz`` ``(n, 3)`` [m], ``size`` [m] across."""
    colours = np.broadcast_to(np.asarray(rgba[:3], dtype=np.float32), xyz.shape)
    geometry = mg.PointsGeometry(
        np.ascontiguousarray(xyz.T, dtype=np.float32), np.ascontiguousarray(colours.T)
    )
    return mg.Points(geometry, mg.PointsMaterial(size=size))


def camera_position(eye: Sequence[float], target: Sequence[float]) -> list[float]:
    """Position for ``/Cameras/default/rotated/<object>``: ``eye - target`` in meshcat's y-up frame.

    meshcat's camera node ``rotated`` turns z-up world coordinates into three.js's
    y-up ones: world (x, y, z) is (x, z, -y) there (DESIGN.md, meshcat 0.3.2).
    """
    x, y, z = (float(e) - float(t) for e, t in zip(eye, target, strict=True))
    return [x, z, -y]
