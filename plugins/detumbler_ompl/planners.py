"""detumbler's Bi-FMT* and FMT* as ``ompl.base.Planner`` subclasses.

``BiFMTstar(si)`` plans any problem on an ``ob.RealVectorStateSpace`` with the
planner core :class:`detumbler.planning.bifmt.BiFMTStar` (``FMTstar``:
:class:`detumbler.planning.bifmt.FMTStar`). It runs under ``og.SimpleSetup`` and
``ompl.tools.Benchmark`` like OMPL's own planners::

    planner = BiFMTstar(ss.getSpaceInformation(), samples=2000, seed=1)
    ss.setPlanner(planner)
    ss.solve(1.0)

Settings are constructor keywords and plain attributes with the core's names
(``samples``, ``eta``, ``seed``, ``k_nearest``, ``heuristic``): OMPL 2.0.1's Python bindings
cannot declare planner parameters (DESIGN.md). The core gets a fresh instance
with the current settings on every :meth:`solve`.
"""

from __future__ import annotations

import time
from dataclasses import MISSING, fields
from typing import Any, ClassVar

import ompl.base as ob
import ompl.geometric as og

from detumbler.errors import PlanningError
from detumbler.planning.bifmt import BiFMTOptions, BiFMTStar, FMTStar
from detumbler.protocol import PlanResult
from detumbler_ompl._states import fill_state
from detumbler_ompl._status import to_ompl
from detumbler_ompl.objectives import core_for_pdef
from detumbler_ompl.problem import InvalidStartError, OMPLProblem

# The core's defaults, by option name.
_CORE_DEFAULTS = {f.name: f.default for f in fields(BiFMTOptions) if f.default is not MISSING}
# Core options the OMPL planners take as keywords and attributes of the same
# names; the objective comes from the problem definition.
_SETTINGS = ("samples", "eta", "seed", "k_nearest", "heuristic")


class _CorePlanner(ob.Planner):
    """``ob.Planner`` that hands the problem to a detumbler planner core.

    Args:
        si: the ``ob.SpaceInformation`` of an ``ob.RealVectorStateSpace``.
        samples: number of samples N (start and goal excluded).
        eta: neighbourhood radius coefficient of eq. (20); ``None`` takes the
            core's default.
        seed: seed of the core's Halton scrambling; ``None`` draws a fresh one
            on every solve.
        k_nearest: the core's k-nearest option; ``None`` takes its default.
        heuristic: the core's A*-ordered open sets (OMPL FMT/BFMT's
            ``heuristics``); ``None`` takes its default.
        batch: use the batch validity fast path when ``si`` carries a
            :class:`~detumbler_ompl.validity.BatchStateValidityChecker`.
        **options: further keywords of the core's constructor.

    Attributes:
        samples, eta, seed, k_nearest, heuristic, batch, options: as above,
            settable.
        core: the planner core class (class attribute),
            :class:`~detumbler.planning.bifmt.BiFMTStar` or ``FMTStar``.
        last_result: the core's :class:`~detumbler.protocol.PlanResult` of the
            latest :meth:`solve` (``None`` before the first); benchmarks read
            its stats and its solution time from here.
    """

    ompl_name: ClassVar[str]
    core: ClassVar[type[BiFMTStar]]

    def __init__(
        self,
        si: Any,
        samples: int = 1000,
        eta: float | None = None,
        seed: int | None = None,
        k_nearest: Any = None,
        heuristic: Any = None,
        batch: bool = True,
        **options: Any,
    ) -> None:
        super().__init__(si, self.ompl_name)
        self.samples = samples
        self.eta = _CORE_DEFAULTS["eta"] if eta is None else eta
        self.seed = seed
        self.k_nearest = _CORE_DEFAULTS["k_nearest"] if k_nearest is None else k_nearest
        self.heuristic = _CORE_DEFAULTS["heuristic"] if heuristic is None else heuristic
        self.batch = batch
        self.options = dict(options)
        self.last_result: PlanResult | None = None
        self.solve_seconds = float("nan")

    @classmethod
    def core_class(cls) -> type[BiFMTStar]:
        """The planner core class, :attr:`core`."""
        return cls.core

    def make_core(self, objective: Any = None) -> BiFMTStar:
        """A core planner with the current settings (and ``objective`` if given)."""
        kwargs: dict[str, Any] = {name: getattr(self, name) for name in _SETTINGS}
        kwargs = {k: v for k, v in kwargs.items() if v is not None or k == "seed"}
        if objective is not None:
            kwargs["objective"] = objective
        kwargs.update(self.options)
        return self.core(**kwargs)

    def solve(self, ptc: Any) -> Any:
        """Plan from the problem definition's start to its goal.

        Args:
            ptc: the ``ob.PlannerTerminationCondition``; the core polls it.

        Returns:
            ``ob.PlannerStatus``: EXACT_SOLUTION (the path is added to the
            problem definition under this planner's name), INVALID_START,
            INVALID_GOAL, UNRECOGNIZED_GOAL_TYPE, or TIMEOUT (terminated, or no
            path through the sample set, as OMPL's FMT reports it).
        """
        t0 = time.perf_counter()
        si = self.getSpaceInformation()
        pdef = self.getProblemDefinition()
        if pdef.getStartStateCount() < 1:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        try:
            problem = OMPLProblem(si, pdef, batch=self.batch)
        except InvalidStartError:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        except PlanningError:
            return ob.PlannerStatus(ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE)
        if not problem.is_valid(problem.start)[0]:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        if not problem.is_valid(problem.goal)[0]:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_GOAL)
        core = self.make_core(core_for_pdef(si, pdef))
        result = core.plan(problem, should_stop=lambda: bool(ptc()))
        self.last_result = result
        self.solve_seconds = time.perf_counter() - t0
        if not result.solved:
            return to_ompl(result.status)
        path = og.PathGeometric(si)
        state = si.allocState()
        for q in result.path:
            path.append(fill_state(state, q))
        pdef.addSolutionPath(path, False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    def clear(self) -> None:
        """Forget the last result (OMPL calls this between benchmark runs)."""
        super().clear()
        self.last_result = None

    def settings(self) -> dict[str, Any]:
        """The current settings, for logs and benchmark tables."""
        out = {name: getattr(self, name) for name in _SETTINGS}
        out.update(self.options)
        return out


class BiFMTstar(_CorePlanner):
    """Bidirectional FMT* (paper table 3) as an OMPL planner named ``BiFMTstar``.

    See :class:`_CorePlanner` for the arguments; the core is
    :class:`detumbler.planning.bifmt.BiFMTStar`.
    """

    ompl_name = "BiFMTstar"
    core = BiFMTStar


class FMTstar(_CorePlanner):
    """Single-tree FMT* from the same core, as an OMPL planner named ``FMTstar``.

    See :class:`_CorePlanner` for the arguments; the core is
    :class:`detumbler.planning.bifmt.FMTStar`.
    """

    ompl_name = "FMTstar"
    core = FMTStar
