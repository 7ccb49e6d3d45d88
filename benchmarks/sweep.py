"""Sweep N for the FMT family: the paper's "2^(d-1) times faster" claim, measured.

Usage::

    python benchmarks/sweep.py [--out benchmarks/results/sweep] [--max-n 64000]
        [--seeds 3] [--time-limit 120] [--dims 3 6]

Two problems, both with analytic validity so that 64000 samples finish here:

* d = 3: the paper's query on the constrained subspace (eqs. 27-29);
* d = 6: the unit box [0, 1]^6 minus a ball of radius 0.35 at its centre,
  from (0.1, ..., 0.1) to (0.9, ..., 0.9): the straight segment is blocked.

For each N: our BiFMTStar against our FMTStar on identical samples (same
seed, same Halton set, same k-nearest graph), and OMPL's BFMT against FMT
(FMT with ``heuristics`` on, BFMT's default, so that the two differ by the
second tree only; both k-nearest, OMPL's default, at radius multiplier 1.1,
the k of our eta = 0.2; BFMT's own default is 1.0). OMPL's planners call a
plain-Python per-state validity function, ours the numpy batch one; both
check the same set. OMPL runs through ``planner.solve(timedPlannerTerminationCondition)``.
Writes ``results.md``, ``sweep.json`` and ``time.png``, ``cost.png``, ``ratio.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from detumbler.planning.bifmt import BiFMTStar, FMTStar, warm_up
from detumbler.planning.problem import DeploymentProblem
from detumbler_bench.ball import BallProblem

SIZES = (250, 500, 1000, 2000, 4000, 8000, 16000, 32000, 64000)


def paper_problem() -> Any:
    """The paper query (d = 3, analytic validity, eqs. 27-29) set up for the sweep.

    Returns:
        ``DeploymentProblem.paper()`` with two attributes added: ``state_free``,
        a plain-Python per-state check of the same set for OMPL, and ``optimum``,
        the analytic optimal cost pi sqrt(21) / 4.
    """
    problem = DeploymentProblem.paper()
    tol = problem.tolerance
    pi = math.pi

    def valid(q: list[float]) -> bool:
        q1, q2, q3 = q
        return (
            -pi - tol <= q1 <= pi + tol
            and -tol <= q2 <= pi + tol
            and -pi - tol <= q3 <= pi + tol
            and -tol <= q2 + q3 <= pi + tol
        )

    problem.state_free = valid  # type: ignore[attr-defined]
    problem.optimum = math.pi * math.sqrt(21) / 4  # type: ignore[attr-defined]
    return problem


def ours(cls: type[BiFMTStar], problem: Any, n: int, seed: int, limit: float) -> dict[str, Any]:
    """Run one of our planners once, under a wall-clock limit.

    Args:
        cls: :class:`BiFMTStar` or :class:`FMTStar`.
        problem: the planning problem.
        n: sample count N.
        seed: the planner's seed.
        limit: time limit [s], polled through ``plan``'s ``should_stop``.

    Returns:
        ``solved``; ``time``, the planner's own wall time [s]; ``cost`` (``None``
        when unsolved); ``expansions`` (wavefront expansions) and ``edge_checks``
        (motion checks).
    """
    deadline = time.perf_counter() + limit
    r = cls(samples=n, seed=seed).plan(problem, lambda: time.perf_counter() > deadline)
    return {
        "solved": r.solved,
        "time": r.stats.seconds,
        "cost": r.cost if r.solved else None,
        "expansions": r.stats.iterations,
        "edge_checks": r.stats.collision_checks,
    }


def ompl_runner(problem: Any) -> Any:
    """Set up OMPL on ``problem`` and return a runner of its FMT and BFMT.

    The validity checker calls ``problem.state_free`` per state; the motion
    resolution is ``problem.resolution`` as a fraction of the box diagonal.

    Args:
        problem: a problem with ``lower``, ``upper``, ``start``, ``goal``,
            ``resolution`` and ``state_free``.

    Returns:
        ``run(name, n, seed, limit) -> dict``: for ``name`` ``"FMT"`` (heuristics
        on) or ``"BFMT"``, reseeds OMPL's RNG with ``seed + 1``, plans once with
        N = ``n`` under a ``limit`` [s] ``timedPlannerTerminationCondition``, and
        gives ``solved``, ``time`` (``planner.solve`` alone) [s] and ``cost``
        (path length, ``None`` when unsolved).
    """
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    extent = float(np.linalg.norm(problem.upper - problem.lower))
    si = real_vector_si(problem, problem.resolution / extent)

    def run(name: str, n: int, seed: int, limit: float) -> dict[str, Any]:
        # heuristics on for both: FMT set to BFMT's default
        solved, seconds, cost = solve_fmt(si, problem, name, n, seed, limit, True)
        return {"solved": solved, "time": seconds, "cost": cost if solved else None}

    return run


def real_vector_si(problem: Any, resolution: float) -> Any:
    """OMPL's ``SpaceInformation`` of a box problem with a plain Python per-state checker.

    ``resolution`` is the motion-check step as a fraction of the space's extent.
    """
    import ompl.base as ob

    d = problem.lower.shape[0]
    space = ob.RealVectorStateSpace(d)
    bounds = ob.RealVectorBounds(d)
    for i in range(d):
        bounds.setLow(i, float(problem.lower[i]))
        bounds.setHigh(i, float(problem.upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    check = problem.state_free
    si.setStateValidityChecker(lambda s: check([s[i] for i in range(d)]))
    si.setStateValidityCheckingResolution(resolution)
    si.setup()
    return si


def solve_fmt(
    si: Any, problem: Any, name: str, n: int, seed: int, limit: float, heuristics: bool
) -> tuple[bool, float, float]:
    """One timed run of OMPL's FMT or BFMT on ``si``: ``(solved, seconds, cost)``.

    N = ``n`` samples, radius multiplier 1.1 for both (BFMT's default is 1.0):
    the k of our eta = 0.2; ``seconds`` is ``planner.solve`` alone; ``cost``
    is the path length (``nan`` when unsolved).
    """
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.RNG.setSeed(seed + 1)
    space = si.getStateSpace()
    d = problem.lower.shape[0]
    pdef = ob.ProblemDefinition(si)
    start, goal = space.allocState(), space.allocState()
    for i in range(d):
        start[i], goal[i] = float(problem.start[i]), float(problem.goal[i])
    pdef.setStartAndGoalStates(start, goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = og.FMT(si) if name == "FMT" else og.BFMT(si)
    planner.setNumSamples(n)
    planner.setRadiusMultiplier(1.1)
    planner.setHeuristics(heuristics)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    status = planner.solve(ob.timedPlannerTerminationCondition(limit))
    seconds = time.perf_counter() - t0
    solved = pdef.hasExactSolution() and status == ob.PlannerStatus.EXACT_SOLUTION
    return solved, seconds, pdef.getSolutionPath().length() if solved else math.nan


def sweep(problem: Any, sizes: list[int], seeds: int, limit: float, log: Any) -> dict[str, Any]:
    """Run the four planners for every N on one problem.

    Each N gets ``seeds`` seeds (one above N = 16000); per seed BiFMTstar,
    FMTstar, BFMT and FMT run in turn, so that load changes hit them alike.

    Args:
        problem: the planning problem (see :func:`ompl_runner` for what it needs).
        sizes: sample counts N.
        seeds: seeds per N up to 16000.
        limit: time limit per run [s].
        log: called after each N as ``log(n, {planner: median time [s]})``.

    Returns:
        ``{str(n): {planner: [run dict, ...]}}`` with the dicts of :func:`ours`
        and :func:`ompl_runner`.
    """
    run_ompl = ompl_runner(problem)
    out: dict[str, Any] = {}
    for n in sizes:
        row: dict[str, list[dict[str, Any]]] = {}
        k = seeds if n <= 16000 else 1
        for seed in range(k):
            # Interleaved per seed so that load on the shared machine hits all alike.
            row.setdefault("BiFMTstar", []).append(ours(BiFMTStar, problem, n, seed, limit))
            row.setdefault("FMTstar", []).append(ours(FMTStar, problem, n, seed, limit))
            row.setdefault("BFMT", []).append(run_ompl("BFMT", n, seed, limit))
            row.setdefault("FMT", []).append(run_ompl("FMT", n, seed, limit))
        out[str(n)] = row
        log(n, {p: _median(r, "time") for p, r in row.items()})
    return out


def _median(runs: list[dict[str, Any]], key: str) -> float:
    values = [r[key] for r in runs if r["solved"] and r[key] is not None]
    return statistics.median(values) if values else math.nan


def _ratio(row: dict[str, list[dict[str, Any]]], key: str) -> float:
    return _median(row["FMTstar"], key) / _median(row["BiFMTstar"], key)


def table(name: str, d: int, data: dict[str, Any], optimum: float) -> str:
    """Markdown table of one problem's sweep, against the paper's 2^(d-1) claim.

    Per N: runs, median times [ms] of the four planners (with the solved count
    where not all solved), the speed-ups FMTstar / BiFMTstar and FMT / BFMT,
    the ratio of median expansions, and median costs divided by ``optimum``.
    Medians are over the solved runs.

    Args:
        name: problem name, for the heading.
        d: dimension of the problem.
        data: the output of :func:`sweep`.
        optimum: the analytic optimal cost.

    Returns:
        The heading, the table and a note on costs, newline-terminated.
    """
    claim = 2 ** (d - 1)
    lines = [
        f"### {name} (d = {d}; paper's claim: Bi-FMT* {claim}x faster than FMT*)",
        "",
        "| N | runs | BiFMTstar ms | FMTstar ms | FMTstar / BiFMTstar | expansions FMTstar /"
        " BiFMTstar | BFMT ms | FMT ms | FMT / BFMT | cost BiFMTstar | cost FMTstar | cost BFMT |"
        " cost FMT |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, row in data.items():
        t = {p: _median(r, "time") * 1e3 for p, r in row.items()}
        c = {p: _median(r, "cost") / optimum for p, r in row.items()}
        ok = {p: sum(x["solved"] for x in r) for p, r in row.items()}
        runs = len(row["BiFMTstar"])

        def ms(p: str, t: dict[str, float] = t, ok: dict[str, int] = ok, runs: int = runs) -> str:
            return f"{t[p]:.1f}" + ("" if ok[p] == runs else f" ({ok[p]}/{runs} solved)")

        lines.append(
            f"| {n} | {runs} | {ms('BiFMTstar')} | {ms('FMTstar')} |"
            f" {t['FMTstar'] / t['BiFMTstar']:.2f} | {_ratio(row, 'expansions'):.2f} |"
            f" {ms('BFMT')} | {ms('FMT')} |"
            f" {t['FMT'] / t['BFMT']:.2f} | {c['BiFMTstar']:.4f} | {c['FMTstar']:.4f} |"
            f" {c['BFMT']:.4f} | {c['FMT']:.4f} |"
        )
    lines.append("")
    lines.append("Costs are medians divided by the optimum (analytic).")
    return "\n".join(lines) + "\n"


def plots(results: dict[str, Any], out: Path) -> None:
    """Write ``time.png``, ``cost.png`` and ``ratio.png`` under ``out``.

    Median time [s] and median cost / optimum against N (log axes), one panel
    per problem; then the measured speed-ups FMTstar / BiFMTstar and OMPL
    FMT / BFMT against N for every problem, with the paper's 2^(d-1) dotted.

    Args:
        results: ``{problem name: {"d", "optimum", "data"}}`` as in ``sweep.json``.
        out: output folder.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for key, fname, ylabel in (
        ("time", "time.png", "median time [s]"),
        ("cost", "cost.png", "median cost / optimum"),
    ):
        fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4))
        for ax, (name, entry) in zip(np.atleast_1d(axes), results.items(), strict=True):
            sizes = [int(n) for n in entry["data"]]
            for planner in ("BiFMTstar", "FMTstar", "BFMT", "FMT"):
                ys = [_median(entry["data"][str(n)][planner], key) for n in sizes]
                if key == "cost":
                    ys = [y / entry["optimum"] for y in ys]
                ax.plot(sizes, ys, marker="o", label=planner)
            ax.set_xscale("log")
            if key == "time":
                ax.set_yscale("log")
            ax.set_xlabel("N (samples)")
            ax.set_ylabel(ylabel)
            ax.set_title(f"{name}, d = {entry['d']}")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / fname, dpi=100)
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for entry in results.values():
        sizes = [int(n) for n in entry["data"]]
        rows = [entry["data"][str(n)] for n in sizes]
        ours_r = [_median(r["FMTstar"], "time") / _median(r["BiFMTstar"], "time") for r in rows]
        ompl_r = [_median(r["FMT"], "time") / _median(r["BFMT"], "time") for r in rows]
        line = ax.plot(sizes, ours_r, marker="o", label=f"FMTstar / BiFMTstar, d = {entry['d']}")
        ax.plot(sizes, ompl_r, marker="s", ls="--", color=line[0].get_color(),
                label=f"OMPL FMT / BFMT, d = {entry['d']}")  # fmt: skip
        ax.axhline(2 ** (entry["d"] - 1), color=line[0].get_color(), ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (samples)")
    ax.set_ylabel("speed-up of the bidirectional planner")
    ax.set_title("measured speed-up; dotted: paper's 2^(d-1)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "ratio.png", dpi=100)
    plt.close(fig)


def main() -> None:
    """Parse the options, run the sweep and write ``sweep.json``, ``results.md`` and plots.

    Loads the compiled kernels first (:func:`warm_up`), sweeps each problem in
    ``--dims`` over the sizes up to ``--max-n``, printing each N's median times
    as it goes, then prints the Markdown tables and the sweep's wall time.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/sweep")
    parser.add_argument("--max-n", type=int, default=64000)
    parser.add_argument("--seeds", type=int, default=3, help="seeds per N (1 above N = 16000)")
    parser.add_argument("--time-limit", type=float, default=120.0, help="per run [s]")
    parser.add_argument("--dims", type=int, nargs="+", default=[3, 6])
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    warm_up()
    sizes = [n for n in SIZES if n <= args.max_n]
    problems = {3: ("paper query", paper_problem()), 6: ("6-D box minus a ball", BallProblem())}
    results: dict[str, Any] = {}
    t0 = time.perf_counter()
    for d in args.dims:
        name, problem = problems[d]
        data = sweep(
            problem,
            sizes,
            args.seeds,
            args.time_limit,
            lambda n, t, d=d: print(d, n, t, flush=True),
        )
        results[name] = {"d": d, "optimum": problem.optimum, "data": data}
    (out / "sweep.json").write_text(json.dumps(results, indent=1))
    text = "".join(
        table(name, e["d"], e["data"], e["optimum"]) + "\n" for name, e in results.items()
    )
    text += f"Wall time of the sweep: {time.perf_counter() - t0:.0f} s.\n"
    (out / "results.md").write_text(text)
    plots(results, out)
    print(text)


if __name__ == "__main__":
    main()
