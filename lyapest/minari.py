"""Minari (Farama's offline-RL format) to :class:`~lyapest.TrajectoryDataset`.

:func:`from_minari` reads a local Minari dataset, by id, folder or object,
into the toolkit's dataset; ``minari`` is an optional dependency
(``pip install 'lyapest[minari]'``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.validation import positive_float

__all__ = ["from_minari"]


def _import_minari():
    try:
        import minari
    except ImportError as exc:
        raise ImportError(
            "from_minari needs minari, an optional dependency of lyapest: "
            "pip install 'lyapest[minari]'"
        ) from exc
    return minari


def _flat(values, what: str) -> np.ndarray:
    if isinstance(values, dict):
        raise ValueError(
            f"{what} are a dict space ({sorted(values)}); give info_key or flatten them first"
        )
    arr = np.asarray(values, dtype=float)
    return arr.reshape(arr.shape[0], -1)


def from_minari(
    dataset_or_path,
    *,
    dt: float | None = None,
    info_key: str | None = None,
    state: Callable | None = None,
    periods: Sequence[float | None] | None = None,
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
) -> TrajectoryDataset:
    """Read a local Minari dataset (Farama's offline-RL format) into a TrajectoryDataset.

    Each Minari episode holds ``N + 1`` observations and ``N`` actions; it
    becomes one episode of ``N + 1`` samples whose last action is a copy of
    the one before (a final sample has no successor, so its action is never
    used). Needs the optional dependency ``minari`` (``pip install
    'lyapest[minari]'``).

    Parameters
    ----------
    dataset_or_path : minari.MinariDataset, str or path-like
        A loaded dataset, a dataset id in the local Minari root
        (``$MINARI_DATASETS_PATH``), or the folder of one (the folder that
        holds ``data/`` or ``data/`` itself).
    dt : float, optional
        Time between samples. Default: ``dt`` of the dataset's environment
        (``env.unwrapped.dt``, as gymnasium's classic-control environments
        have), if it can be recovered.
    info_key : str, optional
        Take the states from ``infos[info_key]`` (recorded with
        ``DataCollector(record_infos=True)``) instead of the observations:
        the lyapest environments put the raw state, with its angles, in
        ``info["state"]``, where the observation has ``(cos, sin)`` pairs.
    state : callable, optional
        ``state(observations, infos) -> states``, called once per episode with
        its ``N + 1`` observations (an array, or a dict of arrays for a dict
        space) and its infos (a dict of arrays, ``{}`` when not recorded),
        returning the ``(N + 1, n)`` states: for gymnasium's Pendulum-v1,
        whose observation is ``(cos θ, sin θ, θ̇)``, ``lambda obs, infos:
        np.c_[np.arctan2(obs[:, 1], obs[:, 0]), obs[:, 2]]`` with ``periods=(2 *
        np.pi, None)``. Observations that embed an angle as a ``(cos, sin)``
        pair are not states for a spectrum. Not with ``info_key``.
    periods, state_names, action_names : optional
        As for :class:`TrajectoryDataset`; Minari does not record them.

    Returns
    -------
    TrajectoryDataset

    Raises
    ------
    ImportError
        If minari is not installed (the message gives the install command).
    ValueError
        If the dataset cannot be found or read, its observations are not
        flat arrays, or no ``dt`` is known.
    """
    if state is not None and info_key is not None:
        raise ValueError(
            "give state= or info_key=, not both: state(observations, infos) sees both"
        )
    if state is not None and not callable(state):
        raise ValueError(f"state={state!r} must be a function (observations, infos) -> states")
    minari = _import_minari()
    ds = _open_minari(minari, dataset_or_path)
    if dt is None:
        dt = _minari_dt(ds)
    dt = positive_float(dt, "dt")
    states_list, actions_list = [], []
    for episode in ds.iterate_episodes():
        if state is not None:
            states = _flat(state(episode.observations, episode.infos or {}), "state(...)'s states")
            if states.shape[0] != len(episode.actions) + 1:
                raise ValueError(
                    f"state(observations, infos) returned {states.shape[0]} states for episode "
                    f"{episode.id}, which has {len(episode.actions) + 1} observations; return "
                    "one state per observation"
                )
        elif info_key is None:
            states = _flat(episode.observations, "observations")
        else:
            if info_key not in episode.infos:
                raise ValueError(
                    f"episode {episode.id} has no info {info_key!r} (infos: "
                    f"{sorted(episode.infos)}); record with DataCollector(record_infos=True)"
                )
            states = _flat(episode.infos[info_key], f"infos[{info_key!r}]")
        actions = _flat(episode.actions, "actions")
        if states.shape[0] != actions.shape[0] + 1:
            raise ValueError(
                f"episode {episode.id} has {states.shape[0]} states and {actions.shape[0]} "
                "actions; expected one state more than actions"
            )
        states_list.append(states)
        actions_list.append(np.vstack([actions, actions[-1:]]))
    if not states_list:
        raise ValueError("the Minari dataset has no episodes")
    return TrajectoryDataset.from_episodes(
        states_list,
        actions_list,
        dt=dt,
        state_names=state_names,
        action_names=action_names,
        periods=periods,
    )


def _open_minari(minari, dataset_or_path):
    if hasattr(dataset_or_path, "iterate_episodes"):
        return dataset_or_path
    text = os.fspath(dataset_or_path)
    path = Path(text)
    if path.is_dir():
        data = path if (path / "metadata.json").is_file() else path / "data"
        try:
            return minari.MinariDataset(str(data))
        except Exception as exc:  # minari raises several types for a bad folder
            raise ValueError(f"{text!r} is not a readable Minari dataset folder: {exc}") from None
    try:
        return minari.load_dataset(text)
    except Exception as exc:
        raise ValueError(
            f"no local Minari dataset {text!r} (looked in $MINARI_DATASETS_PATH, "
            f"default ~/.minari/datasets): {exc}"
        ) from None


def _minari_dt(ds) -> float:
    try:
        env = ds.recover_environment()
    except Exception as exc:
        raise ValueError(
            f"the Minari dataset's environment cannot be rebuilt ({exc}); give dt"
        ) from None
    try:
        # gymnasium's classic-control environments have ``dt``; the lyapest ones a system.
        dt = getattr(env.unwrapped, "dt", None)
        if dt is None:
            dt = getattr(getattr(env.unwrapped, "system", None), "dt", None)
    finally:
        env.close()
    if dt is None:
        raise ValueError(
            "the Minari dataset's environment has no dt (nor system.dt) attribute; give dt"
        )
    return float(dt)
