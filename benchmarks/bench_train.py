"""Throughput of one `suple train` process: environment steps per second while SAC learns.

For each system and reward, trains a short run with the default settings
(rl.train.TrainConfig: 64x64 networks, batch 256, one update per step, one
torch thread) and times the learning phase only (from 100 steps after
learning_starts, whose random steps cost almost nothing), both in wall time
and in this process's CPU time. On a shared machine the wall rate depends on the neighbours; the
CPU rate is what one dedicated core gives. The last columns project a 100k-step
run. Each cell runs once per SAC implementation (rl.algorithms: SB3's PyTorch
SAC, the baseline, and SBX's JAX SAC) and per number of batched environments
(rl.vec_env.BatchedVecEnv, with gradient_steps = n_envs: one update per
transition), in the same process, one after the other; the ratio column is
the CPU rate against the cell's first configuration.

    .venv/bin/python benchmarks/bench_train.py [--steps 4000] [--cells pendulum:quadratic ...]
        [--algorithms sac sbx-sac] [--n-envs 1 8]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from stable_baselines3.common.callbacks import BaseCallback

from rl.train import TrainConfig, train


class Clock(BaseCallback):
    """Wall and CPU time at the first learning step and at the end."""

    def __init__(self, start_step: int) -> None:
        super().__init__()
        self.start_step = start_step
        self.marks: dict[str, tuple[int, float, float]] = {}

    def _on_step(self) -> bool:
        if self.num_timesteps == self.start_step:
            self.marks["start"] = (self.num_timesteps, time.perf_counter(), time.process_time())
        return True

    def _on_training_end(self) -> None:
        self.marks["end"] = (self.num_timesteps, time.perf_counter(), time.process_time())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000, help="learning steps timed")
    parser.add_argument(
        "--cells",
        nargs="+",
        default=[
            "pendulum:quadratic",
            "pendulum:suple-model",
            "cartpole:suple-model",
            "double_pendulum:suple-model",
        ],
        help="SYSTEM:REWARD[-SOURCE]",
    )
    parser.add_argument(
        "--algorithms",
        nargs="+",
        default=["sac", "sbx-sac"],
        help="SAC implementations; the first is the baseline of the ratio",
    )
    parser.add_argument(
        "--n-envs", nargs="+", type=int, default=[1, 8], help="batched environments"
    )
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()})")
    print(
        "| system | reward | algorithm | n_envs | steps/s (wall) | steps/s (CPU) | ratio (CPU) "
        "| 100k steps, CPU minutes |"
    )
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for cell in args.cells:
        system, label = cell.split(":")
        reward, _, source = label.partition("-")
        baseline = None
        for algorithm in args.algorithms:
            for n_envs in args.n_envs:
                wall_rate, cpu_rate = _rates(system, reward, source, algorithm, args.steps, n_envs)
                baseline = baseline or cpu_rate
                print(
                    f"| {system} | {label} | {algorithm} | {n_envs} | {wall_rate:.0f} "
                    f"| {cpu_rate:.0f} "
                    f"| {cpu_rate / baseline:.2f} | {100_000 / cpu_rate / 60:.1f} |",
                    flush=True,
                )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def _rates(system: str, reward: str, source: str, algorithm: str, steps: int, n_envs: int):
    """Wall and CPU steps per second of the learning phase of one short run."""
    learning_starts = 1000
    # Timing starts 100 steps into learning: after JAX's compilation (5-10 s per run,
    # once) and the first updates' warm-up.
    start = learning_starts + 100 * n_envs
    total = start + steps // n_envs * n_envs
    with tempfile.TemporaryDirectory() as tmp:
        config = TrainConfig(
            system=system,
            reward=reward,
            source=source or None,
            algorithm=algorithm,
            n_envs=n_envs,
            gradient_steps=n_envs,
            total_steps=total,
            eval_every=total,
            checkpoint_every=total,
            progress=False,
            run_dir=tmp,
        )
        clock = Clock(start)
        train(config, callbacks=[clock])
    (s0, w0, c0), (s1, w1, c1) = clock.marks["start"], clock.marks["end"]
    return (s1 - s0) / (w1 - w0), (s1 - s0) / (c1 - c0)


if __name__ == "__main__":
    main()
