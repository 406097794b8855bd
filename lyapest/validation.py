"""Input checks shared across lyapest; errors name the argument and the fix."""

from __future__ import annotations

import numpy as np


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
