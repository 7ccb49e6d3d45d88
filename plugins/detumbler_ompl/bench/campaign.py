"""Campaign files: a declared set of benchmark variants in TOML.

A campaign runs every experiment it lists, with each combination of the
values given for ``samples``, ``time_limit`` and ``runs`` (a number or a
list of numbers), into one results folder and one Planner Arena database::

    name = "sweep"                 # the database's name (default: the file's stem)

    [defaults]                     # optional; any key of an experiment entry
    planners = ["BiFMTstar", "BFMT"]

    [[experiments]]
    experiment = "paper"           # a name of `detumbler benchmark`
    samples = [250, 1000, 4000]    # one variant per value: paper-N250, ...
    time_limit = 10.0
    runs = 5

A variant is named after its experiment (or the entry's ``name``), with
``-N<samples>``, ``-t<time limit>``, ``-r<runs>`` for each key given as a
list of several values; its queries are ``VARIANT-qNN`` in the database.
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path
from typing import Any

from detumbler.errors import InvalidInputError
from detumbler_ompl.bench.runner import Variant, make_variant

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_ENTRY_KEYS = ("experiment", "name", "samples", "time_limit", "runs", "planners", "quick")
_LISTED = (("samples", "N"), ("time_limit", "t"), ("runs", "r"))


def load(path: Path | str) -> tuple[str, list[Variant]]:
    """The campaign in file ``path``: its name and its variants, checked.

    Raises:
        InvalidInputError: the file cannot be read, is not TOML, or declares
            something invalid (the message names the entry and the key).
    """
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInputError(f"campaign file {p}: cannot read: {exc.strerror or exc}") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"campaign file {p}: not valid TOML: {exc}") from exc
    return parse(doc, p.stem, str(p))


def parse(
    doc: dict[str, Any], default_name: str, where: str = "campaign"
) -> tuple[str, list[Variant]]:
    """The campaign of a parsed TOML document (see the module docstring).

    Raises:
        InvalidInputError: unknown keys, no experiments, bad values, two
            variants of the same name.
    """
    unknown = set(doc) - {"name", "defaults", "experiments"}
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown keys {sorted(unknown)}; valid: name, defaults, experiments"
        )
    name = doc.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"{where}: name must be a non-empty string, got {name!r}")
    defaults = doc.get("defaults", {})
    entries = doc.get("experiments")
    if not isinstance(defaults, dict):
        raise InvalidInputError(f"{where}: [defaults] must be a table")
    if (
        not isinstance(entries, list)
        or not entries
        or not all(isinstance(e, dict) for e in entries)
    ):
        raise InvalidInputError(
            f"{where}: needs at least one [[experiments]] table with experiment = NAME"
        )
    variants: list[Variant] = []
    for i, entry in enumerate(entries):
        variants += _variants({**defaults, **entry}, f"{where}: experiments[{i}]")
    names = [v.name for v in variants]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InvalidInputError(
            f"{where}: variants named twice: {', '.join(twice)}; give the entries a name = ..."
        )
    try:
        make_variant("paper", name=name)  # the same character rule as variant names
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where}: campaign {exc}") from None
    return name, variants


def _variants(entry: dict[str, Any], where: str) -> list[Variant]:
    unknown = set(entry) - set(_ENTRY_KEYS)
    if unknown:
        raise InvalidInputError(f"{where}: unknown keys {sorted(unknown)}; valid: {_ENTRY_KEYS}")
    if "experiment" not in entry:
        raise InvalidInputError(f"{where}: experiment = NAME is missing")
    values = {}
    for key, _ in _LISTED:
        v = entry.get(key)
        values[key] = list(v) if isinstance(v, list) else [v]
        if not values[key]:
            raise InvalidInputError(f"{where}: {key} is an empty list")
    quick = entry.get("quick", False)
    if not isinstance(quick, bool):
        raise InvalidInputError(f"{where}: quick must be true or false, got {quick!r}")
    base = entry.get("name", entry["experiment"])
    out = []
    for combo in itertools.product(*(values[k] for k, _ in _LISTED)):
        settings = dict(zip((k for k, _ in _LISTED), combo, strict=True))
        suffix = "".join(
            f"-{short}{settings[key]:g}" if key == "time_limit" else f"-{short}{settings[key]}"
            for key, short in _LISTED
            if len(values[key]) > 1
        )
        try:
            out.append(
                make_variant(
                    str(entry["experiment"]),
                    runs=settings["runs"],
                    time_limit=settings["time_limit"],
                    samples=settings["samples"],
                    quick=quick,
                    planners=entry.get("planners"),
                    name=f"{base}{suffix}",
                )
            )
        except InvalidInputError as exc:
            raise InvalidInputError(f"{where}: {exc}") from None
    return out
