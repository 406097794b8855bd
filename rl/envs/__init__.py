"""gymnasium environments on the lyapest systems, registered on import.

- ``lyapest/Pendulum-v0``: :class:`~rl.envs.pendulum.PendulumEnv`, torque 1.25 N·m;
- ``lyapest/CartPole-v0``: :class:`~rl.envs.cartpole.CartPoleEnv`, force 2 N;
- ``lyapest/DoublePendulum-v0``: :class:`~rl.envs.double_pendulum.DoublePendulumEnv`,
  elbow torque 2 N·m;
- ``lyapest/FullyActuatedDoublePendulum-v0``:
  :class:`~rl.envs.double_pendulum.FullyActuatedDoublePendulumEnv`, torque 4 N·m at
  the shoulder and at the elbow.

All step every 0.1 s, run 200-step (20-s) episodes (``max_episode_steps``),
start at rest and take actions in [-1, 1]. Their ids, limits and steps are
the robots' tasks (:mod:`rl.tasks`), which register them.

>>> import gymnasium as gym
>>> import rl.envs
>>> env = gym.make("lyapest/CartPole-v0", random_reset=True)
>>> env.spec.max_episode_steps
200
"""

from __future__ import annotations

from rl.envs.base import LyapestEnv
from rl.envs.cartpole import CartPoleEnv
from rl.envs.double_pendulum import DoublePendulumEnv, FullyActuatedDoublePendulumEnv
from rl.envs.pendulum import PendulumEnv

__all__ = [
    "LyapestEnv",
    "PendulumEnv",
    "CartPoleEnv",
    "DoublePendulumEnv",
    "FullyActuatedDoublePendulumEnv",
]
