"""Dataset and online Lyapunov rewards that know where their data end.

A landscape estimated from data is excellent where the data are and
extrapolates into spikes elsewhere (the rest-start double pendulum's dataset
SuPLE reaches 35 times the model's upright value outside its recording), and
SAC finds those spikes. The ``trust`` option of
:meth:`rl.lyapunov_rewards.LandscapeReward.from_dataset` and
:class:`rl.lyapunov_rewards.OnlineLandscapeReward` transforms the landscape
once, at construction, by the coverage ratio of each grid state
(:class:`lyapest.compare.Coverage`: the ``k``-th-nearest recorded state's
distance over the data's own ``k``-NN scale; covered where ``<= 1``). Inside
coverage every option leaves the values as they are; outside, with ``M`` the
largest and ``m`` the median value over the covered grid states:

==================  =================================================================
``"none"``          today's landscape, unchanged
``"cap"``           ``min(v, M)``: no unexplored state pays more than the best covered one
``"shrink"``        ``m + (min(v, M) - m) * exp(1 - ratio)``: toward the covered
                    median, the further out the more
``"zero_outside"``  ``0``: only covered states pay
``"optimistic"``    ``M``: every unexplored state pays the best covered value
                    (novelty: pulls the agent out of its data)
==================  =================================================================

Where the data cover the task's goal (the robots' upright state: the grid node
nearest it, :func:`goal_node`), ``M`` is at most the landscape's value there
(and ``m`` at most ``M``): no unexplored state pays more than the goal as the
data estimate it. Without that bound a recording that reaches states of
higher SuPLE than the goal's lets every unexplored state pay those: the fully
actuated double pendulum's rest-start data reach states where the model's
SuPLE is up to 1.99 times its upright value, estimate them well, and the
covered maximum is 1.80 times upright. Where the goal is not covered, its
value is an extrapolation and ``M`` stays the covered maximum.

``M`` and ``m`` are numbers of the data's own landscape, not of a model; the
measured bound against the model's upright value, and the choice among the
options, are in ``docs/rl.md`` ("When to trust a data-driven
reward"). The coverage ratios of a cached landscape's grid are cached beside
it (:func:`grid_coverage_ratio`).
"""

from __future__ import annotations

import hashlib
import os
import warnings
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lyapest.atomic import atomic_path
from lyapest.compare import Coverage
from lyapest.conventions import wrap_periodic
from lyapest.dataset import TrajectoryDataset
from lyapest.landscape import Landscape
from lyapest.validation import check_option
from rl.landscape_cache import dataset_digest, default_cache_dir

__all__ = ["TRUST_OPTIONS", "check_trust", "trust_transform", "goal_node", "grid_coverage_ratio"]

#: The values of the ``trust`` option, the plain landscape first.
TRUST_OPTIONS = ("none", "cap", "shrink", "zero_outside", "optimistic")


def check_trust(trust: str) -> str:
    """``trust`` if it is one of :data:`TRUST_OPTIONS`.

    Raises
    ------
    ValueError
        ``trust=VALUE must be one of [...]``.
    """
    return check_option(trust, "trust", TRUST_OPTIONS)


def trust_transform(
    values: np.ndarray,
    ratio: np.ndarray,
    trust: str,
    *,
    goal: tuple[int, ...] | None = None,
) -> np.ndarray:
    """The landscape's values with the ``trust`` option applied outside coverage.

    Parameters
    ----------
    values : ndarray
        SuPLE or MaxLE on a grid (nat/s), any shape.
    ratio : ndarray
        Coverage ratio of each grid state, the shape of ``values``; covered
        where ``<= 1``.
    trust : str
        One of :data:`TRUST_OPTIONS`.
    goal : tuple of int, optional
        Index into ``values`` of the task's goal (:func:`goal_node`). Where
        the goal is covered (``ratio[goal] <= 1``), the best covered value
        ``M`` is at most ``values[goal]`` (and the median ``m`` at most
        ``M``); elsewhere, or without a goal, ``M`` is the covered maximum.

    Returns
    -------
    ndarray
        A new array of the shape of ``values``; equal to it wherever
        ``ratio <= 1``.

    Raises
    ------
    ValueError
        If ``trust`` is unknown, ``ratio`` has another shape than ``values``,
        or ``goal`` does not index one node of the grid.

    Warns
    -----
    UserWarning
        If no grid state is covered (then every option but ``"none"`` gives 0
        outside: the data vouch for no value).
    """
    check_trust(trust)
    values = np.asarray(values, dtype=float)
    ratio = np.asarray(ratio, dtype=float)
    if ratio.shape != values.shape:
        raise ValueError(f"ratio has shape {ratio.shape}, values {values.shape}: they must match")
    if goal is not None and len(goal) != values.ndim:
        raise ValueError(
            f"goal={goal!r} must index one node of the {values.ndim}-D grid "
            "(rl.trust_rewards.goal_node gives it)"
        )
    if trust == "none":
        return values.copy()
    inside = ratio <= 1.0
    if inside.any():
        top, mid = float(values[inside].max()), float(np.median(values[inside]))
        if goal is not None and ratio[goal] <= 1.0:
            # Leaving the data must not pay more than reaching the goal does.
            top = min(top, float(values[goal]))
            mid = min(mid, top)
    else:
        warnings.warn(
            "no grid state is covered by the data: the trust-aware reward is 0 "
            "everywhere; record more data or use a finer grid",
            stacklevel=2,
        )
        top = mid = 0.0
    capped = np.minimum(values, top)
    outside_value = {
        "cap": capped,
        "shrink": mid + (capped - mid) * np.exp(1.0 - np.maximum(ratio, 1.0)),
        "zero_outside": np.zeros_like(values),
        "optimistic": np.full_like(values, top),
    }[trust]
    return np.where(inside, values, outside_value)


def goal_node(
    land: Landscape, goal: Sequence[float] | np.ndarray, periods: Sequence[float | None]
) -> tuple[int, ...]:
    """Index of the landscape's grid node nearest a goal state.

    Parameters
    ----------
    land : Landscape
    goal : array_like of shape (n,)
        E.g. ``system.upright``; only its varied coordinates are used.
    periods : sequence of float or None, length n
        ``System.periods``: distances along angles are wrapped.

    Returns
    -------
    tuple of int
        One index per varied coordinate (an index into ``land.values(...)``).
    """
    goal = np.asarray(goal, dtype=float)
    index = []
    for d, axis in zip(land.dims, land.axes, strict=True):
        offset = wrap_periodic((axis - goal[d])[:, None], [periods[d]])[:, 0]
        index.append(int(np.argmin(np.abs(offset))))
    return tuple(index)


def grid_coverage_ratio(
    land: Landscape,
    dataset: TrajectoryDataset,
    n_neighbors: int,
    *,
    cache_dir: str | os.PathLike | None = None,
) -> np.ndarray:
    """Coverage ratio of every state of a landscape's grid, computed once and cached.

    Parameters
    ----------
    land : Landscape
        Its grid states (:meth:`lyapest.landscape.Landscape.states`).
    dataset : TrajectoryDataset
        The data behind the landscape.
    n_neighbors : int
        ``k`` of the coverage test: the estimator's neighbour count.
    cache_dir : str or PathLike, optional
        Default :func:`rl.landscape_cache.default_cache_dir`.

    Returns
    -------
    ndarray of the landscape's shape
        ``k``-NN distance over the data's own radius
        (:meth:`lyapest.compare.Coverage.ratio`).
    """
    states = land.states().reshape(-1, len(land.state_names))
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(states).tobytes())
    h.update(f"{dataset_digest(dataset)}-{int(n_neighbors)}".encode())
    path = Path(cache_dir or default_cache_dir()) / f"coverage-{h.hexdigest()[:16]}.npz"
    if path.exists():
        try:
            with np.load(path) as f:
                ratio = f["ratio"]
            if ratio.shape == land.shape:
                return ratio
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
            warnings.warn(f"ignoring unreadable coverage cache {path} ({exc})", stacklevel=2)
    ratio = Coverage(dataset, n_neighbors).ratio(states).reshape(land.shape)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, ratio=ratio)
    return ratio
