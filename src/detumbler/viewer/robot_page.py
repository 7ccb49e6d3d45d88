"""A self-contained meshcat page of any URDF robot's planning problem and motion.

The counterpart of :mod:`detumbler.viewer.plan_page` for a
:class:`~detumbler.planning.robot_problem.RobotProblem`: the robot's visual
geometry (meshes read from their files, STL, DAE or OBJ; primitives as in
:mod:`detumbler.viewer.scene`), translucent start and goal poses, the
obstacles, and the timed motion as an animation. This module imports meshcat.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import numpy as np

from detumbler.checks import positive
from detumbler.errors import InvalidInputError
from detumbler.output import check_page, write_page
from detumbler.viewer.page import SceneRecorder
from detumbler.viewer.scene import (
    BACKGROUND,
    GOAL_COLOUR,
    OBSTACLE_COLOUR,
    START_COLOUR,
    phong,
    shape_geometry,
)
from detumbler.viewer.viewer import camera_position, obstacle_geometry

__all__ = ["robot_page_html", "write_robot_page"]

_MESHES = {".stl": mg.StlMeshGeometry, ".dae": mg.DaeMeshGeometry, ".obj": mg.ObjMeshGeometry}

#: Most animation frames in one page.
MAX_FRAMES = 3600


def geometry_of(obj: Any) -> Any:
    """Meshcat geometry of a Pinocchio geometry object: its mesh file or its primitive.

    Raises:
        InvalidInputError: a mesh format meshcat cannot read, or another shape.
    """
    path = str(getattr(obj, "meshPath", "") or "")
    suffix = Path(path).suffix.lower()
    if path and Path(path).is_file():
        if suffix not in _MESHES:
            raise InvalidInputError(
                f"cannot draw mesh {path}: meshcat reads {', '.join(sorted(_MESHES))}"
            )
        return _MESHES[suffix].from_file(path)
    return shape_geometry(obj.geometry, obj.name)


def _colour(obj: Any) -> tuple[float, float, float, float]:
    c = tuple(float(x) for x in obj.meshColor)
    return (c[0], c[1], c[2], c[3]) if len(c) == 4 else (0.8, 0.8, 0.8, 1.0)


def _scaled(obj: Any) -> np.ndarray:
    S = np.eye(4)
    scale = np.asarray(getattr(obj, "meshScale", np.ones(3)), dtype=float)
    if scale.shape == (3,):
        S[:3, :3] = np.diag(scale)
    return S


class _Scene:
    """The robot drawn into a recorder, placed per configuration."""

    def __init__(self, problem: Any, eye: Any, target: Any) -> None:
        import pinocchio as pin

        self.problem = problem
        self.recorder = SceneRecorder(forward=None)
        self.vis = meshcat.Visualizer(window=self.recorder)
        self.vis["/Grid"].set_property("visible", False)
        self.vis["/Axes"].set_property("visible", False)
        self.vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
        self.vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", camera_position(eye, target)
        )
        self.root = np.eye(4)
        self.root[:3, 3] = -np.asarray(target, dtype=float)
        # A URDF without <visual> elements is drawn with its collision geometry.
        visual = problem.visual_model
        self.gmodel = visual if len(visual.geometryObjects) else problem.robot_collision_model
        self.gdata = pin.GeometryData(self.gmodel)
        self.data = problem.model.createData()
        self.objects = list(self.gmodel.geometryObjects)
        self.geoms = [geometry_of(o) for o in self.objects]

    def placements(self, q: np.ndarray) -> list[np.ndarray]:
        import pinocchio as pin

        full = self.problem.to_full(q)[0]
        pin.forwardKinematics(self.problem.model, self.data, full)
        pin.updateGeometryPlacements(self.problem.model, self.data, self.gmodel, self.gdata)
        return [
            np.asarray(M.homogeneous) @ _scaled(o)
            for M, o in zip(self.gdata.oMg, self.objects, strict=True)
        ]

    def draw(self, layer: str, q: np.ndarray, rgba: Any = None) -> list[str]:
        self.vis[f"/{layer}"].set_transform(self.root)
        paths = []
        for obj, geom, T in zip(self.objects, self.geoms, self.placements(q), strict=True):
            path = f"/{layer}/{obj.name}"
            self.vis[path].set_object(geom, phong(rgba if rgba is not None else _colour(obj)))
            self.vis[path].set_transform(T)
            paths.append(path)
        return paths

    def obstacles(self, q: np.ndarray) -> None:
        import pinocchio as pin

        from detumbler.planning.robot_problem import Mesh

        problem = self.problem
        if not problem.obstacles:
            return
        self.vis["/obstacles"].set_transform(self.root)
        fid = problem.model.getFrameId(problem.obstacle_frame)
        pin.framesForwardKinematics(problem.model, self.data, problem.to_full(q)[0])
        oMf = np.asarray(self.data.oMf[fid].homogeneous)
        for i, ob in enumerate(problem.obstacles):
            R = pin.rpy.rpyToMatrix(*map(float, ob.rpy))
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, np.asarray(ob.position, dtype=float)
            if isinstance(ob, Mesh):
                geom = _MESHES.get(Path(ob.path).suffix.lower(), mg.StlMeshGeometry).from_file(
                    str(ob.path)
                )
                T = T @ np.diag([*map(float, ob.scale), 1.0])
            else:
                geom = obstacle_geometry(ob)
            path = f"/obstacles/{i}_{type(ob).__name__.lower()}"
            self.vis[path].set_object(geom, phong(OBSTACLE_COLOUR))
            self.vis[path].set_transform(oMf @ T)


def robot_page_html(
    problem: Any,
    trajectory: Any = None,
    speed: float = 1.0,
    fps: float = 30.0,
    eye: tuple[float, float, float] = (1.3, 1.0, 0.9),
    target: tuple[float, float, float] = (0.0, 0.0, 0.4),
) -> str:
    """The page of a robot problem: the robot at its start, start and goal ghosts, obstacles.

    The robot is drawn with its visual geometry, or with its collision
    geometry when the URDF has no ``<visual>`` elements.

    Args:
        problem: a :class:`~detumbler.planning.robot_problem.RobotProblem`.
        trajectory: a :class:`~detumbler.planning.trajectory.Trajectory` of it
            to animate, or ``None``.
        speed: animation speed-up over real time (> 0).
        fps: animation frames per second (> 0).
        eye: camera position in the world frame [m].
        target: the point the camera looks at [m].

    Returns:
        The page's HTML (plays in a browser with no server).

    Raises:
        InvalidInputError: ``speed`` or ``fps`` not > 0, or geometry meshcat
            cannot draw.
    """
    speed = positive("speed", speed)
    fps = positive("fps", fps)
    scene = _Scene(problem, eye, target)
    start = np.asarray(problem.start, dtype=float)
    moving = scene.draw("robot", start)
    scene.draw("start_pose", start, START_COLOUR)
    scene.draw("goal_pose", np.asarray(problem.goal, dtype=float), GOAL_COLOUR)
    scene.obstacles(start)
    if trajectory is not None:
        page_seconds = float(trajectory.duration) / speed
        frames = min(MAX_FRAMES, max(2, int(math.ceil(page_seconds * fps)) + 1))
        rate = (frames - 1) / page_seconds if page_seconds > 0 else fps
        q, _, _ = trajectory.sample(np.linspace(0.0, float(trajectory.duration), frames))
        anim = meshcat.animation.Animation(default_framerate=rate)
        for k, qk in enumerate(q):
            frame = anim.at_frame(scene.vis, k)
            for path, T in zip(moving, scene.placements(qk), strict=True):
                frame[path].set_transform(T)
        scene.vis.set_animation(anim, play=True, repetitions=1)
    return str(scene.recorder.get_scene())


def write_robot_page(path: str | Path, problem: Any, trajectory: Any = None, **kwargs: Any) -> Path:
    """Write :func:`robot_page_html` to ``path``, whole or not at all.

    Raises:
        InvalidInputError: an unwritable ``path`` or a file there that
            detumbler did not write (checked first), or see
            :func:`robot_page_html`.
    """
    check_page(path)
    return write_page(path, robot_page_html(problem, trajectory, **kwargs))
