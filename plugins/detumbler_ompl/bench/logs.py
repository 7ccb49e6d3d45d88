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
    lines = path.read_text().splitlines()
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


def merge(logs: list[Log], crashes: dict[str, int], labels: list[str]) -> Log:
    """One log from several, planner blocks of the same name joined in order.

    Args:
        logs: parsed logs of one query (any planners, any run splits).
        crashes: crashed runs per planner label.
        labels: planner labels in the order the merged log lists them.
    """
    if not logs:
        raise BenchmarkError("nothing to merge: every job of this query crashed")
    header = list(logs[0].header)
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
    return Log(header, [merged[k] for k in order])
