"""What the cart-pole's rewards pay for three behaviours from rest, plain and trust-aware.

The first test trajectory (200 steps from rest) of three scripted policies:
no force (stays at rest), the reference swing-up with its LQR catch (reaches
upright and balances: ``rl.controllers.CartPoleSwingUp``), and the same pump
aiming at twice upright's energy that never catches (spins the pole). Each is
scored by the mean per-step SuPLE at 2 s (the RL horizon) from the model and
from the rest-start recording, plain and with ``trust="cap"`` and
``"optimistic"``, on 101² landscapes (``rl.rewards.make_reward``). A reward
that an agent should follow pays the balancing behaviour most.

    PYTHONPATH=. .venv/bin/python docs/results/trust_behaviours.py

About 2 CPU-minutes (the dataset landscape).
"""

from __future__ import annotations

import tempfile

import numpy as np

from lyapest.datasets import load_builtin
from rl import tasks
from rl.algorithms import one_thread
from rl.controllers import CartPoleSwingUp
from rl.rewards import make_reward
from rl.rollout import rollout

GRID, HORIZON = 101, 2.0


class NoForce:
    """Zero action (SB3's ``predict``)."""

    def predict(self, observation, deterministic: bool = True):
        """Zeros of the action's shape."""
        return np.zeros((np.atleast_2d(observation).shape[0], 1)), None


def main() -> None:
    """Print the table."""
    one_thread()
    system = tasks.get("cartpole").make_system()
    limit = tasks.get("cartpole").action_limit
    spin = CartPoleSwingUp(system, limit, catch_angle=0.0)
    spin.energy_target *= 2.0  # pump past upright and never catch: the pole spins
    policies = {
        "no force (rest)": NoForce(),
        "swing-up and balance (reference)": CartPoleSwingUp(system, limit),
        "spinning (pump to 2x upright energy)": spin,
    }
    runs = {name: rollout(p, "cartpole", n_frames=2) for name, p in policies.items()}
    with tempfile.TemporaryDirectory(prefix="trust-") as cache:
        common = {"grid": GRID, "horizon_seconds": HORIZON, "cache_dir": cache}
        rewards = {"model": make_reward("suple", system, **common)}
        data = load_builtin("cartpole-rest")
        for trust in ("none", "cap", "optimistic"):
            rewards[f"dataset, trust={trust}"] = make_reward(
                "suple", system, source="dataset", dataset=data, trust=trust, **common
            )
        print("| behaviour | final distance to upright (rad) | " + " | ".join(rewards) + " |")
        print("| --- | ---: |" + " ---: |" * len(rewards))
        for name, run in runs.items():
            x = run.states[1:]
            paid = [float(np.mean(r(x, run.actions))) for r in rewards.values()]
            print(
                f"| {name} | {run.distances[-1]:.2f} | "
                + " | ".join(f"{v:.2f}" for v in paid)
                + " |"
            )


if __name__ == "__main__":
    main()
