"""Gymnasium's Acrobot-v1 from random actions, against its exact step map.

Run: ``python docs/examples/gym_acrobot.py [N] [--save FILE.npz]`` (N
transitions, default 99000). Prints the Spearman rank correlation of SuPLE,
sample against model, at held-out covered states; ``--save`` also writes the
recording, for ``lyapest compare --system gym_acrobot:acrobot_system``. The
state is ``(θ1, θ2, θ̇1, θ̇2)`` from ``env.unwrapped.state``; the action index
{0, 1, 2} is recorded as its torque {-1, 0, 1} N·m, so the spectra's default
action 0 is zero torque.
"""

import sys

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

import lyapest
from lyapest.compare import Coverage

PERIODS = (2 * np.pi, 2 * np.pi, None, None)


def acrobot_system(env=None) -> lyapest.systems.System:
    """Acrobot-v1's own physics as a lyapest system: set the state, step, read the state."""
    acrobot = (env or gym.make("Acrobot-v1")).unwrapped

    def step(x, u):
        acrobot.state = np.array(x)
        acrobot.step(int(round(u[0])) + 1)  # torque -1, 0, 1 -> action index 0, 1, 2
        return acrobot.state

    names = ("theta1", "theta2", "theta1_dot", "theta2_dot")
    return lyapest.systems.from_step(
        step, 4, 1, acrobot.dt, periods=PERIODS, state_names=names, name="acrobot_v1"
    )


def record(env, n: int, seed: int) -> lyapest.TrajectoryDataset:
    """``n`` random transitions, each action index recorded as its torque."""
    torque = env.unwrapped.AVAIL_TORQUE
    state = lambda env, obs, info: env.unwrapped.state  # noqa: E731
    return lyapest.record_env(
        env, n, seed=seed, state=state, periods=PERIODS, action=lambda a: [torque[a]]
    )


def main(n: int = 99_000, horizon: int = 5, n_test: int = 4000, save: str | None = None) -> float:
    """Record, fit, compare; return the Spearman correlation of SuPLE."""
    env = gym.make("Acrobot-v1")
    system, train = acrobot_system(env), record(env, n, seed=0)
    if save:
        train.save(save)
    test = record(env, n_test, seed=1).states
    test = test[Coverage(train, n_neighbors=20).covered(test)]
    est = lyapest.SampleLyapunov(horizon=horizon, random_state=0).fit(train)
    sample = lyapest.suple(est.spectrum(test))
    model = lyapest.suple(lyapest.model_spectrum(system, test, horizon))
    rho = spearmanr(sample, model).statistic
    print(f"Acrobot-v1: {n} transitions, {len(test)} covered held-out states, Spearman {rho:.4f}")
    return rho


if __name__ == "__main__":
    args = sys.argv[1:]
    out = args.pop(args.index("--save") + 1) if "--save" in args else None
    args = [a for a in args if a != "--save"]
    main(int(args[0]) if args else 99_000, save=out)
