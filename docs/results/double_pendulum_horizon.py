"""The double pendulum's model SuPLE at three horizons: a ridge from rest to upright.

Writes ``double_pendulum_horizon/horizons.md`` (the table of docs/rl.md) and
``double_pendulum_horizon/horizons.png``. Seeded; about a minute on one core.

    .venv/bin/python docs/results/double_pendulum_horizon.py

For each horizon (0.5, 1, 2 s) on the environment's system (control step
0.1 s, elbow torque zero during the horizon):

- the profile along the straight swing-up line: theta1 from 0 (rest) to pi
  (upright), theta2 = 0, at rest;
- whether rest is a local maximum: SuPLE at rest against the largest value at
  its 80 neighbours (every coordinate moved by -0.2, 0 or +0.2);
- over 5000 random states (angles uniform, speeds uniform on the landscape's
  ranges, the system's facts.ranges): the mean, and Spearman's rank
  correlation of SuPLE with the tip height and with minus the distance to
  upright, i.e. how well a higher reward says "closer to the goal".
"""

from __future__ import annotations

import itertools
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
from scipy.stats import spearmanr

import rl.tasks
from lyapest.model import model_spectrum
from rl.rewards import upright_error

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HORIZONS = (0.5, 1.0, 2.0)
OUT = Path(__file__).with_suffix("").with_name("double_pendulum_horizon")


def suple(system, states, seconds):
    """Model SuPLE (nat/s) at ``states`` over a horizon of ``seconds``, zero torque."""
    lam = model_spectrum(system, states, int(round(seconds / system.dt)))
    return np.clip(lam, 0.0, None).sum(axis=-1)


def main() -> None:
    """Compute the three horizons' numbers, write the table and the figure."""
    system = gym.make(rl.tasks.get("double_pendulum").env_id).unwrapped.system
    rng = np.random.default_rng(0)
    ranges = system.facts.ranges
    n = 5000
    random_states = np.column_stack(
        [
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(*ranges["theta1_dot"], n),
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(*ranges["theta2_dot"], n),
        ]
    )
    line = np.zeros((41, 4))
    line[:, 0] = np.linspace(0.0, np.pi, 41)
    rest = np.zeros(4)
    moves = np.array([m for m in itertools.product((-0.2, 0.0, 0.2), repeat=4) if any(m)])
    height = system.tip_height(random_states)
    closeness = -upright_error(system, random_states)

    rows, profiles, scatters = [], {}, {}
    for seconds in HORIZONS:
        at_line = suple(system, line, seconds)
        at_random = suple(system, random_states, seconds)
        around = suple(system, rest + moves, seconds)
        profiles[seconds], scatters[seconds] = at_line, at_random
        rows.append(
            f"| {seconds:g} s | {at_line[0]:.2f} | {around.max():.2f} "
            f"| {at_line.min():.2f} at θ1 = {line[at_line.argmin(), 0]:.2f} | {at_line[-1]:.2f} "
            f"| {at_random.mean():.2f} | {spearmanr(at_random, height)[0]:.2f} "
            f"| {spearmanr(at_random, closeness)[0]:.2f} |"
        )
        print(rows[-1], flush=True)

    OUT.mkdir(exist_ok=True)
    header = (
        "| horizon | rest | max of rest's 80 neighbours | minimum on the line "
        "| upright | mean, random states | Spearman with tip height "
        "| Spearman with −distance to upright |\n"
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    )
    (OUT / "horizons.md").write_text(header + "\n".join(rows) + "\n")

    fig, axes = plt.subplots(1, 1 + len(HORIZONS), figsize=(15, 3.8), layout="constrained")
    for seconds, profile in profiles.items():
        axes[0].plot(line[:, 0], profile, label=f"{seconds:g} s")
    axes[0].set(xlabel="θ1 (rad), θ2 = 0, at rest", ylabel="SuPLE (nat/s)", title="rest → upright")
    axes[0].legend()
    for ax, (seconds, values) in zip(axes[1:], scatters.items(), strict=True):
        ax.scatter(height, values, s=2, alpha=0.3)
        ax.set(
            xlabel="tip height (m)",
            ylabel="SuPLE (nat/s)",
            title=f"{seconds:g} s: 5000 random states",
        )
    fig.savefig(OUT / "horizons.png", dpi=100)
    print(f"wrote {OUT / 'horizons.md'} and {OUT / 'horizons.png'}")


if __name__ == "__main__":
    main()
