"""Fixed per-plan overhead: small N through the core and through ``og.SimpleSetup``.

Usage::

    python benchmarks/bench_overhead.py [--runs 200] [--samples 10 100]
        [--problems paper open-box] [--warm] [--no-phases] [--pieces]

Times, interleaved (one run of every configuration per round, in a seeded
random order each round, medians over ``--runs`` rounds), on the
paper query (analytic validity, eqs. 27-29) and, with ``--problems paper
open-box``, on an open unit cube where every state is valid
(for the core, a problem whose batch functions return all True), which
leaves only the planners' own cost:

- ``core``: ``BiFMTStar(samples=N).plan(problem)`` and the same for
  ``FMTStar`` (construction included), on ``DeploymentProblem.paper()``
  (batch validity, resolution 0.05 rad) or the open cube;
- ``ompl``: an OMPL user's ``og.SimpleSetup`` (``RealVectorStateSpace``, a
  plain Python validity function, OMPL's default ``DiscreteMotionValidator``
  at 0.05 rad set explicitly) with our ``BiFMTstar`` / ``FMTstar``
  (``batch=False``, their default k: OMPL FMT's k at radius multiplier 1.1)
  against ``og.BFMT`` / ``og.FMT`` at ``setRadiusMultiplier(1.1)`` (BFMT's
  default termination ``OPTIMALITY``); ``planner.solve(ptc)`` timed alone, a
  fresh planner per run. For ours the table also
  gives the median time inside the core's ``plan`` (``stats.seconds``), so
  the rest is the adapter's.

A run that follows another problem's or planner's run starts with cold
caches; ``--warm`` runs each configuration twice in a row (two seeds) and
times the second (what a loop of plans of one kind sees). Then (unless
``--no-phases``) it splits one configuration's time into
phases with ``perf_counter`` probes wrapped around the functions a plan
calls (exclusive times: a probe inside another is not counted twice; the
probes cost about 0.3 us each, included in the total), the median of each
phase over ``--runs`` plans. Prints Markdown tables. ``--pieces`` prints
only the set-up steps' costs (the sampler, the memory check, the options, the
OMPL problem), each called ``4 * --runs`` times in a loop.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import detumbler_ompl.planners as op
import detumbler_ompl.problem as pm
import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
from detumbler_ompl.planners import BiFMTstar, FMTstar
from numpy.typing import NDArray

from detumbler.planning import _wavefront as wf
from detumbler.planning import bifmt
from detumbler.planning.problem import DeploymentProblem
from detumbler_bench.experiments import Query

CORES = {"BiFMTStar": bifmt.BiFMTStar, "FMTStar": bifmt.FMTStar}
#: (lower, upper, start, goal, scalar validity of a list of floats, resolution [rad])
Spec = tuple[
    list[float], list[float], list[float], list[float], Callable[[list[float]], bool], float
]


def paper_spec() -> Spec:
    """The paper query with its scalar analytic validity (eqs. 27-29), 0.05 rad."""
    base = DeploymentProblem.paper()
    query = Query(base, base.start, base.goal)
    return (
        base.lower.tolist(), base.upper.tolist(), base.start.tolist(), base.goal.tolist(),
        query.state_free, 0.05,
    )  # fmt: skip


def open_box_spec() -> Spec:
    """The open unit cube, every state valid, 0.05 rad."""

    def valid(q: list[float]) -> bool:
        return True

    return [0.0] * 3, [1.0] * 3, [0.1] * 3, [0.9] * 3, valid, 0.05


SPECS: dict[str, Callable[[], Spec]] = {"paper": paper_spec, "open-box": open_box_spec}


def setup(problem: str) -> Any:
    """An OMPL user's set-up ``SimpleSetup``: a plain Python checker, the resolution set."""
    lower, upper, start, goal, valid, resolution = SPECS[problem]()
    dim = len(lower)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, lower[i])
        bounds.setHigh(i, upper[i])
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)

    def check(state: Any) -> bool:
        return valid([state[i] for i in range(dim)])

    ss.setStateValidityChecker(check)
    space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    for i in range(dim):
        s[i], g[i] = start[i], goal[i]
    ss.setStartAndGoalStates(s, g)
    ss.getSpaceInformation().setup()
    return ss


def make(name: str, si: Any, n: int, seed: int) -> Any:
    """A fresh planner ``name`` with ``n`` samples (radius multiplier 1.1 for OMPL's)."""
    if name in ("BiFMTstar", "FMTstar"):
        cls = BiFMTstar if name == "BiFMTstar" else FMTstar
        return cls(si, samples=n, seed=seed, batch=False)
    planner = og.BFMT(si) if name == "BFMT" else og.FMT(si)
    planner.setNumSamples(n)
    planner.setRadiusMultiplier(1.1)
    return planner


OMPL = ("BFMT", "BiFMTstar", "FMT", "FMTstar")


def time_core(name: str, problem: Any, n: int, seed: int) -> tuple[float, float, bool]:
    """One ``Core(samples=n, seed=seed).plan(problem)``: seconds, seconds in plan, solved."""
    t0 = time.perf_counter()
    result = CORES[name](samples=n, seed=seed).plan(problem)
    seconds = time.perf_counter() - t0
    return seconds, result.stats.seconds, result.solved


def time_ompl(ss: Any, name: str, n: int, seed: int) -> tuple[float, float, bool]:
    """One ``planner.solve`` through ``SimpleSetup``: seconds, seconds in the core, solved."""
    ss.clear()
    planner = make(name, ss.getSpaceInformation(), n, seed)
    ss.setPlanner(planner)
    ss.setup()
    ptc = ob.timedPlannerTerminationCondition(60.0)
    t0 = time.perf_counter()
    planner.solve(ptc)
    seconds = time.perf_counter() - t0
    last = getattr(planner, "last_result", None)
    inner = last.stats.seconds if last is not None else float("nan")
    return seconds, inner, bool(ss.getProblemDefinition().hasExactSolution())


class Probes:
    """Exclusive wall time per probe name, collected by wrapping functions."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = {}
        self.runs: list[dict[str, float]] = []
        self._stack: list[float] = []  # time spent in children of each open probe
        self._undo: list[tuple[Any, str, Any]] = []

    def wrap(self, owner: Any, attr: str, label: str) -> None:
        """Replace ``owner.attr`` by a timed wrapper that records under ``label``.

        Nothing happens when ``owner`` (``None``: not there) has no ``attr``,
        so that the same probes serve the planner core before and after a change.
        """
        if owner is None or not hasattr(owner, attr):
            return
        original = owner.__dict__[attr] if isinstance(owner, type) else getattr(owner, attr)
        func = original.__func__ if isinstance(original, staticmethod | classmethod) else original

        def timed(*args: Any, **kwargs: Any) -> Any:
            self._stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return func(*args, **kwargs)
            finally:
                spent = time.perf_counter() - t0
                children = self._stack.pop()
                self.totals[label] = self.totals.get(label, 0.0) + spent - children
                if self._stack:
                    self._stack[-1] += spent

        wrapped: Any = timed
        if isinstance(original, classmethod):
            wrapped = classmethod(timed)
        elif isinstance(original, staticmethod):
            wrapped = staticmethod(timed)
        self._undo.append((owner, attr, original))
        setattr(owner, attr, wrapped)

    def restore(self) -> None:
        """Put every wrapped function back."""
        for owner, attr, original in reversed(self._undo):
            setattr(owner, attr, original)
        self._undo.clear()

    @contextmanager
    def total(self, label: str) -> Iterator[None]:
        """Time a block as the outermost probe ``label``."""
        self._stack.append(0.0)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            spent = time.perf_counter() - t0
            children = self._stack.pop()
            self.totals[label] = self.totals.get(label, 0.0) + spent - children
            self.totals["total"] = self.totals.get("total", 0.0) + spent
            self.runs.append(self.totals)
            self.totals = {}

    def medians(self) -> dict[str, float]:
        """Median over the runs (blocks timed with :meth:`total`) of each probe's time [s]."""
        labels = {label for run in self.runs for label in run}
        return {k: statistics.median(run.get(k, 0.0) for run in self.runs) for k in labels}


def core_probes(probes: Probes, problem: Any | None) -> None:
    """Wrap what ``BiFMTStar.plan`` calls (the core's phases); ``problem``'s validity if given."""
    probes.wrap(bifmt.BiFMTStar, "__init__", "construct (options)")
    probes.wrap(bifmt, "_goal_rows", "goal rows")
    probes.wrap(bifmt, "check_memory", "check_memory")
    probes.wrap(bifmt, "sample_free", "sampling (sampler, draws)")
    probes.wrap(bifmt, "make_objective", "objective")
    probes.wrap(bifmt.BiFMTStar, "_free_volume", "free volume")
    probes.wrap(bifmt.BiFMTStar, "_graph", "graph")
    probes.wrap(bifmt.BiFMTStar, "_cost_to_go", "cost-to-go")
    probes.wrap(bifmt.Wavefront, "__init__", "wavefront arrays")
    probes.wrap(bifmt.Wavefront, "grow", "wavefront (Python)")
    probes.wrap(wf, "expand", "wavefront (compiled)")
    probes.wrap(wf, "rollback", "wavefront (compiled)")
    probes.wrap(bifmt, "_trace_path", "path")
    probes.wrap(bifmt, "_result", "result")
    if problem is not None:
        probes.wrap(problem, "states_free", "validity: states")
        probes.wrap(problem, "segments_free", "validity: motions")
        probes.wrap(problem, "check_motion", "validity: motions")


def adapter_probes(probes: Probes) -> None:
    """Wrap what ``_CorePlanner.solve`` calls besides the core (the adapter's phases)."""
    probes.wrap(pm.OMPLProblem, "states_free", "validity: states")
    probes.wrap(pm.OMPLProblem, "segments_free", "validity: motions")
    probes.wrap(pm.OMPLProblem, "_first_invalid_motion", "validity: motions")
    probes.wrap(op, "termination_condition", "adapter: termination")
    probes.wrap(op, "OMPLProblem", "adapter: OMPLProblem")
    probes.wrap(op, "core_for_pdef", "adapter: objective")
    probes.wrap(op._CorePlanner, "make_core", "adapter: make_core")
    probes.wrap(op._CorePlanner, "_add_path", "adapter: add path")


def phases_core(name: str, problem: Any, n: int, runs: int) -> dict[str, float]:
    """Median exclusive time per phase over ``runs`` plans of ``problem`` [s]."""
    probes = Probes()
    core_probes(probes, problem)
    try:
        for r in range(runs):
            with probes.total("plan (own lines)"):
                CORES[name](samples=n, seed=r).plan(problem)
    finally:
        probes.restore()
    return probes.medians()


def phases_ompl(ss: Any, name: str, n: int, runs: int) -> dict[str, float]:
    """Median exclusive time per phase of ``planner.solve`` over ``runs`` solves [s]."""
    probes = Probes()
    adapter_probes(probes)
    core_probes(probes, None)
    try:
        for r in range(runs):
            ss.clear()
            planner = make(name, ss.getSpaceInformation(), n, r)
            ss.setPlanner(planner)
            ss.setup()
            ptc = ob.timedPlannerTerminationCondition(60.0)
            with probes.total("solve (own lines)"):
                planner.solve(ptc)
    finally:
        probes.restore()
    return probes.medians()


def print_phases(title: str, split: dict[str, float]) -> None:
    """One Markdown table of a split, largest first."""
    total = split.pop("total")
    print(
        f"\n{title}: median {1e6 * total:.1f} us a plan (probes included); the phases'"
        f" medians sum to {1e6 * sum(split.values()):.1f} us\n"
    )
    print("| phase | us | share |")
    print("|---|---|---|")
    for label, seconds in sorted(split.items(), key=lambda kv: -kv[1]):
        print(f"| {label} | {1e6 * seconds:.1f} | {100 * seconds / total:.0f} % |")


class OpenBox:
    """The open unit cube of :func:`open_box_spec` as a core problem: all valid."""

    lower = np.zeros(3)
    upper = np.ones(3)
    start = np.full(3, 0.1)
    goal = np.full(3, 0.9)

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Every state is valid."""
        return np.ones(np.shape(Q)[0], dtype=bool)

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Every motion is valid."""
        return np.ones(np.shape(A)[0], dtype=bool)


CORE_PROBLEMS: dict[str, Callable[[], Any]] = {
    "paper": DeploymentProblem.paper,
    "open-box": OpenBox,
}


def pieces(runs: int) -> None:
    """Print the set-up costs a plan pays once: median of ``runs`` calls each, in a loop."""
    from detumbler.planning import budget
    from detumbler.planning.sampling import HaltonSampler

    ss = setup("paper")
    si, pdef = ss.getSpaceInformation(), ss.getProblemDefinition()
    si.setup()
    lo, hi = np.zeros(3), np.ones(3)
    seeds = iter(range(10**6, 10**7))

    def k_of_n(n: int) -> int:
        return min(bifmt.nearest_count(n, 3, 0.2), n - 1)

    calls: dict[str, Callable[[], object]] = {
        "HaltonSampler, a new seed": lambda: HaltonSampler(lo, hi, next(seeds)),
        "HaltonSampler, the same seed": lambda: HaltonSampler(lo, hi, 5),
        "check_memory, N = 10": lambda: budget.check_memory(10, 3, k_of_n, 2),
        "BiFMTStar(samples=10, seed=3)": lambda: bifmt.BiFMTStar(samples=10, seed=3),
        "OMPLProblem(si, pdef, batch=False)": lambda: pm.OMPLProblem(si, pdef, batch=False),
    }
    print(f"\n| set-up step | median of {runs} calls [us] |")
    print("|---|---|")
    for label, call in calls.items():
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        print(f"| {label} | {1e6 * statistics.median(times):.1f} |")


def main() -> None:
    """Parse options, run the configurations interleaved, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--samples", type=int, nargs="+", default=[10, 100])
    parser.add_argument("--problems", nargs="+", default=["paper"], choices=list(CORE_PROBLEMS))
    parser.add_argument("--no-phases", action="store_true")
    parser.add_argument("--pieces", action="store_true", help="only the set-up steps' costs")
    parser.add_argument(
        "--warm", action="store_true", help="time each run right after the same run (warm caches)"
    )
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_ERROR)
    bifmt.warm_up()
    if args.pieces:
        pieces(4 * args.runs)
        return
    Run = Callable[[int], tuple[float, float, bool]]
    configs: list[tuple[str, str, str, int, Run]] = []
    setups: dict[str, Any] = {}
    for prob in args.problems:
        problem = CORE_PROBLEMS[prob]()
        ss = setups[prob] = setup(prob)
        for n in args.samples:
            for name in CORES:
                run: Run = lambda s, name=name, n=n, p=problem: time_core(name, p, n, s)  # noqa: E731
                configs.append((prob, "core", name, n, run))
            for name in OMPL:
                run = lambda s, name=name, n=n, ss=ss: time_ompl(ss, name, n, s)  # noqa: E731
                configs.append((prob, "ompl", name, n, run))
    for *_, run in configs:  # warm-up
        run(0)
    rows: list[list[tuple[float, float, bool]]] = [[] for _ in configs]
    order = np.random.default_rng(0)
    for r in range(args.runs):
        # a fresh order each round: a run after another problem's or planner's run
        # pays for cold caches, and so every configuration gets random predecessors
        for i in order.permutation(len(configs)):
            if args.warm:  # the same plan (another seed) just before: caches warm
                configs[i][-1](10**6 + r)
            rows[i].append(configs[i][-1](r + 1))
    warm = ", each right after the same run (--warm)" if args.warm else ""
    print(f"{args.runs} interleaved runs per row{warm}; medians\n")
    print("ratio: to OMPL's BFMT (FMT for FMTStar/FMTstar) at the same N through SimpleSetup\n")
    print("| problem | path | N | planner | solved | median [ms] | ratio | in core plan [ms] |")
    print("|---|---|---|---|---|---|---|---|")
    med = {c[:4]: statistics.median(x[0] for x in v) for c, v in zip(configs, rows, strict=True)}
    for (prob, path, name, n, _), v in zip(configs, rows, strict=True):
        ref = "FMT" if name.startswith("FMT") else "BFMT"
        inner = statistics.median(x[1] for x in v)
        inner_text = f"{1e3 * inner:.3f}" if name not in ("BFMT", "FMT") else "-"
        t = med[prob, path, name, n]
        print(
            f"| {prob} | {path} | {n} | {name} | {sum(x[2] for x in v)} | {1e3 * t:.3f} "
            f"| {t / med[prob, 'ompl', ref, n]:.2f} | {inner_text} |"
        )
    if args.no_phases:
        return
    for prob in args.problems:
        for n in args.samples:
            split = phases_core("BiFMTStar", CORE_PROBLEMS[prob](), n, args.runs)
            print_phases(f"{prob}, core BiFMTStar, N = {n}", split)
            split = phases_ompl(setups[prob], "BiFMTstar", n, args.runs)
            print_phases(f"{prob}, SimpleSetup BiFMTstar, N = {n}", split)


if __name__ == "__main__":
    main()
