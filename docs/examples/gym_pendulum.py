"""Gymnasium's Pendulum-v1 from random actions, against its exact step map.

Run: ``python docs/examples/gym_pendulum.py [N]`` (N transitions, default 50000).
Prints the Spearman rank correlation of SuPLE, sample against model, at
held-out covered states. The state is ``(θ, θ̇)`` from ``env.unwrapped.state``
(θ from upright, periodic), not the observation ``(cos θ, sin θ, θ̇)``.
"""

import sys

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

import lyapest
from lyapest.compare import Coverage


def main(n: int = 50_000, horizon: int = 8, n_test: int = 4000) -> float:
    """Record, fit, compare; return the Spearman correlation of SuPLE."""
    env = gym.make("Pendulum-v1")
    pendulum = env.unwrapped

    def step(x, u):  # the env's own physics: set the state, step, read the state
        pendulum.state = np.array(x)
        pendulum.step(u)
        return pendulum.state

    system = lyapest.systems.from_step(step, 2, 1, pendulum.dt, periods=(2 * np.pi, None))
    options = dict(state=lambda env, obs, info: env.unwrapped.state, periods=system.periods)
    train = lyapest.record_env(env, n, seed=0, **options)
    test = lyapest.record_env(env, n_test, seed=1, **options).states
    test = test[Coverage(train, n_neighbors=20).covered(test)]
    est = lyapest.SampleLyapunov(horizon=horizon, random_state=0).fit(train)
    sample = lyapest.suple(est.spectrum(test))
    model = lyapest.suple(lyapest.model_spectrum(system, test, horizon))
    rho = spearmanr(sample, model).statistic
    print(f"Pendulum-v1: {n} transitions, {len(test)} covered held-out states, Spearman {rho:.4f}")
    return rho


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50_000)
