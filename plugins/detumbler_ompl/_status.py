"""Planning statuses between detumbler (:class:`~detumbler.protocol.PlanStatus`) and OMPL.

One table serves both directions, so the two cannot drift apart.
"""

from __future__ import annotations

from typing import Any

import ompl.base as ob

from detumbler.protocol import PlanStatus

# (detumbler status, OMPL status name). OMPL has no "no solution within the
# sample set" status; its FMT and BFMT report an exhausted tree as TIMEOUT
# (PlannerStatus(false, false)), and so do we. An approximate OMPL solution
# does not reach the goal: detumbler reads it as TIMEOUT.
_TABLE: tuple[tuple[PlanStatus, str], ...] = (
    (PlanStatus.EXACT_SOLUTION, "EXACT_SOLUTION"),
    (PlanStatus.TIMEOUT, "TIMEOUT"),
    (PlanStatus.INVALID_START, "INVALID_START"),
    (PlanStatus.INVALID_GOAL, "INVALID_GOAL"),
    (PlanStatus.FAILURE, "TIMEOUT"),
    (PlanStatus.TIMEOUT, "APPROXIMATE_SOLUTION"),
)


def to_ompl(status: PlanStatus) -> Any:
    """The ``ob.PlannerStatus`` an OMPL planner returns for a detumbler ``status``."""
    name = next(n for s, n in _TABLE if s is status)
    return ob.PlannerStatus(getattr(ob.PlannerStatus, name))


def from_ompl(status: Any) -> PlanStatus:
    """The detumbler status of an OMPL ``ob.PlannerStatus``.

    Statuses detumbler has no twin for (``CRASH``, ``ABORT``,
    ``UNRECOGNIZED_GOAL_TYPE``, ...) give FAILURE.
    """
    for plan_status, name in _TABLE:
        if plan_status is not PlanStatus.FAILURE and status == getattr(ob.PlannerStatus, name):
            return plan_status
    return PlanStatus.FAILURE
