"""Acrobot-v1 for the command line: its exact step map as a system, and a recording.

With ``PYTHONPATH=docs/examples``, ``lyapest compare --system
acrobot_v1:acrobot_system --dataset FILE.npz`` compares a recording with the
exact map; ``python docs/examples/acrobot_v1.py N FILE.npz`` records N random
transitions (seed 0) into FILE, as ``gym_acrobot.py`` does: the state
``(θ1, θ2, θ̇1, θ̇2)`` from ``env.unwrapped.state``, each action index recorded
as its torque {-1, 0, 1} N·m.
"""

import sys

import gymnasium as gym
import numpy as np

import lyapest

PERIODS = (2 * np.pi, 2 * np.pi, None, None)
NAMES = ("theta1", "theta2", "theta1_dot", "theta2_dot")


def acrobot_system() -> lyapest.systems.System:
    """Acrobot-v1's own physics as a lyapest system: set the state, step, read the state."""
    acrobot = gym.make("Acrobot-v1").unwrapped

    def step(x, u):
        acrobot.state = np.array(x)
        acrobot.step(int(round(u[0])) + 1)  # torque -1, 0, 1 -> action index 0, 1, 2
        return acrobot.state

    return lyapest.systems.from_step(
        step, 4, 1, acrobot.dt, periods=PERIODS, state_names=NAMES, name="acrobot_v1"
    )


def record(n: int, seed: int = 0) -> lyapest.TrajectoryDataset:
    """``n`` random transitions of Acrobot-v1, each action index recorded as its torque."""
    env = gym.make("Acrobot-v1")
    torque = env.unwrapped.AVAIL_TORQUE
    state = lambda env, obs, info: env.unwrapped.state  # noqa: E731
    return lyapest.record_env(
        env, n, seed=seed, state=state, periods=PERIODS, action=lambda a: [torque[a]]
    )


if __name__ == "__main__":
    record(int(sys.argv[1])).save(sys.argv[2])
