"""Returns under SuPLE of a balancing policy and of the spinning one SAC found.

For trained final models of the main sweep (their checkpoints must be on this
machine: they are not in git), runs the first test trajectory and sums the
rewards each reward function gives along it (undiscounted, 200 steps):

    .venv/bin/python docs/results/returns_under_suple.py

If a balancing policy scores higher under SuPLE than the policy SAC learned
with SuPLE, SAC stopped at a local optimum; if lower, the reward itself
prefers the learned behaviour.
"""

from __future__ import annotations

import gymnasium as gym

import rl.tasks
from lyapest.datasets import load_builtin
from rl.algorithms import load_agent, one_thread
from rl.rewards import make_reward
from rl.rollout import rollout

RUNS = "docs/results/runs/pendulum_cartpole"
HORIZONS = {"pendulum": 1.0, "cartpole": 2.0}  # the sweep's
POLICIES = {
    "cartpole": [("quadratic", 1), ("suple-model", 0), ("suple-dataset", 0)],
    "pendulum": [("quadratic", 0), ("suple-model", 1)],
}


def main() -> None:
    """Print the return of each policy under each reward."""
    one_thread()
    for system, policies in POLICIES.items():
        env_system = gym.make(rl.tasks.get(system).env_id).unwrapped.system
        horizon = HORIZONS[system]
        dataset = load_builtin(f"{system}-rest")
        rewards = {
            "suple-model": make_reward("suple", env_system, horizon_seconds=horizon),
            "suple-dataset": make_reward(
                "suple", env_system, source="dataset", horizon_seconds=horizon, dataset=dataset
            ),
            "quadratic": make_reward("quadratic", env_system),
        }
        for label, seed in policies:
            model = load_agent(
                "sbx-sac", f"{RUNS}/{system}/{label}/seed{seed}/checkpoints/step_0100000.zip"
            )
            result = rollout(model, system, n_frames=2)
            states, actions = result.states[1:], result.actions
            returns = ", ".join(
                f"{name} {float(r(states, actions).sum()):.0f}" for name, r in rewards.items()
            )
            print(
                f"{system}, {label} seed {seed} policy: returns {returns}; "
                f"last-quarter distance {result.distances[-50:].mean():.2f} rad"
            )


if __name__ == "__main__":
    main()
