"""OMPL adapters for detumbler's planners (installed with detumbler).

``BiFMTstar`` and ``FMTstar`` are ``ompl.base.Planner`` subclasses that any
``og.SimpleSetup`` or ``ompl.tools.Benchmark`` can run; they are registered in
the ``detumbler.planners`` entry-point group. :func:`solve` plans a detumbler
problem with any of those planners or OMPL's own by name.
"""

from __future__ import annotations

from detumbler_ompl.objectives import CoreObjective, ompl_objective
from detumbler_ompl.planners import BiFMTstar, FMTstar
from detumbler_ompl.problem import OMPLProblem
from detumbler_ompl.registry import available_planners, make_planner
from detumbler_ompl.solve import setup_for, solve
from detumbler_ompl.validity import BatchStateValidityChecker

__all__ = [
    "BatchStateValidityChecker",
    "BiFMTstar",
    "CoreObjective",
    "FMTstar",
    "OMPLProblem",
    "available_planners",
    "make_planner",
    "ompl_objective",
    "setup_for",
    "solve",
]
