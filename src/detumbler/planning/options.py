"""Settings of the FMT* family, :class:`BiFMTOptions`, validated once on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from detumbler.errors import InvalidInputError
from detumbler.planning.objectives import Objective, PathLength

MAX_SAMPLES = 10**9
"""Largest sample count accepted; the memory check (:mod:`detumbler.planning.budget`)
refuses counts that do not fit the machine long before it."""
MAX_ETA = 100.0
"""Largest ``eta`` accepted: the neighbour count grows as (2 + eta)^d, and at 100 every
node of any graph that fits in memory neighbours every other in 3-D already."""


@dataclass(frozen=True)
class BiFMTOptions:
    """Settings of :class:`BiFMTStar` and :class:`FMTStar`, validated on construction.

    Change one with :func:`dataclasses.replace`, which validates again.

    Attributes:
        samples: number of valid samples, >= 2 (as OMPL FMT's ``num_samples``).
        eta: radius coefficient of eq. (20), > 0.
        seed: seed of the Halton scrambling, >= 0; same seed, same answer.
            ``None``: fresh entropy each run.
        k_nearest: neighbours are the k nearest (:func:`nearest_count`) rather
            than the eq. (20) ball (:func:`radius`).
        objective: edge cost, default :class:`~detumbler.planning.objectives.PathLength`.
        balanced: expand the tree with the smaller open cost (open key with
            ``heuristic``) instead of strictly alternating (Bi-FMT* only).
        heuristic: order the open sets on cost + cost-to-go estimate, the
            Euclidean distance to the tree's target times the objective's
            ``cost_per_length`` lower bound (1 for path length); an objective
            without that attribute gets no heuristic (Dijkstra order).

    Raises:
        InvalidInputError: ``samples`` not an integer in [2, ``MAX_SAMPLES``],
            ``eta`` not a number in (0, ``MAX_ETA``], a seed that is not an integer >= 0
            (or None), an objective without ``edge_costs``/``path_cost``, or a
            switch (``k_nearest``, ``balanced``, ``heuristic``) that is not a bool.
    """

    samples: int = 1000
    eta: float = 0.2
    seed: int | None = 0
    k_nearest: bool = True
    objective: Objective = field(default_factory=PathLength)
    balanced: bool = False
    heuristic: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen to its users, not to its own validation
        set_(self, "samples", _integer("samples", self.samples, 2, MAX_SAMPLES))
        set_(self, "eta", _positive_float("eta", self.eta, MAX_ETA))
        if self.seed is not None:
            set_(self, "seed", _integer("seed", self.seed, 0, 2**63 - 1))
        if not isinstance(self.objective, Objective):
            raise InvalidInputError(
                f"objective must have edge_costs(A, B) and path_cost(path), got {self.objective!r}"
            )
        for name in ("k_nearest", "balanced", "heuristic"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise InvalidInputError(f"{name} must be True or False, got {value!r}")
            set_(self, name, bool(value))


def _integer(name: str, value: object, lo: int, hi: int) -> int:
    """``value`` as an int in ``[lo, hi]``; a bool, a fraction, NaN, inf or text is refused."""
    valid = f"{name} must be an integer in [{lo}, {hi}], got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(valid)
    if not math.isfinite(float(value)) or int(value) != value or not lo <= int(value) <= hi:
        raise InvalidInputError(valid)
    return int(value)


def _positive_float(name: str, value: object, hi: float) -> float:
    """``value`` as a float in (0, ``hi``]; None, text, NaN and inf are refused."""
    valid = f"{name} must be a number in (0, {hi:g}], got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(valid)
    v = float(value)
    if not math.isfinite(v) or not 0.0 < v <= hi:
        raise InvalidInputError(valid)
    return v
