"""Discrete (categorical) actions: which recordings have them, and which action a query means.

A recording whose actions take a few distinct values (gymnasium's Acrobot-v1:
torques ``{-1, 0, 1}``) cannot identify an action Jacobian: the neighbours of
a query at torque 0 all have torque 0, so every local fit in ``(s, a)`` is
rank deficient. :class:`~lyapest.local_maps.LocalLinearMaps` then matches
neighbours on the action exactly and fits the state map per action value;
this module holds the rules it follows:

* :func:`action_values`: whether a dataset's actions are discrete
  (``action_kind="auto"``: at most :data:`MAX_DISCRETE_VALUES` distinct
  action vectors among the transitions) and which values they take;
* :func:`match_actions`: the recorded value of each query action (a value
  that was never recorded is an error, not a nearest match);
* :func:`default_action`: what ``action=None`` means on discrete data.
"""

from __future__ import annotations

import numpy as np

from lyapest.validation import as_actions

__all__ = [
    "ACTION_KINDS",
    "MAX_DISCRETE_VALUES",
    "action_values",
    "match_actions",
    "default_action",
    "query_actions",
    "check_group_sizes",
]

#: Values of the ``action_kind`` parameter of the estimators.
ACTION_KINDS = ("auto", "continuous", "discrete")

#: ``action_kind="auto"`` calls actions discrete when the transitions' action
#: vectors take at most this many distinct values. Continuous exploration
#: (Ornstein–Uhlenbeck, uniform) gives one value per sample; a quantised
#: controller with more levels than this is fitted as continuous.
MAX_DISCRETE_VALUES = 16

# Two action values closer than this (relative to their size) are the same value.
_MATCH_RTOL = 1e-9


def _used_actions(dataset) -> np.ndarray:
    """Actions of the samples that have a successor (each episode's last one is unused)."""
    return dataset.actions[dataset.steps_left() >= 1]


def action_values(dataset, action_kind: str = "auto") -> np.ndarray | None:
    """The distinct recorded action vectors when the actions are treated as discrete.

    Parameters
    ----------
    dataset : TrajectoryDataset
    action_kind : {"auto", "continuous", "discrete"}, default="auto"
        ``"auto"``: discrete when the actions of the transitions take at most
        :data:`MAX_DISCRETE_VALUES` distinct values; ``"discrete"`` always
        (for an action dataset); ``"continuous"`` never.

    Returns
    -------
    ndarray of shape (n_values, m) or None
        Sorted rows (``np.unique``); ``None`` for continuous actions or an
        autonomous series.

    Raises
    ------
    ValueError
        For an unknown ``action_kind``, or ``"discrete"`` on a dataset without
        actions.
    """
    if action_kind not in ACTION_KINDS:
        raise ValueError(f"action_kind={action_kind!r} must be one of {ACTION_KINDS}")
    if dataset.action_dim == 0:
        if action_kind == "discrete":
            raise ValueError(
                "action_kind='discrete' but the dataset has no actions (an autonomous "
                "series); leave action_kind='auto'"
            )
        return None
    if action_kind == "continuous":
        return None
    values = np.unique(_used_actions(dataset), axis=0)
    if action_kind == "auto" and values.shape[0] > MAX_DISCRETE_VALUES:
        return None
    return values


def _format(values: np.ndarray) -> str:
    rows = [v[0] if v.size == 1 else v.tolist() for v in values]
    return "[" + ", ".join(f"{r:g}" if np.isscalar(r) else str(r) for r in rows) + "]"


def match_actions(u: np.ndarray, values: np.ndarray, name: str = "action") -> np.ndarray:
    """Index of each query action among the recorded values.

    Parameters
    ----------
    u : ndarray of shape (batch, m)
    values : ndarray of shape (n_values, m)
        From :func:`action_values`.
    name : str, default="action"
        Argument name for the error message.

    Returns
    -------
    ndarray of int of shape (batch,)

    Raises
    ------
    ValueError
        When an action is not one of the recorded values: with discrete
        actions the local maps know nothing about other actions.
    """
    tol = _MATCH_RTOL * np.maximum(1.0, np.abs(values))
    same = np.all(np.abs(u[:, None, :] - values[None, :, :]) <= tol[None], axis=2)
    found = same.any(axis=1)
    if not found.all():
        bad = u[np.flatnonzero(~found)[0]]
        raise ValueError(
            f"{name}={bad.tolist() if bad.size > 1 else float(bad[0])!r} is not one of the "
            f"recorded action values {_format(values)}: with discrete actions each local map "
            "is fitted from the samples of one action value, so only those can be queried; "
            f"pass one of them (or fit with action_kind='continuous')"
        )
    return np.argmax(same, axis=1)


def default_action(values: np.ndarray, name: str = "action") -> np.ndarray:
    """What ``action=None`` means on discrete actions: zero, where zero is unambiguous.

    Zero is the default when it is a recorded value and, for every action
    coordinate, recorded values lie on both sides of it (``{-1, 0, 1}``), or
    when it is the only value recorded. Otherwise (``{0, 1, 2}``, where 0 is
    likely the index of the first of three actions; ``{-1, 1}``, where zero
    was never recorded) there is no safe default and an error asks for the
    action.

    Parameters
    ----------
    values : ndarray of shape (n_values, m)
    name : str, default="action"

    Returns
    -------
    ndarray of shape (m,)
        Zeros.

    Raises
    ------
    ValueError
        When zero is not an unambiguous default.
    """
    zero = np.zeros(values.shape[1])
    recorded = bool(np.all(values == 0.0, axis=1).any())
    between = np.all((values < 0).any(axis=0) & (values > 0).any(axis=0))
    if recorded and (between or values.shape[0] == 1):
        return zero
    if not recorded:
        why = "zero was never recorded"
    else:
        why = (
            "zero is at the edge of the recorded values, so if they are indices of a discrete "
            "action space (gymnasium's Discrete) 0 is the first action, not 'no action'"
        )
    middle = _format(values[values.shape[0] // 2 : values.shape[0] // 2 + 1])
    raise ValueError(
        f"{name}=None is ambiguous: the recorded actions take the discrete values "
        f"{_format(values)} and {why}. Pass the action the spectra should hold, one of "
        f"those values (e.g. {name}={middle}), "
        "or record the physical actions (e.g. torques -1, 0, 1) instead of indices"
    )


def query_actions(actions, batch: int, m: int, values, name: str = "action") -> np.ndarray:
    """Query actions as a (batch, m) array, checked against discrete recorded values.

    Parameters
    ----------
    actions : array_like of shape (m,) or (batch, m), or None
    batch, m : int
    values : ndarray of shape (n_values, m) or None
        From :func:`action_values`; ``None`` for continuous actions (any finite
        action; ``None`` is zero).
    name : str, default="action"

    Returns
    -------
    ndarray of shape (batch, m)

    Raises
    ------
    ValueError
        With discrete ``values``: an action that is not one of them, or
        ``None`` where zero is ambiguous (:func:`default_action`).
    """
    if values is None:
        return as_actions(actions, batch, m, name)
    u = as_actions(default_action(values, name) if actions is None else actions, batch, m, name)
    match_actions(u, values, name)
    return u


def check_group_sizes(group: np.ndarray, values: np.ndarray, k: int) -> None:
    """Refuse discrete actions with fewer than ``k`` usable transitions for some value.

    Parameters
    ----------
    group : ndarray of int of shape (N,)
        Index of each usable transition's action value (:func:`match_actions`).
    values : ndarray of shape (n_values, m)
    k : int
        Neighbours per local fit.

    Raises
    ------
    ValueError
        Naming the value, its count and the fixes.
    """
    counts = np.bincount(group, minlength=len(values))
    if counts.min() < k:
        g = int(np.argmin(counts))
        raise ValueError(
            f"the discrete action value {values[g].tolist()} has {counts[g]} usable "
            f"transitions, fewer than the n_neighbors={k} that each local fit needs "
            "(neighbours are matched on the action exactly); record more data with "
            "this action, decrease n_neighbors, or pass action_kind='continuous'"
        )
