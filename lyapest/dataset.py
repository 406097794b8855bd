"""Recorded trajectories: the input of every sample-based estimator.

A :class:`TrajectoryDataset` holds states sampled every ``dt`` along one or
more episodes, the actions applied at those states (optional), and which state
coordinates are periodic. Episodes are contiguous runs of samples in time
order; a transition ``(s_t, a_t, s_{t+1})`` exists only inside an episode, never
across the boundary between two episodes.

:func:`~lyapest.recording.record` produces such a dataset from a
:class:`~lyapest.systems.System` with exploratory, temporally correlated
(Ornstein–Uhlenbeck) actions.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from lyapest.conventions import wrap_periodic
from lyapest.validation import positive_float, positive_int

if TYPE_CHECKING:
    from lyapest.systems.base import System

__all__ = ["TrajectoryDataset", "Transitions", "check_matches"]

#: Version of the on-disk layout written by :meth:`TrajectoryDataset.save`.
FORMAT_VERSION = 1
_CSV_MAGIC = "lyapest-dataset"


class Transitions(NamedTuple):
    """Within-episode transitions ``(s_t, a_t, s_{t+1})``.

    Attributes
    ----------
    states : ndarray of shape (n_transitions, n)
    actions : ndarray of shape (n_transitions, m)
        ``m = 0`` for an autonomous system.
    next_states : ndarray of shape (n_transitions, n)
    index : ndarray of shape (n_transitions,)
        Row of ``states[i]`` in the dataset.
    """

    states: np.ndarray
    actions: np.ndarray
    next_states: np.ndarray
    index: np.ndarray


#: How to fill the action of an episode's last sample, which has no successor.
_LAST_ACTION_HINT = (
    "; if they mark the last sample of each episode (which has no successor, so its "
    "action is never used), repeat the episode's previous action there instead, as "
    "lyapest.record_env and lyapest.from_minari do"
)


def _check_finite(arr: np.ndarray, name: str, hint: str = "") -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.flatnonzero(bad.reshape(arr.shape[0], -1).any(axis=1))
        raise ValueError(
            f"{name} contain NaN or infinite values (rows {rows[:5].tolist()}"
            f"{' ...' if rows.size > 5 else ''}); remove or interpolate them first{hint}"
        )


def _check_periods(periods, n: int) -> tuple[float | None, ...]:
    if periods is None:
        return (None,) * n
    periods = tuple(periods)
    if len(periods) != n:
        raise ValueError(
            f"periods must have one entry per state coordinate (n={n}), got {len(periods)}"
        )
    out = []
    for i, p in enumerate(periods):
        if p is None or (isinstance(p, float) and np.isnan(p)):
            out.append(None)
            continue
        try:
            value = float(p)
        except (TypeError, ValueError):
            raise ValueError(f"periods[{i}]={p!r} must be a positive number or None") from None
        if not np.isfinite(value) or value <= 0:
            raise ValueError(
                f"periods[{i}]={p!r} must be a finite positive number (or None for a "
                "coordinate that is not periodic)"
            )
        out.append(value)
    return tuple(out)


def _check_names(names, count: int, prefix: str, what: str) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}{i}" for i in range(count))
    names = tuple(str(s) for s in names)
    if len(names) != count:
        raise ValueError(f"{what} must have {count} entries, got {len(names)}: {names}")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} must be distinct, got {names}")
    return names


class TrajectoryDataset:
    """States (and actions) recorded every ``dt`` along one or more episodes.

    Parameters
    ----------
    states : array_like of shape (N, n)
        Sample ``i`` is the state at time ``t_i``; within an episode,
        consecutive rows are ``dt`` apart.
    actions : array_like of shape (N, m) or (N,), optional
        ``actions[i]`` is the action applied from ``states[i]`` to the next
        sample (the last sample of each episode has no successor, so its
        action is unused). Omit for an autonomous series (``m = 0``).
    dt : float, default=1.0
        Time between consecutive samples; exponents come out per unit of it.
    episode_ids : array_like of shape (N,), optional
        Episode label of every sample. Each episode must be a contiguous run
        of rows in time order. Default: a single episode.
    state_names, action_names : sequence of str, optional
        Coordinate names; default ``x0, x1, ...`` and ``u0, u1, ...``.
    periods : sequence of (float or None), optional
        Period of each state coordinate (e.g. ``2*pi`` for an angle), ``None``
        where the coordinate is not periodic. Default: none periodic.

    Attributes
    ----------
    states : ndarray of shape (N, n)
    actions : ndarray of shape (N, m)
        An ``(N, 0)`` array for an autonomous series.
    dt : float
    episode_ids : ndarray of int of shape (N,)
    state_names, action_names : tuple of str
    periods : tuple of (float or None), length n

    Raises
    ------
    ValueError
        On NaN or infinite values, mismatched shapes, ``dt <= 0``, episodes
        that are not contiguous or have fewer than two samples (no transition),
        periods that are not positive.

    Examples
    --------
    >>> import numpy as np
    >>> ds = TrajectoryDataset.from_episodes([np.zeros((5, 2)), np.ones((3, 2))], dt=0.1)
    >>> ds.n_samples, ds.n_episodes, ds.n_transitions
    (8, 2, 6)
    >>> ds.episodes()
    [slice(0, 5, None), slice(5, 8, None)]
    """

    def __init__(
        self,
        states,
        actions=None,
        *,
        dt: float = 1.0,
        episode_ids=None,
        state_names: Sequence[str] | None = None,
        action_names: Sequence[str] | None = None,
        periods: Sequence[float | None] | None = None,
    ) -> None:
        states = np.array(states, dtype=float)
        if states.ndim == 1:
            states = states[:, None]
        if states.ndim != 2 or states.shape[1] == 0:
            raise ValueError(f"states must have shape (N, n), got {np.shape(states)}")
        n_samples, n = states.shape
        if n_samples == 0:
            raise ValueError("states is empty (0 samples): give at least 2 samples per episode")
        _check_finite(states, "states")

        if actions is None:
            actions = np.zeros((n_samples, 0))
        else:
            actions = np.array(actions, dtype=float)
            if actions.ndim == 1:
                actions = actions[:, None]
            if actions.ndim != 2 or actions.shape[0] != n_samples:
                raise ValueError(
                    f"actions must have shape (N, m) with N={n_samples} like states, "
                    f"got {actions.shape}"
                )
            _check_finite(actions, "actions", _LAST_ACTION_HINT)

        self.dt = positive_float(dt, "dt")
        self.states = states
        self.actions = actions
        self.episode_ids = self._check_episode_ids(episode_ids, n_samples)
        self.state_names = _check_names(state_names, n, "x", "state_names")
        self.action_names = _check_names(action_names, actions.shape[1], "u", "action_names")
        self.periods = _check_periods(periods, n)
        self._bounds = self._episode_bounds()
        lengths = np.diff(self._bounds)
        if lengths.min() < 2:
            short = np.flatnonzero(lengths < 2)
            labels = self.episode_ids[self._bounds[short]]
            raise ValueError(
                f"episode(s) {labels[:5].tolist()} have fewer than 2 samples, so no "
                "transition: drop them or merge them with a neighbouring episode"
            )
        # Wrap periodic coordinates once so that every consumer sees [-p/2, p/2).
        self.states = self.wrap(self.states)

    @staticmethod
    def _check_episode_ids(episode_ids, n_samples: int) -> np.ndarray:
        if episode_ids is None:
            return np.zeros(n_samples, dtype=np.int64)
        ids = np.asarray(episode_ids)
        if ids.shape != (n_samples,):
            raise ValueError(
                f"episode_ids must have shape ({n_samples},) like states, got {ids.shape}"
            )
        if not np.issubdtype(ids.dtype, np.integer):
            as_float = np.asarray(ids, dtype=float)
            if not np.all(np.isfinite(as_float)) or np.any(as_float != np.round(as_float)):
                raise ValueError("episode_ids must be whole numbers")
            ids = as_float.astype(np.int64)
        ids = ids.astype(np.int64)
        starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
        run_labels = ids[starts]
        if np.unique(run_labels).size != run_labels.size:
            labels, counts = np.unique(run_labels, return_counts=True)
            raise ValueError(
                f"episode_ids must label contiguous runs of rows; episode(s) "
                f"{labels[counts > 1][:5].tolist()} appear in several separate runs "
                "(sort the rows by episode, then by time)"
            )
        return ids

    def _episode_bounds(self) -> np.ndarray:
        ids = self.episode_ids
        starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
        return np.r_[starts, ids.size]

    # -- constructors -------------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        states,
        actions=None,
        *,
        dt: float = 1.0,
        episode_ids=None,
        state_names: Sequence[str] | None = None,
        action_names: Sequence[str] | None = None,
        periods: Sequence[float | None] | None = None,
    ) -> TrajectoryDataset:
        """Build a dataset from flat arrays; the same arguments as the constructor."""
        return cls(
            states,
            actions,
            dt=dt,
            episode_ids=episode_ids,
            state_names=state_names,
            action_names=action_names,
            periods=periods,
        )

    @classmethod
    def from_episodes(
        cls,
        states_list: Sequence,
        actions_list: Sequence | None = None,
        *,
        dt: float = 1.0,
        state_names: Sequence[str] | None = None,
        action_names: Sequence[str] | None = None,
        periods: Sequence[float | None] | None = None,
    ) -> TrajectoryDataset:
        """Build a dataset from one array per episode.

        Parameters
        ----------
        states_list : sequence of array_like, each of shape (N_e, n)
        actions_list : sequence of array_like, each of shape (N_e, m), optional
        dt, state_names, action_names, periods
            As in the constructor.

        Returns
        -------
        TrajectoryDataset
            Episode ``e`` gets ``episode_ids == e``.
        """
        states_list = [np.asarray(s, dtype=float) for s in states_list]
        if not states_list:
            raise ValueError("states_list is empty: give at least one episode")
        states_list = [s[:, None] if s.ndim == 1 else s for s in states_list]
        dims = {s.shape[1:] for s in states_list}
        if len(dims) != 1 or any(s.ndim != 2 for s in states_list):
            raise ValueError(
                "every episode's states must have shape (N_e, n) with the same n, got "
                f"{[s.shape for s in states_list]}"
            )
        actions = None
        if actions_list is not None:
            actions_list = [np.asarray(a, dtype=float) for a in actions_list]
            if len(actions_list) != len(states_list):
                raise ValueError(
                    f"actions_list has {len(actions_list)} episodes but states_list has "
                    f"{len(states_list)}"
                )
            actions_list = [a[:, None] if a.ndim == 1 else a for a in actions_list]
            for e, (s, a) in enumerate(zip(states_list, actions_list, strict=True)):
                if a.ndim != 2 or a.shape[0] != s.shape[0]:
                    raise ValueError(
                        f"episode {e}: actions must have shape ({s.shape[0]}, m) like its "
                        f"states, got {a.shape}"
                    )
            if len({a.shape[1] for a in actions_list}) != 1:
                raise ValueError("every episode's actions must have the same width m")
            actions = np.concatenate(actions_list)
        ids = np.concatenate([np.full(s.shape[0], e) for e, s in enumerate(states_list)])
        return cls(
            np.concatenate(states_list),
            actions,
            dt=dt,
            episode_ids=ids,
            state_names=state_names,
            action_names=action_names,
            periods=periods,
        )

    # -- description --------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of recorded states ``N``."""
        return self.states.shape[0]

    @property
    def state_dim(self) -> int:
        """Number of state coordinates ``n``."""
        return self.states.shape[1]

    @property
    def action_dim(self) -> int:
        """Number of action coordinates ``m`` (0 for an autonomous series)."""
        return self.actions.shape[1]

    @property
    def n_episodes(self) -> int:
        """Number of episodes."""
        return self._bounds.size - 1

    @property
    def n_transitions(self) -> int:
        """Number of within-episode transitions, ``N - n_episodes``."""
        return self.n_samples - self.n_episodes

    @property
    def periodic_mask(self) -> np.ndarray:
        """Boolean array of shape (n,), true for periodic coordinates."""
        return np.array([p is not None for p in self.periods])

    @property
    def period_array(self) -> np.ndarray:
        """Periods as floats of shape (n,), ``0.0`` where not periodic."""
        return np.array([0.0 if p is None else p for p in self.periods])

    def __len__(self) -> int:
        return self.n_samples

    def __repr__(self) -> str:
        return (
            f"TrajectoryDataset(n_samples={self.n_samples}, n_episodes={self.n_episodes}, "
            f"state_dim={self.state_dim}, action_dim={self.action_dim}, dt={self.dt})"
        )

    def episodes(self) -> list[slice]:
        """Row slices of the episodes, in order.

        Returns
        -------
        list of slice
            ``states[sl]`` is one episode's states in time order.
        """
        b = self._bounds
        return [slice(int(lo), int(hi)) for lo, hi in zip(b[:-1], b[1:], strict=True)]

    def episode_lengths(self) -> np.ndarray:
        """Return the number of samples of each episode, shape (n_episodes,)."""
        return np.diff(self._bounds)

    def time_index(self) -> np.ndarray:
        """Step index of every sample inside its episode, shape (N,)."""
        starts = np.repeat(self._bounds[:-1], self.episode_lengths())
        return np.arange(self.n_samples) - starts

    def steps_left(self) -> np.ndarray:
        """Return how many recorded steps follow each sample in its episode, shape (N,)."""
        ends = np.repeat(self._bounds[1:], self.episode_lengths())
        return ends - 1 - np.arange(self.n_samples)

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Map periodic coordinates into ``[-p/2, p/2)``; other coordinates unchanged.

        Parameters
        ----------
        x : ndarray of shape (..., n)

        Returns
        -------
        ndarray of shape (..., n)
            :func:`lyapest.conventions.wrap_periodic` with :attr:`periods`.
        """
        return wrap_periodic(x, self.periods)

    def transitions(self, n_steps: int = 1) -> Transitions:
        """All within-episode transitions ``(s_t, a_t, s_{t+n_steps})``.

        Parameters
        ----------
        n_steps : int, default=1
            Steps between a state and its successor; a sample has a successor
            only if its episode continues ``n_steps`` more steps.

        Returns
        -------
        Transitions
            ``(states, actions, next_states, index)``.
        """
        n_steps = positive_int(n_steps, "n_steps")
        index = np.flatnonzero(self.steps_left() >= n_steps)
        return Transitions(
            self.states[index],
            self.actions[index],
            self.states[index + n_steps],
            index,
        )

    def subset(self, episodes) -> TrajectoryDataset:
        """Return a dataset of the chosen episodes (by position, in the given order).

        Parameters
        ----------
        episodes : array_like of int
            Positions in :meth:`episodes`; repeats are allowed (each copy
            becomes its own episode, as a bootstrap needs).

        Returns
        -------
        TrajectoryDataset
        """
        slices = self.episodes()
        chosen = [slices[int(e)] for e in np.atleast_1d(episodes)]
        if not chosen:
            raise ValueError("episodes is empty: choose at least one episode")
        return TrajectoryDataset.from_episodes(
            [self.states[s] for s in chosen],
            [self.actions[s] for s in chosen],
            dt=self.dt,
            state_names=self.state_names,
            action_names=self.action_names if self.action_dim else None,
            periods=self.periods,
        )

    # -- input/output -------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Write the dataset to ``.npz`` or ``.csv`` (chosen by the extension).

        ``.npz`` stores the arrays ``states``, ``actions``, ``episode_ids``,
        ``dt``, ``periods`` (NaN where not periodic), ``state_names``,
        ``action_names`` and ``format_version``, without pickles.

        ``.csv`` has one row per sample: a first comment line carries the
        metadata, then a header row of column names, then the data::

            # lyapest-dataset v1; dt=0.01; periods=6.283185307179586,none; n_states=2; n_rows=1001
            episode,t,theta,theta_dot,torque
            0,0.0,0.1,0.0,0.25
            ...

        Columns: ``episode`` (integer label), ``t`` (time within the episode,
        ``step * dt``), the ``n_states`` state columns, then the action
        columns. Rows of an episode are contiguous and in time order.
        ``n_rows`` (optional when reading) guards against truncated files.

        Parameters
        ----------
        path : str or path-like
            Ends in ``.npz`` or ``.csv``.
        """
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        periods = np.array([np.nan if p is None else p for p in self.periods])
        if ext == ".npz":
            np.savez(
                path,
                states=self.states,
                actions=self.actions,
                episode_ids=self.episode_ids,
                dt=np.float64(self.dt),
                periods=periods,
                state_names=np.array(self.state_names, dtype=str),
                action_names=np.array(self.action_names, dtype=str),
                format_version=np.int64(FORMAT_VERSION),
            )
        elif ext == ".csv":
            meta = (
                f"# {_CSV_MAGIC} v{FORMAT_VERSION}; dt={self.dt!r}; periods="
                + ",".join("none" if p is None else repr(p) for p in self.periods)
                + f"; n_states={self.state_dim}; n_rows={self.n_samples}"
            )
            header = ",".join(("episode", "t", *self.state_names, *self.action_names))
            table = np.column_stack(
                [self.episode_ids, self.time_index() * self.dt, self.states, self.actions]
            )
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(meta + "\n" + header + "\n")
                np.savetxt(fh, table, delimiter=",", fmt="%.17g")
        else:
            raise ValueError(f"cannot save to {path!r}: the extension must be .npz or .csv")

    @classmethod
    def load(cls, path: str | os.PathLike) -> TrajectoryDataset:
        """Read a dataset written by :meth:`save` (``.npz`` or ``.csv``).

        A ``.csv`` written by another tool is accepted if it follows the column
        convention of :meth:`save`, including its metadata comment line.

        Parameters
        ----------
        path : str or path-like

        Returns
        -------
        TrajectoryDataset

        Raises
        ------
        ValueError
            If the file is missing, truncated, corrupt or does not follow the
            layout; the message names the file.
        """
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        if os.path.isdir(path):
            raise ValueError(f"cannot load {path!r}: it is a folder, not a dataset file")
        if ext not in (".npz", ".csv"):
            raise ValueError(f"cannot load {path!r}: the extension must be .npz or .csv")
        if not os.path.isfile(path):
            raise ValueError(f"cannot load {path!r}: no such file")
        reader = cls._load_npz if ext == ".npz" else cls._load_csv
        try:
            return reader(path)
        except ValueError as exc:
            if path in str(exc):
                raise
            raise ValueError(f"{path!r} is not a valid lyapest dataset: {exc}") from None
        except Exception as exc:  # zip, EOF, OS and parse errors: all mean a bad file
            raise ValueError(
                f"{path!r} is truncated or corrupt ({type(exc).__name__}: {exc})"
            ) from None

    @classmethod
    def _load_npz(cls, path: str) -> TrajectoryDataset:
        # Open the file ourselves so that it is closed even when np.load fails.
        with open(path, "rb") as fh:
            try:
                with np.load(fh, allow_pickle=False) as data:
                    files = set(data.files)
                    fields = {k: data[k] for k in data.files}
            except Exception as exc:
                raise ValueError(
                    f"{path!r} is truncated or corrupt ({type(exc).__name__}: {exc})"
                ) from None
        missing = {"states", "actions", "episode_ids", "dt", "periods"} - files
        if missing:
            raise ValueError(f"missing arrays {sorted(missing)}")
        version = int(fields.get("format_version", FORMAT_VERSION))
        if version > FORMAT_VERSION:
            raise ValueError(f"format_version {version} is newer than this lyapest reads")
        periods = [None if np.isnan(p) else float(p) for p in fields["periods"]]
        names = fields.get("state_names")
        anames = fields.get("action_names")
        n_named = max(fields["periods"].size, 0 if names is None else names.size)
        if fields["states"].ndim == 1 and n_named != 1:
            # Said here: the constructor would read a 1-D array as one coordinate
            # and complain about the names instead.
            raise ValueError(
                f"'states' is 1-D (shape {fields['states'].shape}) but the file describes "
                f"{n_named} coordinates; store states as an (N, {n_named}) array"
            )
        return cls(
            fields["states"],
            fields["actions"] if fields["actions"].shape[1] else None,
            dt=float(fields["dt"]),
            episode_ids=fields["episode_ids"],
            state_names=None if names is None else names.tolist(),
            action_names=None if anames is None or not anames.size else anames.tolist(),
            periods=periods,
        )

    @classmethod
    def _load_csv(cls, path: str) -> TrajectoryDataset:
        with open(path, encoding="utf-8") as fh:
            meta_line = fh.readline().strip()
            header_line = fh.readline().strip()
        match = re.match(rf"#\s*{_CSV_MAGIC}\s+v(\d+)\s*;(.*)$", meta_line)
        if match is None:
            raise ValueError(
                f"the first line must be the metadata comment '# {_CSV_MAGIC} v1; dt=...; "
                "periods=...; n_states=...', got " + repr(meta_line[:80])
            )
        meta = {}
        for item in match.group(2).split(";"):
            key, _, value = item.partition("=")
            meta[key.strip()] = value.strip()
        for key in ("dt", "periods", "n_states"):
            if key not in meta:
                raise ValueError(f"the metadata line lacks '{key}='")
        n_states = int(meta["n_states"])
        periods = [
            None if p.strip().lower() in ("none", "") else float(p)
            for p in meta["periods"].split(",")
        ]
        columns = [c.strip() for c in header_line.split(",")]
        if columns[:2] != ["episode", "t"] or len(columns) < 2 + n_states:
            raise ValueError(
                "the header row must be 'episode,t,<state names>,<action names>' with "
                f"{n_states} state columns, got {header_line[:80]!r}"
            )
        table = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2)
        if "n_rows" in meta and table.shape[0] != int(meta["n_rows"]):
            raise ValueError(
                f"the file has {table.shape[0]} data rows but its metadata says "
                f"n_rows={meta['n_rows']}: it is truncated"
            )
        if table.shape[1] != len(columns):
            raise ValueError(
                f"rows have {table.shape[1]} columns but the header names {len(columns)}"
            )
        states = table[:, 2 : 2 + n_states]
        actions = table[:, 2 + n_states :]
        return cls(
            states,
            actions if actions.shape[1] else None,
            dt=float(meta["dt"]),
            episode_ids=table[:, 0],
            state_names=columns[2 : 2 + n_states],
            action_names=columns[2 + n_states :] or None,
            periods=periods,
        )


def check_matches(
    system: System, dataset: TrajectoryDataset, *, purpose: str = "the model"
) -> None:
    """Raise a ValueError naming the mismatch unless ``dataset`` is in ``system``'s layout.

    The one check that a recording can stand for a system: the same state and
    action dimensions, the same time step (relative ``1e-9``) and the same
    periodic coordinates. Comparisons, rewards from data and landscapes from
    data all call it.

    Parameters
    ----------
    system : System
    dataset : TrajectoryDataset
    purpose : str, default="the model"
        What needs the system's step, for the message (``"the reward"``).

    Raises
    ------
    ValueError
        If ``dataset`` is not a :class:`TrajectoryDataset` or does not match.
    """
    if not isinstance(dataset, TrajectoryDataset):
        raise ValueError(f"expected a TrajectoryDataset, got {type(dataset).__name__}")
    if dataset.state_dim != system.state_dim or dataset.action_dim != system.action_dim:
        raise ValueError(
            f"the dataset has {dataset.state_dim} state and {dataset.action_dim} action "
            f"coordinate(s), but {system.name} has {system.state_dim} "
            f"({', '.join(system.state_names)}) and {system.action_dim} "
            f"({', '.join(system.action_names)}): is it a recording of another system?"
        )
    if not math.isclose(dataset.dt, system.dt, rel_tol=1e-9):
        raise ValueError(
            f"the dataset was recorded every {dataset.dt:g} s, {purpose} needs the control "
            f"step dt={system.dt:g} s: build the system with dt={dataset.dt:g} or record the "
            f"data every {system.dt:g} s"
        )
    mine = [p is not None for p in dataset.periods]
    theirs = [p is not None for p in system.periods]
    if mine != theirs:
        raise ValueError(
            f"the dataset's periodic coordinates {mine} differ from {system.name}'s {theirs} "
            f"({', '.join(system.state_names)}); give periods= when building the dataset"
        )
