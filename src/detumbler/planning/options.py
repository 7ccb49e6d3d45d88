"""Settings of the FMT* family, :class:`BiFMTOptions`, validated once on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Generic, TypeVar, overload

import numpy as np

from detumbler.errors import InvalidInputError
from detumbler.planning.objectives import (
    OBJECTIVES,
    AdditiveObjective,
    JacobianTrace,
    Objective,
    PathLength,
)

MAX_SAMPLES = 10**9
"""Largest sample count accepted; the memory check (:mod:`detumbler.planning.budget`)
refuses counts that do not fit the machine long before it."""
MAX_ETA = 100.0
"""Largest ``eta`` accepted: the neighbour count grows as (2 + eta)^d, and at 100 every
node of any graph that fits in memory neighbours every other in 3-D already."""


NEIGHBOURHOODS = ("knn", "ball")
"""``neighbourhood`` values: the k nearest (:func:`~detumbler.planning.bifmt.nearest_count`)
or the eq. (20) ball (:func:`~detumbler.planning.bifmt.radius`)."""
ORDERINGS = ("cost-to-go", "cost")
"""``ordering`` values: open sets keyed on cost + cost-to-go estimate (A*-like) or on
cost alone (Dijkstra, the paper's FMT*)."""
TERMINATIONS = ("optimal", "first-meeting", "starek")
"""``termination`` values: stop when no later meeting point can be cheaper (by more than
a factor ``1 + epsilon``), at the first iteration where the trees meet (table 3, steps
5-9), or after expanding a node both trees have closed (Starek et al. 2015, OMPL BFMT's
``OPTIMALITY``)."""
#: Largest ``epsilon``.
MAX_EPSILON = 1e3
ALIASES = {
    "k_nearest": ("neighbourhood", "knn", "ball"),
    "heuristic": ("ordering", "cost-to-go", "cost"),
}
"""Former switches, still accepted at the boundary (planner keywords and attributes,
OMPL parameter names): name -> (field, its value for True, its value for False)."""
FREE_VOLUMES = ("estimate", "exact")
"""``free_volume`` names (a number is also accepted): mu(X_free) of eq. (20) from the
valid fraction of the samples, or the problem's exact volume where it knows one."""

VARIANTS: dict[str, dict[str, object]] = {
    "default": {
        "neighbourhood": "knn",
        "ordering": "cost-to-go",
        "termination": "optimal",
        "free_volume": "estimate",
        "objective": "length",
        "balanced": False,
        "epsilon": 0.0,
    },
    "paper": {
        "neighbourhood": "ball",
        "ordering": "cost",
        "termination": "first-meeting",
        "free_volume": "exact",
        "objective": "jacobian-trace-eq10",
        "balanced": False,
        "epsilon": 0.0,
    },
}
"""The ingredients of each named variant (:meth:`BiFMTOptions.variant_options`).

``"paper"`` is table 3 as written: the eq. (20) ball with the exact mu(X_free)
where the problem knows it, cost-ordered (Dijkstra) open sets, the first-meeting
stop with the meeting node of least J, J = tr(J J^T) with all nine columns of
eq. (10) (the translational d0, d7, a8 beside the six revolute joints), strictly alternating
trees (step 11 grows both in every iteration). Both variants sample by Halton
(step 3). ``"default"`` is the best-performing combination measured
(``benchmarks/bench_variants.py``, README "Where the paper is loose").
"""


@dataclass(frozen=True)
class BiFMTOptions:
    """Settings of :class:`BiFMTStar` and :class:`FMTStar`, validated on construction.

    Change one with :func:`dataclasses.replace`, which validates again.
    :meth:`variant_options` builds the settings of a named variant.

    Attributes:
        samples: number of valid samples, >= 2 (as OMPL FMT's ``num_samples``).
        eta: neighbourhood coefficient: the eq. (20) radius coefficient with the
            ball; with k nearest it sets k (:func:`~detumbler.planning.bifmt.nearest_count`), > 0.
        seed: seed of the Halton scrambling, >= 0; same seed, same answer.
            ``None``: fresh entropy each run.
        neighbourhood: ``"knn"``: the k nearest; ``"ball"``: the eq. (20) ball.
        objective: edge cost, an :class:`~detumbler.planning.objectives.Objective`
            or a name in :data:`~detumbler.planning.objectives.OBJECTIVES`
            (built for the problem when planning); default path length.
        balanced: expand the tree with the smaller open key instead of
            strictly alternating (Bi-FMT* only).
        ordering: ``"cost-to-go"``: open sets ordered on cost + the Euclidean
            distance to the tree's target times the objective's
            ``cost_per_length`` lower bound (an objective without one gets
            Dijkstra order); ``"cost"``: on cost alone (Dijkstra).
        termination: ``"optimal"``: stop once no later meeting point can be
            cheaper (bidirectional Dijkstra/A* bound): the best path through
            the trees lazy FMT* grows (within ``1 + epsilon``);
            ``"first-meeting"``: stop after the first iteration (both trees
            expanded once when alternating) that makes a meeting point,
            taking the meeting node of least total cost (table 3, steps
            5-9); ``"starek"``: stop after expanding a node the other tree has
            closed, taking the best meeting point so far (Starek et al. 2015,
            OMPL BFMT's ``OPTIMALITY``; asymptotically optimal, no bound at a
            given N). FMT* (one tree) stops as ``"optimal"`` with both.
        epsilon: with ``"optimal"``, stop once no later path can be cheaper
            by more than a factor ``1 + epsilon``: the path costs at most
            ``1 + epsilon`` times the ``epsilon = 0`` one, for fewer
            expansions; >= 0, 0 (exact) by default.
        free_volume: mu(X_free) of eq. (20) [rad^d]: ``"estimate"`` (box volume
            times the valid fraction of the drawn samples), ``"exact"`` (the
            problem's ``free_volume()`` where it gives one, the estimate
            otherwise) or a positive number.

    Raises:
        InvalidInputError: ``samples`` not an integer in [2, ``MAX_SAMPLES``],
            ``eta`` not a number in (0, ``MAX_ETA``], a seed that is not an integer >= 0
            (or None), an objective without ``edge_costs``/``path_cost`` and not
            a registered name, ``balanced`` not a bool, or a ``neighbourhood``,
            ``ordering``, ``termination`` or ``free_volume`` not among its
            values, ``epsilon`` not a number in [0, ``MAX_EPSILON``] or
            nonzero with a ``termination`` other than ``"optimal"``.
    """

    samples: int = 1000
    eta: float = 0.2
    seed: int | None = 0
    neighbourhood: str = "knn"
    objective: Objective | str = field(default_factory=PathLength)
    balanced: bool = False
    ordering: str = "cost-to-go"
    termination: str = "optimal"
    free_volume: float | str = "estimate"
    epsilon: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen to its users, not to its own validation
        set_(self, "samples", sample_count(self.samples))
        set_(self, "eta", _positive_float("eta", self.eta, MAX_ETA))
        if self.seed is not None:
            set_(self, "seed", _integer("seed", self.seed, 0, 2**63 - 1, "[0, 2^63)"))
        if isinstance(self.objective, str):
            if self.objective not in OBJECTIVES:
                raise InvalidInputError(
                    f"objective must be one of {sorted(OBJECTIVES)} or have"
                    f" edge_costs(A, B) and path_cost(path), got {self.objective!r}"
                )
        # the ABC first: a runtime Protocol check costs a few us a call
        elif not isinstance(self.objective, AdditiveObjective | Objective):
            raise InvalidInputError(
                f"objective must have edge_costs(A, B) and path_cost(path) or be one of"
                f" {sorted(OBJECTIVES)}, got {self.objective!r}"
            )
        if not isinstance(self.balanced, bool | np.bool_):
            raise InvalidInputError(f"balanced must be True or False, got {self.balanced!r}")
        set_(self, "balanced", bool(self.balanced))
        _choice("neighbourhood", self.neighbourhood, NEIGHBOURHOODS)
        _choice("ordering", self.ordering, ORDERINGS)
        _choice("termination", self.termination, TERMINATIONS)
        set_(self, "epsilon", _epsilon(self.epsilon, self.termination))
        fv = self.free_volume
        if isinstance(fv, str):
            _choice("free_volume", fv, FREE_VOLUMES)
        else:
            valid = f"free_volume must be one of {FREE_VOLUMES} or a number > 0 [rad^d], got {fv!r}"
            if isinstance(fv, bool) or not isinstance(fv, int | float | np.integer | np.floating):
                raise InvalidInputError(valid)
            if not (math.isfinite(float(fv)) and float(fv) > 0.0):
                raise InvalidInputError(valid)
            set_(self, "free_volume", float(fv))

    @property
    def k_nearest(self) -> bool:
        """Alias (:data:`ALIASES`): ``neighbourhood == "knn"``."""
        return self.neighbourhood == "knn"

    @property
    def heuristic(self) -> bool:
        """Alias (:data:`ALIASES`): ``ordering == "cost-to-go"``."""
        return self.ordering == "cost-to-go"

    def with_settings(self, **changes: Any) -> BiFMTOptions:
        """These options with ``changes`` (fields, or the :data:`ALIASES`), validated again.

        Raises:
            InvalidInputError: a value out of range, an alias that is not a
                bool or that contradicts its field given beside it.
            TypeError: a name that is neither a field nor an alias.
        """
        return replace(self, **from_aliases(changes))

    def with_objective(self, objective: Objective | str) -> BiFMTOptions:
        """These options with ``objective``; a named variant's options stay that variant.

        Raises:
            InvalidInputError: ``objective`` is not the variant's (``"paper"``
                prices J), or not an objective.
        """
        variant = self.variant
        if variant == "custom":
            return replace(self, objective=objective)
        values: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        values["objective"] = objective
        return BiFMTOptions.variant_options(variant, **values)

    def settings(self) -> dict[str, Any]:
        """The fields (the objective left out) and the aliases, by name, for logs and tables."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        del out["objective"]
        out.update({alias: getattr(self, alias) for alias in ALIASES})
        return out

    @property
    def variant(self) -> str:
        """``"paper"`` or ``"default"`` when the ingredients are that variant's, else ``"custom"``.

        ``samples``, ``eta`` and ``seed`` do not count; an objective counts by
        name (``"jacobian-trace"`` or a :class:`JacobianTrace`, ``"jacobian-trace-eq10"``
        or one with ``columns="eq10"``, ``"length"`` or
        a :class:`PathLength`).
        """
        mine = {name: getattr(self, name) for name in VARIANTS["default"]}
        mine["objective"] = objective_name(self.objective)
        for name, ingredients in VARIANTS.items():
            if mine == ingredients:
                return name
        return "custom"

    @classmethod
    def variant_options(cls, variant: str, **settings: object) -> BiFMTOptions:
        """The options of a named variant (:data:`VARIANTS`), with ``settings`` on top.

        Args:
            variant: ``"default"`` or ``"paper"``.
            **settings: other fields (or :data:`ALIASES`). ``samples``,
                ``eta`` and ``seed`` are free; an ingredient of the variant may
                only be given its variant's value (a different one is a
                different variant).

        Raises:
            InvalidInputError: an unknown variant, an ingredient that departs
                from the variant, an alias contradicting its field, or a
                setting out of range.
        """
        _choice("variant", variant, tuple(VARIANTS))
        values = dict(VARIANTS[variant])
        for name, value in from_aliases(settings).items():
            if name in values and variant != "default":
                wanted = values[name]
                given = objective_name(value) if name == "objective" else value
                if given != wanted:
                    raise InvalidInputError(
                        f"variant {variant!r} uses {name}={wanted!r}, got {name}={value!r};"
                        f" leave {name} out, or use variant='default' with the settings"
                        " you want"
                    )
            values[name] = value
        if values["objective"] == "length":
            values["objective"] = PathLength()
        return cls(**values)  # type: ignore[arg-type]


def objective_name(objective: object) -> object:
    """Registry name of ``objective`` when it is a plain path length or J; otherwise itself."""
    if isinstance(objective, str):
        return objective
    if type(objective) is PathLength and objective.cost_per_length == 1.0:
        return "length"
    if type(objective) is JacobianTrace:
        return "jacobian-trace" if objective.columns == "arm" else "jacobian-trace-eq10"
    return objective


def from_aliases(settings: dict[str, Any]) -> dict[str, Any]:
    """``settings`` with each alias of :data:`ALIASES` replaced by its field's value.

    Raises:
        InvalidInputError: an alias that is not a bool, or that contradicts
            its field given beside it.
    """
    out = {name: value for name, value in settings.items() if name not in ALIASES}
    for alias in (alias for alias in ALIASES if alias in settings):
        value = settings[alias]
        if not isinstance(value, bool | np.bool_):
            raise InvalidInputError(f"{alias} must be True or False, got {value!r}")
        name, on, off = ALIASES[alias]
        mapped = on if value else off
        if out.setdefault(name, mapped) != mapped:
            raise InvalidInputError(
                f"{alias}={value!r} contradicts {name}={out[name]!r}; give one of them"
            )
    return out


def sample_count(value: object) -> int:
    """The sample count N as an int in [2, :data:`MAX_SAMPLES`], the one rule for ``samples``.

    Raises:
        InvalidInputError: a bool, a fraction, NaN, inf, text, or a number out
            of range; the message gives the range.
    """
    return _integer("samples", value, 2, MAX_SAMPLES)


T = TypeVar("T")


class Setting(Generic[T]):
    """An attribute of a planner that holds ``options``: one field (or alias) of them.

    Reading it reads ``planner.options``; setting it replaces ``options`` by
    :meth:`BiFMTOptions.with_settings`, so the value is validated there, once.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, planner: None, owner: type) -> Setting[T]: ...
    @overload
    def __get__(self, planner: object, owner: type) -> T: ...
    def __get__(self, planner: object, owner: type) -> T | Setting[T]:
        if planner is None:
            return self
        value: T = getattr(planner.options, self.name)  # type: ignore[attr-defined]
        return value

    def __set__(self, planner: Any, value: T) -> None:
        planner.options = planner.options.with_settings(**{self.name: value})


class OptionAttributes:
    """The settings of a planner's ``options`` (a :class:`BiFMTOptions`) as its attributes.

    ``planner.samples = 2000`` stands for
    ``planner.options = dataclasses.replace(planner.options, samples=2000)``;
    ``k_nearest`` and ``heuristic`` (:data:`ALIASES`) read and set
    ``neighbourhood`` and ``ordering``.
    """

    options: BiFMTOptions

    samples = Setting[int]()
    eta = Setting[float]()
    seed = Setting["int | None"]()
    neighbourhood = Setting[str]()
    objective = Setting["Objective | str"]()
    balanced = Setting[bool]()
    ordering = Setting[str]()
    termination = Setting[str]()
    epsilon = Setting[float]()
    free_volume = Setting["float | str"]()
    k_nearest = Setting[bool]()
    heuristic = Setting[bool]()

    @property
    def variant(self) -> str:
        """``"paper"``, ``"default"`` or ``"custom"`` (:attr:`BiFMTOptions.variant`)."""
        return self.options.variant


C = TypeVar("C", bound=type)


def option_attributes(cls: C) -> C:
    """Class decorator: give ``cls`` the attributes of :class:`OptionAttributes`.

    For a class that cannot take it as a base (a nanobind class such as
    ``ompl.base.Planner`` allows one base only).
    """
    for name, value in vars(OptionAttributes).items():
        if isinstance(value, Setting | property):
            setattr(cls, name, value)
    return cls


def _choice(name: str, value: object, allowed: tuple[str, ...]) -> None:
    """Refuse ``value`` unless it is one of ``allowed``, naming them."""
    if not isinstance(value, str) or value not in allowed:
        raise InvalidInputError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


def _epsilon(value: object, termination: str) -> float:
    """``epsilon`` as a float in [0, ``MAX_EPSILON``], nonzero only with ``"optimal"``."""
    valid = f"epsilon must be a number in [0, {MAX_EPSILON:g}], got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(valid)
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v <= MAX_EPSILON):
        raise InvalidInputError(valid)
    if v > 0.0 and termination != "optimal":
        raise InvalidInputError(
            f"epsilon = {v:g} bounds the 'optimal' stop; termination={termination!r}"
            " takes epsilon = 0"
        )
    return v


def _integer(name: str, value: object, lo: int, hi: int, interval: str = "") -> int:
    """``value`` as an int in ``[lo, hi]``; a bool, a fraction, NaN, inf or text is refused.

    The message writes the range as ``interval`` when given (``"[0, 2^63)"``).
    """
    valid = f"{name} must be an integer in {interval or f'[{lo}, {hi}]'}, got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(valid)
    if not math.isfinite(float(value)) or int(value) != value or not lo <= int(value) <= hi:
        raise InvalidInputError(valid)
    return int(value)


def _positive_float(name: str, value: object, hi: float) -> float:
    """``value`` as a float in (0, ``hi``]; None, text, NaN and inf are refused."""
    valid = f"{name} must be a finite number > 0 and <= {hi:g}, got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(valid)
    v = float(value)
    if not math.isfinite(v) or not 0.0 < v <= hi:
        raise InvalidInputError(valid)
    return v
