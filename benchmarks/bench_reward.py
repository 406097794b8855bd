"""Cost of the rewards per step against one SAC update, and the landscapes' interpolation error.

Two measurements, both in this run:

1. Interpolation error of the cached SuPLE landscapes (rl.rewards, source
   "model") against direct ``model_spectrum`` at random states of the grid's
   box, for each system at its default grid and at any extra grids asked for
   (``--grids double_pendulum=11,21``). Landscapes are computed once and
   cached (``--cache-dir``); a missing 4-D landscape takes minutes.
2. Seconds per environment step of each reward: one call at batch 1 (a
   single environment stepping), per state at batch 256 (a replay minibatch
   relabelled at once), and the uncached path (``model_spectrum`` at one
   state, what a reward without the landscape would cost), against one
   stable-baselines3 SAC gradient update (64x64 networks, batch 256, torch
   on one thread) on the same machine. Prints the ratios.

Run:  .venv/bin/python benchmarks/bench_reward.py [--systems pendulum cartpole double_pendulum]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from rl import tasks
from rl.rewards import make_reward


def best_time(fn, repeat: int, number: int) -> float:
    """Best of ``repeat`` means over ``number`` calls, in s (least disturbed by other load)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def sac_update_seconds(env_id: str, repeat: int = 5, number: int = 50) -> float:
    """Seconds per SAC gradient update (64x64 networks, batch 256, one thread)."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(1)
    env = gym.make(env_id)
    model = SAC(
        "MlpPolicy",
        env,
        policy_kwargs={"net_arch": [64, 64]},
        batch_size=256,
        learning_starts=300,
        seed=0,
        device="cpu",
    )
    # Fill the replay buffer past learning_starts; only train() is timed.
    model.learn(total_timesteps=400)
    return best_time(lambda: model.train(gradient_steps=1, batch_size=256), repeat, number)


def parse_grids(items: list[str]) -> dict[str, list[int]]:
    """``["double_pendulum=11,21"]`` to ``{"double_pendulum": [11, 21]}``."""
    grids: dict[str, list[int]] = {}
    for item in items:
        name, _, counts = item.partition("=")
        grids[name] = [int(c) for c in counts.split(",") if c]
    return grids


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=tasks.available())
    parser.add_argument("--grids", nargs="*", default=[], help="extra grids, NAME=N1,N2")
    parser.add_argument("--cache-dir", default=None, help="landscape cache (default ~/.cache)")
    parser.add_argument("--error-states", type=int, default=2000)
    parser.add_argument("--workers", type=int, default=1, help="processes for missing grids")
    parser.add_argument("--skip-sac", action="store_true")
    args = parser.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    extra = parse_grids(args.grids)

    executor = None
    if args.workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        executor = ProcessPoolExecutor(args.workers)

    first = tasks.get(args.systems[0])
    print(
        f"control step {first.control_dt} s ({first.substeps} RK4 substeps), SuPLE from the model"
    )
    print("\n1. interpolation error of the cached landscape (linear), nat/s")
    rewards = {}
    for name in args.systems:
        task = tasks.get(name)
        system = task.make_system()
        for points in [task.reward_grid, *extra.get(name, [])]:
            t0 = time.perf_counter()
            reward = make_reward(
                "suple",
                system,
                grid=points,
                cache_dir=args.cache_dir,
                executor=executor,
                progress=True,
            )
            built = time.perf_counter() - t0
            check = reward.check_interpolation(args.error_states, seed=1)
            print(
                f"  {name:16s} grid {points:3d}/axis  horizon {reward.horizon_seconds:g} s  "
                f"(built or loaded in {built:.1f} s)\n    {check}"
            )
            if points == task.reward_grid:
                rewards[name] = reward
    if executor is not None:
        executor.shutdown()

    print("\n2. reward cost per environment step")
    rng = np.random.default_rng(0)
    costs = {}
    for name, reward in rewards.items():
        system = reward.system
        one = rng.uniform(-1, 1, system.state_dim)
        batch = rng.uniform(-1, 1, (256, system.state_dim))
        quad = make_reward("quadratic", system)
        costs[name] = {
            "suple, batch 1": best_time(lambda r=reward, s=one: r(s), 5, 200),
            "suple, per state of 256": best_time(lambda r=reward, b=batch: r(b), 5, 20) / 256,
            "quadratic, batch 1": best_time(lambda r=quad, s=one: r(s), 5, 200),
            "uncached, 1 state": best_time(lambda r=reward, s=one: r.direct(s), 3, 5),
        }
    if args.skip_sac:
        for name, rows in costs.items():
            for label, sec in rows.items():
                print(f"  {name:16s} {label:34s} {sec * 1e6:9.1f} us")
        return
    sac = {name: sac_update_seconds(tasks.get(name).env_id) for name in costs}
    for name, rows in costs.items():
        print(f"  {name}: one SAC update (64x64, batch 256, 1 thread) {sac[name] * 1e3:.2f} ms")
        for label, sec in rows.items():
            print(f"    {label:34s} {sec * 1e6:9.1f} us   = {sec / sac[name]:8.4f} x SAC update")


if __name__ == "__main__":
    main()
