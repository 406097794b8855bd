"""How high each double-pendulum model gets the tip on the first test trajectory.

Needs the runs' checkpoints (not in git; they are where the sweep ran):

    .venv/bin/python docs/results/double_pendulum_tips.py
"""

from __future__ import annotations

import json
from pathlib import Path

from rl.algorithms import load_agent, one_thread
from rl.rollout import rollout
from rl.train import checkpoint_paths


def main() -> None:
    """Print the maximum tip height, the last quarter's mean and the closest approach."""
    one_thread()
    for result_file in sorted(
        Path("docs/results/runs").glob("double_pendulum*/*/*/*/result.json")
    ):
        run = result_file.parent  # finished runs only
        config = json.loads((run / "config.json").read_text())
        final = max(checkpoint_paths(run).items())[1]
        result = rollout(load_agent(config["algorithm"], final), "double_pendulum", n_frames=2)
        tip = result.tip_height
        print(
            f"{run.parts[3]}, {run.parts[5]}, {run.parts[6]}: tip up to {tip.max():.2f} m "
            f"(2 m upright), last quarter's mean {tip[-50:].mean():.2f} m, closest to upright "
            f"{result.distances.min():.2f} rad"
        )


if __name__ == "__main__":
    main()
