"""Where the double pendulum's dataset SuPLE departs from the model's: outside its data.

The sweep's dataset reward is a 31⁴ landscape estimated from the built-in
rest-start recording (``double_pendulum-rest``, 900 episodes of random elbow
torque from near rest) at the 1-s horizon. This script compares it with the
model's landscape over 20,000 seeded random states of the landscapes' box,
split by whether the recording covers the state
(:class:`lyapest.compare.Coverage` with the estimator's neighbour count),
and along the first test trajectory of the final SuPLE-dataset model of
each sweep (when its checkpoints are on this machine):

    .venv/bin/python docs/results/double_pendulum_dataset_landscape.py

Reads (or builds: 41 minutes for the dataset's) the two cached landscapes.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from double_pendulum_tips import final_rollouts, sweep_rewards  # beside this script
from scipy.stats import spearmanr

import rl.tasks
from lyapest.compare import Coverage
from lyapest.datasets import load_builtin
from lyapest.local_maps import LocalLinearMaps
from lyapest.map_choices import auto_order
from rl.algorithms import one_thread
from rl.landscape_cache import grid_box

N_STATES = 20_000


def describe(name: str, model: np.ndarray, data: np.ndarray) -> str:
    """One line: means, the dataset's largest value, the rank agreement."""
    rho = spearmanr(model, data).statistic if model.size > 2 else float("nan")
    return (
        f"{name} ({model.size} states): model mean {model.mean():.2f} (max {model.max():.2f}), "
        f"dataset mean {data.mean():.2f} (max {data.max():.2f}), "
        f"median |dataset - model| {np.median(np.abs(data - model)):.2f} nat/s, Spearman {rho:.2f}"
    )


def main() -> None:
    """Print the comparison over random states and along the SuPLE-dataset rollouts."""
    one_thread()
    system = gym.make(rl.tasks.get("double_pendulum").env_id).unwrapped.system
    dataset = load_builtin("double_pendulum-rest")
    model, data = sweep_rewards(system).values()
    n_features = system.state_dim + system.action_dim
    k = LocalLinearMaps(order=auto_order(n_features)).fit(dataset).n_neighbors_
    coverage = Coverage(dataset, n_neighbors=k)

    lo, hi = grid_box(system, rl.tasks.get("double_pendulum").reward_grid)
    states = np.random.default_rng(0).uniform(lo, hi, (N_STATES, system.state_dim))
    no_action = np.zeros((N_STATES, system.action_dim))
    covered = coverage.covered(states)
    s_model, s_data = model(states, no_action), data(states, no_action)
    print(f"{covered.mean():.1%} of random states covered by the recording (k = {k})")
    print(describe("covered", s_model[covered], s_data[covered]))
    print(describe("not covered", s_model[~covered], s_data[~covered]))

    for run, result in final_rollouts("suple-dataset*"):
        x, a = result.states[1:], result.actions
        inside = coverage.covered(x)
        print(
            f"{run.parts[3]}, {run.parts[6]}: {inside.mean():.0%} of its steps covered; "
            + describe("its steps", model(x, a), data(x, a))
        )


if __name__ == "__main__":
    main()
