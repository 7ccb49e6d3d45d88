"""meshcat viewer: the robot, its deployment motion and the planner's trees.

:class:`Viewer` draws the URDF's visual geometry (platform, panels, arm,
brush) with meshcat and keeps the scene in-process
(:class:`~detumbler.viewer.page.SceneRecorder`), so :meth:`Viewer.save_html`
writes one self-contained page with no server. ``Viewer(live=True)`` also
starts meshcat's server, listening on 127.0.0.1 only
(:class:`~detumbler.viewer.live_server.LiveServer`), and mirrors every command
to it.

The scene's top-level paths are its layers, each a switch in meshcat's
"Scene" controls: ``robot``, ``start_pose`` and ``goal_pose`` (translucent
ghosts), ``tip_path`` (the brush tip's path), ``obstacles``, ``trees``
(Bi-FMT* tree edges between brush-tip positions) and ``samples`` (sampled
states as brush-tip points). :mod:`~detumbler.viewer.plan_page` fills them from
a planning problem and the planner's result.

Importing this module imports meshcat; ``import detumbler`` does not.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import meshcat
import meshcat.animation
import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector, positive
from detumbler.errors import InvalidInputError
from detumbler.model.collision import Obstacle, obstacle_placement
from detumbler.model.robot import Robot, load_robot
from detumbler.output import check_page, write_page
from detumbler.params import STOWED
from detumbler.viewer.live_server import LiveServer
from detumbler.viewer.motion import TimedMotion, sample_arm, time_span
from detumbler.viewer.page import SceneRecorder
from detumbler.viewer.scene import (
    BACKGROUND,
    CAMERA_EYE,
    CAMERA_TARGET,
    GOAL_COLOUR,
    OBSTACLE_COLOUR,
    RGBA,
    SAMPLE_COLOUR,
    START_COLOUR,
    TIP_PATH_COLOUR,
    TREE_COLOURS,
    camera_position,
    obstacle_geometry,
    phong,
    points,
    polyline,
    segments,
    shape_geometry,
)

log = logging.getLogger(__name__)

LAYERS = ("robot", "start_pose", "goal_pose", "tip_path", "obstacles", "trees", "samples")
"""Top-level scene paths, one switch each in meshcat's controls."""

MAX_FRAMES = 3600
"""Most animation frames in one page; a longer animation gets a lower frame rate."""
MAX_FPS = 1000.0
"""Highest frame rate a page's animation may ask for [1/s]."""
MAX_PAGE_SECONDS = 1e7
"""Longest animation a page plays [s] (about 116 days of page time)."""
TIP_PATH_POINTS = 400
"""Points of the brush-tip path drawn for a played motion."""


class Viewer:
    """The robot in meshcat, as a live view and as a self-contained page.

    Args:
        robot: the robot to draw (default: :func:`~detumbler.model.robot.load_robot`).
        live: also start meshcat's server, on 127.0.0.1 only; its address is
            :attr:`url`. :meth:`close` stops it (it also stops when this
            process ends).
        eye: camera position in the platform frame [m].
        target: point the camera looks at and orbits [m].

    Attributes:
        robot: the :class:`~detumbler.model.robot.Robot` drawn.
        vis: the ``meshcat.Visualizer`` (its window records the scene) for
            drawing anything else.
        duration: length of the page's animation [s]; 0 before :meth:`play`.

    Raises:
        InvalidInputError: the robot's visual model holds a shape that cannot be drawn.
        DetumblerError: ``live`` and meshcat's server did not start.
    """

    def __init__(
        self,
        robot: Robot | None = None,
        *,
        live: bool = False,
        eye: Sequence[float] = CAMERA_EYE,
        target: Sequence[float] = CAMERA_TARGET,
    ) -> None:
        import pinocchio as pin

        self.robot = robot if robot is not None else load_robot()
        # Reused by every placement update (one per animation frame).
        self._geom_data = pin.GeometryData(self.robot.visual_model)
        self._server: LiveServer | None = None
        self._live: meshcat.visualizer.ViewerWindow | None = None
        self._recorder = SceneRecorder(forward=None)
        self.vis = meshcat.Visualizer(window=self._recorder)
        self.duration = 0.0
        self._layers: set[str] = set()
        self._scene_T = np.eye(4)
        try:
            if live:
                self._server = LiveServer()
                # meshcat prints the URL itself; the library leaves printing to the CLI.
                with contextlib.redirect_stdout(io.StringIO()):
                    self._live = meshcat.visualizer.ViewerWindow(
                        zmq_url=self._server.zmq_url, start_server=False, server_args=[]
                    )
                self._recorder.forward = self._live
            self._setup_scene(eye, target)
            self._moving = self._load_robot("robot", None)
            self.show(STOWED)
        except BaseException:
            # Nobody else holds this viewer yet, so nobody else could stop its server.
            self.close()
            raise

    # -- scene set-up -------------------------------------------------------

    def _setup_scene(self, eye: Sequence[float], target: Sequence[float]) -> None:
        vis = self.vis
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
        vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
        self.set_camera(eye, target)

    def set_camera(self, eye: Sequence[float], target: Sequence[float]) -> None:
        """Place the camera at ``eye`` looking at ``target`` (platform frame) [m].

        meshcat 0.3.2's camera always looks at and orbits the scene origin, so
        the layers are shifted by ``-target`` instead of moving the camera's target.
        """
        self._scene_T = np.eye(4)
        self._scene_T[:3, 3] = -np.asarray(as_vector("target", target, 3))
        as_vector("eye", eye, 3)
        # Pinocchio's setCameraPosition fails with meshcat 0.3.2 (DESIGN.md).
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", camera_position(eye, target)
        )
        for name in self._layers:
            self.vis[f"/{name}"].set_transform(self._scene_T)

    def _layer(self, name: str, clear: bool = False) -> meshcat.Visualizer:
        """The top-level node of layer ``name``, placed in the camera's frame."""
        node = self.vis[f"/{name}"]
        if clear:
            node.delete()
        node.set_transform(self._scene_T)
        self._layers.add(name)
        return node

    def _load_robot(self, layer: str, rgba: RGBA | None) -> list[tuple[str, int]]:
        """Add the visual geometry under ``layer``; return (path, geometry id) of moving parts.

        With ``rgba`` every part gets that colour and only the arm is drawn
        (a ghost); otherwise the URDF's colours are used.
        """
        moving: list[tuple[str, int]] = []
        self._layer(layer, clear=True)
        fixed_base = self.robot.base == "fixed"
        for gid, obj in enumerate(self.robot.visual_model.geometryObjects):
            attached_to_base = fixed_base and obj.parentJoint == 0
            if rgba is not None and attached_to_base:
                continue
            path = f"/{layer}/{obj.name}"
            colour = rgba if rgba is not None else tuple(float(c) for c in obj.meshColor)
            self.vis[path].set_object(shape_geometry(obj.geometry, obj.name), phong(colour))
            if not attached_to_base:
                moving.append((path, gid))
            else:
                self.vis[path].set_transform(obj.placement.homogeneous)
        return moving

    # -- configurations -----------------------------------------------------

    def _placements(self, q: ArrayLike) -> list[NDArray[np.float64]]:
        """Homogeneous transforms ``(4, 4)`` [m] of every visual geometry at ``q`` [rad]."""
        return self.robot.geometry_placements(q, self.robot.visual_model, self._geom_data)

    def show(self, q: ArrayLike) -> None:
        """Put the robot at ``q``: six arm angles [rad] (three: wrist locked, eq. 26).

        Raises:
            InvalidInputError: wrong length or non-finite entries.
        """
        oMg = self._placements(q)
        for path, gid in self._moving:
            self.vis[path].set_transform(oMg[gid])

    # -- layers ---------------------------------------------------------------

    def add_ghost(self, layer: str, q: ArrayLike, rgba: RGBA) -> None:
        """Draw the arm at ``q`` [rad] as a translucent copy under top-level ``layer``."""
        oMg = self._placements(q)
        for path, gid in self._load_robot(layer, rgba):
            self.vis[path].set_transform(oMg[gid])

    def add_start_goal(self, start: ArrayLike, goal: ArrayLike) -> None:
        """Ghosts of the start (green) and goal (violet) poses [rad]."""
        self.add_ghost("start_pose", start, START_COLOUR)
        self.add_ghost("goal_pose", goal, GOAL_COLOUR)

    def add_obstacles(self, obstacles: Sequence[Obstacle]) -> None:
        """Draw the problem's obstacles (platform frame) in translucent red."""
        self._layer("obstacles", clear=True)
        for i, ob in enumerate(obstacles):
            path = f"/obstacles/{i}_{type(ob).__name__.lower()}"
            self.vis[path].set_object(obstacle_geometry(ob), phong(OBSTACLE_COLOUR))
            self.vis[path].set_transform(np.asarray(obstacle_placement(ob).homogeneous))

    def add_tip_path(self, Q: ArrayLike) -> NDArray[np.float64]:
        """Draw the brush tip's path through configurations ``Q`` ``(n, 6)`` [rad].

        Returns:
            The tip positions, ``(n, 3)`` [m].
        """
        tips = self.robot.tip_positions(Q)
        self._layer("tip_path").set_object(polyline(tips, TIP_PATH_COLOUR))
        return tips

    def add_trees(
        self,
        samples: ArrayLike,
        parents: ArrayLike,
        to_full: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        visible: bool = False,
    ) -> int:
        """Draw planner trees as segments between brush-tip positions.

        Args:
            samples: ``(n, d)`` tree nodes in the planning space [rad].
            parents: ``(trees, n)`` or ``(n,)`` parent index of each node, -1 for none.
            to_full: maps ``(n, d)`` to ``(n, 6)`` arm angles (a problem's
                ``to_full``); default: the wrist is locked for ``d = 3``.
            visible: whether the layer starts switched on.

        Returns:
            The number of edges drawn.

        Raises:
            InvalidInputError: shapes or indices that do not fit together.
        """
        X = np.atleast_2d(np.asarray(samples, dtype=float))
        P = np.atleast_2d(np.asarray(parents))
        if P.shape[-1] != X.shape[0] or not np.issubdtype(P.dtype, np.integer):
            raise InvalidInputError(
                f"parents must be integer indices of shape (trees, {X.shape[0]}) to match "
                f"{X.shape[0]} samples, got {P.shape} {P.dtype}"
            )
        if np.any(P >= X.shape[0]) or np.any(P < -1):
            raise InvalidInputError(f"parent indices must lie in -1..{X.shape[0] - 1}")
        tips = self.robot.tip_positions(X if to_full is None else to_full(X))
        layer = self._layer("trees", clear=True)
        count = 0
        for k, row in enumerate(P):
            child = np.flatnonzero(row >= 0)
            if child.size == 0:
                continue
            colour = TREE_COLOURS[k % len(TREE_COLOURS)]
            self.vis[f"/trees/tree_{k}"].set_object(segments(tips[row[child]], tips[child], colour))
            count += int(child.size)
        layer.set_property("visible", bool(visible))
        return count

    def add_samples(
        self,
        samples: ArrayLike,
        to_full: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        visible: bool = False,
    ) -> None:
        """Draw sampled states ``(n, d)`` [rad] as points at their brush-tip positions.

        ``to_full`` and ``visible`` as for :meth:`add_trees`.
        """
        X = np.atleast_2d(np.asarray(samples, dtype=float))
        tips = self.robot.tip_positions(X if to_full is None else to_full(X))
        layer = self._layer("samples")
        layer.set_object(points(tips, SAMPLE_COLOUR))
        layer.set_property("visible", bool(visible))

    # -- animation ------------------------------------------------------------

    def play(
        self,
        trajectory: TimedMotion,
        speed: float = 10.0,
        fps: float = 30.0,
        base_attitude: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    ) -> float:
        """Animate a motion ``speed`` times faster than real time and draw the tip's path.

        Args:
            trajectory: a :class:`~detumbler.viewer.motion.JointMotion`, or any object
                with ``duration`` [s] and ``sample(t)`` returning joint angles
                (or a tuple starting with them) for an array of times (a
                :class:`detumbler.planning.trajectory.Trajectory`; see
                :class:`~detumbler.viewer.motion.TimedMotion`); 3 angles per row
                are (q1, q2, q3) with the wrist locked, eq. (26).
            speed: speed-up over real time (> 0): the page shows
                ``duration / speed`` seconds.
            fps: frames per second of the page's animation (> 0).
            base_attitude: floating robot only: times ``(m,)`` [s] -> platform
                attitude quaternions ``(m, 4)`` ``(x, y, z, w)``, e.g.
                :meth:`detumbler.dynamics.attitude.PlatformAttitude.sample`:
                the platform (and the arm on it) turns with it. Its
                translation is not shown; the tip path stays in the
                platform's initial frame.

        Returns:
            The animation's length on the page [s].

        Raises:
            InvalidInputError: ``speed`` or ``fps`` not > 0, ``fps`` above
            :data:`MAX_FPS`, an animation longer than :data:`MAX_PAGE_SECONDS`, or a trajectory
                that does not give six (or three) joint angles per time.
        """
        speed = positive("speed", speed)
        fps = positive("fps", fps)
        if fps > MAX_FPS:
            raise InvalidInputError(f"fps must be in (0, {MAX_FPS:g}], got {fps:g}")
        start, duration = time_span(trajectory)
        page_seconds = duration / speed
        if not page_seconds <= MAX_PAGE_SECONDS:
            raise InvalidInputError(
                f"speed {speed:g} would make the {duration:g} s motion last {page_seconds:.3g} s "
                f"on the page; the most is {MAX_PAGE_SECONDS:g} s: give a speed of at least "
                f"{duration / MAX_PAGE_SECONDS:.3g}"
            )
        frames = min(MAX_FRAMES, max(2, int(math.ceil(page_seconds * fps)) + 1))
        if page_seconds > 0.0:
            # Whole frames, and a rate that makes them last exactly page_seconds.
            fps = (frames - 1) / page_seconds
        if frames == MAX_FRAMES:
            log.info("animation limited to %d frames (%.3g fps)", frames, fps)
        ts = start + np.linspace(0.0, duration, frames)
        Q = sample_arm(trajectory, ts)
        poses = self._base_poses(base_attitude, ts)
        anim = meshcat.animation.Animation(default_framerate=fps)
        for k, q in enumerate(Q):
            oMg = self._placements(q if poses is None else np.concatenate([poses[k], q]))
            frame = anim.at_frame(self.vis, k)
            for path, gid in self._moving:
                frame[path].set_transform(oMg[gid])
        self.show(Q[0])
        self.add_tip_path(
            sample_arm(trajectory, start + np.linspace(0.0, duration, TIP_PATH_POINTS))
        )
        self.vis.set_animation(anim, play=True, repetitions=1)
        self.duration = (frames - 1) / fps
        return self.duration

    def _base_poses(
        self,
        base_attitude: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None,
        ts: NDArray[np.float64],
    ) -> NDArray[np.float64] | None:
        """Free-flyer poses ``(m, 7)`` (origin, attitude) for :meth:`play`, or ``None``."""
        if base_attitude is None:
            return None
        if self.robot.base != "floating":
            raise InvalidInputError(
                "base_attitude needs a floating robot: Viewer(load_robot('floating'))"
            )
        quats = np.asarray(base_attitude(ts), dtype=float)
        if quats.shape != (ts.shape[0], 4) or not np.all(np.isfinite(quats)):
            raise InvalidInputError(
                f"base_attitude must give finite ({ts.shape[0]}, 4) quaternions, got {quats.shape}"
            )
        quats = quats / np.linalg.norm(quats, axis=1, keepdims=True)
        return np.concatenate([np.zeros((ts.shape[0], 3)), quats], axis=1)

    # -- output ---------------------------------------------------------------

    @property
    def url(self) -> str | None:
        """Address of the live meshcat server (127.0.0.1), ``None`` when not live."""
        return None if self._live is None else str(self._live.web_url)

    def html(self) -> str:
        """The scene as one self-contained page (scripts, geometry and animation inlined).

        Open ``page.html#t=SECONDS`` to hold the animation at that page time.
        """
        return self._recorder.get_scene()

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`html` to ``path``, whole or not at all.

        An existing file is replaced only when it is a page detumbler wrote
        (its generator tag, :data:`detumbler.output.PAGE_SIGNATURE`).

        Returns:
            The path written.

        Raises:
            InvalidInputError: the path cannot be written, or is a file
                detumbler did not write.
        """
        check_page(path)
        return write_page(path, self.html())

    def close(self) -> None:
        """Stop the live server, if any, and wait until its process has exited.

        The page (:meth:`html`) stays available; closing twice is harmless.
        """
        self._recorder.forward = None
        if self._live is not None:
            # linger=0: a message the server never took must not block the exit.
            self._live.zmq_socket.close(linger=0)
            self._live = None
        if self._server is not None:
            self._server.close()
            self._server = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
