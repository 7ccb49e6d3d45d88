"""What a new user waits for: the first plan on a fresh install, then every warm one.

Each measurement runs in a fresh process. A fresh install is an empty numba
cache (``NUMBA_CACHE_DIR`` pointed at a new empty folder: numba then compiles
every kernel it needs, as on a machine where the project was just installed);
a warm run finds the cache that earlier runs of the same folder filled.

- ``detumbler plan`` (the paper's scenario, README's first command): wall time
  with an empty cache, then the median of ``--runs`` warm runs.
- The OMPL README example (``BiFMTstar`` on a 2-D disc problem, 2000 samples):
  on an empty cache, ``ss.setup()`` then ``ss.solve(1.0)``; on another empty
  cache, ``planner.solve(1.0)`` without ``setup()`` and ``ss.solve(1.0)``
  without ``ss.setup()`` (``SimpleSetup.solve`` calls the planner's
  ``setup()`` itself); then the same warm.

Usage::

    python benchmarks/bench_first_plan.py [--runs 10] [--json FILE]

The ``detumbler`` on ``PATH`` next to this interpreter is the one measured.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

OMPL_EXAMPLE = r"""
import json, sys, time
t0 = time.perf_counter()
import ompl.base as ob
import ompl.geometric as og
from detumbler_ompl import BiFMTstar

mode = sys.argv[1]
space = ob.RealVectorStateSpace(2)
space.setBounds(-1.0, 1.0)
ss = og.SimpleSetup(space)
ss.setStateValidityChecker(lambda s: s[0] ** 2 + s[1] ** 2 > 0.3**2)
start, goal = space.allocState(), space.allocState()
start[0], start[1], goal[0], goal[1] = -0.8, 0.0, 0.8, 0.0
ss.setStartAndGoalStates(start, goal)
planner = BiFMTstar(ss.getSpaceInformation(), samples=2000, seed=1)
ss.setPlanner(planner)
out = {"import_s": time.perf_counter() - t0}
if mode == "setup":
    t = time.perf_counter(); ss.setup(); out["setup_s"] = time.perf_counter() - t
if mode == "planner":  # the planner alone, no setup() at all
    planner.setProblemDefinition(ss.getProblemDefinition())
    t = time.perf_counter(); status = planner.solve(1.0)
else:
    t = time.perf_counter(); status = ss.solve(1.0)
out["solve_s"] = time.perf_counter() - t
out["status"] = str(status)
out["solved"] = bool(ss.haveExactSolutionPath()) if mode != "planner" else (
    "Exact" in str(status))
print(json.dumps(out))
sys.stdout.flush()
import os; os._exit(0)
"""


def _env(cache: Path) -> dict[str, str]:
    return {**os.environ, "NUMBA_CACHE_DIR": str(cache)}


def _detumbler() -> str:
    return str(Path(sys.executable).with_name("detumbler"))


def time_plan(cache: Path, cwd: Path) -> float:
    """Wall time [s] of one ``detumbler plan`` with numba's cache at ``cache``."""
    t = time.perf_counter()
    subprocess.run(
        [_detumbler(), "plan"], env=_env(cache), cwd=cwd, check=True, capture_output=True
    )
    return time.perf_counter() - t


def ompl_example(cache: Path, mode: str) -> dict[str, Any]:
    """The OMPL README example in a fresh process; ``mode``: setup, solve or planner."""
    t = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", OMPL_EXAMPLE, mode],
        env=_env(cache),
        check=True,
        capture_output=True,
        text=True,
    )
    out: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    out["process_s"] = time.perf_counter() - t
    return out


def main() -> None:
    """Measure and print (and with ``--json`` save) the first and warm figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10, help="warm runs of each (default 10)")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        results: dict[str, Any] = {"load": os.getloadavg()[0]}
        plan_cache = root / "plan-cache"
        results["plan_cold_s"] = time_plan(plan_cache, root)
        warm = [time_plan(plan_cache, root) for _ in range(args.runs)]
        results["plan_warm_s"] = {"median": statistics.median(warm), "runs": warm}
        results["ompl_setup_then_solve_cold"] = ompl_example(root / "ompl-a", "setup")
        results["ompl_planner_solve_without_setup_cold"] = ompl_example(root / "ompl-b", "planner")
        results["ompl_ss_solve_without_setup_cold"] = ompl_example(root / "ompl-c", "solve")
        results["ompl_setup_then_solve_warm"] = ompl_example(root / "ompl-a", "setup")
        results["ompl_ss_solve_without_setup_warm"] = ompl_example(root / "ompl-a", "solve")
        results["load_after"] = os.getloadavg()[0]
    print(json.dumps(results, indent=1))
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
