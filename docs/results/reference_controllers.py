"""Can the tasks be solved at all? Scripted reference controllers, scored like agents.

For each robot, :func:`rl.controllers.reference_controller` (energy-pumping
swing-up, discrete LQR catch on the exact 0.1-s step map) is run on the five
test trajectories from rest by :func:`rl.evaluate.evaluate_policy`, exactly as
a trained agent is. For the double pendulum, whose controller fails, the
script also measures why: how much of a neighbourhood of upright the
saturated LQR can hold at all (its basin), against the elbow's torque limit,
and the smallest stabilising gain (the LQR gain as the action cost grows),
which says how far from upright the torque limit still answers. For the
fully actuated double pendulum (a torque at the shoulder too), it measures
the controller at each torque limit tried: successes and test error from
rest, when it arrives upright, successes from random resets, and the basin of
its two-torque LQR.

    .venv/bin/python docs/results/reference_controllers.py > docs/results/reference_controllers.md

Runs in about 50 s on one core.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from rl.controllers import lqr_gain, reference_controller
from rl.evaluate import SUCCESS_THRESHOLD, evaluate_policy
from rl.tasks import get as get_task

CASES = [
    ("pendulum", {}),
    ("cartpole", {}),
    ("double_pendulum", {"profile": "elbow"}),  # the elbow-only acrobot
    ("double_pendulum", {"profile": "elbow", "max_torque": 7.0}),  # the authors' torque limit
    ("fully_actuated_double_pendulum", {}),
]
# The authors' tasks (rl.tasks' "paper" profiles), from their own resets.
PAPER_CASES = [("pendulum", {}), ("cartpole", {}), ("double_pendulum", {})]
BASIN_TORQUES = (2.0, 7.0, 20.0)  # N·m at the elbow
BASIN_HALF_WIDTHS = (0.05, 0.1, 0.3)  # rad on the angles; twice that in rad/s on the speeds
BASIN_STARTS = 200
BASIN_SECONDS = 10.0
FULL = "fully_actuated_double_pendulum"
FULL_TORQUES = (1.0, 2.0, 2.5, 3.0, 4.0, 5.0, 7.0)  # N·m at each joint
FULL_BASIN_HALF_WIDTHS = (0.3, 0.5)
RANDOM_STARTS = 20


def controller_table(cases=CASES, profile: str | None = None) -> list[str]:
    """Markdown rows: the reference controller of each case on the test trajectories."""
    rows = [
        "| system | environment options | test error (rad) | successes "
        "| last-quarter distance (rad) |",
        "| --- | --- | ---: | ---: | --- |",
    ]
    for name, options in cases:
        if profile is not None:
            options = {**options, "profile": profile}
        env = gym.make(get_task(name).env_id, **options)
        result = evaluate_policy(reference_controller(env), name, env_kwargs=options)
        quarter = ", ".join(f"{v:.3f}" for v in result.last_quarter)
        rows.append(
            f"| {name} | {options or 'defaults'} | {result.test_error:.3f} "
            f"| {int(result.success.sum())}/{result.success.size} | {quarter} |"
        )
    return rows


def basin_table() -> list[str]:
    """Markdown rows: fraction of starts near upright the saturated LQR holds."""
    env = gym.make(get_task("double_pendulum").env_id, profile="elbow").unwrapped
    system = env.system
    upright = np.asarray(system.upright, dtype=float)
    gain = lqr_gain(system, upright, [10.0, 1.0, 10.0, 1.0])
    rows = [
        "| elbow torque limit (N·m) | "
        + " | ".join(f"±{a:g} rad, ±{2 * a:g} rad/s" for a in BASIN_HALF_WIDTHS)
        + " |",
        "| ---: |" + " ---: |" * len(BASIN_HALF_WIDTHS),
    ]
    for torque in BASIN_TORQUES:
        cells = [f"{basin(system, gain, torque, half):.0%}" for half in BASIN_HALF_WIDTHS]
        rows.append(f"| {torque:g} | " + " | ".join(cells) + " |")
    return rows


def basin(system, gain: np.ndarray, torque: float, half: float) -> float:
    """Fraction of starts in the box about upright that the saturated LQR holds.

    ``BASIN_STARTS`` starts uniform within ``±half`` rad on the angles and
    ``±2 half`` rad/s on the speeds, held at 0.1 s for ``BASIN_SECONDS``; held
    means within 0.05 of upright on every coordinate at the end.
    """
    upright = np.asarray(system.upright, dtype=float)
    rng = np.random.default_rng(0)
    scale = np.array([half, 2 * half, half, 2 * half])
    x = upright + rng.uniform(-1.0, 1.0, (BASIN_STARTS, 4)) * scale
    for _ in range(round(BASIN_SECONDS / system.dt)):
        offset = system.wrap(x - upright)
        x = system.step(x, np.clip(-offset @ gain.T, -torque, torque))
    return float((np.abs(system.wrap(x - upright)).max(axis=1) < 0.05).mean())


def arrival_time(distances: np.ndarray, dt: float) -> np.ndarray:
    """Time in s after which each trajectory stays within the success threshold of upright.

    ``inf`` where it is not there at the end.
    """
    outside = distances >= SUCCESS_THRESHOLD
    last = distances.shape[1] - np.argmax(outside[:, ::-1], axis=1)  # steps up to the last miss
    return np.where(outside[:, -1], np.inf, np.where(outside.any(axis=1), last, 0) * dt)


def fully_actuated_table() -> list[str]:
    """Markdown rows: the fully actuated double pendulum's controller at each torque limit."""
    system = get_task(FULL).make_system()
    rows = [
        "| torque limit per joint (N·m) | successes from rest | test error (rad) "
        "| upright after (s) | successes from random resets | "
        + " | ".join(f"LQR basin ±{a:g} rad, ±{2 * a:g} rad/s" for a in FULL_BASIN_HALF_WIDTHS)
        + " |",
        "| ---: | ---: | ---: | --- | ---: |" + " ---: |" * len(FULL_BASIN_HALF_WIDTHS),
    ]
    for torque in FULL_TORQUES:
        options = {"max_torque": torque}
        controller = reference_controller(gym.make(get_task(FULL).env_id, **options))
        rest = evaluate_policy(controller, FULL, env_kwargs=options)
        random = evaluate_policy(
            controller, FULL, env_kwargs=options, random_reset=True, n_trajectories=RANDOM_STARTS
        )
        arrive = ", ".join(f"{t:.1f}" for t in arrival_time(rest.distances, system.dt))
        basins = " | ".join(
            f"{basin(system, controller.gain, torque, half):.0%}"
            for half in FULL_BASIN_HALF_WIDTHS
        )
        rows.append(
            f"| {torque:g} | {int(rest.success.sum())}/{rest.success.size} "
            f"| {rest.test_error:.3f} | {arrive} "
            f"| {int(random.success.sum())}/{random.success.size} | {basins} |"
        )
    return rows


def paper_basin_table(half_widths=((0.05, 0.1), (0.1, 0.2), (0.3, 0.5))) -> list[str]:
    """Markdown row: the saturated LQR on the authors' acrobot (Euler step, clipped rates)."""
    env = gym.make(get_task("double_pendulum").env_id, profile="paper").unwrapped
    system, torque = env.system, env.max_action
    upright = np.asarray(system.upright, dtype=float)
    gain = lqr_gain(system, upright, [10.0, 1.0, 10.0, 1.0])
    rows = [
        "| elbow torque limit (N·m) | "
        + " | ".join(f"±{a:g} rad, ±{v:g} rad/s" for a, v in half_widths)
        + " |",
        "| ---: |" + " ---: |" * len(half_widths),
    ]
    cells = []
    for angle, rate in half_widths:
        rng = np.random.default_rng(0)
        x = upright + rng.uniform(-1.0, 1.0, (BASIN_STARTS, 4)) * [angle, rate, angle, rate]
        for _ in range(round(BASIN_SECONDS / system.dt)):
            offset = system.wrap(x - upright)
            u = np.clip(-offset @ gain.T, -torque, torque)
            x = np.stack([env.constrain(s) for s in system.step(x, u)])
        held = np.abs(system.wrap(x - upright)).max(axis=1) < 0.05
        cells.append(f"{held.mean():.0%}")
    rows.append(f"| {torque:g} | " + " | ".join(cells) + " |")
    return rows


def least_gain() -> np.ndarray:
    """The LQR gain as the action cost grows: the gentlest stabilising linear feedback."""
    system = get_task("double_pendulum").profile("elbow").make_system()
    return lqr_gain(system, system.upright, [1.0, 1.0, 1.0, 1.0], r=1e6)[0]


def main() -> None:
    """Print the Markdown report."""
    print("# Reference controllers (issue 16)\n")
    print("Made by `.venv/bin/python docs/results/reference_controllers.py`.\n")
    print("## Swing-up and catch from rest, scored like an agent (`rl.evaluate`)\n")
    print("\n".join(controller_table()))
    print("\n## Double pendulum: what the saturated LQR holds near upright\n")
    print(
        f"Fraction of {BASIN_STARTS} starts, uniform in the box about upright, within "
        f"0.05 of upright on every coordinate after {BASIN_SECONDS:g} s (0.1-s hold):\n"
    )
    print("\n".join(basin_table()))
    k = least_gain()
    print(
        "\nThe gentlest stabilising feedback (LQR with action cost 10⁶) is "
        f"K = ({', '.join(f'{v:.1f}' for v in k)}) N·m per (rad, rad/s, rad, rad/s): an "
        f"error of 0.1 rad on the shoulder alone already asks {abs(k[0]) * 0.1:.1f} N·m, so "
        f"a 2-N·m elbow can answer shoulder errors up to about {2.0 / abs(k[0]):.3f} rad."
    )
    print("\n## Fully actuated double pendulum: the torque limit\n")
    print(
        "The same double pendulum with a torque at the shoulder too (the same limit at both "
        "joints); controller `rl.controllers.DoublePendulumSwingUp` (shoulder energy pump, "
        "elbow PD holding the links in line, two-torque LQR catch). *Upright after*: the time "
        f"after which each test trajectory stays within {SUCCESS_THRESHOLD:g} rad of upright "
        f"(inf: not there at the end). Random resets: {RANDOM_STARTS} starts of the "
        "environment's `random_reset=True`, scored the same way. Basin: as above, with the "
        "controller's LQR and both torques saturated at the limit.\n"
    )
    print("\n".join(fully_actuated_table()))
    print("\n## The authors' tasks (profile `paper`), from their resets\n")
    print(
        "The same evaluation on the `paper` profiles (`rl.tasks`; `docs/rl.md`, "
        "\"Task profiles\"): test trajectories from the profile's own reset (the authors'), "
        "seeds and success criterion as above. The double pendulum's controller is "
        "`PaperAcrobotSwingUp` (bang-bang search for height over 1 s, LQR catch).\n"
    )
    print("\n".join(controller_table(PAPER_CASES, profile="paper")))
    print(
        "\nThe saturated LQR on the authors' acrobot (one Euler step of 0.1 s, rates "
        "clipped at ±4 and ±1 rad/s, 7 N·m), as the basin table above:\n"
    )
    print("\n".join(paper_basin_table()))


if __name__ == "__main__":
    main()
