"""Which Bi-FMT* combination performs best: every neighbourhood x ordering x stop.

Usage::

    python benchmarks/bench_variants.py [--seeds 20] [--samples 1000] [--out FILE.md]

Runs :class:`~detumbler.planning.bifmt.BiFMTStar` on the paper query
(analytic validity, eqs. 27-29) with each combination of ``neighbourhood``
(knn, ball), ``ordering`` (cost-to-go, cost) and ``termination`` (optimal,
first-meeting), path length objective, same seeds (same Halton samples) for
every combination, runs interleaved (seed-major), one untimed warm-up per
combination. Then the full paper variant (J = tr(J J^T)) against the default
settings with J. Prints Markdown tables of success, median planner wall time
(``stats.seconds``), median expansions and median cost; path length is
reported as cost / optimum, the straight segment pi sqrt(21) / 4 (the valid set
is convex).
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import sys
from pathlib import Path
from typing import Any

from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.problem import DeploymentProblem

OPTIMUM = math.pi * math.sqrt(21) / 4

COMBOS = [
    {"neighbourhood": nb, "ordering": order, "termination": stop}
    for nb, order, stop in itertools.product(
        ("knn", "ball"), ("cost-to-go", "cost"), ("optimal", "first-meeting")
    )
]


def measure(configs: list[dict[str, Any]], samples: int, seeds: int) -> list[dict[str, Any]]:
    """Plan the paper query with each config for each seed, interleaved.

    Returns:
        One row per config: the config, ``runs``, ``success``, median
        ``seconds``, median ``expansions``, median ``cost`` and median
        ``edge_evaluations``.
    """
    problem = DeploymentProblem.paper()
    for cfg in configs:  # compile and warm caches, untimed
        BiFMTStar(samples=samples, seed=0, **cfg).plan(problem)
    runs: list[list[Any]] = [[] for _ in configs]
    for seed in range(seeds):
        for i, cfg in enumerate(configs):
            runs[i].append(BiFMTStar(samples=samples, seed=seed, **cfg).plan(problem))
    rows = []
    for cfg, results in zip(configs, runs, strict=True):
        ok = [r for r in results if r.solved]
        rows.append(
            {
                **cfg,
                "runs": len(results),
                "success": len(ok) / len(results),
                "seconds": statistics.median(r.stats.seconds for r in results),
                "expansions": statistics.median(r.stats.iterations for r in results),
                "edge_evaluations": statistics.median(r.stats.edge_evaluations for r in results),
                "cost": statistics.median(r.cost for r in ok) if ok else math.inf,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run both tables and print (and optionally write) them as Markdown."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    lines = [
        f"Paper query, analytic validity, N = {args.samples}, seeds 0-{args.seeds - 1}"
        f" ({args.seeds} runs per row, interleaved), path length objective.",
        "",
        "| neighbourhood | ordering | termination | success | median time [ms] |"
        " median expansions | median edge evaluations | median cost / optimum |",
        "|---|---|---|---|---:|---:|---:|---:|",
    ]
    for r in measure(COMBOS, args.samples, args.seeds):
        lines.append(
            f"| {r['neighbourhood']} | {r['ordering']} | {r['termination']} |"
            f" {r['success']:.0%} | {r['seconds'] * 1e3:.2f} | {r['expansions']:.0f} |"
            f" {r['edge_evaluations']:.0f} | {r['cost'] / OPTIMUM:.4f} |"
        )
    j_configs: list[dict[str, Any]] = [
        {"variant": "paper"},
        {"objective": "jacobian-trace", "ordering": "cost"},
        {"objective": "jacobian-trace", "ordering": "cost", "neighbourhood": "ball"},
    ]
    lines += [
        "",
        f"J = tr(J J^T) objective (no cost-to-go bound: cost order), N = {args.samples},"
        f" {args.seeds} runs per row:",
        "",
        "| settings | success | median time [ms] | median expansions | median J |",
        "|---|---|---:|---:|---:|",
    ]
    for r in measure(j_configs, args.samples, args.seeds):
        name = (
            "variant paper (ball, exact volume, first-meeting)"
            if r.get("variant") == "paper"
            else f"{r.get('neighbourhood', 'knn')}, estimated volume, optimal"
        )
        lines.append(
            f"| {name} | {r['success']:.0%} | {r['seconds'] * 1e3:.1f} |"
            f" {r['expansions']:.0f} | {r['cost']:.3f} |"
        )
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            f"`python benchmarks/bench_variants.py --seeds {args.seeds}"
            f" --samples {args.samples}`\n\n" + text
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
