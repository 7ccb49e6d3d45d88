"""Exceptions raised by detumbler.

Every error the library raises on purpose derives from :class:`DetumblerError`.
Errors about the caller's input also derive from :class:`ValueError`, so code
that already catches ``ValueError`` keeps working. Messages say what would
have been valid.
"""

from __future__ import annotations


class DetumblerError(Exception):
    """Root of all detumbler exceptions."""


class InvalidInputError(DetumblerError, ValueError):
    """An argument has the wrong shape, type, value or name."""


class InvalidStateError(InvalidInputError):
    """A configuration (start, goal, ...) violates a bound or a constraint.

    Attributes:
        name: which state (``"start"``, ``"goal"``, ...).
        constraint: the violated constraint, as text.
        value: the value that violated it.
    """

    def __init__(self, name: str, constraint: str, value: float | str) -> None:
        self.name = name
        self.constraint = constraint
        self.value = value
        shown = f"{value:.6g}" if isinstance(value, float) else value
        super().__init__(f"{name} violates {constraint}: {shown}")


class ModelError(DetumblerError):
    """A robot description (URDF) cannot be read or is inconsistent."""


class PlanningError(DetumblerError):
    """A planner could not be set up or run."""


class InvalidStartError(PlanningError):
    """No start state of an OMPL problem definition is valid (OMPL's INVALID_START)."""


class InvalidGoalError(PlanningError):
    """An OMPL goal gave no valid state within the bounds (OMPL's INVALID_GOAL)."""


class UnrecognizedGoalError(PlanningError):
    """An OMPL goal the planners cannot sample states from (OMPL's UNRECOGNIZED_GOAL_TYPE)."""


class PlanningInterrupted(PlanningError):
    """A termination condition fired inside a batch of validity checks.

    Raised instead of returning an answer with unchecked states in it; the
    OMPL planners end the run with TIMEOUT.
    """


class UnsupportedSettingError(PlanningError, NotImplementedError):
    """A planner setting (an OMPL FMT/BFMT setter's value) that detumbler does not implement."""


class UnsupportedSpaceError(PlanningError, NotImplementedError):
    """An OMPL state space the planners cannot plan in; the message names the supported ones."""


class UnsupportedObjectiveError(PlanningError, NotImplementedError):
    """An OMPL objective the planners cannot optimise (a non-additive one)."""


class SimulationError(DetumblerError):
    """The integrator failed; the message carries scipy's reason."""


class BrowserError(DetumblerError):
    """The browser is missing or did not produce a screenshot."""


class BenchmarkError(DetumblerError):
    """A benchmark log or database is malformed, or an experiment produced no runs."""


class TrajectoryError(DetumblerError):
    """A path cannot be timed within the given limits.

    Attributes:
        min_T_plan: the shortest total time [s] that would satisfy the limits,
            when it is known.
    """

    def __init__(self, message: str, min_T_plan: float | None = None) -> None:
        self.min_T_plan = min_T_plan
        super().__init__(message)
