"""What the online SuPLE pays the double-pendulum agent while it trains.

The online landscape is refitted every 10k steps on the agent's own replay
buffer, so the reward moves under the agent. For every finished SuPLE-online
run (from rest and with random resets) this reads the training episodes'
returns (``monitor.csv``: one row per 200-step episode, in the reward of the
landscape current at the time) and the refits' values at rest and upright
(``refits.csv``), prints how often an episode earned more per step than
balancing would have under the landscape of its time, and draws the reward
per step against training steps (``double_pendulum_online/returns.png``):

    .venv/bin/python docs/results/double_pendulum_online_returns.py
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib
import numpy as np

from rl.table import load_results

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RUNS = Path("docs/results/runs")
SETTINGS = {
    "from rest": RUNS / "double_pendulum",
    "random resets": RUNS / "double_pendulum_random_reset",
}
OUT = Path("docs/results/double_pendulum_online/returns.png")


def episodes(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """Training steps at each episode's end and its mean reward per step.

    Episodes have a fixed length and the ``n_envs`` vectorised environments
    finish theirs together, so ``monitor.csv`` holds them batch by batch.
    """
    n_envs = json.loads((run / "config.json").read_text())["n_envs"]
    with open(run / "monitor.csv") as fh:
        next(fh)  # the Monitor's JSON header line
        rows = list(csv.DictReader(fh))
    lengths = np.array([int(r["l"]) for r in rows])
    if np.any(lengths != lengths[0]):
        raise ValueError(f"{run}: episodes of different lengths; the steps would be wrong")
    returns = np.array([float(r["r"]) for r in rows])
    batch = np.arange(len(rows)) // n_envs + 1
    return batch * n_envs * lengths, returns / lengths


def refits(run: Path) -> dict[str, np.ndarray]:
    """Each refit's step and the landscape's values at rest and upright, nat/s."""
    with open(run / "refits.csv") as fh:
        rows = list(csv.DictReader(fh))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def main() -> None:
    """Print one line per run and draw one panel per setting."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True, layout="constrained")
    for ax, (setting, root) in zip(axes, SETTINGS.items(), strict=True):
        for row in load_results(root)[0]:  # finished runs only
            if row.label != "suple-online":
                continue
            run = row.path
            steps, per_step = episodes(run)
            fits = refits(run)
            # The landscape an episode was paid by: the last refit before it ended.
            current = np.searchsorted(fits["step"], steps, side="right") - 1
            paid = current >= 0
            upright = fits["reward_upright"][current[paid]]
            above = per_step[paid] > upright
            print(
                f"{setting}, {run.name}: {paid.sum()} paid episodes, "
                f"{above.mean():.0%} earn more per step than upright "
                f"(median {np.median(per_step[paid]):.2f} nat/s, largest "
                f"{per_step[paid].max():.1f}; upright at the last refit "
                f"{fits['reward_upright'][-1]:.2f}, rest {fits['reward_rest'][-1]:.2f}); "
                f"final test error {row.errors.mean():.3f} rad"
            )
            line = ax.plot(steps[paid], per_step[paid], lw=0.6, alpha=0.8, label=run.name)[0]
            ax.step(
                fits["step"],
                fits["reward_upright"],
                where="post",
                color=line.get_color(),
                ls="--",
                lw=1.2,
            )
        ax.set(
            title=f"SuPLE-online, {setting}",
            xlabel="training steps",
            yscale="log",
        )
        ax.grid(alpha=0.3)
        ax.legend(title="solid: episode; dashed: upright", fontsize=8, loc="upper right")
    axes[0].set_ylabel("reward per step, nat/s (log)")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
