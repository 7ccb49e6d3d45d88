"""A planning problem for any URDF arm: bounds, coal validity, motions, limits.

:class:`RobotProblem` satisfies :class:`~detumbler.protocol.PlanningProblem`
like :class:`~detumbler.planning.problem.DeploymentProblem`, so the planners
(:class:`~detumbler.planning.bifmt.BiFMTStar`, ``FMTStar``, OMPL's through
``detumbler_ompl``), :func:`~detumbler.planning.trajectory.time_path` and the
benchmark take it as they are. The planning state is the vector of the chosen
active joints (one coordinate each: an angle [rad] or a displacement [m]); the
other joints are held at fixed values.

Validity of a state: inside the joint limits, and no collision between the
geometry pairs of the collision model (self-collision on every pair of
geometries on different bodies, minus the SRDF's disabled link pairs, see
:mod:`detumbler.model.urdf_model`) nor between the robot and the obstacles.
The checks go through the same stack as our robot's: a
:class:`~detumbler.model.collision.CollisionChecker` on the model, which uses
the compiled kernel where every joint is revolute, every checked object a
sphere, capsule, cylinder or box and the padding zero (motions then stop at
their first colliding state, in one call), and coal through
``pin.computeCollisions`` otherwise. The space and the query come from
:class:`~detumbler.planning.box_problem.BoxProblem`.

Continuous joints (no limits; Pinocchio stores them as (cos, sin)) are planned
as an angle bounded to [-pi, pi]: the core has no wrap-around metric yet, so a
path from 3 rad to -3 rad goes the long way round.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_state, as_states, as_vector, positive
from detumbler.errors import InvalidInputError, InvalidStateError, ModelError
from detumbler.model.collision import Box, CollisionChecker, Cylinder, Sphere
from detumbler.model.segments import Segments
from detumbler.model.urdf_check import MAX_MESH_BYTES
from detumbler.model.urdf_model import (
    ROBOT_DATA,
    UrdfModels,
    load_urdf_models,
    robot_data_files,
    srdf_pose,
)
from detumbler.planning.box_problem import BoxProblem
from detumbler.planning.problem import DEFAULT_RESOLUTION

__all__ = ["DEFAULT_ACCELERATION", "Mesh", "RobotObstacle", "RobotProblem"]

#: Joint acceleration limit used when none is given [rad/s^2 or m/s^2]; URDF has
#: no acceleration limits, and MoveIt's time parameterisation takes 1.0 likewise.
DEFAULT_ACCELERATION = 1.0


@dataclass(frozen=True)
class Mesh:
    """Mesh obstacle (STL, DAE, OBJ: anything coal's loader reads).

    Attributes:
        path: the mesh file.
        position: origin [m].
        rpy: roll, pitch, yaw [rad].
        scale: scale along x, y, z.
    """

    path: str | Path
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        if not Path(self.path).is_file():
            raise InvalidInputError(f"Mesh obstacle file not found: {self.path}")
        size = Path(self.path).stat().st_size
        if size > MAX_MESH_BYTES:
            raise InvalidInputError(
                f"Mesh obstacle {self.path} is {size / 2**20:.1f} MiB; at most "
                f"{MAX_MESH_BYTES // 2**20} MiB is loaded"
            )
        as_vector("Mesh.position", self.position, 3)
        as_vector("Mesh.rpy", self.rpy, 3)
        for s in as_vector("Mesh.scale", self.scale, 3):
            positive("Mesh.scale entries", s)

    def shape(self) -> Any:
        """The coal BVH model."""
        import coal

        loader = coal.MeshLoader()
        return loader.load(str(self.path), np.asarray(self.scale, dtype=float))


RobotObstacle = Box | Sphere | Cylinder | Mesh


@dataclass(frozen=True)
class _Joint:
    name: str
    idx_q: int
    idx_v: int
    continuous: bool


def _placement(obstacle: RobotObstacle) -> Any:
    import pinocchio as pin

    R = pin.rpy.rpyToMatrix(*map(float, obstacle.rpy))
    return pin.SE3(R, np.asarray(obstacle.position, dtype=float))


class RobotProblem(BoxProblem):
    """Single-query planning problem of a URDF arm over chosen joints (PlanningProblem).

    Build one with :meth:`from_urdf` or :meth:`from_robot_data`.

    Attributes:
        start: start state, ``(dim,)`` [rad or m].
        goal: goal state, ``(dim,)``.
        lower: lower bounds, ``(dim,)``: the URDF's joint limits.
        upper: upper bounds, ``(dim,)``.
        dim: number of active joints.
        joints: names of the active joints, in state order.
        velocity_limits: ``(dim,)`` the URDF's ``velocity`` limits;
            :func:`~detumbler.planning.trajectory.time_path` uses them by default.
        acceleration_limits: ``(dim,)`` accelerations (given, or
            :data:`DEFAULT_ACCELERATION`).
        effort_limits: ``(dim,)`` the URDF's ``effort`` limits [N m or N].
        resolution: largest step between states checked along a motion.
        padding: collision margin [m]: geometries closer than this collide.
        obstacles: the obstacles, placed in :attr:`obstacle_frame`.
        obstacle_frame: name of the frame the obstacles are placed in.
        model: the ``pin.Model``; ``collision_model`` / ``visual_model`` its
            ``pin.GeometryModel`` s (robot and obstacles, pairs set; visual:
            the robot's); ``robot_collision_model`` the robot's alone.
        q_hold: the full configuration ``(nq,)`` the held joints take.
        validity: ``"collision"``.
        checker: the :class:`~detumbler.model.collision.CollisionChecker`
            of :attr:`collision_model`.
        collision_backend: its backend, ``"kernel"`` or ``"coal"``.
        tolerance: 0: the joint limits hold exactly.
    """

    validity = "collision"

    def __init__(
        self,
        models: UrdfModels,
        *,
        joints: Sequence[str] | None = None,
        hold: Mapping[str, float] | None = None,
        obstacles: Sequence[RobotObstacle] = (),
        obstacle_frame: str | None = None,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        padding: float = 0.0,
        resolution: float = DEFAULT_RESOLUTION,
        acceleration_limits: ArrayLike | None = None,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        collision_backend: str = "auto",
    ) -> None:
        """Set up a problem on loaded models (see :meth:`from_urdf` for the arguments).

        Raises:
            InvalidInputError: unknown joint names (the message lists the
                model's joints), a joint with more than one coordinate, bad
                shapes or values.
            InvalidStateError: start or goal outside the limits or in
                collision (the message names the colliding pair).
            ModelError: a prismatic joint without limits.
        """
        import pinocchio as pin

        self._pin = pin
        self.urdf = models.urdf
        self.srdf = models.srdf
        self.package_dirs = models.package_dirs
        self._xml = models.xml
        self.model = model = models.model
        model.gravity.linear[:] = as_vector("gravity", gravity, 3)
        step = positive("resolution", resolution)
        pad = float(padding)
        if not math.isfinite(pad) or pad < 0.0:
            raise InvalidInputError(f"padding must be a finite number >= 0 [m], got {padding!r}")
        self.padding = pad
        self._joints = self._active(model, joints)
        self.joints = tuple(j.name for j in self._joints)
        self.dim = len(self._joints)  # _bounds reads it
        self.q_hold = self._hold(model, hold)
        self._set_box(*self._bounds(model), 0.0, step)
        v_idx = [j.idx_v for j in self._joints]
        self.velocity_limits = np.asarray(model.velocityLimit, dtype=float)[v_idx].copy()
        self.effort_limits = np.asarray(model.effortLimit, dtype=float)[v_idx].copy()
        if acceleration_limits is None:
            self.acceleration_limits = np.full(self.dim, DEFAULT_ACCELERATION)
        else:
            acc = as_vector("acceleration_limits", acceleration_limits, self.dim)
            for a in acc:
                positive("acceleration_limits entries", a)
            self.acceleration_limits = acc
        self.obstacles = tuple(obstacles)
        self.obstacle_frame = obstacle_frame or model.frames[0].name
        self.collision_model = self._with_obstacles(models.collision_model)
        self.visual_model = models.visual_model
        self.robot_collision_model = models.collision_model
        self.checker = CollisionChecker.for_geometry(
            model, self.collision_model, self.padding, collision_backend
        )
        self.collision_backend = self.checker.backend
        # Bounds of the full configuration, for the kernel's segments (held joints free).
        self._full_lo = np.full(model.nq, -np.inf)
        self._full_hi = np.full(model.nq, np.inf)
        q_idx = [j.idx_q for j in self._joints]
        self._full_lo[q_idx], self._full_hi[q_idx] = self.lower, self.upper
        self._floating: Any = None
        held = self._held_state()
        start_q = held if start is None else as_vector("start", start, self.dim)
        self._set_query(start_q, start_q.copy() if goal is None else goal)

    # construction -------------------------------------------------------

    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        srdf: str | Path | None = None,
        *,
        package_dirs: Sequence[str | Path] = (),
        joints: Sequence[str] | None = None,
        hold: Mapping[str, float] | None = None,
        base_frame: str | None = None,
        obstacles: Sequence[RobotObstacle] = (),
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        padding: float = 0.0,
        resolution: float = DEFAULT_RESOLUTION,
        acceleration_limits: ArrayLike | None = None,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        collision_backend: str = "auto",
    ) -> RobotProblem:
        """A problem for the arm of a URDF.

        Args:
            urdf: the URDF file.
            srdf: its SRDF: ``disable_collisions`` honoured pair by pair.
            package_dirs: folders holding the packages of ``package://`` mesh
                URIs (``ROS_PACKAGE_PATH``'s are searched after them); meshes
                must lie inside these folders or the URDF's own.
            joints: the active (planned) joints; default every joint with one
                coordinate (revolute, prismatic, continuous).
            hold: values of the other joints (default 0, clipped into their
                limits); a continuous joint's angle [rad].
            base_frame: the frame obstacles are placed in (default the world).
            obstacles: ``Box``, ``Sphere``, ``Cylinder`` or :class:`Mesh`
                obstacles in ``base_frame``.
            start: start state ``(dim,)``; default the active joints' values
                in ``hold`` (0 when not given), clipped into the limits.
            goal: goal state ``(dim,)``; default the start.
            padding: collision margin [m], >= 0.
            resolution: motion-check step, > 0 (the norm of the step in state
                space; rad for revolute joints).
            acceleration_limits: ``(dim,)`` joint acceleration limits;
                default :data:`DEFAULT_ACCELERATION` each.
            gravity: gravity in the world frame [m/s^2], for torques.
            collision_backend: ``"auto"`` (the compiled kernel where it can
                check the model: revolute joints, primitive geometry, zero
                padding; else coal), ``"kernel"`` or ``"coal"``; both give
                coal's answer (:mod:`detumbler.model.collision`).

        Returns:
            A :class:`RobotProblem`.

        Raises:
            ModelError: see :func:`~detumbler.model.urdf_model.load_urdf_models`.
            InvalidInputError: see the constructor.
            InvalidStateError: see the constructor.
        """
        models = load_urdf_models(urdf, srdf, package_dirs)
        return cls(
            models,
            joints=joints,
            hold=hold,
            obstacles=obstacles,
            obstacle_frame=base_frame,
            start=start,
            goal=goal,
            padding=padding,
            resolution=resolution,
            acceleration_limits=acceleration_limits,
            gravity=gravity,
            collision_backend=collision_backend,
        )

    @classmethod
    def from_robot_data(cls, name: str, **kwargs: Any) -> RobotProblem:
        """A problem for an example-robot-data arm, with its SRDF.

        Args:
            name: the loader name, one of :data:`~detumbler.model.urdf_model.ROBOT_DATA`
                (``"panda"``, ``"ur5"``, ...).
            **kwargs: :meth:`from_urdf` keywords; ``joints`` defaults to the
                arm's joints (the Panda's fingers are held, at the SRDF's
                ``default`` pose when it has one).

        Returns:
            A :class:`RobotProblem`.

        Raises:
            InvalidInputError: an unknown name (the message lists the known).
            ModelError: example-robot-data is not installed.
        """
        urdf, srdf, share = robot_data_files(name)
        entry = ROBOT_DATA[name]
        kwargs.setdefault("joints", entry.joints)
        if entry.pose and "hold" not in kwargs:
            kwargs["hold"] = srdf_pose(srdf, entry.pose)
        dirs = [share, *kwargs.pop("package_dirs", ())]
        return cls.from_urdf(urdf, srdf, package_dirs=dirs, **kwargs)

    @staticmethod
    def _active(model: Any, joints: Sequence[str] | None) -> list[_Joint]:
        names = list(model.names)[1:]
        if joints is None:
            joints = [n for n in names if model.joints[model.getJointId(n)].nv == 1]
        if isinstance(joints, str):
            raise InvalidInputError(
                f"joints must be a sequence of names, got the string {joints!r}"
            )
        out = []
        for name in joints:
            if name not in names:
                raise InvalidInputError(f"unknown joint {name!r}; the model's joints: {names}")
            jm = model.joints[model.getJointId(name)]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise InvalidInputError(
                    f"joint {name!r} ({jm.shortname()}) has {jm.nv} velocities; "
                    "only one-coordinate joints (revolute, prismatic, continuous) can be planned"
                )
            out.append(_Joint(str(name), jm.idx_q, jm.idx_v, jm.nq == 2))
        if len({j.name for j in out}) != len(out) or not out:
            raise InvalidInputError(f"joints must be distinct names, at least one; got {joints}")
        return out

    def _hold(self, model: Any, hold: Mapping[str, float] | None) -> NDArray[np.float64]:
        pin = self._pin
        q = np.asarray(pin.neutral(model), dtype=float).copy()
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        for i in range(1, model.njoints):
            jm = model.joints[i]
            if jm.nq == 1 and math.isfinite(lo[jm.idx_q]) and lo[jm.idx_q] > -1e100:
                q[jm.idx_q] = min(max(0.0, lo[jm.idx_q]), hi[jm.idx_q])
        names = list(model.names)
        for name, value in (hold or {}).items():
            if name not in names:
                raise InvalidInputError(
                    f"hold: unknown joint {name!r}; the model's joints: {names}"
                )
            jm = model.joints[model.getJointId(name)]
            if jm.nq == 2:
                q[jm.idx_q : jm.idx_q + 2] = (math.cos(value), math.sin(value))
            elif jm.nq == 1:
                q[jm.idx_q] = float(value)
            else:
                raise InvalidInputError(f"hold: joint {name!r} has {jm.nq} coordinates, not one")
        return q

    def _bounds(self, model: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lo = np.empty(self.dim)
        hi = np.empty(self.dim)
        for k, j in enumerate(self._joints):
            if j.continuous:  # no wrap-around metric in the core: bound to one turn
                lo[k], hi[k] = -math.pi, math.pi
                continue
            a = float(model.lowerPositionLimit[j.idx_q])
            b = float(model.upperPositionLimit[j.idx_q])
            if not (math.isfinite(a) and math.isfinite(b) and abs(a) < 1e100 and abs(b) < 1e100):
                raise ModelError(f"joint {j.name!r} has no finite <limit lower upper> in the URDF")
            if not a < b:
                raise ModelError(f"joint {j.name!r} has limits lower {a} >= upper {b}")
            lo[k], hi[k] = a, b
        return lo, hi

    def _with_obstacles(self, collision_model: Any) -> Any:
        pin = self._pin
        model = self.model
        gmodel = collision_model.copy()
        if not self.obstacles:
            return gmodel
        frames = [f.name for f in model.frames]
        if not model.existFrame(self.obstacle_frame):
            raise InvalidInputError(
                f"unknown base_frame {self.obstacle_frame!r}; the model's frames: {frames}"
            )
        fid = model.getFrameId(self.obstacle_frame)
        frame = model.frames[fid]
        robot = list(range(len(gmodel.geometryObjects)))
        parents = [g.parentJoint for g in gmodel.geometryObjects]
        for k, obstacle in enumerate(self.obstacles):
            if not isinstance(obstacle, (Box, Sphere, Cylinder, Mesh)):
                raise InvalidInputError(
                    f"obstacle {k} must be a Box, Sphere, Cylinder or Mesh, got {obstacle!r}"
                )
            placement = frame.placement * _placement(obstacle)
            geom = pin.GeometryObject(
                f"obstacle_{k}", frame.parentJoint, fid, placement, obstacle.shape()
            )
            index = gmodel.addGeometryObject(geom)
            for a in robot:
                if parents[a] != frame.parentJoint:
                    gmodel.addCollisionPair(pin.CollisionPair(a, index))
        return gmodel

    def _held_state(self) -> NDArray[np.float64]:
        """The active joints' values in :attr:`q_hold`, clipped into the limits."""
        q = self.q_hold
        out = np.array(
            [
                math.atan2(q[j.idx_q + 1], q[j.idx_q]) if j.continuous else q[j.idx_q]
                for j in self._joints
            ]
        )
        return np.clip(out, self.lower, self.upper)

    # the planning protocol ---------------------------------------------

    def to_full(self, Q: ArrayLike) -> NDArray[np.float64]:
        """Full Pinocchio configurations ``(n, nq)`` of states ``(n, dim)`` (held joints filled).

        Raises:
            InvalidInputError: ``Q`` is not ``(n, dim)`` or ``(dim,)``.
        """
        Qm = as_states("Q", Q, self.dim, single=True)
        full = np.tile(self.q_hold, (Qm.shape[0], 1))
        for k, j in enumerate(self._joints):
            if j.continuous:
                full[:, j.idx_q] = np.cos(Qm[:, k])
                full[:, j.idx_q + 1] = np.sin(Qm[:, k])
            else:
                full[:, j.idx_q] = Qm[:, k]
        return full

    def to_velocity(self, V: ArrayLike) -> NDArray[np.float64]:
        """Full Pinocchio velocities ``(n, nv)`` of state rates ``(n, dim)``; held joints rest."""
        Vm = as_states("V", V, self.dim, single=True)
        full = np.zeros((Vm.shape[0], self.model.nv))
        full[:, [j.idx_v for j in self._joints]] = Vm
        return full

    def floating_model(self) -> Any:
        """The robot on a free-flyer root (``pin.Model``, no gravity), built once.

        Its configuration is the free flyer's 7 entries, then :attr:`model`'s;
        its velocity the 6 base ones, then :attr:`model`'s.

        Raises:
            ModelError: the URDF has a root joint of its own (a floating robot).
        """
        if self._floating is None:
            pin = self._pin
            root = pin.JointModelFreeFlyer()
            if self._xml:  # the text checked and loaded, not the file as it is now
                fm = pin.buildModelFromXML(self._xml, root)
            else:
                fm = pin.buildModelFromUrdf(str(self.urdf), root)
            if fm.nq != self.model.nq + 7 or fm.nv != self.model.nv + 6:
                raise ModelError(f"cannot put {self.urdf} on a free-flyer root")
            fm.gravity.linear[:] = 0.0
            self._floating = fm
        return self._floating

    @property
    def v_indices(self) -> list[int]:
        """Indices of the active joints in Pinocchio's velocity vector."""
        return [j.idx_v for j in self._joints]

    @property
    def checks(self) -> int:
        """States checked for collision so far (shared with copies by :meth:`with_query`)."""
        return self.checker.checks

    def _states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Within the limits and collision-free, for each checked row of ``(n, dim)``."""
        ok = self._in_limits(Q)
        idx = np.flatnonzero(ok)
        if idx.size:
            ok[idx] = self.checker.states_free(self.to_full(Q[idx]))
        return ok

    def _in_limits(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok: NDArray[np.bool_] = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        return ok

    def _state_free(self, q: Sequence[float]) -> bool:
        return self.checker.state_free(self.to_full(np.asarray(q, dtype=float))[0])

    def _segments_free(self, segments: Segments) -> NDArray[np.bool_]:
        """The kernel's segment check where it checks the model, else the states coarse to fine.

        With the kernel every joint is revolute, so a full configuration is
        the state's coordinates among held values: interpolating the full
        ends gives the full configurations of the interpolated states.
        """
        if self.checker.kernel is None:
            return super()._segments_free(segments)
        return self.checker.segments_free(
            segments.map_ends(self.to_full), self._full_lo, self._full_hi
        )

    # diagnostics --------------------------------------------------------

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """Names of the geometry pairs in collision at state ``q`` ``(dim,)``."""
        return self.checker.colliding_pairs(self.to_full(as_state("q", q, self.dim))[0])

    def _check_state(self, name: str, q: NDArray[np.float64]) -> None:
        for k, j in enumerate(self._joints):
            if not self.lower[k] <= q[k] <= self.upper[k]:
                raise InvalidStateError(
                    name,
                    f"the limits {self.lower[k]:.6g} <= {j.name} <= {self.upper[k]:.6g}",
                    f"{j.name} = {q[k]:.6g}",
                )
        pairs = self.colliding_pairs(q)
        if pairs:
            shown = ", ".join(f"{a} - {b}" for a, b in pairs[:5])
            more = f" and {len(pairs) - 5} more" if len(pairs) > 5 else ""
            raise InvalidStateError(name, "collision-free", f"colliding pairs {shown}{more}")

    def __repr__(self) -> str:
        return (
            f"RobotProblem({self.urdf.name!r}, joints={list(self.joints)}, "
            f"obstacles={len(self.obstacles)}, start={self.start.tolist()}, "
            f"goal={self.goal.tolist()})"
        )
