"""OMPL adapters for detumbler's planners (installed with detumbler).

``BiFMTstar`` and ``FMTstar`` are ``ompl.base.Planner`` subclasses that any
``og.SimpleSetup`` or ``ompl.tools.Benchmark`` can run; they are registered in
the ``detumbler.planners`` entry-point group. :func:`solve` plans a detumbler
problem with any of those planners or OMPL's own by name.

The names below load on first use: ``detumbler_ompl.registry`` lists planner
names without importing ompl, so ``detumbler --help`` stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from detumbler.exports import lazy_exports

if TYPE_CHECKING:
    from detumbler_ompl._spaces import SpaceLayout
    from detumbler_ompl.objectives import CoreObjective, ompl_objective
    from detumbler_ompl.planners import BiFMTstar, FMTstar
    from detumbler_ompl.problem import OMPLProblem
    from detumbler_ompl.registry import available_planners, make_planner
    from detumbler_ompl.solver import setup_for, solve
    from detumbler_ompl.validity import BatchMotionValidator, BatchStateValidityChecker

_EXPORTS = {
    "BatchMotionValidator": "detumbler_ompl.validity",
    "BatchStateValidityChecker": "detumbler_ompl.validity",
    "BiFMTstar": "detumbler_ompl.planners",
    "CoreObjective": "detumbler_ompl.objectives",
    "FMTstar": "detumbler_ompl.planners",
    "OMPLProblem": "detumbler_ompl.problem",
    "SpaceLayout": "detumbler_ompl._spaces",
    "available_planners": "detumbler_ompl.registry",
    "make_planner": "detumbler_ompl.registry",
    "ompl_objective": "detumbler_ompl.objectives",
    "setup_for": "detumbler_ompl.solver",
    "solve": "detumbler_ompl.solver",
}

__all__ = [
    "BatchMotionValidator",
    "BatchStateValidityChecker",
    "BiFMTstar",
    "CoreObjective",
    "FMTstar",
    "OMPLProblem",
    "SpaceLayout",
    "available_planners",
    "make_planner",
    "ompl_objective",
    "setup_for",
    "solve",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
