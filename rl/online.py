r"""The online Lyapunov reward in a SAC run: refit on the replay buffer, relabel it.

The paper's Algorithm 1 with the model replaced by data: every K steps the
agent's own transitions, as stored in the stable-baselines3 replay buffer,
are turned into a :class:`lyapest.TrajectoryDataset`
(:func:`replay_dataset`), :class:`lyapest.SampleLyapunov` is refitted on
them and the reward landscape rebuilt
(:meth:`rl.lyapunov_rewards.OnlineLandscapeReward.refit`), and every reward stored in
the buffer is recomputed with the new landscape (:func:`relabel`), so that
the critic learns one reward, not a mixture of stale ones.

States come from the stored observations, not from a side record: an
observation holds ``(cos θ, sin θ)`` for every angle, so ``θ = atan2(sin,
cos)`` exactly (wrapped, which the spectrum does not see), and the other
coordinates as they are unless clipped to the observation bounds. Clipped
transitions are left out of the fit (their state is not known); their
rewards are still exact, because every observation bound lies outside the
landscape's grid box, where the interpolator holds the value of the nearest
face anyway (the relabelled reward equals the wrapper's; a test checks it).

Importing this module imports stable-baselines3 (and torch); :mod:`rl` does not.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback

from lyapest.dataset import TrajectoryDataset
from rl.envs.base import LyapestEnv, decode_observations
from rl.lyapunov_rewards import OnlineLandscapeReward

__all__ = ["states_from_observations", "replay_dataset", "relabel", "OnlineRefit"]


def states_from_observations(env: LyapestEnv, obs) -> tuple[np.ndarray, np.ndarray]:
    """Recover raw states from a batch of observations of a lyapest environment.

    Parameters
    ----------
    env : LyapestEnv
        The (unwrapped) environment that produced them.
    obs : array_like of shape (batch, obs_dim)

    Returns
    -------
    states : ndarray of shape (batch, n)
        Angles in ``(-π, π]``.
    clipped : ndarray of bool of shape (batch,)
        True where a non-angle coordinate sits at its observation bound, so
        that its true value may lie beyond it.
    """
    obs = np.asarray(obs, dtype=float)
    system = env.system
    states = decode_observations(system, obs)
    free = ~system.periodic_mask
    names = [name for name, f in zip(system.state_names, free, strict=True) if f]
    # float32 observations: compare at float32 resolution.
    bounds = np.array([env.observation_limits[name] for name in names], dtype=np.float32)
    clipped = (np.abs(states[:, free].astype(np.float32)) >= bounds).any(axis=1)
    return states, clipped


def _stored(buffer: ReplayBuffer) -> np.ndarray:
    """Time indices of the stored transitions in the order they were added."""
    if buffer.optimize_memory_usage:
        raise ValueError("the online reward needs next_observations: optimize_memory_usage=False")
    if not buffer.full:
        return np.arange(buffer.pos)
    return np.r_[buffer.pos : buffer.buffer_size, 0 : buffer.pos]


def _by_environment(array: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``array[idx]`` of shape (time, n_envs, ...) as one sequence per environment, end to end.

    A buffer of several environments stores their transitions side by side;
    each column is one environment's own sequence in time.
    """
    picked = array[idx]
    return picked.swapaxes(0, 1).reshape(-1, *picked.shape[2:])


def replay_dataset(buffer: ReplayBuffer, env: LyapestEnv) -> TrajectoryDataset:
    """The transitions in a replay buffer as a dataset of contiguous episodes.

    Consecutive stored transitions form one recorded episode while each one's
    next observation is the following one's observation; an episode ends at a
    ``done``, at the seam of a full circular buffer, and around a transition
    with a clipped observation (left out, see :func:`states_from_observations`).

    Parameters
    ----------
    buffer : ReplayBuffer
        Of one or several environments, with ``next_observations`` stored.
    env : LyapestEnv
        The unwrapped environment (observation layout, actuator limit).

    Returns
    -------
    TrajectoryDataset
        States from the observations, actions in the actuator's units
        (normalised action times ``env.max_action``, as a recorded dataset
        has them), ``dt`` the control step, the system's names and periods.

    Raises
    ------
    ValueError
        If no two consecutive usable transitions are stored.
    """
    idx = _stored(buffer)
    obs = _by_environment(buffer.observations, idx)
    nxt = _by_environment(buffer.next_observations, idx)
    actions = _by_environment(buffer.actions, idx).astype(float) * env.max_action
    done = _by_environment(buffer.dones, idx).astype(bool)
    states, clipped = states_from_observations(env, obs)
    next_states, next_clipped = states_from_observations(env, nxt)
    usable = ~(clipped | next_clipped)

    # A transition continues the previous one iff it starts where that one
    # ended; an unusable one ends its run (its successor does not follow it)
    # and is then dropped, which leaves every run contiguous.
    follows = np.zeros(obs.shape[0], dtype=bool)
    follows[1:] = ~done[:-1] & np.all(obs[1:] == nxt[:-1], axis=1) & usable[:-1]
    follows[:: max(idx.size, 1)] = False  # each environment's sequence starts anew
    run_id = np.cumsum(~follows)
    kept = np.flatnonzero(usable)
    states_list, actions_list = [], []
    for run in np.split(kept, np.flatnonzero(np.diff(run_id[kept])) + 1):
        if run.size == 0:
            continue
        states_list.append(np.vstack([states[run], next_states[run[-1]]]))
        # The last sample has no successor; its action is never used.
        actions_list.append(np.vstack([actions[run], np.zeros_like(actions[run[-1]])]))
    if not states_list:
        raise ValueError("the replay buffer holds no usable transition yet")
    system = env.system
    return TrajectoryDataset.from_episodes(
        states_list,
        actions_list,
        dt=system.dt,
        state_names=system.state_names,
        action_names=system.action_names,
        periods=system.periods,
    )


def relabel(buffer: ReplayBuffer, env: LyapestEnv, reward: Callable) -> int:
    """Recompute every stored reward, ``r_t = reward(s_{t+1}, a_t)``, in place.

    Parameters
    ----------
    buffer : ReplayBuffer
    env : LyapestEnv
        The unwrapped environment (observation layout).
    reward : callable
        ``reward(states, actions) -> (batch,)``, an :class:`rl.rewards.Reward`.

    Returns
    -------
    int
        Transitions relabelled.
    """
    idx = _stored(buffer)
    n_envs = buffer.n_envs
    nxt = buffer.next_observations[idx].reshape(idx.size * n_envs, -1)
    next_states, _ = states_from_observations(env, nxt)
    actions = buffer.actions[idx].reshape(idx.size * n_envs, -1).astype(float)
    buffer.rewards[idx] = reward(next_states, actions).reshape(idx.size, n_envs)
    return idx.size * n_envs


class OnlineRefit(BaseCallback):
    """Refit an online SuPLE reward (``OnlineLandscapeReward``) on the replay buffer every K steps.

    The first fit comes at the end of the rollout in which the run reaches
    ``first`` steps (SAC's ``learning_starts``: stable-baselines3 trains only
    after more than that many), then every ``every`` steps. A fit runs after
    the step's transition is stored and before the gradient update, so each
    update sees one landscape throughout the buffer. Each fit is logged
    (steps, transitions, seconds, reward at rest and upright) in
    :attr:`history`.

    Parameters
    ----------
    reward : OnlineLandscapeReward
        The reward object the training environment's wrapper holds (the
        same object: the wrapper reads the new landscape from the next step).
    env : LyapestEnv
        The unwrapped training environment.
    every : int
        Steps between refits (K).
    first : int
        Steps before the first fit.
    on_refit : callable, optional
        ``on_refit(history_row)`` after each refit (e.g. to write a log).
    """

    def __init__(
        self,
        reward: OnlineLandscapeReward,
        env: LyapestEnv,
        every: int,
        first: int,
        on_refit: Callable[[dict], None] | None = None,
    ) -> None:
        super().__init__()
        if not isinstance(reward, OnlineLandscapeReward):
            raise ValueError(
                f"reward must be an OnlineLandscapeReward, got {type(reward).__name__}"
            )
        if int(every) < 1 or int(first) < 1:
            raise ValueError(f"every={every!r} and first={first!r} must be positive step counts")
        self.reward, self.env = reward, env
        self.every, self.first = int(every), int(first)
        self.on_refit = on_refit
        self.history: list[dict] = []
        self._last: int | None = None

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        steps = self.num_timesteps
        due = steps >= self.first if self._last is None else steps - self._last >= self.every
        if due:
            self.refit()

    def refit(self) -> dict:
        """Refit on the buffer now, relabel it, and log the fit.

        Returns
        -------
        dict
            ``step``, ``transitions`` (fitted), ``relabelled``, ``seconds``,
            ``reward_rest``, ``reward_upright``.
        """
        start = time.perf_counter()
        buffer = self.model.replay_buffer
        dataset = replay_dataset(buffer, self.env)
        self.reward.refit(dataset)
        n = relabel(buffer, self.env, self.reward)
        system = self.env.system
        row = {
            "step": int(self.num_timesteps),
            "transitions": int(dataset.n_transitions),
            "relabelled": int(n),
            "seconds": round(time.perf_counter() - start, 3),
            "reward_rest": float(self.reward(np.zeros(system.state_dim))),
            "reward_upright": float(self.reward(system.upright)),
        }
        self._last = self.num_timesteps
        self.history.append(row)
        if self.on_refit is not None:
            self.on_refit(row)
        return row
