"""Input checks shared by lyapest and rl; errors name the argument, the value and the fix.

Every message has the form ``NAME=VALUE must be EXPECTED``. Arrays:
:func:`as_states`, :func:`as_actions`. Scalars: :func:`check_int`,
:func:`check_real`, :func:`check_option` (and the shortcuts
:func:`positive_int`, :func:`nonnegative_int`, :func:`positive_float`).
Estimators declare their parameter limits once, as a table of checks
(``functools.partial`` of these functions), and :func:`validate_params` runs it:

>>> from functools import partial
>>> checks = {"k": partial(check_int, low=1), "kernel": partial(check_option, options=("a", "b"))}
>>> validate_params({"k": 0, "kernel": "a"}, checks)
Traceback (most recent call last):
...
ValueError: k=0 must be a whole number >= 1
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np

__all__ = [
    "as_states",
    "as_actions",
    "check_int",
    "check_real",
    "check_option",
    "validate_params",
    "positive_int",
    "nonnegative_int",
    "positive_float",
]


def as_states(x, n: int, name: str = "states") -> tuple[np.ndarray, bool]:
    """Validate states as a float array of shape (batch, n).

    Returns the 2-D array and whether the input was a single state of shape (n,).
    """
    arr = np.asarray(x, dtype=float)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ValueError(
            f"{name} must have shape (n,) or (batch, n) with n={n}, got shape {np.shape(x)}"
        )
    if arr.shape[0] == 0:
        raise ValueError(f"{name} is empty: give at least one state")
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        raise ValueError(
            f"{name} contain NaN or infinite values (rows {rows[:5].tolist()}"
            f"{' ...' if rows.size > 5 else ''})"
        )
    return arr, single


def as_actions(u, batch: int, m: int, name: str = "action") -> np.ndarray:
    """Broadcast an action (None, scalar, (m,) or (batch, m)) to shape (batch, m)."""
    if u is None:
        return np.zeros((batch, m))
    arr = np.asarray(u, dtype=float)
    if m == 0:
        if arr.size:
            raise ValueError(f"{name} given for a system without actions")
        return np.zeros((batch, 0))
    if arr.ndim == 0:
        arr = np.full((batch, m), float(arr))
    elif arr.ndim == 1 and arr.shape[0] == m:
        arr = np.broadcast_to(arr, (batch, m))
    elif arr.ndim == 2 and arr.shape in ((batch, m), (1, m)):
        arr = np.broadcast_to(arr, (batch, m))
    else:
        raise ValueError(
            f"{name} must be a scalar, shape ({m},) or ({batch}, {m}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def positive_int(value, name: str) -> int:
    """Check a positive whole number; the error names the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name}={value!r} must be a positive whole number")
    return int(value)


def nonnegative_int(value, name: str) -> int:
    """Check a non-negative whole number; the error names the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name}={value!r} must be a non-negative whole number")
    return int(value)


def positive_float(value, name: str) -> float:
    """Check a finite positive number; the error names the parameter."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a positive number") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name}={value!r} must be a finite positive number")
    return v


def check_int(
    value,
    name: str,
    low: int | None = None,
    high: int | None = None,
    *,
    allow_none: bool = False,
    integral_float: bool = False,
) -> int | None:
    """Check a whole number in ``[low, high]``.

    Parameters
    ----------
    value : object
    name : str
        The parameter's name in the message.
    low, high : int, optional
        Inclusive bounds.
    allow_none : bool, default=False
        Accept ``None`` (returned as is).
    integral_float : bool, default=False
        Accept a float with an integral value (``1e5`` from a YAML file).

    Returns
    -------
    int or None

    Raises
    ------
    ValueError
        ``NAME=VALUE must be a whole number >= LOW [<= HIGH] [or None]``.
    """
    if value is None and allow_none:
        return None
    kinds = (Integral, Real) if integral_float else (Integral,)
    ok = not isinstance(value, bool) and isinstance(value, kinds)
    ok = ok and math.isfinite(value) and value == int(value)
    ok = ok and (low is None or value >= low) and (high is None or value <= high)
    if not ok:
        bounds = (f" >= {low}" if low is not None else "") + (
            f" <= {high}" if high is not None else ""
        )
        raise ValueError(
            f"{name}={value!r} must be a whole number{bounds}{' or None' if allow_none else ''}"
        )
    return int(value)


def check_real(
    value,
    name: str,
    low: float | None = None,
    high: float | None = None,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
    allow_none: bool = False,
) -> float | None:
    """Check a finite number within bounds.

    Parameters
    ----------
    value : object
    name : str
        The parameter's name in the message.
    low, high : float, optional
        Bounds, written in the message as given (``0`` or ``0.0``).
    low_inclusive, high_inclusive : bool, default=True
        Whether a bound itself is allowed.
    allow_none : bool, default=False
        Accept ``None`` (returned as is).

    Returns
    -------
    float or None

    Raises
    ------
    ValueError
        ``NAME=VALUE must be > LOW`` (``>=``, ``<``, ``<=``, ``in (LOW, HIGH]``,
        ``a finite number`` without bounds), ``or None`` when allowed.
    """
    if value is None and allow_none:
        return None
    ok = not isinstance(value, bool) and isinstance(value, Real) and math.isfinite(value)
    if ok and low is not None:
        ok = value >= low if low_inclusive else value > low
    if ok and high is not None:
        ok = value <= high if high_inclusive else value < high
    if not ok:
        if low is not None and high is not None:
            left, right = "[" if low_inclusive else "(", "]" if high_inclusive else ")"
            expected = f"in {left}{low}, {high}{right}"
        elif low is not None:
            expected = f"{'>=' if low_inclusive else '>'} {low}"
        elif high is not None:
            expected = f"{'<=' if high_inclusive else '<'} {high}"
        else:
            expected = "a finite number"
        raise ValueError(f"{name}={value!r} must be {expected}{' or None' if allow_none else ''}")
    return float(value)


def check_option(value, name: str, options: Iterable) -> Any:
    """Check that ``value`` is one of ``options`` (``True`` never counts as ``1``).

    Raises
    ------
    ValueError
        ``NAME=VALUE must be one of [OPTIONS]``.
    """
    options = list(options)
    hashable = not isinstance(value, bool)
    try:
        found = hashable and value in options
    except (TypeError, ValueError):  # an array compared with the options
        found = False
    if not found:
        raise ValueError(f"{name}={value!r} must be one of {options}")
    return value


def validate_params(params: Mapping[str, Any], checks: Mapping[str, Callable]) -> None:
    """Run a table of checks ``{name: check(value, name)}`` over the parameters it names.

    Parameters
    ----------
    params : mapping
        Parameter values (an estimator's ``get_params()``).
    checks : mapping of str to callable
        ``check(value, name)`` raising a ValueError, such as
        ``functools.partial(check_int, low=1)``; parameters without a check
        are not checked.
    """
    for name, check in checks.items():
        if name in params:
            check(params[name], name)
