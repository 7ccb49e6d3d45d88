"""Reading, merging and patching OMPL benchmark logs (text format).

The runner writes one log per job (one planner, one query); Planner Arena
wants one experiment per query with every planner in it. Crashed runs, which
OMPL never got to log, are added as runs with status ``Crash``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from detumbler.errors import BenchmarkError


@dataclass
class PlannerBlock:
    """One planner's section of a log."""

    name: str
    common: list[str]
    properties: list[str]
    runs: list[str]
    progress_properties: list[str] = field(default_factory=list)
    progress_runs: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        """The block as log lines."""
        out = [self.name, f"{len(self.common)} common properties", *self.common]
        out += [f"{len(self.properties)} properties for each run", *self.properties]
        out += [f"{len(self.runs)} runs", *self.runs]
        if self.progress_properties:
            out += [f"{len(self.progress_properties)} progress properties for each run"]
            out += self.progress_properties
            out += [f"{len(self.progress_runs)} runs", *self.progress_runs]
        out.append(".")
        return out

    def set_common(self, settings: dict[str, str]) -> None:
        """Add or replace ``name = value`` common properties, sorted by name as OMPL writes them."""
        current = dict(line.split(" = ", 1) for line in self.common if " = " in line)
        current.update(settings)
        self.common = [f"{name} = {current[name]}" for name in sorted(current)]

    def set_column(self, name: str, values: list[str]) -> None:
        """Write ``values`` (one per run, in order) into the run property ``name``.

        Raises:
            BenchmarkError: the block has no property ``name`` or not one value a run.
        """
        names = [prop.rsplit(" ", 1)[0] for prop in self.properties]
        if name not in names:
            raise BenchmarkError(f"OMPL log block {self.name} has no run property {name!r}")
        if len(values) != len(self.runs):
            raise BenchmarkError(
                f"{self.name}: {len(values)} values for {name!r}, {len(self.runs)} runs"
            )
        column = names.index(name)
        for i, value in enumerate(values):
            cells = self.runs[i].split("; ")
            cells[column] = value
            self.runs[i] = "; ".join(cells)


@dataclass
class Log:
    """A parsed log: header lines (up to the planner count) and planner blocks."""

    header: list[str]
    planners: list[PlannerBlock]

    def text(self) -> str:
        """The log as text."""
        lines = [*self.header, f"{len(self.planners)} planners"]
        for block in self.planners:
            lines += block.lines()
        return "\n".join(lines) + "\n"

    def status_value(self, label: str) -> int:
        """Integer value of the ``status`` enum entry called ``label``."""
        for line in self.header:
            if line.startswith("status|"):
                return line.split("|")[1:].index(label)
        raise BenchmarkError(f"OMPL log has no status enum entry {label!r} (no 'status|' line)")


def parse(path: Path) -> Log:
    """Parse an OMPL benchmark log written by ``Benchmark.saveResultsToFile``."""
    return parse_text(path.read_text(), str(path))


def parse_text(text: str, where: str = "log") -> Log:
    """Parse the text of an OMPL benchmark log; ``where`` names it in messages."""
    path = where
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.endswith(" planners") and line[0].isdigit())
    header, count = lines[:i], int(lines[i].split()[0])
    i += 1
    blocks = []
    for _ in range(count):
        name = lines[i]
        n = int(lines[i + 1].split()[0])
        common = lines[i + 2 : i + 2 + n]
        i += 2 + n
        n = int(lines[i].split()[0])
        props = lines[i + 1 : i + 1 + n]
        i += 1 + n
        n = int(lines[i].split()[0])
        runs = lines[i + 1 : i + 1 + n]
        i += 1 + n
        block = PlannerBlock(name, common, props, runs)
        if lines[i] != ".":
            n = int(lines[i].split()[0])
            block.progress_properties = lines[i + 1 : i + 1 + n]
            i += 1 + n
            n = int(lines[i].split()[0])
            block.progress_runs = lines[i + 1 : i + 1 + n]
            i += 1 + n
        if lines[i] != ".":
            raise BenchmarkError(f"{path}: malformed OMPL log, expected '.' at line {i + 1}")
        i += 1
        blocks.append(block)
    return Log(header, blocks)


def crash_run(block: PlannerBlock, crash: int) -> str:
    """A run line for ``block``'s properties: unsolved, status ``crash``, rest empty."""
    values = []
    for prop in block.properties:
        name = prop.rsplit(" ", 1)[0]
        values.append(str(crash) if name == "status" else "0" if name == "solved" else "")
    return "; ".join(values) + "; "


def _setup(header: list[str]) -> tuple[int, int]:
    """Line span ``[begin, end)`` of the setup text between the first ``<<<|`` and ``|>>>``."""
    begin = header.index("<<<|") + 1
    return begin, header.index("|>>>", begin)


def _find(header: list[str], suffix: str) -> int:
    """Index of the header line ending in ``suffix`` (``" is the random seed"``)."""
    for i, line in enumerate(header):
        if line.endswith(suffix):
            return i
    raise BenchmarkError(f"OMPL log header has no line ending in {suffix!r}")


def merge_header(logs: list[Log], runs: int, seed: int | None = None) -> list[str]:
    """The header of the merged log: the whole experiment's, not its first job's.

    The first log's lines, with: the earliest start; a setup text holding
    the problem (the first job's) and every planner's specs, plus each job's
    OMPL random seed; ``seed`` (the experiment's) as the random seed when
    given; ``runs`` runs per planner; the summed time spent collecting data.

    Args:
        logs: the parsed job logs of one query.
        runs: runs per planner in the merged log.
        seed: the experiment's seed (``None``: keep the first job's).
    """
    header = list(logs[0].header)
    starts = [line for log in logs for line in log.header if line.startswith("Starting at ")]
    at = next((i for i, line in enumerate(header) if line.startswith("Starting at ")), None)
    if at is not None:
        header[at] = min(starts)  # ISO dates: the earliest sorts first
    begin, end = _setup(header)
    mark = "Properties of benchmarked planners:"
    setup = header[begin:end]
    problem = setup[: setup.index(mark)] if mark in setup else setup
    specs: list[str] = []
    seeds: dict[str, list[str]] = {}
    for log in logs:
        lines = log.header[slice(*_setup(log.header))]
        spec = lines[lines.index(mark) + 1 :] if mark in lines else []
        if spec and spec[0] not in specs:  # a run split repeats its planner's specs
            specs += spec
        job_seed = log.header[_find(log.header, " is the random seed")].split()[0]
        for block in log.planners:
            seeds.setdefault(block.name.removeprefix("geometric_"), []).append(job_seed)
    jobs = "; ".join(f"{label} {', '.join(s)}" for label, s in seeds.items())
    problem += [f"Merged from {len(logs)} job logs; OMPL random seed of each job: {jobs}"]
    header[begin:end] = [*problem, mark, *specs]
    if seed is not None:
        header[_find(header, " is the random seed")] = f"{seed} is the random seed"
    header[_find(header, " runs per planner")] = f"{runs} runs per planner"
    spent = " seconds spent to collect the data"
    total = sum(float(log.header[_find(log.header, spent)].split()[0]) for log in logs)
    header[_find(header, spent)] = f"{total:g}{spent}"
    return header


def merge(
    logs: list[Log], crashes: dict[str, int], labels: list[str], seed: int | None = None
) -> Log:
    """One log from several, planner blocks of the same name joined in order.

    Args:
        logs: parsed logs of one query (any planners, any run splits).
        crashes: crashed runs per planner label.
        labels: planner labels in the order the merged log lists them.
        seed: the experiment's seed for the merged header (``None``: the
            first log's); see :func:`merge_header`.
    """
    if not logs:
        raise BenchmarkError("nothing to merge: every job of this query crashed")
    crash = logs[0].status_value("Crash")
    merged: dict[str, PlannerBlock] = {}
    for log in logs:
        for block in log.planners:
            key = block.name.removeprefix("geometric_")
            if key not in merged:
                merged[key] = PlannerBlock(
                    block.name, block.common, block.properties, [], block.progress_properties
                )
            merged[key].runs += block.runs
            merged[key].progress_runs += block.progress_runs
    for label, count in crashes.items():
        if count == 0:
            continue
        if label not in merged:
            merged[label] = PlannerBlock(
                f"geometric_{label}", [], ["solved BOOLEAN", "status ENUM", "time REAL"], []
            )
        block = merged[label]
        block.runs += [crash_run(block, crash)] * count
        if block.progress_properties:
            block.progress_runs += [""] * count
    # Planners that rename themselves in setup() (BITstar -> kBITstar) come last.
    order = [k for k in labels if k in merged] + [k for k in merged if k not in labels]
    runs = max(len(block.runs) for block in merged.values())
    return Log(merge_header(logs, runs, seed), [merged[k] for k in order])
