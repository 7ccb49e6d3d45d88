"""Planners by name: OMPL's built-ins and the ``detumbler.planners`` entry points.

Any installed package can add a planner to ``detumbler plan`` and
``detumbler benchmark`` by declaring, in its ``pyproject.toml``::

    [project.entry-points."detumbler.planners"]
    MyPlanner = "my_package.planners:MyPlanner"

where ``MyPlanner(si, **settings)`` is an ``ompl.base.Planner`` subclass.
Listing the names (:func:`available_planners`) imports neither ompl nor any
plugin, so ``detumbler plan --help`` stays cheap; building a planner does.
"""

from __future__ import annotations

import functools
import importlib.metadata
import inspect
from collections.abc import Callable
from typing import Any

from detumbler.errors import InvalidInputError, PlanningError

ENTRY_POINT_GROUP = "detumbler.planners"

#: OMPL's geometric planners offered by name (classes of ``ompl.geometric``).
OMPL_PLANNERS: tuple[str, ...] = (
    "FMT",
    "BFMT",
    "RRTstar",
    "RRTConnect",
    "BITstar",
    "PRMstar",
    "InformedRRTstar",
)


@functools.cache
def plugin_planners() -> dict[str, Any]:
    """Entry points of the ``detumbler.planners`` group, by name (not loaded).

    Read once per process, as scanning every installed distribution's metadata
    is slow (``plugin_planners.cache_clear()`` reads them again).
    """
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def available_planners() -> tuple[str, ...]:
    """Names of every planner :func:`make_planner` builds, OMPL's first."""
    plugins = sorted(n for n in plugin_planners() if n not in OMPL_PLANNERS)
    return OMPL_PLANNERS + tuple(plugins)


def is_ompl_planner(name: str) -> bool:
    """True for one of OMPL's own planners (seeded through OMPL's process-wide RNG)."""
    return name in OMPL_PLANNERS


def takes_samples(planner: Any) -> bool:
    """True when a built planner has a sample count N (``setNumSamples`` or ``samples``)."""
    return hasattr(planner, "setNumSamples") or hasattr(planner, "samples")


def planner_class(name: str) -> Callable[..., Any]:
    """The class (or factory) of the planner called ``name``.

    Raises:
        InvalidInputError: unknown name; the message lists the known ones.
        PlanningError: the entry point exists but cannot be loaded.
    """
    if name in OMPL_PLANNERS:
        import ompl.geometric as og

        return getattr(og, name)
    plugins = plugin_planners()
    if name not in plugins:
        known = ", ".join(available_planners())
        raise InvalidInputError(f"unknown planner {name!r}; valid: {known}")
    try:
        return plugins[name].load()
    except Exception as exc:  # a broken plugin must not look like a bad name
        raise PlanningError(f"planner {name!r} could not be loaded: {exc}") from exc


def make_planner(
    name: str,
    si: Any,
    samples: int | None = None,
    seed: int | None = None,
    **settings: Any,
) -> Any:
    """Build the planner called ``name`` on ``si``.

    Args:
        name: one of :func:`available_planners`.
        si: the ``ob.SpaceInformation``.
        samples: sample count N for the FMT family (``setNumSamples`` for
            OMPL's FMT and BFMT, ``samples=`` for plugins); ignored by others.
        seed: seed for plugins that take one (OMPL's planners draw from OMPL's
            process-wide RNG, seeded by ``ompl.util.RNG.setSeed``).
        **settings: OMPL setters without the ``set`` prefix for built-ins
            (``heuristics=True`` calls ``setHeuristics(True)``), constructor
            keywords for plugins.

    Returns:
        An ``ob.Planner`` named ``name`` in logs.

    Raises:
        InvalidInputError: unknown planner or setting.
    """
    cls = planner_class(name)
    if name in OMPL_PLANNERS:
        planner = cls(si)
        if samples is not None and hasattr(planner, "setNumSamples"):
            planner.setNumSamples(int(samples))
        for key, value in settings.items():
            # extended_fmt -> setExtendedFMT: match OMPL's setters case-insensitively.
            wanted = "set" + key.replace("_", "").lower()
            setter = next((a for a in dir(planner) if a.lower() == wanted), None)
            if setter is None:
                raise InvalidInputError(f"planner {name} has no setting {key!r} (set{key})")
            getattr(planner, setter)(value)
        return planner
    kwargs = dict(settings)
    params = _parameters(cls)
    if samples is not None and (params is None or "samples" in params):
        kwargs["samples"] = samples
    if seed is not None and (params is None or "seed" in params):
        kwargs["seed"] = seed
    try:
        return cls(si, **kwargs)
    except TypeError as exc:
        raise InvalidInputError(f"planner {name}: {exc}") from exc


def _parameters(cls: Any) -> set[str] | None:
    try:
        params = inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return None
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return None
    return set(params)
