r"""What a policy does, as a picture: ``suple rollout RUN_DIR``.

One test trajectory (the first of :mod:`rl.evaluate`'s test set: from rest,
seed :data:`rl.evaluate.TEST_SEED`, deterministic actions) of a run's saved
model, drawn as a strip of rendered frames at evenly spaced times above the
distance to upright and, for the double pendulum, the tip height against
time. A reader sees at a glance what "balanced", "spins over the top" and
"stays at rest" look like; the numbers of the test set are in
``result.json``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from lyapest.atomic import atomic_path
from rl import tasks
from rl.evaluate import SUCCESS_THRESHOLD, TEST_SEED, Policy, last_quarter_mean
from rl.rewards import upright_error

__all__ = ["Rollout", "rollout", "plot_rollout", "rollout_run"]


@dataclass(frozen=True)
class Rollout:
    """One episode of a policy from rest.

    Attributes
    ----------
    states : ndarray of shape (n_steps + 1, n)
        Raw states, the reset state first.
    actions : ndarray of shape (n_steps, m)
        Normalised actions in [-1, 1].
    frames : list of ndarray of shape (height, width, 3)
        Rendered frames at ``frame_steps``.
    frame_steps : ndarray of int
        Step index (0 = reset) of each frame.
    distances : ndarray of shape (n_steps + 1,)
        Distance to upright in rad (:func:`rl.rewards.upright_error`).
    tip_height : ndarray of shape (n_steps + 1,) or None
        Height of the tip in m, where the system defines one.
    dt : float
        Control step in s.
    """

    states: np.ndarray
    actions: np.ndarray
    frames: list
    frame_steps: np.ndarray
    distances: np.ndarray
    tip_height: np.ndarray | None
    dt: float


def rollout(
    policy: Policy,
    system: str,
    *,
    n_frames: int = 8,
    seed: int = TEST_SEED,
    env_kwargs: dict | None = None,
) -> Rollout:
    """Run one test trajectory of a policy and render ``n_frames`` frames of it.

    Parameters
    ----------
    policy : object with ``predict(obs, deterministic=True)``
    system : {"pendulum", "cartpole", "double_pendulum"}
    n_frames : int, default=8
        Frames at evenly spaced steps, the first at the reset, the last at
        the episode's end.
    seed : int, default=TEST_SEED
        Seed of the start noise (the first test trajectory's by default).
    env_kwargs : dict, optional
        Keywords of the environment; ``random_reset`` is always off.

    Returns
    -------
    Rollout
    """
    task = tasks.get(system)  # an unknown system fails here, naming the valid ones
    if int(n_frames) < 2:
        raise ValueError(f"n_frames={n_frames!r} must be at least 2")
    kwargs = {**dict(env_kwargs or {}), "random_reset": False, "render_mode": "rgb_array"}
    env = gym.make(task.env_id, **kwargs)
    n_steps = env.spec.max_episode_steps
    frame_steps = np.unique(np.linspace(0, n_steps, int(n_frames)).round().astype(int))
    obs, info = env.reset(seed=seed)
    states, actions, frames = [info["state"]], [], []
    for t in range(n_steps + 1):
        if t in frame_steps:
            frames.append(env.render())
        if t == n_steps:
            break
        action, _ = policy.predict(obs[None], deterministic=True)
        action = np.asarray(action, dtype=np.float32).reshape(-1)
        obs, _, _, _, info = env.step(action)
        states.append(info["state"])
        actions.append(action)
    env.close()
    sys_obj = env.unwrapped.system
    states = np.array(states)
    height = getattr(sys_obj, "tip_height", None)
    return Rollout(
        states=states,
        actions=np.array(actions),
        frames=frames,
        frame_steps=frame_steps,
        distances=upright_error(sys_obj, states),
        tip_height=None if height is None else height(states),
        dt=task.control_dt,
    )


def plot_rollout(path: str | os.PathLike, result: Rollout, title: str) -> Path:
    """Write the frame strip and the traces of a :class:`Rollout` as a PNG.

    Parameters
    ----------
    path : str or PathLike
    result : Rollout
    title : str

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(result.frames)
    traces = 1 if result.tip_height is None else 2
    fig = plt.figure(figsize=(1.9 * n, 2.0 + 1.9 * traces), layout="constrained")
    grid = fig.add_gridspec(1 + traces, n, height_ratios=[1.1] + [1.0] * traces)
    for k, (frame, step) in enumerate(zip(result.frames, result.frame_steps, strict=True)):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(frame)
        ax.set_axis_off()
        ax.set_title(f"t = {step * result.dt:.1f} s", fontsize=9)
    t = np.arange(result.distances.size) * result.dt
    ax = fig.add_subplot(grid[1, :])
    ax.plot(t, result.distances, lw=1.2)
    ax.axhline(SUCCESS_THRESHOLD, color="k", ls=":", lw=1, label="success threshold")
    ax.axvspan(t[-1] * 0.75, t[-1], color="0.9", zorder=0, label="last quarter")
    ax.set(ylabel="distance to\nupright (rad)", ylim=(0, None), xlim=(0, t[-1]))
    ax.legend(loc="upper right", fontsize=8)
    if result.tip_height is not None:
        ax = fig.add_subplot(grid[2, :], sharex=ax)
        ax.plot(t, result.tip_height, lw=1.2, color="C1")
        top = float(np.max(np.abs(result.tip_height))) if result.tip_height.size else 1.0
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set(ylabel="tip height (m)", ylim=(-1.05 * max(top, 2.0), 1.05 * max(top, 2.0)))
    ax.set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)
    return path


def rollout_run(
    run_dir: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    checkpoint: str = "final",
    n_frames: int = 8,
) -> Path:
    """Draw a run's model on the first test trajectory (see the module docstring).

    Parameters
    ----------
    run_dir : str or PathLike
        A run of :func:`rl.train.train`.
    out : str or PathLike, optional
        Default ``RUN_DIR/rollout.png``.
    checkpoint : {"final", "best"}, default="final"
        The final model (the evaluated one) or the best-by-training-reward
        checkpoint (needs ``result.json``).
    n_frames : int, default=8

    Returns
    -------
    Path
        The PNG written.
    """
    from rl.algorithms import load_agent
    from rl.runs import saved_models  # the run's training stack only when a run is read

    if checkpoint not in ("final", "best"):
        raise ValueError(f"checkpoint={checkpoint!r} must be 'final' or 'best'")
    run = Path(run_dir)
    config, chosen = saved_models(run, checkpoint)
    if checkpoint == "best" and "best_by_train_reward" not in chosen:
        raise ValueError(f"{run} has no best-by-training-reward checkpoint (no episode ended)")
    step, path = chosen["final" if checkpoint == "final" else "best_by_train_reward"]
    model = load_agent(config.algorithm, path)
    result = rollout(model, config.system, n_frames=n_frames, env_kwargs=config.env_kwargs())
    last = float(last_quarter_mean(result.distances))
    title = (
        f"{config.system}, {config.label}"
        f"{', random resets' if config.random_reset else ''}, seed {config.seed}, "
        f"{checkpoint} model (step {step}): test trajectory 1, "
        f"last-quarter distance {last:.2f} rad"
    )
    return plot_rollout(run / "rollout.png" if out is None else out, result, title)
