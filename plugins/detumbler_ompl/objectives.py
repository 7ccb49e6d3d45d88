"""OMPL optimisation objectives that match detumbler's objectives exactly.

Every planner in a benchmark must optimise the same thing. Path length is
OMPL's own ``ob.PathLengthOptimizationObjective`` (Euclidean in joint space,
as :class:`detumbler.planning.objectives.PathLength`). The paper's cost, the integral
of tr(J J^T) along the path (section 3.2), is :class:`CoreObjective` wrapping
:class:`detumbler.planning.objectives.JacobianTrace`: its ``motionCost`` is the core's
``edge_costs`` on that one edge, so OMPL's planners and ours add up the same
numbers. The platform's disturbance (beyond the paper), the rotation a
free-floating platform travels, alone or added to the path length, is a
:class:`CoreObjective` on :class:`detumbler.planning.objectives.PlatformDisturbance`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray

from detumbler.checks import choice
from detumbler.errors import InvalidInputError, UnsupportedObjectiveError
from detumbler.planning.metric import MetricLength
from detumbler.planning.objectives import AdditiveObjective, Objective
from detumbler_ompl._spaces import SpaceLayout
from detumbler_ompl._states import to_array

OBJECTIVES = ("length", "jacobian-trace", "jacobian-trace-eq10", "platform-disturbance")

_DESCRIPTIONS = {
    "jacobian-trace": "tr(J J^T) integral",
    "jacobian-trace-eq10": "tr(J J^T) integral, eq. (10)'s nine columns",
    "platform-disturbance": "platform rotation travelled",
}


class CoreObjective(ob.OptimizationObjective):
    """``ob.OptimizationObjective`` whose motion cost is a detumbler objective's.

    Costs add along a path (OMPL's default ``combineCosts``), state costs are
    zero: the whole cost sits in the motions, as in the core.

    Args:
        si: the ``ob.SpaceInformation``.
        core: a detumbler objective with batch ``edge_costs(A, B)``, e.g.
            ``detumbler.planning.objectives.JacobianTrace``.
        description: a name for logs (OMPL's own description cannot be set
            from Python).

    Attributes:
        core: the wrapped detumbler objective; detumbler's OMPL planners hand
            it to the planner core unchanged.
        description: the objective's name.
    """

    def __init__(self, si: Any, core: Objective, description: str = "") -> None:
        super().__init__(si)
        self.core = core
        self._dim = int(si.getStateDimension())
        self.description = description or type(core).__name__

    def stateCost(self, s: Any) -> Any:  # noqa: N802 - OMPL's name
        """Zero: the cost is carried by the motions."""
        return self.identityCost()

    def motionCost(self, s1: Any, s2: Any) -> Any:  # noqa: N802 - OMPL's name
        """Cost of the straight motion ``s1 -> s2``, ``core.edge_costs`` of that edge."""
        a = to_array(s1, self._dim)[None, :]
        b = to_array(s2, self._dim)[None, :]
        return ob.Cost(float(self.core.edge_costs(a, b)[0]))


def core_objective(name: str, problem: Any = None, **options: Any) -> Any:
    """Return detumbler's core objective called ``name``.

    Args:
        name: ``"length"``, ``"jacobian-trace"``, ``"jacobian-trace-eq10"``
            or ``"platform-disturbance"``.
        problem: the problem whose configurations the objective sees. The
            Jacobian-trace objective is tr(J J^T) of the paper's arm
            (``detumbler.planning.objectives.paper_jacobians``; with
            ``-eq10`` all nine columns of eq. (10), ``eq10_jacobians``, the
            paper variant's): states are lifted to the six
            joints with ``problem.to_full`` when the problem has it (the
            locked-wrist subspace), else they must be 6-vectors. The
            platform-disturbance objective lifts the same way, onto the
            paper's floating arm (or a ``batch_jacobian=`` option's robot).
        **options: passed to the objective's factory in
            ``detumbler.planning.objectives.OBJECTIVES`` (``weight=`` and
            ``params=`` for platform-disturbance, ``columns=`` for jacobian-trace).

    Returns:
        A ``PathLength``, ``JacobianTrace`` or ``PlatformDisturbance`` instance.

    Raises:
        InvalidInputError: unknown ``name`` or options, or an arm objective
            for a problem that is neither 6-D nor liftable to the arm's six joints.
    """
    choice("objective", name, OBJECTIVES)
    from detumbler.planning.objectives import make_objective

    if name == "length":
        return make_objective(name, problem, **options)
    dim = None if problem is None else np.asarray(problem.lower).shape[0]
    custom = "batch_jacobian" in options
    if dim not in (None, 6) and getattr(problem, "to_full", None) is None and not custom:
        raise InvalidInputError(
            f"objective {name!r} is defined on detumbler's 6-joint arm: the problem "
            f"needs 6-D states or a to_full() lift, got {dim}-D"
        )
    return make_objective(name, problem, **options)


def ompl_objective(si: Any, name: str = "length", problem: Any = None, **options: Any) -> Any:
    """Return the OMPL objective called ``name`` on ``si``.

    Args:
        si: the ``ob.SpaceInformation``.
        name: ``"length"`` (``ob.PathLengthOptimizationObjective``),
            ``"jacobian-trace"`` or ``"platform-disturbance"``
            (:class:`CoreObjective` on ``JacobianTrace`` or
            ``PlatformDisturbance`` of ``detumbler.planning.objectives``).
        problem: passed to :func:`core_objective`.
        **options: passed to :func:`core_objective` (not for ``"length"``).

    Returns:
        An ``ob.OptimizationObjective``.

    Raises:
        InvalidInputError: unknown ``name``; the message lists the valid ones.
    """
    choice("objective", name, OBJECTIVES)
    if name == "length":
        if options:
            raise InvalidInputError(f"objective 'length' takes no options, got {sorted(options)}")
        return ob.PathLengthOptimizationObjective(si)
    return CoreObjective(si, core_objective(name, problem, **options), _DESCRIPTIONS[name])


class OMPLObjectiveAsCore(AdditiveObjective):
    """Any additive OMPL objective seen as a detumbler objective (one callback per edge).

    Lets detumbler's planners optimise objectives they do not know natively
    (a custom ``motionCost``, an ``ob.MultiOptimizationObjective``), at the
    price of one C++ call per edge.

    Args:
        si: the ``ob.SpaceInformation``.
        objective: an ``ob.OptimizationObjective`` with additive motion costs
            (see :func:`check_additive`).
        layout: how the space's states map to rows; ``None``: a real vector space.
    """

    def __init__(self, si: Any, objective: Any, layout: SpaceLayout | None = None) -> None:
        self.objective = objective
        self._layout = layout if layout is not None else SpaceLayout(si.getStateSpace())
        self._a = si.allocState()
        self._b = si.allocState()

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Costs of the segments ``A[i] -> B[i]``; ``(m,)`` array."""
        A = np.atleast_2d(np.asarray(A, dtype=float))
        B = np.atleast_2d(np.asarray(B, dtype=float))
        out = np.empty(A.shape[0])
        sa, sb, fill = self._a, self._b, self._layout.fill
        for k, (a, b) in enumerate(zip(A, B, strict=True)):
            out[k] = self.objective.motionCost(fill(sa, a), fill(sb, b)).value()
        return out


def check_additive(objective: Any) -> None:
    """Refuse an OMPL objective whose costs do not add up along a path.

    The planners sum edge costs (a path's cost is the sum of its motions'
    costs) and minimise. An objective is taken as additive when, probed on
    costs 1 and 2, ``combineCosts`` gives 3, ``identityCost`` is 0 and
    ``isCostBetterThan`` prefers the smaller cost.

    Raises:
        UnsupportedObjectiveError: ``combineCosts`` is not a sum (a bottleneck
            ``max``, a ``min`` clearance, ...), or the objective maximises.
    """
    one, two = ob.Cost(1.0), ob.Cost(2.0)
    name = type(objective).__name__
    combined = float(objective.combineCosts(one, two).value())
    if combined != 3.0:
        raise UnsupportedObjectiveError(
            f"objective {name} is not additive: combineCosts(Cost(1), Cost(2)) = {combined:g},"
            " not 3; detumbler's planners sum motion costs along a path, so only objectives"
            " with OMPL's default combineCosts (a sum) and identityCost 0 are valid"
        )
    identity = float(objective.identityCost().value())
    if identity != 0.0:
        raise UnsupportedObjectiveError(
            f"objective {name} is not additive: identityCost() = {identity:g}, not 0"
        )
    if not objective.isCostBetterThan(one, two):
        raise UnsupportedObjectiveError(
            f"objective {name} maximises (isCostBetterThan(Cost(1), Cost(2)) is False);"
            " detumbler's planners minimise a sum of motion costs"
        )


def core_for_pdef(si: Any, pdef: Any, layout: SpaceLayout | None = None) -> Any | None:
    """The detumbler objective matching the problem definition's objective.

    Args:
        si: the ``ob.SpaceInformation``.
        pdef: the ``ob.ProblemDefinition``.
        layout: the space's :class:`~detumbler_ompl._spaces.SpaceLayout`;
            ``None``: read from ``si``.

    Returns:
        ``None`` for no objective or OMPL's path length on a real vector
        space (the core's default), a
        :class:`~detumbler.planning.metric.MetricLength` for path length on
        any other space (OMPL's path length is ``si.distance``),
        ``CoreObjective.core`` for ours, and an :class:`OMPLObjectiveAsCore`
        wrapper for any other additive OMPL objective.

    Raises:
        UnsupportedObjectiveError: the objective is not additive
            (:func:`check_additive`).
    """
    layout = layout if layout is not None else SpaceLayout(si.getStateSpace())
    objective = pdef.getOptimizationObjective() if pdef.hasOptimizationObjective() else None
    # exactly OMPL's class: a Python subclass may override motionCost
    if objective is None or type(objective) is ob.PathLengthOptimizationObjective:
        return None if layout.metric is None else MetricLength(layout.metric)
    if isinstance(objective, CoreObjective):
        return objective.core
    check_additive(objective)
    return OMPLObjectiveAsCore(si, objective, layout)
