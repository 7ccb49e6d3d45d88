"""detumbler: model, plan and check the arm deployment of a space detumbling robot.

The public names below are loaded on first use, so ``import detumbler`` stays
cheap and never imports ompl or meshcat.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from detumbler.exports import lazy_exports

if TYPE_CHECKING:  # the types mypy and IDEs see; at run time names load on first use
    from detumbler.dynamics.attitude import PlatformAttitude, platform_attitude
    from detumbler.dynamics.lagrangian import LagrangianArm
    from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm
    from detumbler.dynamics.loads import joint_torques, trajectory_loads
    from detumbler.dynamics.simulation import SimulationResult, simulate
    from detumbler.errors import (
        BenchmarkError,
        BrowserError,
        DetumblerError,
        InvalidGoalError,
        InvalidInputError,
        InvalidStartError,
        InvalidStateError,
        ModelError,
        PlanningError,
        PlanningInterrupted,
        SimulationError,
        TrajectoryError,
        UnrecognizedGoalError,
        UnsupportedObjectiveError,
        UnsupportedSettingError,
        UnsupportedSpaceError,
    )
    from detumbler.model.collision import Box, CollisionChecker, Cylinder, Sphere
    from detumbler.model.dh import DHChain, DHRow
    from detumbler.model.robot import Robot, load_robot
    from detumbler.params import PAPER_GOAL, PAPER_START, lock_wrist
    from detumbler.planning.bifmt import BiFMTOptions, BiFMTStar, FMTStar
    from detumbler.planning.objectives import JacobianTrace, PathLength, PlatformDisturbance
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.robot_problem import Mesh, RobotProblem
    from detumbler.planning.trajectory import Trajectory, time_path
    from detumbler.planning.validity import (
        AnalyticValidity,
        CollisionValidity,
        CustomValidity,
        Validity,
    )
    from detumbler.protocol import PlannerTrees, PlanningProblem, PlanResult, PlanStats, PlanStatus
    from detumbler.viewer.motion import JointMotion, load_motion, save_motion
    from detumbler.viewer.viewer import Viewer

__version__ = "0.1.0"

_EXPORTS = {
    "DetumblerError": "detumbler.errors",
    "InvalidInputError": "detumbler.errors",
    "InvalidStateError": "detumbler.errors",
    "ModelError": "detumbler.errors",
    "PlanningError": "detumbler.errors",
    "TrajectoryError": "detumbler.errors",
    "BenchmarkError": "detumbler.errors",
    "BrowserError": "detumbler.errors",
    "SimulationError": "detumbler.errors",
    "InvalidStartError": "detumbler.errors",
    "InvalidGoalError": "detumbler.errors",
    "UnrecognizedGoalError": "detumbler.errors",
    "PlanningInterrupted": "detumbler.errors",
    "UnsupportedSettingError": "detumbler.errors",
    "UnsupportedObjectiveError": "detumbler.errors",
    "UnsupportedSpaceError": "detumbler.errors",
    "PlanResult": "detumbler.protocol",
    "PlannerTrees": "detumbler.protocol",
    "PlanStats": "detumbler.protocol",
    "PlanStatus": "detumbler.protocol",
    "PlanningProblem": "detumbler.protocol",
    "DHRow": "detumbler.model.dh",
    "DHChain": "detumbler.model.dh",
    "Robot": "detumbler.model.robot",
    "load_robot": "detumbler.model.robot",
    "LagrangianArm": "detumbler.dynamics.lagrangian",
    "FloatingLagrangianArm": "detumbler.dynamics.lagrangian_floating",
    "simulate": "detumbler.dynamics.simulation",
    "SimulationResult": "detumbler.dynamics.simulation",
    "DeploymentProblem": "detumbler.planning.problem",
    "RobotProblem": "detumbler.planning.robot_problem",
    "Mesh": "detumbler.planning.robot_problem",
    "PAPER_GOAL": "detumbler.params",
    "PAPER_START": "detumbler.params",
    "lock_wrist": "detumbler.params",
    "CustomValidity": "detumbler.planning.validity",
    "CollisionValidity": "detumbler.planning.validity",
    "AnalyticValidity": "detumbler.planning.validity",
    "Validity": "detumbler.planning.validity",
    "Box": "detumbler.model.collision",
    "Sphere": "detumbler.model.collision",
    "Cylinder": "detumbler.model.collision",
    "CollisionChecker": "detumbler.model.collision",
    "BiFMTOptions": "detumbler.planning.bifmt",
    "BiFMTStar": "detumbler.planning.bifmt",
    "FMTStar": "detumbler.planning.bifmt",
    "Trajectory": "detumbler.planning.trajectory",
    "time_path": "detumbler.planning.trajectory",
    "trajectory_loads": "detumbler.dynamics.loads",
    "joint_torques": "detumbler.dynamics.loads",
    "PathLength": "detumbler.planning.objectives",
    "JacobianTrace": "detumbler.planning.objectives",
    "PlatformDisturbance": "detumbler.planning.objectives",
    "PlatformAttitude": "detumbler.dynamics.attitude",
    "platform_attitude": "detumbler.dynamics.attitude",
    "Viewer": "detumbler.viewer.viewer",
    "JointMotion": "detumbler.viewer.motion",
    "load_motion": "detumbler.viewer.motion",
    "save_motion": "detumbler.viewer.motion",
}

__all__ = [
    "AnalyticValidity",
    "BenchmarkError",
    "BiFMTOptions",
    "BiFMTStar",
    "Box",
    "BrowserError",
    "CollisionChecker",
    "CollisionValidity",
    "CustomValidity",
    "Cylinder",
    "DHChain",
    "DHRow",
    "DeploymentProblem",
    "DetumblerError",
    "FMTStar",
    "FloatingLagrangianArm",
    "InvalidGoalError",
    "InvalidInputError",
    "InvalidStartError",
    "InvalidStateError",
    "JacobianTrace",
    "JointMotion",
    "LagrangianArm",
    "Mesh",
    "ModelError",
    "PAPER_GOAL",
    "PAPER_START",
    "PathLength",
    "PlanResult",
    "PlanStats",
    "PlanStatus",
    "PlannerTrees",
    "PlanningError",
    "PlanningInterrupted",
    "PlanningProblem",
    "PlatformAttitude",
    "PlatformDisturbance",
    "Robot",
    "RobotProblem",
    "SimulationError",
    "SimulationResult",
    "Sphere",
    "Trajectory",
    "TrajectoryError",
    "UnrecognizedGoalError",
    "UnsupportedObjectiveError",
    "UnsupportedSettingError",
    "UnsupportedSpaceError",
    "Validity",
    "Viewer",
    "joint_torques",
    "load_motion",
    "load_robot",
    "lock_wrist",
    "platform_attitude",
    "save_motion",
    "simulate",
    "time_path",
    "trajectory_loads",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
