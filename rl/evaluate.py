r"""The paper's test error: distance to upright along test trajectories from rest.

A *test trajectory* is one 200-step (20-s) episode of the environment from
rest (with its usual ±0.05 noise), driven by the policy's deterministic
action. Its *test error* is the mean, over the 200 states after each step, of
:func:`rl.rewards.upright_error`: the wrapped Euclidean distance of the angles
to upright, in rad (π for a pendulum hanging still, 0 upright). A trajectory
is a *success* when that distance, averaged over the last quarter of the
episode (the last 50 steps, 5 s), is below :data:`SUCCESS_THRESHOLD` = 0.2
rad (about 11°, the sparse reward's tolerance): the system was brought up
and held there, not merely swung through upright or spun over it.

The test trajectories start from the noise drawn with seeds
``TEST_SEED + i``, ``i = 0..4``, the same for every run, reward and training
seed, so that runs are compared on one test set; training never sees them.

``suple evaluate RUN_DIR`` (:func:`evaluate_run`) evaluates a finished or
running training run's checkpoints again and writes ``evaluation.json`` and
``evaluation.png`` (distance to upright against time) into the run.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from lyapest.atomic import atomic_path
from rl import tasks
from rl.envs.base import step_together
from rl.rewards import upright_error

__all__ = [
    "SUCCESS_THRESHOLD",
    "TEST_SEED",
    "N_TEST_TRAJECTORIES",
    "Evaluation",
    "evaluate_policy",
    "evaluate_run",
    "saved_models",
]

#: Success: mean distance to upright over the last quarter of a test episode
#: below this many rad.
SUCCESS_THRESHOLD = 0.2
#: Seed of the first test trajectory's start noise; trajectory ``i`` uses ``TEST_SEED + i``.
TEST_SEED = 1_000_000
#: Test trajectories per model (the paper's 5).
N_TEST_TRAJECTORIES = 5


class Policy(Protocol):
    """Anything with stable-baselines3's ``predict`` (a model or a scripted controller)."""

    def predict(self, observation: np.ndarray, deterministic: bool = ...) -> tuple[Any, Any]:
        """Actions for a batch of observations."""


@dataclass(frozen=True)
class Evaluation:
    """Test error of one policy over its test trajectories.

    Attributes
    ----------
    distances : ndarray of shape (n_trajectories, n_steps)
        Distance to upright (rad) of the state after every step.
    errors : ndarray of shape (n_trajectories,)
        Test error of each trajectory: ``distances.mean(axis=1)``.
    last_quarter : ndarray of shape (n_trajectories,)
        Mean distance over the last quarter of each trajectory.
    success : ndarray of bool of shape (n_trajectories,)
        ``last_quarter < threshold``.
    threshold : float
        The success threshold in rad.
    """

    distances: np.ndarray
    errors: np.ndarray
    last_quarter: np.ndarray
    success: np.ndarray
    threshold: float

    @property
    def test_error(self) -> float:
        """Mean test error over the trajectories, rad."""
        return float(self.errors.mean())

    @property
    def test_error_std(self) -> float:
        """Standard deviation of the trajectories' test errors, rad."""
        return float(self.errors.std())

    @property
    def success_rate(self) -> float:
        """Fraction of successful trajectories."""
        return float(self.success.mean())

    def summary(self) -> dict[str, Any]:
        """The scalars and per-trajectory values, JSON-ready (no distance curves)."""
        return {
            "test_error": self.test_error,
            "test_error_std": self.test_error_std,
            "success_rate": self.success_rate,
            "errors": self.errors.tolist(),
            "last_quarter": self.last_quarter.tolist(),
            "success": self.success.tolist(),
            "threshold": self.threshold,
        }


def evaluate_policy(
    policy: Policy,
    system: str,
    *,
    n_trajectories: int = N_TEST_TRAJECTORIES,
    seed: int = TEST_SEED,
    threshold: float = SUCCESS_THRESHOLD,
    env_kwargs: Mapping[str, Any] | None = None,
) -> Evaluation:
    """Run the test trajectories of a policy from rest and measure the test error.

    The trajectories step together: one batched ``policy.predict`` and one
    :func:`rl.envs.base.step_together` per step.

    Parameters
    ----------
    policy : object with ``predict(obs, deterministic=True)``
        E.g. a stable-baselines3 model; gets observations of shape
        (n_trajectories, obs_dim) and returns actions in [-1, 1].
    system : {"pendulum", "cartpole", "double_pendulum"}
    n_trajectories : int, default=5
    seed : int, default=TEST_SEED
        Trajectory ``i`` starts from the rest noise of seed ``seed + i``.
    threshold : float, default=0.2
        Success threshold in rad.
    env_kwargs : mapping, optional
        Keywords of the environment (e.g. ``max_torque``); ``random_reset``
        is always off: tests start from rest.

    Returns
    -------
    Evaluation

    Examples
    --------
    >>> import numpy as np
    >>> class Idle:
    ...     def predict(self, obs, deterministic=True):
    ...         return np.zeros((len(obs), 1)), None
    >>> result = evaluate_policy(Idle(), "pendulum")
    >>> round(result.test_error, 1), result.success_rate   # hangs at rest
    (3.1, 0.0)
    """
    task = tasks.get(system)  # an unknown system fails here, naming the valid ones
    if int(n_trajectories) < 1:
        raise ValueError(f"n_trajectories={n_trajectories!r} must be at least 1")
    n_trajectories = int(n_trajectories)
    kwargs = {**dict(env_kwargs or {}), "random_reset": False}
    envs = [gym.make(task.env_id, **kwargs).unwrapped for _ in range(n_trajectories)]
    n_steps = task.episode_steps
    for i, env in enumerate(envs):
        env.reset(seed=seed + i)
    sys_obj = envs[0].system
    states = np.empty((len(envs), n_steps, sys_obj.state_dim))
    for t in range(n_steps):
        obs = envs[0].observations(np.stack([env.state for env in envs]))
        actions, _ = policy.predict(obs, deterministic=True)
        step_together(envs, np.asarray(actions, dtype=np.float32))  # as a VecEnv gets them
        states[:, t] = [env.state for env in envs]
    distances = upright_error(sys_obj, states.reshape(-1, sys_obj.state_dim)).reshape(
        len(envs), n_steps
    )
    last_quarter = distances[:, n_steps - n_steps // 4 :].mean(axis=1)
    return Evaluation(
        distances=distances,
        errors=distances.mean(axis=1),
        last_quarter=last_quarter,
        success=last_quarter < threshold,
        threshold=float(threshold),
    )


def evaluate_run(
    run_dir: str | os.PathLike,
    *,
    checkpoints: str = "final",
    n_trajectories: int = N_TEST_TRAJECTORIES,
    plot: bool = True,
) -> dict[str, Any]:
    """Evaluate a training run's saved models again and write the results into it.

    Parameters
    ----------
    run_dir : str or PathLike
        A run of :func:`rl.train.train` (it holds ``config.json`` and
        ``checkpoints/``).
    checkpoints : {"final", "best", "all"}, default="final"
        ``"final"``: the model at the end of training (the evaluated model,
        see :mod:`rl.train`); ``"best"``: also the checkpoint with the best
        training reward (needs ``result.json``); ``"all"``: every checkpoint.
    n_trajectories : int, default=5
    plot : bool, default=True
        Also write ``evaluation.png``: distance to upright against time.

    Returns
    -------
    dict
        ``{"run_dir", "system", "models": {name: summary}}``, also written
        to ``RUN_DIR/evaluation.json``.

    Raises
    ------
    ValueError
        If the folder is not a run or holds no checkpoint yet.
    """
    from rl.algorithms import load_agent  # torch/JAX only when a model is loaded

    run = Path(run_dir)
    config, choice = saved_models(run, checkpoints)
    models: dict[str, dict[str, Any]] = {}
    curves: dict[str, np.ndarray] = {}
    for name, (step, path) in choice.items():
        model = load_agent(config.algorithm, path)
        result = evaluate_policy(
            model, config.system, n_trajectories=n_trajectories, env_kwargs=config.env_kwargs()
        )
        models[name] = {"step": step, "path": str(path.relative_to(run)), **result.summary()}
        curves[name] = result.distances
    report = {"run_dir": str(run), "system": config.system, "models": models}
    with atomic_path(run / "evaluation.json") as tmp:
        tmp.write_text(json.dumps(report, indent=2) + "\n")
    if plot:
        _plot_distances(run / "evaluation.png", curves, config)
    return report


def saved_models(run_dir: str | os.PathLike, which: str = "final"):
    """A run's configuration and the checkpoints ``which`` names.

    Parameters
    ----------
    run_dir : str or PathLike
    which : {"final", "best", "all"}
        As ``checkpoints`` of :func:`evaluate_run`.

    Returns
    -------
    config : rl.train.TrainConfig
    chosen : dict of str to (int, Path)
        ``"final"``, ``"best_by_train_reward"`` or ``"step_<k>"`` to the
        checkpoint's step and file.

    Raises
    ------
    ValueError
        If the folder is not a run, holds no checkpoint yet, or ``which``
        needs a finished run.
    """
    from rl.train import TrainConfig, checkpoint_paths

    run = Path(run_dir)
    config_file = run / "config.json"
    if not config_file.is_file():
        raise ValueError(f"{run} is not a training run: it has no config.json")
    config = TrainConfig.from_dict(json.loads(config_file.read_text()))
    saved = checkpoint_paths(run)
    if not saved:
        raise ValueError(f"{run} has no checkpoint yet under {run / 'checkpoints'}")
    return config, _choose(run, saved, which)


def _choose(run: Path, saved: dict[int, Path], which: str) -> dict[str, tuple[int, Path]]:
    final_step = max(saved)
    if which == "all":
        return {f"step_{s}": (s, p) for s, p in sorted(saved.items())}
    chosen = {"final": (final_step, saved[final_step])}
    if which == "best":
        result_file = run / "result.json"
        if not result_file.is_file():
            raise ValueError(f"{run} is not finished (no result.json): the best is not known yet")
        best = json.loads(result_file.read_text())["best_by_train_reward"]
        if best is not None:
            chosen["best_by_train_reward"] = (best["step"], run / best["path"])
    elif which != "final":
        raise ValueError(f"checkpoints={which!r} must be 'final', 'best' or 'all'")
    return chosen


def _plot_distances(path: Path, curves: Mapping[str, np.ndarray], config) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    dt = tasks.get(config.system).control_dt
    for k, (name, dist) in enumerate(curves.items()):
        t = (np.arange(dist.shape[1]) + 1) * dt
        for i, row in enumerate(dist):
            ax.plot(t, row, color=colours[k % len(colours)], lw=1, label=name if i == 0 else None)
    ax.axhline(SUCCESS_THRESHOLD, color="k", ls=":", lw=1, label="success threshold")
    quarter = dist.shape[1] * dt * 0.75
    ax.axvspan(quarter, t[-1], color="0.9", zorder=0, label="last quarter")
    ax.set(
        xlabel="time (s)",
        ylabel="distance to upright (rad)",
        ylim=(0, None),
        title=f"{config.system}, {config.label}, seed {config.seed}: test trajectories",
    )
    ax.legend(loc="lower left", fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
