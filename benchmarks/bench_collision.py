"""Collision kernel vs coal: per-state cost and planning time on the deck experiments.

Usage::

    python benchmarks/bench_collision.py [--states 10000] [--seeds 5] [--queries 5]

1. Per-state cost on our robot with the deck mast, wrist free (6-D): a batch
   of ``--states`` seeded random states through ``CollisionChecker.states_free``,
   and one state at a time through ``CollisionChecker.state_free`` (the
   scalar entry OMPL's per-state calls use), for ``backend="kernel"`` and
   ``backend="coal"``, interleaved, five repeats, medians. The kernel's
   share of states left to coal is printed too.
2. Planning: the ``deck-obstacle`` query (``--seeds`` seeds) and the first
   ``--queries`` ``deck-random`` queries (one seed each) with the same
   planners, N, motion resolution (the problem's 0.05 rad) and validity
   function, once with each backend, interleaved per run. Every returned path
   is re-checked by coal alone at 0.005 rad. Prints median planning times,
   their kernel/coal ratio, the ratio of the median CPU times of the
   planner's thread (``extra["cpu_seconds"]``: robust to other processes'
   load, which lengthens the short kernel runs' wall time relatively more),
   median costs and the ranking of planners by median time (terminating
   planners) and by median cost, per backend.

Times are wall-clock ``time.perf_counter`` / the planners' own solve time.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np
import ompl.util as ou
from detumbler_ompl.solver import solve

from detumbler.model.collision import CollisionChecker
from detumbler_bench import experiments

#: OMPL FMT/BFMT radius multiplier: the k of our eta = 0.2 (BFMT's default is 1.0).
RM = experiments.OMPL_RADIUS_MULTIPLIER

#: (label, registry name, settings, anytime): anytime planners run to the time limit.
PLANNERS: tuple[tuple[str, str, dict[str, Any], bool], ...] = (
    ("BiFMTstar", "BiFMTstar", {"heuristic": True}, False),
    ("FMTstar", "FMTstar", {"heuristic": True}, False),
    ("FMT", "FMT", {"heuristics": True, "radius_multiplier": RM}, False),
    ("BFMT", "BFMT", {"radius_multiplier": RM}, False),
    ("RRTConnect", "RRTConnect", {}, False),
    ("RRTstar", "RRTstar", {}, True),
    ("BITstar", "BITstar", {}, True),
)
BACKENDS = ("kernel", "coal")
FINE = 0.005  # [rad], re-validation step


def per_state(n: int) -> None:
    """Print the per-state cost of both backends (batch and one at a time)."""
    obstacles = experiments.deck_obstacles()
    checkers = {b: CollisionChecker(obstacles=obstacles, backend=b) for b in BACKENDS}
    rng = np.random.default_rng(0)
    Q = rng.uniform(-np.pi, np.pi, (n, 6))
    rows = [list(q) for q in Q[: min(n, 2000)]]
    batch: dict[str, list[float]] = {b: [] for b in BACKENDS}
    single: dict[str, list[float]] = {b: [] for b in BACKENDS}
    for c in checkers.values():  # warm up
        c.states_free(Q[:10])
    for _ in range(5):
        for b, c in checkers.items():
            t = time.perf_counter()
            c.states_free(Q)
            batch[b].append((time.perf_counter() - t) / n)
            t = time.perf_counter()
            for q in rows:
                c.state_free(q)
            single[b].append((time.perf_counter() - t) / len(rows))
    kernel = checkers["kernel"].kernel
    assert kernel is not None
    codes = kernel.classify_states(Q)
    unsure = float(np.mean(codes == 2))
    ref = checkers["coal"].states_free(Q)
    same = bool(np.array_equal(checkers["kernel"].states_free(Q), ref))
    # Were undecided states called invalid instead of asking coal: the
    # coal-free states that would be lost.
    lost = int(np.count_nonzero((codes == 2) & ref))
    print(f"## Per-state cost, deck mast, 6-D, {n} random states (5 repeats, medians)\n")
    print("| backend | batch [us/state] | one at a time [us/state] |")
    print("|---|---|---|")
    for b in BACKENDS:
        mb, ms = statistics.median(batch[b]), statistics.median(single[b])
        print(f"| {b} | {1e6 * mb:.2f} | {1e6 * ms:.2f} |")
    rb = statistics.median(batch["kernel"]) / statistics.median(batch["coal"])
    rs = statistics.median(single["kernel"]) / statistics.median(single["coal"])
    print(
        f"\nkernel/coal: batch {rb:.3f}, one at a time {rs:.3f}; states left to coal: "
        f"{100 * unsure:.2f} %; answers equal to coal's: {same}; coal-free states the "
        f"kernel could not prove free: {lost} of {int(ref.sum())}\n"
    )


def _coal_path_ok(checker: CollisionChecker, query: Any, path: np.ndarray) -> bool:
    """Every state of ``path`` at ``FINE`` rad in bounds and coal-free."""
    states = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / FINE)))
        states.append(a + np.linspace(0, 1, k + 1)[1:, None] * (b - a))
    S = np.vstack(states)
    tol = query.base.tolerance
    inside = np.all((S >= query.lower - tol) & (S <= query.upper + tol))
    return bool(inside and checker.coal_states_free(query.base.to_full(S)).all())


def planning(seeds: int, queries: int, samples: int, time_limit: float) -> None:
    """Print the planning comparison on deck-obstacle and deck-random."""
    coal = CollisionChecker(obstacles=experiments.deck_obstacles(), backend="coal")
    for name, picks in (("deck-obstacle", [0] * seeds), ("deck-random", list(range(queries)))):
        built = {}
        for b in BACKENDS:
            exp = experiments.get(name if b == "kernel" else f"{name}-coal")
            built[b] = exp.build(exp.queries, exp.seed)
        for q in built["kernel"]:
            solve(q, planner="BiFMTstar", samples=200, seed=0)  # warm up compiled code
        times: dict[tuple[str, str], list[float]] = {}
        cpu: dict[tuple[str, str], list[float]] = {}
        costs: dict[tuple[str, str], list[float]] = {}
        bad: dict[tuple[str, str], int] = {}
        solved = {b: 0 for b in BACKENDS}
        runs = 0
        for run, qi in enumerate(picks):
            for label, planner, settings, _ in PLANNERS:
                for b in BACKENDS:  # interleaved: load changes hit both alike
                    q = built[b][qi]
                    r = solve(
                        q,
                        planner=planner,
                        samples=samples,
                        seed=run + 1,
                        time_limit=time_limit,
                        **settings,
                    )
                    times.setdefault((label, b), []).append(r.stats.seconds)
                    cpu.setdefault((label, b), []).append(r.extra["cpu_seconds"])
                    if r.solved:
                        solved[b] += 1
                        costs.setdefault((label, b), []).append(r.cost)
                        if not _coal_path_ok(coal, q, np.asarray(r.path)):
                            bad[(label, b)] = bad.get((label, b), 0) + 1
            runs += 1
        print(
            f"## {name}: {runs} runs per planner and backend, N = {samples}, "
            f"time limit {time_limit} s, resolution {built['kernel'][0].resolution} rad\n"
        )
        print(
            "| planner | kernel time [ms] | coal time [ms] | ratio | CPU time ratio "
            f"| kernel cost | coal cost | paths colliding at {FINE} rad: kernel, coal |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for label, _, _, anytime in PLANNERS:
            tk = statistics.median(times[(label, "kernel")])
            tc = statistics.median(times[(label, "coal")])
            uk = statistics.median(cpu[(label, "kernel")])
            uc = statistics.median(cpu[(label, "coal")])
            ck = statistics.median(costs.get((label, "kernel"), [float("nan")]))
            cc = statistics.median(costs.get((label, "coal"), [float("nan")]))
            mark = " (anytime)" if anytime else ""
            print(
                f"| {label}{mark} | {1e3 * tk:.1f} | {1e3 * tc:.1f} | {tk / tc:.3f} "
                f"| {uk / uc:.3f} | {ck:.4f} | {cc:.4f} | {bad.get((label, 'kernel'), 0)}, "
                f"{bad.get((label, 'coal'), 0)} |"
            )
        for b in BACKENDS:
            by_time = sorted(
                (lab for lab, _, _, anytime in PLANNERS if not anytime),
                key=lambda lab, b=b: statistics.median(times[(lab, b)]),
            )
            by_cost = sorted(
                (lab for lab, *_ in PLANNERS if (lab, b) in costs),
                key=lambda lab, b=b: statistics.median(costs[(lab, b)]),
            )
            print(
                f"\n{b}: by time {' < '.join(by_time)}; by cost {' < '.join(by_cost)}; "
                f"solved {solved[b]}/{runs * len(PLANNERS)}"
            )
        print()


def main() -> None:
    """Parse the options and print both Markdown sections."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=10000)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--queries", type=int, default=5)
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--time-limit", type=float, default=1.0)
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_WARN)
    per_state(args.states)
    planning(args.seeds, args.queries, args.samples, args.time_limit)


if __name__ == "__main__":
    main()
