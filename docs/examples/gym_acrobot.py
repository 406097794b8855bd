"""Gymnasium's Acrobot-v1 from random actions, against its exact step map.

Run: ``python docs/examples/gym_acrobot.py [N]`` (N transitions, default 99000).
Prints the Spearman rank correlation of SuPLE, sample against model, at
held-out covered states. The state is ``(θ1, θ2, θ̇1, θ̇2)`` from
``env.unwrapped.state``; the action index {0, 1, 2} is recorded as its torque
{-1, 0, 1} N·m, so the spectra's default action 0 is zero torque.
"""

import sys

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

import lyapest
from lyapest.compare import Coverage


def main(n: int = 99_000, horizon: int = 5, n_test: int = 4000) -> float:
    """Record, fit, compare; return the Spearman correlation of SuPLE."""
    env = gym.make("Acrobot-v1")
    acrobot = env.unwrapped

    def step(x, u):  # the env's own physics: set the state, step, read the state
        acrobot.state = np.array(x)
        acrobot.step(int(round(u[0])) + 1)  # torque -1, 0, 1 -> action index 0, 1, 2
        return acrobot.state

    periods = (2 * np.pi, 2 * np.pi, None, None)
    system = lyapest.systems.from_step(step, 4, 1, acrobot.dt, periods=periods)
    options = dict(state=lambda env, obs, info: env.unwrapped.state, periods=periods)
    options["action"] = lambda a: [acrobot.AVAIL_TORQUE[a]]  # record the index's torque
    train = lyapest.record_env(env, n, seed=0, **options)
    test = lyapest.record_env(env, n_test, seed=1, **options).states
    test = test[Coverage(train, n_neighbors=20).covered(test)]
    est = lyapest.SampleLyapunov(horizon=horizon, random_state=0).fit(train)
    sample = lyapest.suple(est.spectrum(test))
    model = lyapest.suple(lyapest.model_spectrum(system, test, horizon))
    rho = spearmanr(sample, model).statistic
    print(f"Acrobot-v1: {n} transitions, {len(test)} covered held-out states, Spearman {rho:.4f}")
    return rho


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 99_000)
