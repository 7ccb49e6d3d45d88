"""What a fair comparison of benchmark planners states: k, motion resolution, termination.

The FMT family's neighbour count follows one formula. OMPL's FMT and BFMT
(``FMT.cpp`` and ``BFMT.cpp``, ``solve()``) take
``k = ceil((2 rm)^d e / d ln n)`` with ``rm`` the radius multiplier and ``n``
the nodes in their nearest-neighbour structure (the samples, start and goal);
our planners take ``k = ceil(e (2 + eta)^d / d ln n)``
(:func:`detumbler.planning.bifmt.nearest_count`) over the same nodes, the same
k for ``eta = 2 (rm - 1)``. Every planner of an experiment checks motions at
the query's ``resolution``, set on the space they share by
:func:`detumbler_ompl.solver.setup_for` (OMPL's discrete motion validator and
our adapter both read the space's longest valid segment).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

#: OMPL 2.0.1's default radius multiplier of its FMT-family planners.
OMPL_DEFAULT_RADIUS_MULTIPLIER = {"FMT": 1.1, "BFMT": 1.0}

#: Our k-nearest FMT-family planners (registry names).
OUR_FMT_PLANNERS = ("BiFMTstar", "FMTstar")

#: How each other planner stops within the time limit of ``ot.Benchmark``.
_TERMINATION = {
    "FMT": "goal reached (single tree)",
    "BFMT": "OPTIMALITY (fixed: OMPL 2.0.1's bindings cannot set FEASIBILITY)",
    "FMTstar": "goal reached (single tree)",
    "RRTConnect": "first solution",
}


def ompl_neighbour_count(n: int, d: int, radius_multiplier: float) -> int:
    """OMPL FMT/BFMT's ``k = ceil((2 rm)^d e / d ln n)`` for ``n`` nodes in ``d`` dimensions."""
    return math.ceil((2.0 * radius_multiplier) ** d * (math.e / d) * math.log(n))


def neighbourhood(name: str, settings: dict[str, Any], d: int, n: int) -> tuple[int | None, str]:
    """Neighbour count of planner ``name`` with ``settings`` at ``n`` nodes in ``d`` dimensions.

    Args:
        name: registry name (``"BFMT"``, ``"BiFMTstar"``, ...).
        settings: the planner's settings as :data:`experiments.PLANNERS` gives them.
        d: state dimension.
        n: nodes of the graph: samples, start and goal.

    Returns:
        ``(k, setting)``: k (``None`` where the planner has no fixed k: a radius
        ball, or a planner outside the FMT family) and the setting that gives
        it (``"rm 1.1"``, ``"eta 0.2"``, ``"eq. (20) ball, eta 0.2"``, ``"-"``).
    """
    if name in OMPL_DEFAULT_RADIUS_MULTIPLIER:
        rm = float(settings.get("radius_multiplier", OMPL_DEFAULT_RADIUS_MULTIPLIER[name]))
        if not settings.get("nearest_k", True):
            return None, f"radius, rm {rm:g}"
        return ompl_neighbour_count(n, d, rm), f"rm {rm:g}"
    if name in OUR_FMT_PLANNERS:
        from detumbler.planning.bifmt import nearest_count
        from detumbler.planning.options import BiFMTOptions

        eta = float(settings.get("eta", BiFMTOptions().eta))
        if not settings.get("k_nearest", BiFMTOptions().k_nearest):
            return None, f"eq. (20) ball, eta {eta:g}"
        return min(nearest_count(n, d, eta), n - 1), f"eta {eta:g}"
    return None, "-"


def termination(name: str, settings: dict[str, Any]) -> str:
    """How planner ``name`` with ``settings`` stops (besides the time limit)."""
    if name == "BiFMTstar":
        return str(settings.get("termination", "optimal"))
    return _TERMINATION.get(name, "time limit (anytime)")


def rows(
    planners: Sequence[tuple[str, str, dict[str, Any]]], d: int, samples: int, resolution: float
) -> list[dict[str, Any]]:
    """Per planner ``(label, name, settings)``: label, k, its setting, resolution, termination.

    ``n`` is ``samples + 2`` (one start, one goal), as both OMPL's and our
    graphs count their nodes.
    """
    out = []
    for label, name, settings in planners:
        k, how = neighbourhood(name, settings, d, samples + 2)
        out.append(
            {
                "planner": label,
                "k": k,
                "neighbourhood": how,
                "resolution": resolution,
                "termination": termination(name, settings),
            }
        )
    return out


def markdown(table: list[dict[str, Any]], title: str) -> str:
    """The settings rows as a Markdown table."""
    lines = [
        f"#### {title}",
        "",
        "| planner | k | neighbourhood | motion resolution [rad] | termination |",
        "|---|---|---|---|---|",
    ]
    for r in table:
        k = "-" if r["k"] is None else str(r["k"])
        lines.append(
            f"| {r['planner']} | {k} | {r['neighbourhood']} | {r['resolution']:g} |"
            f" {r['termination']} |"
        )
    return "\n".join(lines) + "\n"
