"""How high each double-pendulum model gets the tip, and what SuPLE pays for it.

For every finished run's final model, the first test trajectory (from rest,
200 steps of 0.1 s): the tip's maximum height and its mean over the last
quarter, the closest approach to upright, and the mean reward per step that
the two SuPLE landscapes of the sweep (1-s horizon, model and rest-start
dataset) give along it. Held upright, a policy would earn each landscape's
upright value per step (printed first); if that exceeds what the SuPLE
policies earn, the reward prefers balancing and SAC has not found it.

Needs the runs' checkpoints (not in git; they are where the sweep ran) and
builds or reads the two cached landscapes:

    .venv/bin/python docs/results/double_pendulum_tips.py
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import rl.tasks
from lyapest.datasets import load_builtin
from rl.algorithms import load_agent, one_thread
from rl.rewards import make_reward
from rl.rollout import rollout
from rl.runs import saved_models

HORIZON = 1.0  # s, the sweep's


def sweep_rewards(system) -> dict:
    """The sweep's two SuPLE rewards of the double pendulum: ``model`` and ``dataset``."""
    return {
        "model": make_reward("suple", system, horizon_seconds=HORIZON),
        "dataset": make_reward(
            "suple",
            system,
            source="dataset",
            horizon_seconds=HORIZON,
            dataset=load_builtin("double_pendulum-rest"),
        ),
    }


def final_rollouts(pattern: str = "*"):
    """Yield ``(run folder, first test trajectory)`` of each finished run's final model.

    ``pattern`` selects the reward folders (e.g. ``"suple-dataset*"``).
    """
    for result_file in sorted(
        Path("docs/results/runs").glob(f"double_pendulum*/*/{pattern}/*/result.json")
    ):
        run = result_file.parent  # finished runs only
        config, chosen = saved_models(run, "final")
        model = load_agent(config.algorithm, chosen["final"][1])
        yield run, rollout(model, config.system, n_frames=2, env_kwargs=config.env_kwargs())


def main() -> None:
    """Print one line per run, after the landscapes' values at rest and upright."""
    one_thread()
    system = gym.make(rl.tasks.get("double_pendulum").env_id).unwrapped.system
    rewards = sweep_rewards(system)
    rest_upright = np.stack([np.zeros(system.state_dim), system.upright])
    no_action = np.zeros((2, system.action_dim))
    for name, reward in rewards.items():
        rest, upright = reward(rest_upright, no_action)
        print(f"SuPLE-{name}: {rest:.2f} nat/s at rest, {upright:.2f} upright")
    for run, result in final_rollouts():
        tip = result.tip_height
        paid = ", ".join(
            f"SuPLE-{name} {float(r(result.states[1:], result.actions).mean()):.2f}"
            for name, r in rewards.items()
        )
        print(
            f"{run.parts[3]}, {run.parts[5]}, {run.parts[6]}: tip up to {tip.max():.2f} m "
            f"(2 m upright), last quarter's mean {tip[-50:].mean():.2f} m, closest to upright "
            f"{result.distances.min():.2f} rad; mean reward per step {paid}"
        )


if __name__ == "__main__":
    main()
