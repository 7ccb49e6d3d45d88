"""Input validation shared by the public API."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.errors import InvalidInputError


def as_vector(name: str, x: ArrayLike, n: int | None = None) -> NDArray[np.float64]:
    """Return ``x`` as a finite 1-D float array, of length ``n`` if given.

    Raises:
        InvalidInputError: wrong shape, or NaN / inf entries.
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a sequence of numbers, got {x!r}") from exc
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f"a vector of length {n}" if n is not None else "a 1-D vector"
        raise InvalidInputError(f"{name} must be {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    return arr


def as_matrix(name: str, x: ArrayLike, cols: int) -> NDArray[np.float64]:
    """Return ``x`` as a finite ``(n, cols)`` float array; a single row is accepted."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be an array of numbers") from exc
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != cols:
        raise InvalidInputError(f"{name} must have shape (n, {cols}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (no NaN or inf)")
    return arr


def positive(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0."""
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise InvalidInputError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def choice(name: str, value: str, allowed: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise naming them."""
    options = list(allowed)
    if value not in options:
        raise InvalidInputError(f"unknown {name} {value!r}; valid: {', '.join(options)}")
    return value
