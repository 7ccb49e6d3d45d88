"""One benchmark job in its own process: one planner, some queries, some runs.

``python -m detumbler_ompl.bench.worker SPEC.json`` runs ``ompl.tools.Benchmark``
and writes the OMPL log named in the spec plus a JSON side file with our
planners' per-run solution time and cost (OMPL 2.0.1's Python bindings
cannot record them as progress properties). A crash kills only this process.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import zlib
from pathlib import Path
from typing import Any


def run_job(spec: dict[str, Any]) -> None:
    """Run the job described by ``spec`` (see :func:`runner.make_jobs`).

    One planner on the queries ``spec["queries"]`` in turn, ``spec["runs"]``
    runs each, one ``ompl.tools.Benchmark`` per query writing the log
    ``spec["logs"][i]``. OMPL's RNG is reseeded from each query's identity
    and our planners' seeds derive from it too, so a query's runs do not
    depend on which job, or which other queries, it shares a process with.
    """
    import ompl.tools as ot
    import ompl.util as ou

    from detumbler_ompl.bench import experiments
    from detumbler_ompl.registry import make_planner
    from detumbler_ompl.solver import setup_for

    ou.setLogLevel(ou.LOG_NONE)
    exp = experiments.get(spec["experiment"], quick=spec["quick"])
    queries = exp.build(exp.queries, exp.seed)
    warm = False
    for q, log in zip(spec["queries"], spec["logs"], strict=True):
        ident = f"{spec['experiment']}/{q}/{spec['label']}/{spec['run_offset']}"
        ou.RNG.setSeed(zlib.crc32(ident.encode()) % 2**31 + 1)
        ss = setup_for(queries[q])
        si = ss.getSpaceInformation()
        settings = spec.get("settings", {})
        planner = make_planner(spec["planner"], si, samples=spec["samples"], **settings)
        planner.setName(spec["label"])
        if hasattr(planner, "last_result") and not warm:
            # Load our compiled kernels (numba's on-disk cache) before the
            # timed runs, as OMPL's planners are compiled ahead of time.
            from detumbler.planning.bifmt import warm_up

            warm_up()
            warm = True
        _benchmark(ot, ss, planner, spec, q, log)


def _benchmark(ot: Any, ss: Any, planner: Any, spec: dict[str, Any], q: int, log: str) -> None:
    bench = ot.Benchmark(ss, f"{spec['experiment']}-q{q:02d}")
    bench.addPlanner(planner)
    records: list[list[float | None]] = []
    base_seed = 1000 * q + spec["run_offset"]

    def pre(p: Any) -> None:
        if spec.get("crash_at") == spec["run_offset"] + len(records):
            # Fault injection for tests of the crash path: die like a segfault.
            os.kill(os.getpid(), signal.SIGSEGV)
        if hasattr(p, "last_result"):
            p.seed = base_seed + len(records)

    def post(p: Any, run: Any) -> None:
        result = getattr(p, "last_result", None)
        if result is None:
            records.append([None, None])
        else:
            cost = float(result.cost) if result.solved else None
            records.append([float(result.stats.seconds), cost])

    bench.setPreRunEvent(pre)
    bench.setPostRunEvent(post)
    request = ot.Request()
    request.maxTime = float(spec["time_limit"])
    request.runCount = int(spec["runs"])
    request.displayProgress = False
    request.saveConsoleOutput = False
    request.simplify = False
    bench.benchmark(request)
    bench.saveResultsToFile(log)
    side = {"runs": records, "reports_progress": hasattr(planner, "last_result")}
    Path(log + ".json").write_text(json.dumps(side))


def main() -> None:
    """Entry point: read the spec, run, leave without nanobind's exit noise."""
    spec = json.loads(Path(sys.argv[1]).read_text())
    run_job(spec)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
