"""Where a collision-checked plan spends its time, with the kernel backend.

Usage::

    python benchmarks/profile_collision_plan.py [--experiment deck-obstacle] [--runs 5]

For the first query of the experiment (kernel backend) and seeds 1..runs,
three ways of planning it: OMPL's ``SimpleSetup`` with our BiFMTstar and
FMTstar (the batch fast path, as ``bench_collision.py`` runs them) and the
core ``BiFMTStar().plan(problem)`` on the ``DeploymentProblem`` itself.

1. Without a profiler: median planning time, the time inside the kernel's
   entry points (``CollisionKernel.classify`` for state batches,
   ``classify_segments`` for motions, timed with ``time.perf_counter``
   around each call, coal's fallback included), states classified (sampling
   and motions apart), motions checked and how many were invalid.
2. Under ``cProfile`` (which slows the Python parts more than the numba
   ones): cumulative times of the parts of a plan, per plan.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Callable
from typing import Any

import ompl.util as ou
from detumbler_ompl.solver import solve

from detumbler.model import kernel as kernel_module
from detumbler.planning.bifmt import BiFMTStar
from detumbler_bench import experiments

#: (label, file name ending, function): cumulative times printed, in this order.
PARTS = (
    ("whole solve call (OMPL) or plan call (core)", ("solver.py", "solve")),
    (
        "  registry lookup of the planner (outside the planning time)",
        ("registry.py", "make_planner"),
    ),
    ("  planner core plan()", ("bifmt.py", "plan")),
    ("    sampling, state batches (sample_free)", ("sampling.py", "sample_free")),
    ("      of which kernel classify_batch", ("classify.py", "classify_batch")),
    ("    wavefront expansion (numba)", ("_wavefront.py", "expand")),
    (
        "    neighbour grid (its k-NN rows are filled inside the expansion)",
        ("_neighbours.py", "build_grid"),
    ),
    ("    motion checks (OMPL adapter)", ("detumbler_ompl/problem.py", "segments_free")),
    ("    motion checks (DeploymentProblem)", ("planning/problem.py", "segments_free")),
    ("      of which kernel classify_segments", ("classify.py", "classify_segments")),
    ("      of which coal (undecided states)", ("collision.py", "_coal_free")),
)


class KernelMeter:
    """Times the kernel's entry points and counts their states and motions."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.batch_states = 0
        self.motion_states = 0
        self.motions = 0
        self.invalid = 0
        kernel = kernel_module.CollisionKernel
        batch, segments = kernel.classify_states, kernel.classify_segments

        def timed_batch(k: Any, Q: Any) -> Any:
            t = time.perf_counter()
            out = batch(k, Q)
            self.seconds += time.perf_counter() - t
            self.batch_states += len(Q)
            return out

        def timed_segments(k: Any, A: Any, *args: Any) -> Any:
            t = time.perf_counter()
            codes, checked = segments(k, A, *args)
            self.seconds += time.perf_counter() - t
            self.motion_states += checked
            self.motions += len(A)
            self.invalid += int((codes == 1).sum())
            return codes, checked

        kernel.classify_states = timed_batch  # type: ignore[method-assign]
        kernel.classify_segments = timed_segments  # type: ignore[method-assign]

    def reset(self) -> None:
        """Zero the counters."""
        self.seconds = 0.0
        self.batch_states = self.motion_states = self.motions = self.invalid = 0


def measure(label: str, plan: Callable[[int], float], meter: KernelMeter, runs: int) -> None:
    """Print the unprofiled numbers, then the profiled split, of ``runs`` plans."""
    rows = []
    for seed in range(1, runs + 1):
        meter.reset()
        seconds = plan(seed)
        rows.append(
            (
                seconds,
                meter.seconds,
                meter.batch_states,
                meter.motion_states,
                meter.motions,
                meter.invalid,
            )
        )
    med = [statistics.median(r[i] for r in rows) for i in range(6)]
    print(f"### {label} ({runs} runs, medians)\n")
    print(
        f"planning {1e3 * med[0]:.1f} ms; kernel entry points {1e3 * med[1]:.1f} ms "
        f"({100 * med[1] / med[0]:.0f} %); states classified: {med[2]:.0f} in state "
        f"batches (sampling, start, goals), {med[3]:.0f} on {med[4]:.0f} motions "
        f"({med[3] / max(med[4], 1):.1f} per motion, {med[5]:.0f} motions invalid); "
        f"{1e6 * med[1] / max(med[2] + med[3], 1):.2f} us per state in the kernel\n"
    )
    profile = cProfile.Profile()
    profile.enable()
    for seed in range(1, runs + 1):
        plan(seed)
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    print("| under cProfile (cumulative) | ms per plan |")
    print("|---|---|")
    for name, (ending, function) in PARTS:
        cumulative = sum(
            row[3]
            for (filename, _, func), row in stats.items()
            if filename.endswith(ending) and func == function
        )
        if cumulative > 0:
            print(f"| {name} | {1e3 * cumulative / runs:.2f} |")
    print()


def main() -> None:
    """Parse the options and print the three profiles."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="deck-obstacle")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--samples", type=int, default=1000)
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_WARN)
    exp = experiments.get(args.experiment)
    query = exp.build(exp.queries, exp.seed)[0]
    if query.collision_backend != "kernel":
        raise SystemExit(f"{args.experiment} does not use the kernel backend")
    solve(query, planner="BiFMTstar", samples=200, seed=0)  # compile
    meter = KernelMeter()
    n = args.samples

    def ompl(planner: str) -> Callable[[int], float]:
        def run(seed: int) -> float:
            r = solve(
                query, planner=planner, samples=n, seed=seed, time_limit=10, ordering="cost-to-go"
            )
            return float(r.stats.seconds)

        return run

    def core(seed: int) -> float:
        t = time.perf_counter()
        BiFMTStar(samples=n, seed=seed).plan(query.base)
        return time.perf_counter() - t

    print(f"## {args.experiment}, N = {n}, kernel backend\n")
    measure("OMPL SimpleSetup, BiFMTstar (batch fast path)", ompl("BiFMTstar"), meter, args.runs)
    measure("OMPL SimpleSetup, FMTstar (batch fast path)", ompl("FMTstar"), meter, args.runs)
    measure("core BiFMTStar().plan(problem)", core, meter, args.runs)


if __name__ == "__main__":
    main()
