"""detumbler's Bi-FMT* and FMT* as ``ompl.base.Planner`` subclasses.

``BiFMTstar(si)`` plans any problem on a real vector, SO2, SO3, SE2 or SE3
space, or a compound of these (:data:`detumbler_ompl._spaces.SUPPORTED`), with the
planner core :class:`detumbler.planning.bifmt.BiFMTStar` (``FMTstar``:
:class:`detumbler.planning.bifmt.FMTStar`). It runs under ``og.SimpleSetup`` and
``ompl.tools.Benchmark`` like OMPL's own planners::

    planner = BiFMTstar(ss.getSpaceInformation(), samples=2000, seed=1)
    ss.setPlanner(planner)
    ss.solve(1.0)

Settings are one :class:`~detumbler.planning.options.BiFMTOptions`,
``planner.options``, shared with the core: constructor keywords and attributes
have the core's names (``samples``, ``eta``, ``seed``, ``neighbourhood``,
``ordering``, ``balanced``, ``termination``, ...; ``variant`` selects the
defaults), and setting one replaces ``options``, validated there. OMPL 2.0.1's
Python bindings cannot declare planner parameters (DESIGN.md): the parameter
names written to benchmark logs are :meth:`_CorePlanner.settings`'s, which
keeps the former names ``k_nearest`` and ``heuristic``
(:data:`~detumbler.planning.options.ALIASES`) next to the fields; they are
accepted as keywords and attributes too. ``og.FMT`` / ``og.BFMT``'s getters
and setters (``setNumSamples``, ``setRadiusMultiplier``, ...) read and write
the same options; values the core does not implement raise
:class:`~detumbler.errors.UnsupportedSettingError`. The core gets a planner
with the current options on every :meth:`solve`, which accepts seconds, a
callable or a termination condition.
"""

from __future__ import annotations

import logging
import math
import numbers
import threading
import time
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import ompl.base as ob
import ompl.geometric as og

from detumbler.errors import (
    InvalidGoalError,
    InvalidInputError,
    InvalidStartError,
    PlanningError,
    PlanningInterrupted,
    UnrecognizedGoalError,
    UnsupportedObjectiveError,
    UnsupportedSettingError,
)
from detumbler.planning.bifmt import BiFMTOptions, BiFMTStar, FMTStar, OpenBox, warm_up
from detumbler.planning.metric import MetricLength
from detumbler.planning.objectives import PathLength
from detumbler.planning.options import option_attributes
from detumbler.protocol import PlanResult, PlanStats, PlanStatus
from detumbler_ompl._spaces import SpaceLayout
from detumbler_ompl._status import to_ompl
from detumbler_ompl.objectives import OMPLObjectiveAsCore, core_for_pdef
from detumbler_ompl.problem import OMPLProblem

logger = logging.getLogger(__name__)

_NO_FREE_VOLUME = (
    "setFreeSpaceVolume/getFreeSpaceVolume are not supported: the core estimates the free"
    " volume of eq. (20) from the valid fraction of its samples; scale the neighbourhood with"
    " setRadiusMultiplier (or the eta attribute) instead"
)


def termination_condition(ptc: Any) -> Callable[[], bool]:
    """What ``solve`` accepts, as one ``() -> bool`` callable.

    Args:
        ptc: an ``ob.PlannerTerminationCondition``, a plain callable returning
            a bool, or a number of seconds (``ob.timedPlannerTerminationCondition``,
            which starts no watcher thread).

    Raises:
        TypeError: anything else (a bool or NaN included).
    """
    if isinstance(ptc, ob.PlannerTerminationCondition):
        return ptc
    if isinstance(ptc, numbers.Real) and not isinstance(ptc, bool):
        if math.isnan(float(ptc)):
            raise TypeError("solve() takes a number of seconds, not NaN")
        return ob.timedPlannerTerminationCondition(float(ptc))
    if callable(ptc):
        return ptc
    raise TypeError(
        "solve() takes an ob.PlannerTerminationCondition, a callable returning a bool,"
        f" or a number of seconds; got {ptc!r}"
    )


class _PricedLength(PathLength):
    """Path length priced when the graph is built, as every objective but path length is.

    Warm-ups use it for OMPL's objectives (they may run user code): it
    compiles the same kernels without calling them. detumbler's own
    objectives warm up as themselves (the platform disturbance compiles its
    generalized-Jacobian kernel there).
    """


class _Kernels:
    """The compiled kernels each kind of plan needs, loaded once per process.

    A kind is the core class, the settings that select kernels and the
    space's metric; :meth:`load` plans a warm-up of that kind on an
    :class:`~detumbler.planning.bifmt.OpenBox` (no validity checker called).
    A fresh install compiles them, later processes load numba's cache.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._loading: dict[Any, threading.Thread] = {}
        self._loaded: set[Any] = set()

    def load(self, core: BiFMTStar, box: OpenBox) -> None:
        """Load the kernels of ``core``'s plans on ``box``'s space; blocks until loaded."""
        self.start(core, box).join()

    def loaded(self, core: BiFMTStar, box: OpenBox) -> bool:
        """Whether the kernels of that kind are loaded."""
        return _kind(core, box) in self._loaded

    def start(self, core: BiFMTStar, box: OpenBox) -> threading.Thread:
        """Start loading the kernels on a thread of their own (one per kind); returns it."""
        key = _kind(core, box)
        with self._lock:
            thread = self._loading.get(key)
            if thread is None:
                thread = threading.Thread(
                    target=self._run, args=(key, core, box), name="detumbler-kernels", daemon=True
                )
                self._loading[key] = thread
                thread.start()
        return thread

    def _run(self, key: Any, core: BiFMTStar, box: OpenBox) -> None:
        try:
            warm_up(core, box)
        except Exception:  # the solve that needs the kernels reports what fails
            logger.exception("loading the compiled kernels failed")
        finally:
            self._loaded.add(key)


def _kind(core: BiFMTStar, box: OpenBox) -> Any:
    """What selects the compiled kernels of a plan (see :class:`_Kernels`)."""
    o = core.options
    return (type(core), o.neighbourhood, type(o.objective), box.metric is None)


_KERNELS = _Kernels()


@option_attributes
class _CorePlanner(ob.Planner):
    """``ob.Planner`` that hands the problem to a detumbler planner core.

    Args:
        si: the ``ob.SpaceInformation`` of a supported space
            (:data:`~detumbler_ompl._spaces.SUPPORTED`).
        samples: number of samples N (start and goal excluded).
        eta: neighbourhood coefficient, eq. (20) (OMPL's radius multiplier
            ``rm = 1 + eta / 2``).
        seed: seed of the core's Halton scrambling; ``None`` draws a fresh one
            on every solve.
        batch: use the batch validity fast path when ``si`` carries a
            :class:`~detumbler_ompl.validity.BatchStateValidityChecker`.
        variant: the core's variant (``"default"`` or ``"paper"``), whose
            values the settings left out take.
        **settings: the other fields of
            :class:`~detumbler.planning.options.BiFMTOptions`: ``neighbourhood``,
            ``ordering`` (OMPL FMT/BFMT's ``heuristics``), ``balanced`` (BFMT's
            ``setExploration``), ``termination`` (``"first-meeting"`` is BFMT's
            ``setTermination(False)``, ``"starek"`` its OPTIMALITY rule),
            ``epsilon``, ``free_volume``; the former names ``k_nearest`` and
            ``heuristic`` (:data:`~detumbler.planning.options.ALIASES`). A
            setting given as ``None`` takes the variant's value.

    Attributes:
        options: the :class:`~detumbler.planning.options.BiFMTOptions`; its
            objective is replaced by the problem definition's at each solve.
        samples, eta, seed, neighbourhood, ordering, balanced, termination,
            epsilon, free_volume, k_nearest, heuristic, variant: the settings
            of ``options``, settable
            (:class:`~detumbler.planning.options.OptionAttributes`); OMPL's
            FMT/BFMT getters and setters (``setNumSamples``,
            ``setRadiusMultiplier``, ...) read and write the same.
        batch: as above.
        core: the planner core class (class attribute),
            :class:`~detumbler.planning.bifmt.BiFMTStar` or ``FMTStar``.
        last_result: the core's :class:`~detumbler.protocol.PlanResult` of the
            latest :meth:`solve` (``None`` before the first); benchmarks read
            its stats and its solution time from here.
        cost_threshold_met: whether the last solution's cost satisfies the
            objective's cost threshold (``opt.isSatisfied``; ``None`` before a
            solution). OMPL's planners record this in the solution's
            ``optimized`` flag (``pdef.hasOptimizedSolution()``), which
            Python cannot set in OMPL 2.0.1 (``PlannerSolution`` is not bound).

    Raises:
        UnsupportedSpaceError: ``si``'s state space is not supported; the
            message names the supported ones.
    """

    ompl_name: ClassVar[str]
    core: ClassVar[type[BiFMTStar]]

    def __init__(
        self,
        si: Any,
        samples: int = 1000,
        eta: float | None = None,
        seed: int | None = None,
        batch: bool = True,
        *,
        variant: str = "default",
        **settings: Any,
    ) -> None:
        layout = SpaceLayout(si.getStateSpace())  # UnsupportedSpaceError for another space
        super().__init__(si, self.ompl_name)
        # the space's layout, reused by solve() while it describes the space
        self._layout: SpaceLayout | None = layout
        given = {name: value for name, value in settings.items() if value is not None}
        if eta is not None:
            given["eta"] = eta
        self.options = BiFMTOptions.variant_options(variant, samples=samples, seed=seed, **given)
        self.batch = batch
        self.last_result: PlanResult | None = None
        self.solve_seconds = float("nan")
        self.cost_threshold_met: bool | None = None
        # (start, goals, result) of the last solved query, for solve() before clear()
        self._solved: tuple[Any, Any, PlanResult] | None = None

    @classmethod
    def core_class(cls) -> type[BiFMTStar]:
        """The planner core class, :attr:`core`."""
        return cls.core

    def make_core(self, objective: Any = None) -> BiFMTStar:
        """A core planner with the current options (and ``objective`` if given).

        Raises:
            InvalidInputError: ``objective`` contradicts a named variant's
                (:meth:`~detumbler.planning.options.BiFMTOptions.with_objective`).
        """
        options = self.options if objective is None else self.options.with_objective(objective)
        return self.core(options=options)

    def setup(self) -> None:
        """OMPL's set-up step; also loads the compiled kernels its settings use.

        ``SimpleSetup.solve`` and ``Benchmark`` call it before ``solve``, so no
        solve's deadline is spent on them: loading numba's cache in a process's
        first set-up, on a fresh install the compiling (once per install). Not
        interruptible.
        """
        super().setup()
        _KERNELS.load(*self._warm_up_kind())

    def _warm_up_kind(self) -> tuple[BiFMTStar, OpenBox]:
        """A core like the next solve's and an empty box of this space (:class:`_Kernels`)."""
        layout = self._layout or SpaceLayout(self.getSpaceInformation().getStateSpace())
        objective: Any = None
        pdef = self.getProblemDefinition()
        if pdef is not None and pdef.hasOptimizationObjective():
            try:
                objective = core_for_pdef(self.getSpaceInformation(), pdef, layout)
            except UnsupportedObjectiveError:  # solve() reports it
                objective = None
            if isinstance(objective, OMPLObjectiveAsCore):
                objective = _PricedLength()  # compiles what it compiles, runs no user code
        elif layout.metric is not None:
            objective = MetricLength(layout.metric)
        box = OpenBox(np.asarray(layout.lower), np.asarray(layout.upper), layout.metric)
        return self.make_core(objective), box

    def solve(self, ptc: Any) -> Any:
        """Plan from the problem definition's start to the best of its goal states.

        Called again before :meth:`clear` on the same start and goal states,
        it adds the previous solution path again and returns EXACT_SOLUTION
        without planning, as OMPL's FMT does; after a run without a solution,
        or for other start or goal states, it plans afresh.

        Args:
            ptc: an ``ob.PlannerTerminationCondition``, a plain callable
                returning a bool, or a number of seconds. It is polled between
                the core's chunks of expansions and rounds, during sampling,
                and between the states and edges of a batch of checks (at most
                every :data:`~detumbler_ompl.problem.POLL_INTERVAL`).

        Returns:
            ``ob.PlannerStatus``: EXACT_SOLUTION (the path is added to the
            problem definition under this planner's name), INVALID_START,
            INVALID_GOAL, UNRECOGNIZED_GOAL_TYPE, TIMEOUT (terminated, or no
            path through the sample set, as OMPL's FMT reports it), or ABORT
            for an objective that is not additive (logged).

        Raises:
            TypeError: ``ptc`` is none of the above.
        """
        t0 = time.perf_counter()
        stop = termination_condition(ptc)
        si = self.getSpaceInformation()
        pdef = self.getProblemDefinition()
        if pdef.getStartStateCount() < 1:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        try:
            problem = OMPLProblem(
                si, pdef, batch=self.batch, should_stop=lambda: bool(stop()), layout=self._layout
            )
        except InvalidStartError:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        except InvalidGoalError as exc:
            logger.error("%s: %s", self.getName(), exc)
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_GOAL)
        except (UnrecognizedGoalError, PlanningError) as exc:
            logger.error("%s: %s", self.getName(), exc)
            return ob.PlannerStatus(ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE)
        self._layout = problem.layout
        if not self._kernels_ready(stop):
            return ob.PlannerStatus(ob.PlannerStatus.TIMEOUT)
        try:
            objective = core_for_pdef(si, pdef, problem.layout)
        except UnsupportedObjectiveError as exc:
            logger.error("%s: %s", self.getName(), exc)
            return ob.PlannerStatus(ob.PlannerStatus.ABORT)
        if self._solved is not None:
            start, goals, result = self._solved
            if np.array_equal(start, problem.start) and np.array_equal(goals, problem.goals):
                logger.info(
                    "%s: solve() called before clear(); returning the previous solution",
                    self.getName(),
                )
                self._add_path(si, pdef, result, problem.layout)
                return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)
            self._solved = None
        try:
            # the start is valid (OMPLProblem reads valid starts only) and the core
            # checks it again with the goals: INVALID_START comes from there
            core = self.make_core(objective)
            result = core.plan(problem, should_stop=lambda: bool(stop()))
        except PlanningInterrupted:
            stats = PlanStats(seconds=time.perf_counter() - t0)
            result = PlanResult(np.zeros((0, problem.dim)), math.inf, PlanStatus.TIMEOUT, stats)
        self.last_result = result
        self.solve_seconds = time.perf_counter() - t0
        if not result.solved:
            return to_ompl(result.status)
        self._solved = (problem.start, problem.goals, result)
        self._add_path(si, pdef, result, problem.layout)
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    def _kernels_ready(self, stop: Callable[[], Any]) -> bool:
        """Whether the compiled kernels are loaded, waiting for them only while ``stop`` allows.

        Without :meth:`setup` (a ``solve`` called on the planner directly) they
        load on a thread of their own; a deadline that comes first ends the
        solve with TIMEOUT, and the loading goes on for the next solve.
        """
        kind = self._warm_up_kind()
        if _KERNELS.loaded(*kind):
            return True
        logger.warning(
            "%s: loading the compiled kernels inside solve(); call setup() first so that no "
            "deadline is spent on them (on a fresh install this compiles them, seconds)",
            self.getName(),
        )
        thread = _KERNELS.start(*kind)
        while thread.is_alive():
            if stop():
                return False
            thread.join(0.005)
        return _KERNELS.loaded(*kind)

    def _add_path(self, si: Any, pdef: Any, result: PlanResult, layout: SpaceLayout) -> None:
        """Add ``result``'s path to ``pdef`` as an exact solution under this planner's name.

        Also sets :attr:`cost_threshold_met` and logs it, as OMPL's FMT marks
        its solution ``optimized`` when the objective is satisfied.
        """
        path = og.PathGeometric(si)
        state = si.allocState()
        fill = layout.fill_list
        for q in result.path.tolist():  # Python floats: no numpy scalar per element
            path.append(fill(state, q))
        pdef.addSolutionPath(path, False, 0.0, self.getName())
        if pdef.hasOptimizationObjective():
            opt = pdef.getOptimizationObjective()
            cost = path.cost(opt)
            self.cost_threshold_met = bool(opt.isSatisfied(cost))
            if logger.isEnabledFor(logging.INFO):
                logger.info(
                    "%s: solution cost %.6g %s the objective's cost threshold %.6g",
                    self.getName(),
                    cost.value(),
                    "meets" if self.cost_threshold_met else "does not meet",
                    opt.getCostThreshold().value(),
                )

    def clear(self) -> None:
        """Forget the last result and solution (OMPL calls this between benchmark runs)."""
        super().clear()
        self.last_result = None
        self.cost_threshold_met = None
        self._solved = None

    # OMPL FMT/BFMT's getters and setters, on the attributes above.

    def setNumSamples(self, num_samples: int) -> None:  # noqa: N802 - OMPL's name
        """Set the number of samples N (``samples``), as FMT's ``setNumSamples``."""
        self.samples = num_samples

    def getNumSamples(self) -> int:  # noqa: N802 - OMPL's name
        """The number of samples N (``samples``)."""
        return self.options.samples

    def setNearestK(self, nearest_k: bool) -> None:  # noqa: N802 - OMPL's name
        """k-nearest neighbours (True) or the eq. (20) ball (False): ``neighbourhood``."""
        self.k_nearest = nearest_k

    def getNearestK(self) -> bool:  # noqa: N802 - OMPL's name
        """Whether neighbours are the k nearest (``neighbourhood == "knn"``)."""
        return self.options.neighbourhood == "knn"

    def setRadiusMultiplier(self, radius_multiplier: float) -> None:  # noqa: N802 - OMPL's name
        """Set OMPL's radius multiplier rm, stored as ``eta = 2 (rm - 1)``.

        The neighbour count ``ceil((2 rm)^d e / d ln n)`` and the eq. (20)
        radius then equal OMPL FMT's at the same rm (FMT's default 1.1 is our
        default eta 0.2).

        Raises:
            InvalidInputError: rm not in (1, 51], i.e. eta not in (0, 100].
                BFMT's default rm = 1.0 (eta = 0) is outside the range the
                core's eq. (20) allows (eta > 0).
        """
        if isinstance(radius_multiplier, bool) or not isinstance(radius_multiplier, numbers.Real):
            raise InvalidInputError(
                f"radius multiplier must be a number in (1, 51], got {radius_multiplier!r}"
            )
        rm = float(radius_multiplier)
        if not rm > 1.0:
            raise InvalidInputError(
                f"radius multiplier must be > 1 (eta = 2 (rm - 1) must be > 0), got {rm!r}"
            )
        self.eta = 2.0 * (rm - 1.0)

    def getRadiusMultiplier(self) -> float:  # noqa: N802 - OMPL's name
        """OMPL's radius multiplier ``rm = 1 + eta / 2``."""
        return 1.0 + self.options.eta / 2.0

    def setHeuristics(self, heuristics: bool) -> None:  # noqa: N802 - OMPL's name
        """A*-ordered open sets (``ordering="cost-to-go"``), as FMT's ``setHeuristics``."""
        self.heuristic = heuristics

    def getHeuristics(self) -> bool:  # noqa: N802 - OMPL's name
        """Whether the open sets are A*-ordered (``ordering == "cost-to-go"``)."""
        return self.options.ordering == "cost-to-go"

    def setFreeSpaceVolume(self, free_space_volume: float) -> None:  # noqa: N802 - OMPL's name
        """Not supported: the core estimates mu(X_free) itself.

        Raises:
            UnsupportedSettingError: always; the core estimates the free
                volume of eq. (20) from the valid fraction of its samples.
                Scale the radius or neighbour count with
                ``setRadiusMultiplier`` (or ``eta``) instead.
        """
        raise UnsupportedSettingError(_NO_FREE_VOLUME)

    def getFreeSpaceVolume(self) -> float:  # noqa: N802 - OMPL's name
        """Not supported, see :meth:`setFreeSpaceVolume`.

        Raises:
            UnsupportedSettingError: always.
        """
        raise UnsupportedSettingError(_NO_FREE_VOLUME)

    def setCacheCC(self, cache_cc: bool) -> None:  # noqa: N802 - OMPL's name
        """Collision checks are always cached by the core: True is accepted, False refused.

        Raises:
            UnsupportedSettingError: ``cache_cc`` is False.
        """
        if not cache_cc:
            raise UnsupportedSettingError(
                "setCacheCC(False) is not supported: the core always caches edge checks"
                " (it never checks an edge twice); only True is valid"
            )

    def getCacheCC(self) -> bool:  # noqa: N802 - OMPL's name
        """Always True: the core caches every edge check."""
        return True

    def setExtendedFMT(self, extended_fmt: bool) -> None:  # noqa: N802 - OMPL's name
        """The core plans on one fixed sample set: False is accepted, True refused.

        Raises:
            UnsupportedSettingError: ``extended_fmt`` is True (OMPL's
                extended FMT adds samples when the tree is exhausted; ours
                reports TIMEOUT then: raise ``samples`` instead).
        """
        if extended_fmt:
            raise UnsupportedSettingError(
                "setExtendedFMT(True) is not supported: the core plans on one fixed sample set"
                " and reports TIMEOUT when it is exhausted; raise setNumSamples instead."
                " Only False is valid"
            )

    def getExtendedFMT(self) -> bool:  # noqa: N802 - OMPL's name
        """Always False: no samples are added after the first sample set."""
        return False

    def settings(self) -> dict[str, Any]:
        """The current settings by parameter name, for logs and benchmark tables.

        The fields of :attr:`options` but the objective, and the former names
        ``k_nearest`` and ``heuristic`` that benchmark logs have carried
        (:meth:`~detumbler.planning.options.BiFMTOptions.settings`).
        """
        return self.options.settings()


class BiFMTstar(_CorePlanner):
    """Bidirectional FMT* (paper table 3) as an OMPL planner named ``BiFMTstar``.

    See :class:`_CorePlanner` for the arguments; the core is
    :class:`detumbler.planning.bifmt.BiFMTStar`.
    """

    ompl_name = "BiFMTstar"
    core = BiFMTStar

    def setExploration(self, balanced: bool) -> None:  # noqa: N802 - OMPL's name
        """BFMT's exploration: True expands the cheaper tree (``balanced``), False alternates."""
        self.balanced = balanced

    def getExploration(self) -> bool:  # noqa: N802 - OMPL's name
        """Whether the cheaper tree expands (``balanced``, BFMT's BALANCED)."""
        return self.options.balanced

    def setTermination(self, optimality: bool) -> None:  # noqa: N802 - OMPL's name
        """BFMT's termination, the core's ``termination``.

        True (OPTIMALITY): ``"optimal"``, stop when no later meeting point can
        be cheaper (see :mod:`detumbler.planning.bifmt`); BFMT's own
        OPTIMALITY rule (Starek et al.'s: stop after expanding a node both
        trees closed) is ``termination="starek"``, set as an attribute or a
        keyword. False (FEASIBILITY): ``"first-meeting"``, table 3's stop at
        the first iteration where the trees meet, with the meeting node of
        least cost.

        Raises:
            InvalidInputError: ``optimality`` is not a bool.
        """
        if isinstance(optimality, bool | np.bool_):
            self.termination = "optimal" if optimality else "first-meeting"
            return
        raise InvalidInputError(f"setTermination takes True or False, got {optimality!r}")

    def getTermination(self) -> bool:  # noqa: N802 - OMPL's name
        """False for the first-meeting stop (BFMT's FEASIBILITY), True for the others."""
        return self.options.termination != "first-meeting"


class FMTstar(_CorePlanner):
    """Single-tree FMT* from the same core, as an OMPL planner named ``FMTstar``.

    See :class:`_CorePlanner` for the arguments; the core is
    :class:`detumbler.planning.bifmt.FMTStar`.
    """

    ompl_name = "FMTstar"
    core = FMTStar
