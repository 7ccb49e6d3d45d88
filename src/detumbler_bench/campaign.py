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

Everything is checked before any work: values are bounded as
``detumbler benchmark`` bounds its flags (:func:`~detumbler_bench.runner.make_variant`),
names must be usable as file names (:func:`~detumbler_bench.runner.check_name`),
a campaign declares at most :data:`MAX_VARIANTS` variants, and its file is at
most :data:`MAX_FILE_BYTES` long.
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path
from typing import Any

from detumbler.cli.benchmark import MAX_NAME_LENGTH
from detumbler.errors import InvalidInputError
from detumbler.output import read_head
from detumbler_bench.runner import Variant, check_name, make_variant

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_ENTRY_KEYS = ("experiment", "name", "samples", "time_limit", "runs", "planners", "quick")
_LISTED = (("samples", "N"), ("time_limit", "t"), ("runs", "r"))
#: The most variants a campaign declares (each is checked, built and run).
MAX_VARIANTS = 1000
#: The largest campaign file read [bytes]; real ones are a few kB.
MAX_FILE_BYTES = 1_000_000


def load(path: Path | str) -> tuple[str, list[Variant]]:
    """The campaign in file ``path``: its name and its variants, checked.

    Raises:
        InvalidInputError: the file cannot be read, is not TOML, or declares
            something invalid (the message names the entry and the key).
    """
    p = Path(path)
    try:
        data = read_head(p, MAX_FILE_BYTES + 1)
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        why = getattr(exc, "strerror", None) or exc
        raise InvalidInputError(f"campaign file {p}: cannot read: {why}") from None
    if len(data) > MAX_FILE_BYTES:
        raise InvalidInputError(
            f"campaign file {p}: more than {MAX_FILE_BYTES} bytes; a campaign file declares "
            f"at most {MAX_VARIANTS} variants in a few kB"
        )
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InvalidInputError(f"campaign file {p}: line {line}: not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:  # its message names a line and column, no text
        raise InvalidInputError(f"campaign file {p}: not valid TOML: {exc}") from None
    except RecursionError:
        raise InvalidInputError(
            f"campaign file {p}: nested too deeply to read; values are numbers, names or "
            "lists of them"
        ) from None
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
            f"{where}: unknown keys {_keys(unknown)}; valid: name, defaults, experiments"
        )
    name = doc.get("name", default_name)
    check_name(name, f"{where}: campaign name")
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
    count = sum(_count({**defaults, **e}) for e in entries)
    if count > MAX_VARIANTS:
        raise InvalidInputError(
            f"{where}: declares {count} variants; a campaign may declare at most "
            f"{MAX_VARIANTS}: split it into several campaigns"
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
    return name, variants


def _keys(keys: set[str]) -> str:
    """Unknown keys as a message shows them: a few, each cut short (a file may hold anything)."""
    shown = [k if len(k) <= 30 else k[:30] + "..." for k in sorted(keys)[:5]]
    return str(shown) + (f" and {len(keys) - 5} more" if len(keys) > 5 else "")


def _count(entry: dict[str, Any]) -> int:
    """The variants an entry declares (one per combination of its listed values)."""
    n = 1
    for key, _ in _LISTED:
        v = entry.get(key)
        n *= max(len(v), 1) if isinstance(v, list) else 1
    return n


def _variants(entry: dict[str, Any], where: str) -> list[Variant]:
    unknown = set(entry) - set(_ENTRY_KEYS)
    if unknown:
        raise InvalidInputError(f"{where}: unknown keys {_keys(unknown)}; valid: {_ENTRY_KEYS}")
    if "experiment" not in entry:
        raise InvalidInputError(f"{where}: experiment = NAME is missing")
    if not isinstance(entry["experiment"], str) or len(entry["experiment"]) > MAX_NAME_LENGTH:
        raise InvalidInputError(f"{where}: experiment must be the name of one (a short string)")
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
    if not isinstance(base, str):
        raise InvalidInputError(f"{where}: name must be a string, got a {type(base).__name__}")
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
