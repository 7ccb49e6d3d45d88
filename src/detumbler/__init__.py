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
    "PlanStats": "detumbler.protocol",
    "PlanStatus": "detumbler.protocol",
    "PlanningProblem": "detumbler.protocol",
    "DHRow": "detumbler.dh",
    "DHChain": "detumbler.dh",
    "Robot": "detumbler.robot",
    "load_robot": "detumbler.robot",
    "LagrangianArm": "detumbler.lagrangian",
    "FloatingLagrangianArm": "detumbler.lagrangian_floating",
    "simulate": "detumbler.simulation",
    "SimulationResult": "detumbler.simulation",
    "DeploymentProblem": "detumbler.problem",
    "Box": "detumbler.collision",
    "Sphere": "detumbler.collision",
    "Cylinder": "detumbler.collision",
    "CollisionChecker": "detumbler.collision",
    "BiFMTStar": "detumbler.bifmt",
    "FMTStar": "detumbler.bifmt",
    "Trajectory": "detumbler.trajectory",
    "time_path": "detumbler.trajectory",
    "trajectory_loads": "detumbler.loads",
    "PathLength": "detumbler.objectives",
    "JacobianTrace": "detumbler.objectives",
    "Viewer": "detumbler.viewer",
    "JointMotion": "detumbler.motion",
    "load_motion": "detumbler.motion",
    "save_motion": "detumbler.motion",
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
