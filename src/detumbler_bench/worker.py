"""One benchmark job: one planner, some queries, some runs.

:func:`run_job` (called in a Dask worker process by
:func:`detumbler_bench.tasks.execute`) runs ``ompl.tools.Benchmark``
and writes the OMPL log named in the spec plus a JSON side file with our
planners' per-run solution time, cost and graph counts. OMPL 2.0.1's Python
bindings cannot declare parameters, record progress properties or override
``getPlannerData``, so for our planners the worker writes into the log what
OMPL writes for its own: the settings as the planner block's common
properties (``name = value``, as ``og.FMT``'s ``num_samples``) and the
``graph states`` / ``graph motions`` of each run. A crash kills only the
worker process.
"""

from __future__ import annotations

import functools
import json
import os
import signal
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
    from detumbler_ompl.registry import make_planner
    from detumbler_ompl.solver import setup_for

    ou.setLogLevel(ou.LOG_NONE)
    queries = _queries(spec["experiment"], spec["quick"])
    for q, log in zip(spec["queries"], spec["logs"], strict=True):
        ident = f"{spec['experiment']}/{q}/{spec['label']}/{spec['run_offset']}"
        ou.RNG.setSeed(zlib.crc32(ident.encode()) % 2**31 + 1)
        ss = setup_for(queries[q])
        si = ss.getSpaceInformation()
        settings = spec.get("settings", {})
        planner = make_planner(spec["planner"], si, samples=spec["samples"], **settings)
        planner.setName(spec["label"])
        if hasattr(planner, "last_result"):
            # Load our compiled kernels (numba's on-disk cache) before the
            # timed runs, as OMPL's planners are compiled ahead of time.
            planner.setProblemDefinition(ss.getProblemDefinition())
            planner.setup()
        _benchmark(ot, ss, planner, spec, q, log)


def prepare(spec: dict[str, Any]) -> None:
    """What a job needs before its runs, done once per process: imports, queries, kernels.

    Called before the job's time bound starts (a freshly started worker
    spends seconds here); :func:`run_job` would do the same on its own.
    """
    import ompl.tools  # noqa: F401
    import ompl.util  # noqa: F401
    from detumbler_ompl.registry import is_ompl_planner, make_planner
    from detumbler_ompl.solver import setup_for

    queries = _queries(spec["experiment"], spec["quick"])
    if not is_ompl_planner(spec["planner"]):
        ss = setup_for(queries[spec["queries"][0]])
        settings = spec.get("settings", {})
        planner = make_planner(spec["planner"], ss.getSpaceInformation(), **settings)
        planner.setProblemDefinition(ss.getProblemDefinition())
        planner.setup()


@functools.lru_cache(maxsize=8)
def _queries(name: str, quick: bool) -> list[Any]:
    """The experiment's queries, built once per worker process."""
    from detumbler_bench import experiments

    exp = experiments.get(name, quick=quick)
    return exp.build(exp.queries, exp.seed)


def _benchmark(ot: Any, ss: Any, planner: Any, spec: dict[str, Any], q: int, log: str) -> None:
    bench = ot.Benchmark(ss, f"{spec.get('name', spec['experiment'])}-q{q:02d}")
    bench.addPlanner(planner)
    records: list[dict[str, Any]] = []
    base_seed = 1000 * q + spec["run_offset"]

    def pre(p: Any) -> None:
        if spec.get("crash_at") == spec["run_offset"] + len(records):
            # Fault injection for tests of the crash path: die like a segfault.
            os.kill(os.getpid(), signal.SIGSEGV)
        if hasattr(p, "seed"):  # planners that take a seed get the run's
            p.seed = base_seed + len(records)

    def post(p: Any, run: Any) -> None:
        records.append(run_record(getattr(p, "last_result", None)))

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
    ours = hasattr(planner, "last_result")
    side: dict[str, Any] = {"runs": records, "reports_progress": ours}
    if ours:
        side["settings"] = planner_settings(planner, records)
        _patch_log(Path(log), spec["label"], side["settings"], records)
    Path(log + ".json").write_text(json.dumps(side))


def run_record(result: Any) -> dict[str, Any]:
    """One run of our planner as the side file keeps it.

    Args:
        result: the planner's ``last_result`` (a ``PlanResult``) or ``None``.

    Returns:
        ``seconds`` (the core's clock [s]), ``cost`` (``None`` unsolved),
        ``graph_states`` (graph nodes: samples, start and goal, as OMPL's
        FMT counts them), ``graph_motions`` (tree edges: nodes with a parent
        in a tree, as FMT's ``getPlannerData`` adds them; ``None`` when the
        run was stopped and its trees are not final), ``neighbours`` and
        ``radius`` of the graph. Unknown values are ``None``.
    """
    out: dict[str, Any] = dict.fromkeys(
        ("seconds", "cost", "graph_states", "graph_motions", "neighbours", "radius")
    )
    if result is None:
        return out
    out["seconds"] = float(result.stats.seconds)
    out["cost"] = float(result.cost) if result.solved else None
    trees = result.trees
    if trees is None:
        out["graph_states"] = result.stats.samples + 2 if result.stats.samples else 0
        return out
    out["graph_states"] = int(trees.samples.shape[0])
    if trees.parents is not None:
        out["graph_motions"] = int((trees.parents >= 0).sum())
    out["neighbours"] = trees.neighbours
    out["radius"] = None if trees.radius is None else float(trees.radius)
    return out


def _value(value: Any) -> str:
    """A setting as OMPL logs it: bools as 0/1, numbers in ``%g``, objects by type."""
    if hasattr(value, "item") and getattr(value, "shape", None) == ():
        value = value.item()  # a numpy scalar
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int | str):
        return str(value).replace("\n", " ")
    if isinstance(value, float):
        return f"{value:g}"
    if value is None:
        return "none"
    return type(value).__name__


def planner_settings(planner: Any, records: list[dict[str, Any]]) -> dict[str, str]:
    """Our planner's settings as OMPL log values, by name.

    The planner's ``settings()`` (the core's defaults for core options it
    leaves unset), ``batch``, and from the runs' graphs ``neighbours`` (k
    per node) or ``radius``. The seed is the worker's policy: run ``r`` of
    query ``q`` gets seed ``1000 q + r``. A graph value that differs
    between runs is written as ``min..max``.
    """
    from dataclasses import MISSING, fields

    from detumbler.planning.options import BiFMTOptions

    values: dict[str, Any] = {
        f.name: f.default
        for f in fields(BiFMTOptions)
        if f.default is not MISSING and f.name != "seed"
    }
    values.update(planner.settings())
    values["batch"] = getattr(planner, "batch", None)
    out = {name: _value(v) for name, v in values.items() if name != "objective"}
    out["seed"] = "per run: 1000*query + run"
    for key in ("neighbours", "radius"):
        seen = sorted({r[key] for r in records if r[key] is not None})
        if seen:
            out[key] = _value(seen[0]) if len(seen) == 1 else f"{seen[0]:g}..{seen[-1]:g}"
    return out


def _patch_log(path: Path, label: str, settings: dict[str, str], records: list[Any]) -> None:
    """Write our planner's settings and graph counts into its OMPL log."""
    from detumbler_bench import logs

    log = logs.parse(path)
    block = next(b for b in log.planners if b.name.removeprefix("geometric_") == label)
    block.set_common(settings)
    for key in ("graph_states", "graph_motions"):
        cells = ["" if r[key] is None else str(r[key]) for r in records]
        block.set_column(key.replace("_", " "), cells)
    # The planner's specs list the parameters it knows, as OMPL's params() would.
    aware = "Aware of the following parameters:"
    for i, line in enumerate(log.header):
        if line == aware and log.header[i - 4] == f"Planner {label} specs:":
            log.header[i] = f"{aware} {' '.join(sorted(settings))}"
    path.write_text(log.text())
