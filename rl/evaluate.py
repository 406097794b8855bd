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

``suple evaluate RUN_DIR`` (:func:`rl.runs.evaluate_run`) evaluates a
finished or running training run's checkpoints again with this module.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from rl import tasks
from rl.envs.base import step_together
from rl.rewards import upright_error

__all__ = [
    "SUCCESS_THRESHOLD",
    "TEST_SEED",
    "N_TEST_TRAJECTORIES",
    "Evaluation",
    "evaluate_policy",
    "last_quarter_mean",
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
    tip_height : ndarray of shape (n_trajectories, n_steps) or None
        Height of the tip above the pivot (m) after every step, for systems
        that have one (the double pendulum: ``l1 + l2`` upright); else None.
    """

    distances: np.ndarray
    errors: np.ndarray
    last_quarter: np.ndarray
    success: np.ndarray
    threshold: float
    tip_height: np.ndarray | None = None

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
        } | self._tip_summary()

    def _tip_summary(self) -> dict[str, list[float]]:
        if self.tip_height is None:
            return {}
        return {
            "tip_max": self.tip_max.tolist(),
            "tip_last_quarter": self.tip_last_quarter.tolist(),
        }

    @property
    def tip_max(self) -> np.ndarray | None:
        """Highest tip of each trajectory, m, shape (n_trajectories,); None without a tip."""
        return None if self.tip_height is None else self.tip_height.max(axis=1)

    @property
    def tip_last_quarter(self) -> np.ndarray | None:
        """Mean tip height over each trajectory's last quarter, m; None without a tip."""
        return None if self.tip_height is None else last_quarter_mean(self.tip_height)


def last_quarter_mean(values: np.ndarray) -> np.ndarray:
    """Mean over the last quarter of the steps (the last axis): the success window."""
    n_steps = values.shape[-1]
    return values[..., n_steps - n_steps // 4 :].mean(axis=-1)


def evaluate_policy(
    policy: Policy,
    system: str,
    *,
    n_trajectories: int = N_TEST_TRAJECTORIES,
    seed: int = TEST_SEED,
    threshold: float = SUCCESS_THRESHOLD,
    env_kwargs: Mapping[str, Any] | None = None,
    random_reset: bool = False,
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
        Keywords of the environment (e.g. ``max_torque``, ``profile``); its
        ``random_reset`` is ignored (see the next parameter).
    random_reset : bool, default=False
        Start from the environment's random reset instead of its reset (the
        profile's: rest for the physical profiles, the authors' for
        ``paper``), for the record; every table starts from the reset.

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
    kwargs = {**dict(env_kwargs or {}), "random_reset": bool(random_reset)}
    envs = [gym.make(task.env_id, **kwargs).unwrapped for _ in range(n_trajectories)]
    n_steps = envs[0].profile.episode_steps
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
    last_quarter = last_quarter_mean(distances)
    height = getattr(sys_obj, "tip_height", None)
    return Evaluation(
        distances=distances,
        errors=distances.mean(axis=1),
        last_quarter=last_quarter,
        success=last_quarter < threshold,
        threshold=float(threshold),
        tip_height=None if height is None else height(states),
    )
