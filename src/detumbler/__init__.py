"""detumbler: model, plan and check the arm deployment of a space detumbling robot.

The public names below are loaded on first use, so ``import detumbler`` stays
cheap and never imports ompl or meshcat.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "DetumblerError": "detumbler.errors",
    "InvalidInputError": "detumbler.errors",
    "InvalidStateError": "detumbler.errors",
    "ModelError": "detumbler.errors",
    "PlanningError": "detumbler.errors",
    "TrajectoryError": "detumbler.errors",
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
    "PathLength": "detumbler.planning.objectives",
    "JacobianTrace": "detumbler.planning.objectives",
    "Viewer": "detumbler.viewer.viewer",
    "JointMotion": "detumbler.viewer.motion",
    "load_motion": "detumbler.viewer.motion",
    "save_motion": "detumbler.viewer.motion",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'detumbler' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
