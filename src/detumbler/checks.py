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


def as_states(
    name: str, Q: ArrayLike, dim: int | None = None, *, single: bool = False
) -> NDArray[np.float64]:
    """Return ``Q`` as an ``(n, dim)`` float array, without a copy when it already is one.

    Only the shape and the element type are checked: NaN and inf pass, since
    validity checks call such states invalid rather than refuse them. Nothing
    is reshaped: an ``(n, 2 dim)`` or ``(dim, n)`` array is an error, not a
    different set of states.

    Args:
        name: the argument's name, for the message.
        Q: the states.
        dim: the number of columns; any number when ``None``.
        single: also accept one state of shape ``(dim,)``, returned as
            ``(1, dim)``.

    Returns:
        ``(n, dim)`` float array (``n`` may be 0).

    Raises:
        InvalidInputError: ``Q`` does not hold numbers, or has another shape;
            the message gives the expected and the received shape.
    """
    arr = as_numbers(name, Q)
    if arr.ndim == 2 and (dim is None or arr.shape[1] == dim):
        return arr
    if single and arr.ndim == 1 and (dim is None or arr.shape[0] == dim):
        return arr[None, :]
    d = "d" if dim is None else str(dim)
    want = f"an (n, {d}) array" + (f" or one ({d},) state" if single else "")
    raise InvalidInputError(f"{name} must be {want}, got shape {arr.shape}")


def as_state(name: str, q: ArrayLike, dim: int | None = None) -> NDArray[np.float64]:
    """Return ``q`` as one ``(dim,)`` float state; NaN and inf pass, as in :func:`as_states`.

    Args:
        name: the argument's name, for the message.
        q: the state.
        dim: its length; any length when ``None``.

    Returns:
        ``(dim,)`` float array.

    Raises:
        InvalidInputError: ``q`` does not hold numbers, or has another shape.
    """
    arr = as_numbers(name, q)
    if arr.ndim == 1 and (dim is None or arr.shape[0] == dim):
        return arr
    d = "d" if dim is None else str(dim)
    raise InvalidInputError(f"{name} must be one ({d},) state, got shape {arr.shape}")


def as_flags(name: str, flags: ArrayLike, n: int) -> NDArray[np.bool_]:
    """Return a validity function's answer as an ``(n,)`` bool array.

    Args:
        name: the function, for the message (``"the validity function"``).
        flags: what it returned.
        n: the number of states it was given.

    Returns:
        ``(n,)`` bool array.

    Raises:
        InvalidInputError: ``flags`` has another shape than ``(n,)``.
    """
    ok = np.asarray(flags, dtype=bool)
    if ok.shape != (n,):
        raise InvalidInputError(
            f"{name} must return one bool per state, shape ({n},), got shape {ok.shape}"
        )
    return ok


def as_numbers(name: str, x: ArrayLike) -> NDArray[np.float64]:
    """Return ``x`` as a float array of any shape.

    Booleans, integers and floats are accepted; text, complex numbers and
    other objects are not (no silent parsing, no dropped imaginary part).

    Raises:
        InvalidInputError: ``x`` does not hold real numbers.
    """
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(f"{name} must be an array of numbers: {exc}") from exc
    if arr.dtype.kind not in "biuf":
        raise InvalidInputError(f"{name} must be an array of real numbers, got dtype {arr.dtype}")
    return arr.astype(float, copy=False)


def as_times(name: str, t: ArrayLike) -> NDArray[np.float64]:
    """Return one time or a sequence of times as an ``(m,)`` float array.

    Raises:
        InvalidInputError: ``t`` is not a number or a 1-D array of numbers.
    """
    tt = np.atleast_1d(as_numbers(name, t))
    if tt.ndim != 1:
        raise InvalidInputError(
            f"{name} must be one time or an (m,) array of times, got shape {tt.shape}"
        )
    return tt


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
