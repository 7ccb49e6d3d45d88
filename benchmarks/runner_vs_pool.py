"""Wall time and database rows: the Dask runner against another `detumbler` (the old pool).

Runs ``detumbler benchmark EXPERIMENT --jobs J`` with two installations in
turn (``--old`` first, then ``--new``; ``--repeats`` rounds, interleaved),
each into its own folder, and prints the wall times, their ratio of medians
and whether the databases hold the same rows. Rows are compared per
(query, planner, run): solved and solution length for the deterministic
planners (the FMT family, seeded per run), solved and status for all.

    python benchmarks/runner_vs_pool.py paper-random --jobs 2 --old OLD --new NEW

with OLD and NEW command lines such as ``/work/main/.venv/bin/detumbler`` and
``"env PYTHONPATH=src:plugins .venv/bin/python -m detumbler"``.
"""

from __future__ import annotations

import argparse
import shlex
import sqlite3
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

DETERMINISTIC = {"BiFMTstar", "FMTstar", "FMT", "BFMT"}


def rows(db: Path) -> dict[tuple[str, str, int], tuple[int, float | None, int]]:
    """(query, planner, run index) -> (solved, solution length, status)."""
    con = sqlite3.connect(db)
    try:
        found = con.execute(
            "SELECT e.name, p.name, runs.solved, runs.solution_length, runs.status FROM runs"
            " JOIN experiments e ON runs.experimentid = e.id"
            " JOIN plannerConfigs p ON runs.plannerid = p.id ORDER BY runs.id"
        ).fetchall()
    finally:
        con.close()
    out, seen = {}, {}
    for exp, planner, solved, length, status in found:
        name = planner.removeprefix("geometric_")
        k = seen.get((exp, name), 0)
        seen[(exp, name)] = k + 1
        out[(exp, name, k)] = (solved, length, status)
    return out


def compare(a: Path, b: Path) -> str:
    """Which rows of two databases differ (deterministic planners fully, others by status)."""
    ra, rb = rows(a), rows(b)
    if set(ra) != set(rb):
        return f"different runs: {len(ra)} vs {len(rb)} rows"
    diff = []
    for key, (solved, length, status) in ra.items():
        other = rb[key]
        if key[1] in DETERMINISTIC:
            same = (solved, status) == other[::2] and (
                length == other[1] or (length and other[1] and abs(length - other[1]) < 1e-9)
            )
        else:
            same = (solved, status) == (other[0], other[2])
        if not same:
            diff.append(key)
    return f"{len(ra)} rows, {len(diff)} differ" + (f": {diff[:5]}" if diff else "")


def main() -> None:
    """Run both commands in turn, print times, ratio and the row comparison."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiment")
    p.add_argument("--old", required=True, help="command line of the other detumbler")
    p.add_argument("--new", required=True, help="command line of this detumbler")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--extra", default="", help="more flags for both (--quick, --runs 2)")
    args = p.parse_args()
    work = Path(tempfile.mkdtemp(prefix="runner-vs-pool-"))
    times: dict[str, list[float]] = {"old": [], "new": []}
    dbs: dict[str, Path] = {}
    for r in range(args.repeats):
        for which in ("old", "new"):
            out = work / f"{which}{r}"
            cmd = [*shlex.split(getattr(args, which)), "benchmark", args.experiment]
            cmd += ["--jobs", str(args.jobs), "--out", str(out), *shlex.split(args.extra)]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[which].append(time.perf_counter() - t0)
            dbs[which] = out / args.experiment / f"{args.experiment}.db"
            print(f"{which} round {r}: {times[which][-1]:.1f} s", flush=True)
    old, new = statistics.median(times["old"]), statistics.median(times["new"])
    print(f"median wall time: old {old:.1f} s, new {new:.1f} s, new/old {new / old:.3f}")
    print(f"rows (last round): {compare(dbs['old'], dbs['new'])}")
    print(f"folders: {work}")


if __name__ == "__main__":
    main()
