"""Two conventions every module shares: where a periodic coordinate lives, and time in steps.

* Periodic coordinates (angles) are represented in ``[-p/2, p/2)``:
  :func:`wrap_periodic` maps any value there (``System.wrap`` and
  ``TrajectoryDataset.wrap`` call it with their periods).
* A duration in seconds becomes a number of control steps by
  :func:`seconds_to_steps`: the nearest whole number of steps
  (``round(seconds / dt)``, ties to even as Python's :func:`round`), at least
  one. Landscapes, rewards and reports use it for their default horizons, so a
  given number of seconds is the same number of steps everywhere.

>>> import numpy as np
>>> wrap_periodic(np.array([3 * np.pi / 2, 5.0]), (2 * np.pi, None)).round(4).tolist()
[-1.5708, 5.0]
>>> seconds_to_steps(0.4, 0.1), seconds_to_steps(2.0, 0.01)
(4, 200)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["wrap_periodic", "seconds_to_steps"]


def wrap_periodic(x, periods: Sequence[float | None] | np.ndarray) -> np.ndarray:
    """Map periodic coordinates into ``[-p/2, p/2)``; other coordinates unchanged.

    Parameters
    ----------
    x : array_like of shape (..., n)
        States (or any arrays whose last axis is the state coordinates).
    periods : sequence of length n
        Period of each coordinate; ``None`` (or ``0``) where it is not periodic.

    Returns
    -------
    ndarray of shape (..., n)
        A new float array; ``x`` is not modified.

    Raises
    ------
    ValueError
        If ``periods`` does not have one entry per coordinate or a period is negative.
    """
    x = np.array(x, dtype=float, copy=True)
    p = np.array([0.0 if q is None else float(q) for q in periods], dtype=float)
    if x.ndim == 0 or p.shape != (x.shape[-1],):
        raise ValueError(
            f"periods has {p.size} entries but the states have {x.shape[-1:] or 'no'} "
            "coordinates: give one period (or None) per coordinate"
        )
    if np.any(p < 0) or not np.all(np.isfinite(p)):
        raise ValueError(f"periods={list(periods)!r} must be positive numbers or None")
    periodic = p > 0
    if periodic.any():
        q = p[periodic]
        x[..., periodic] = (x[..., periodic] + 0.5 * q) % q - 0.5 * q
    return x


def seconds_to_steps(
    seconds: float, dt: float, *, exact: bool = False, name: str = "seconds"
) -> int:
    """Whole control steps in a duration: ``round(seconds / dt)``, at least 1.

    Parameters
    ----------
    seconds : float
        Duration in s, positive.
    dt : float
        Control step in s, positive.
    exact : bool, default=False
        Require ``seconds`` to be a whole number of steps (within a relative
        ``1e-9``) instead of rounding to the nearest.
    name : str, default="seconds"
        The argument's name in error messages.

    Returns
    -------
    int
        ``max(1, round(seconds / dt))``.

    Raises
    ------
    ValueError
        If ``dt`` is not a positive number, ``seconds`` is not a positive
        finite number, or (``exact``) is not a whole number of steps.
    """
    step = float(dt)
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"dt={dt!r} must be a finite positive number of seconds")
    try:
        value = float(seconds)
    except (TypeError, ValueError):
        value = math.nan
    steps = round(value / step) if math.isfinite(value) else 0
    if exact:
        if steps < 1 or not math.isclose(steps * step, value, rel_tol=1e-9):
            raise ValueError(
                f"{name}={seconds!r} must be a positive whole number of control steps of "
                f"dt={step:g} s"
            )
        return steps
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={seconds!r} must be a finite positive number of seconds")
    return max(1, steps)
