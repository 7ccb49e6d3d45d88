"""What the benchmark worker writes for our planners: settings and graph counts."""

from __future__ import annotations

import numpy as np

from detumbler.protocol import PlannerTrees, PlanResult, PlanStats, PlanStatus
from detumbler_bench.worker import _value, run_record


def test_settings_are_written_as_ompl_writes_its_parameters() -> None:
    values = (True, np.bool_(False), 3, np.int64(4), 0.2, np.float64(1.5), None, "a\nb", [1])
    assert [_value(v) for v in values] == ["1", "0", "3", "4", "0.2", "1.5", "none", "a b", "list"]


def test_graph_counts_are_fmts_nodes_and_tree_edges() -> None:
    X = np.zeros((7, 3))  # start, goal, 5 samples
    parents = np.array([[-1, 0, 0, 2, -1, -1, -1], [1, -1, 1, -1, -1, -1, -1]])
    trees = PlannerTrees(X, parents=parents, neighbours=4)
    stats = PlanStats(samples=5, seconds=0.01)
    solved = PlanResult(X[:2], 1.0, PlanStatus.EXACT_SOLUTION, stats, trees=trees)
    record = run_record(solved)
    assert record["graph_states"] == 7 and record["graph_motions"] == 5
    assert record["cost"] == 1.0 and record["neighbours"] == 4 and record["radius"] is None
    stopped = PlanResult(X[:0], np.inf, PlanStatus.TIMEOUT, stats, trees=PlannerTrees(X))
    assert run_record(stopped)["graph_motions"] is None  # trees not final: left empty
    assert run_record(stopped)["cost"] is None
    assert run_record(None)["graph_states"] is None
