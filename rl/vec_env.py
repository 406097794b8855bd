"""Vectorised lyapest environments for stable-baselines3: one batched call per step.

:class:`BatchedVecEnv` steps the physics of all its environments as one
batch: a lyapest system's RK4 step costs about the same for 1 or 32 states
(numpy's per-call overhead dominates at this size: double pendulum, 10
substeps, 1.7 ms for one state, 2.1 ms for 8), so 8 environments cost 0.26
ms per transition instead of 1.7. :class:`VecLyapunovReward` computes the
Lyapunov rewards of all of them in one call.

Importing this module imports stable-baselines3 (and torch); :mod:`rl` does not.
"""

from __future__ import annotations

from copy import deepcopy

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper

from lyapest.validation import check_int
from rl import tasks
from rl.envs.base import step_together
from rl.rewards import Reward
from rl.wrappers import check_reward_matches

__all__ = ["BatchedVecEnv", "VecLyapunovReward"]


class BatchedVecEnv(DummyVecEnv):
    """``n_envs`` copies of one lyapest environment whose physics step as one batch.

    Behaves exactly as a :class:`~stable_baselines3.common.vec_env.DummyVecEnv`
    of ``gym.make(tasks.get(system).env_id, **env_kwargs)`` environments (same seeds,
    same observations, rewards, time limit of the task's ``episode_steps``
    steps, ``terminal_observation`` and ``TimeLimit.truncated`` in the info of
    an episode's last step, automatic reset; a test checks it), but
    :meth:`step_wait` advances them all with one
    :func:`rl.envs.base.step_together` (one ``system.step`` call, one task
    reward call) and makes their observations as one batch.

    Parameters
    ----------
    system : {"pendulum", "cartpole", "double_pendulum"}
    n_envs : int
    **env_kwargs
        Keywords of the environment (``reward``, ``random_reset``, actuator
        limit, ...), the same for all.

    Attributes
    ----------
    envs : list of LyapestEnv
        The environments, unwrapped (no gymnasium wrappers: the time limit is
        counted here).
    """

    def __init__(self, system: str, n_envs: int, **env_kwargs) -> None:
        if system not in tasks.TASKS:
            raise ValueError(
                f"system={system!r} is unknown; valid systems: {', '.join(tasks.TASKS)}"
            )
        n_envs = check_int(n_envs, "n_envs", 1)
        self.task = tasks.get(system)
        env_id = self.task.env_id
        super().__init__([lambda: gym.make(env_id, **env_kwargs).unwrapped] * n_envs)
        self.system = self.envs[0].system
        self._elapsed = np.zeros(n_envs, dtype=int)

    def reset(self):
        """Reset all environments (with the seeds of :meth:`seed`, if given)."""
        self._elapsed[:] = 0
        return super().reset()

    def step_wait(self):
        """Advance every environment by one control step, the physics as one batch."""
        envs = self.envs
        rewards = step_together(envs, self.actions)
        observations = envs[0].observations(np.stack([env.state for env in envs]))
        self._elapsed += 1
        for i, (env, obs) in enumerate(zip(envs, observations, strict=True)):
            info = env._info()
            done = bool(self._elapsed[i] >= self.task.episode_steps)
            # gymnasium's TimeLimit truncates; SB3 bootstraps through a truncation.
            info["TimeLimit.truncated"] = done
            if done:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
                self._elapsed[i] = 0
            self.buf_rews[i], self.buf_dones[i], self.buf_infos[i] = rewards[i], done, info
            self._save_obs(i, obs)
        return (
            self._obs_from_buf(),
            np.copy(self.buf_rews),
            np.copy(self.buf_dones),
            deepcopy(self.buf_infos),
        )


class VecLyapunovReward(VecEnvWrapper):
    """Replace the rewards of a VecEnv of lyapest environments, computed as one batch.

    Each step gathers ``info["state"]`` of every environment (the state the
    step reached, also for an episode that just ended: SB3 resets after
    filling ``info``), evaluates ``reward(states, actions)`` once, and keeps
    the environments' own rewards in ``info["task_reward"]``.

    Parameters
    ----------
    venv : VecEnv
        Environments from :mod:`rl.envs`, all on the same system.
    reward : Reward
        Built for their system (:func:`rl.rewards.make_reward`).
    """

    def __init__(self, venv: VecEnv, reward: Reward) -> None:
        super().__init__(venv)
        # The systems, not the environments: they pickle cheaply out of subprocesses.
        for system in venv.get_attr("system"):
            check_reward_matches(reward, system)
        self.reward = reward
        self._actions: np.ndarray | None = None

    def reset(self):
        """Reset all environments."""
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        """Remember the actions (for the reward) and pass them on."""
        low, high = self.action_space.low, self.action_space.high
        self._actions = np.clip(np.asarray(actions, dtype=float), low, high)
        self.venv.step_async(actions)

    def step_wait(self):
        """Wait for the step and reward all the states it reached at once."""
        obs, task_rewards, dones, infos = self.venv.step_wait()
        states = np.stack([info["state"] for info in infos])
        rewards = self.reward(states, self._actions.reshape(len(infos), -1))
        for info, r in zip(infos, task_rewards, strict=True):
            info["task_reward"] = float(r)
        return obs, rewards.astype(np.float32), dones, infos
