r"""Train SAC on a swing-up task with one reward: ``suple train``.

The script reads top to bottom (CleanRL style) and lets stable-baselines3 do
the algorithm: :class:`TrainConfig` holds every option, :func:`train` builds
the environment and its reward, runs SAC (:mod:`rl.algorithms`: SB3's
PyTorch implementation or SBX's JAX one) with a few small callbacks, and
writes one run folder:

=====================  ==================================================
``config.json``        the :class:`TrainConfig`, written first
``monitor.csv``        one row per training episode (stable-baselines3
                       ``VecMonitor``: return of the training reward ``r``,
                       length ``l``, wall time ``t``)
``eval.csv``           one row per evaluation: ``step``, ``test_error``,
                       ``test_error_std``, ``success_rate``,
                       ``train_reward`` (mean return of the last 10
                       training episodes), ``seconds`` since the start
``refits.csv``         ``source="online"`` only: one row per refit
``dataset.npz``        never: datasets are read where they are
``checkpoints/``       ``step_0010000.zip``, ...: every checkpoint is kept
``result.json``        written last; its presence marks a finished run
=====================  ==================================================

Every file is written atomically (:func:`lyapest.atomic.atomic_path`) except
``monitor.csv``, a log appended line by line. A killed run leaves complete
files or none, and no ``result.json``.

Which model is evaluated. The *final* model (after ``total_steps``) is the
run's result: it needs no choice, hence no peeking at the test set. Because a
solved run can later collapse, every checkpoint is kept and evaluated, and
``result.json`` also records the checkpoint with the best *training* reward
(``best_by_train_reward``, the mean return of the 10 training episodes
before it), a choice an agent could make without test trajectories.

Resuming. ``train`` on a folder that holds a finished run (``result.json``)
with the same configuration returns that result without training; with
another configuration it refuses. A folder with an unfinished run (a
``config.json`` but no ``result.json``) is cleared and the run restarts from
step 0: a clean restart is deterministic (the same seed gives the same run),
where resuming SAC mid-way would need its replay buffer on disk too.

Seeding. ``seed`` seeds Python, numpy and torch
(:func:`stable_baselines3.common.utils.set_random_seed`), SAC (torch or a
JAX key), the environment's resets and its action space. Test trajectories
use their own fixed seeds (:data:`rl.evaluate.TEST_SEED`). Each process
computes with one thread (:func:`rl.algorithms.one_thread`): on a small
shared machine a second thread per process nearly stalls training, and a
process pool parallelises runs.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import shutil
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecMonitor
from tqdm.auto import tqdm

import lyapest
from lyapest.atomic import atomic_path
from lyapest.dataset import TrajectoryDataset
from lyapest.datasets import resolve_dataset
from rl import tasks
from rl.algorithms import make_agent, one_thread, versions
from rl.config import TrainConfig
from rl.evaluate import evaluate_policy
from rl.online import OnlineRefit
from rl.rewards import LYAPUNOV_REWARDS, make_reward
from rl.vec_env import BatchedVecEnv, VecLyapunovReward

__all__ = ["TrainConfig", "TrainResult", "train", "checkpoint_paths", "RESULT_FILE"]

#: The file that marks a finished run.
RESULT_FILE = "result.json"
# Bump when result.json's layout changes.
_RESULT_FORMAT = 1
# Files and folders a run writes; only these are cleared before a restart.
_RUN_FILES = (
    "config.json",
    "monitor.csv",
    "eval.csv",
    "refits.csv",
    "evaluation.json",
    "evaluation.png",
    "checkpoints",
)


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train` returns.

    Attributes
    ----------
    run_dir : Path
    result : dict
        The contents of ``result.json``: ``config``, ``final`` (the evaluated
        model's test result, :meth:`rl.evaluate.Evaluation.summary` plus its
        ``step`` and ``path``), ``best_by_train_reward``, ``checkpoints``,
        ``evaluations``, timings and versions.
    skipped : bool
        True if the run had already finished and was not trained again.
    """

    run_dir: Path
    result: dict[str, Any]
    skipped: bool

    @property
    def test_error(self) -> float:
        """Final model's mean test error, rad."""
        return float(self.result["final"]["test_error"])

    @property
    def success_rate(self) -> float:
        """Final model's fraction of successful test trajectories."""
        return float(self.result["final"]["success_rate"])


def checkpoint_paths(run_dir: str | os.PathLike) -> dict[int, Path]:
    """The complete checkpoints of a run, by step.

    Parameters
    ----------
    run_dir : str or PathLike

    Returns
    -------
    dict of int to Path
    """
    folder = Path(run_dir) / "checkpoints"
    found = {}
    for path in folder.glob("step_*.zip") if folder.is_dir() else ():
        step = path.stem.removeprefix("step_")
        if step.isdigit():  # temporary files start with a dot and do not match
            found[int(step)] = path
    return dict(sorted(found.items()))


def train(config: TrainConfig, *, callbacks: Sequence = ()) -> TrainResult:
    """Train SAC with one reward and write the run folder (see the module docstring).

    Parameters
    ----------
    config : TrainConfig
    callbacks : sequence of stable_baselines3 BaseCallback, optional
        Extra callbacks, run after the run's own.

    Returns
    -------
    TrainResult

    Raises
    ------
    ValueError
        If the folder holds something other than a run, or a finished run
        of another configuration; for a missing dataset or a bad option.
    """
    # -- 0. one compute thread, before torch or JAX does any work -----------------------
    one_thread()

    # -- 1. a finished run is not trained again ------------------------------------------
    run = config.path
    finished = _finished_result(run, config)
    if finished is not None:
        return TrainResult(run, finished, skipped=True)

    # -- 2. seeding ----------------------------------------------------------------
    set_random_seed(config.seed)

    # -- 3. environment and reward (a bad dataset fails here, before any file) ---------
    env, reward, template = _make_env(config)

    # -- 4. the run folder: an unfinished run's files are cleared ------------------------
    _prepare_run_dir(run)
    _write_json(run / "config.json", config.to_dict())
    env = VecMonitor(env, str(run / "monitor.csv"))

    # -- 5. the agent --------------------------------------------------------------
    model = make_agent(
        config.algorithm,
        env,
        seed=config.seed,
        learning_rate=config.learning_rate,
        gamma=config.gamma,
        batch_size=config.batch_size,
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        tau=config.tau,
        policy_kwargs={"net_arch": list(config.net_arch)},
    )

    # -- 6. callbacks: progress, online refits, evaluation + checkpoints ----------------
    start, cpu_start = time.perf_counter(), time.process_time()
    evaluator = _EvaluateAndCheckpoint(config, run, start)
    own = [_Progress(config, evaluator.log), evaluator]
    refit_log = None
    if config.source == "online":
        refit_log = _CsvLog(run / "refits.csv")
        own.insert(
            0,
            OnlineRefit(
                reward,
                template,
                every=config.refit_every,
                first=config.learning_starts,
                on_refit=refit_log.append,
            ),
        )

    # -- 7. train --------------------------------------------------------------------
    try:
        model.learn(total_timesteps=config.total_steps, callback=CallbackList([*own, *callbacks]))
        # Wall time depends on what else the machine runs; CPU time of this process does not.
        seconds = (time.perf_counter() - start, time.process_time() - cpu_start)
        evaluator.finish(model)  # the final model: saved and evaluated if not yet
    finally:
        env.close()  # also on a crash: the Monitor's log file

    # -- 8. result.json, last ----------------------------------------------------------
    result = _result(config, evaluator, seconds, refit_log)
    _write_json(run / RESULT_FILE, result)
    return TrainResult(run, result, skipped=False)


# -- pieces of train(), in the order it uses them ------------------------------------------
def _finished_result(run: Path, config: TrainConfig) -> dict | None:
    """The result of a finished run of this configuration, None if unfinished or absent."""
    path = run / RESULT_FILE
    if not path.is_file():
        return None
    result = json.loads(path.read_text())
    theirs = TrainConfig.from_dict(result["config"])
    differ = config.differences(theirs)
    if differ:
        raise ValueError(
            f"{run} holds a finished run of another configuration ({'; '.join(differ)}); "
            "choose another run folder or delete that one"
        )
    return result


def _make_env(config: TrainConfig):
    """The training environments, their reward, and one unwrapped environment (the layout).

    A :class:`~rl.vec_env.BatchedVecEnv` of ``n_envs`` environments (one by
    default), the Lyapunov rewards computed for the whole batch
    (:class:`~rl.vec_env.VecLyapunovReward`).
    """
    env_kwargs = {**config.env_kwargs(), "random_reset": config.random_reset}
    lyapunov = config.reward in LYAPUNOV_REWARDS
    if not lyapunov:
        env_kwargs["reward"] = config.reward
    env = BatchedVecEnv(config.system, config.n_envs, **env_kwargs)
    template = env.envs[0]
    if not lyapunov:
        return env, template.task_reward, template
    reward = _make_lyapunov_reward(config, template.system)
    return VecLyapunovReward(env, reward), reward, template


def _prepare_run_dir(run: Path) -> None:
    """Make ``run`` an empty run folder, clearing an unfinished run's files."""
    if run.exists() and not run.is_dir():
        raise ValueError(f"run folder {run} is a file")
    if run.is_dir() and any(run.iterdir()) and not (run / "config.json").is_file():
        raise ValueError(
            f"{run} is not empty and holds no run (no config.json): refusing to write into it; "
            "choose an empty or new folder"
        )
    for name in _RUN_FILES:
        target = run / name
        if target.is_dir():
            shutil.rmtree(target)
        else:
            target.unlink(missing_ok=True)
    for stale in run.glob(".*.tmp*"):  # a killed atomic write's leftovers
        stale.unlink(missing_ok=True)
    (run / "checkpoints").mkdir(parents=True, exist_ok=True)


def _write_json(path: Path, payload: Mapping) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(payload, indent=2) + "\n")


def _make_lyapunov_reward(config: TrainConfig, system):
    """SuPLE or MaxLE for the environment's system, from the configured source."""
    # The profile's form (log base, lookup, grid, horizon, landscape steps),
    # then what the configuration sets explicitly.
    profile = tasks.get(config.system).profile(config.profile)
    options: dict[str, Any] = profile.lyapunov_options(config.source)
    if config.horizon_seconds is not None:
        options["horizon_seconds"] = config.horizon_seconds
    if config.grid is not None:
        options["grid"] = config.grid
    if config.trust != "none":
        options["trust"] = config.trust
    if config.predictor is not None:
        options["estimator_params"] = {"predictor": config.predictor}
    if config.source == "dataset":
        options["dataset"] = _load_dataset(config)
        options["progress"] = config.progress
    elif config.source == "model":
        options["progress"] = config.progress
    return make_reward(config.reward, system, source=config.source, **options)


def _load_dataset(config: TrainConfig) -> TrajectoryDataset:
    """The configured dataset: a file, or a built-in name (default the profile's)."""
    profile = tasks.get(config.system).profile(config.profile)
    return resolve_dataset(config.dataset or profile.dataset or f"{config.system}-rest")


class _CsvLog:
    """Rows of dicts, the whole file rewritten atomically on every append (small files)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: list[dict] = []

    def append(self, row: Mapping) -> None:
        self.rows.append(dict(row))
        with atomic_path(self.path) as tmp, open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(self.rows[0]))
            writer.writeheader()
            writer.writerows(self.rows)


class _Progress(BaseCallback):
    """A tqdm bar over the environment steps, showing the latest test error.

    Plain tqdm rather than SB3's ``progress_bar=True`` (tqdm.rich): it also
    reads well in a redirected log (``nohup``), and it can show the test error.
    """

    def __init__(self, config: TrainConfig, evaluations: _CsvLog) -> None:
        super().__init__()
        self.config, self.evaluations = config, evaluations
        self.bar = None
        self._shown = 0
        self._learning = False

    def _on_training_start(self) -> None:
        self.bar = tqdm(
            total=self.config.total_steps,
            unit="step",
            desc=f"{self.config.system} {self.config.label} seed {self.config.seed}",
            disable=not self.config.progress,
            smoothing=0.05,
        )

    def _on_step(self) -> bool:
        self.bar.update(self.num_timesteps - self.bar.n)
        if not self._learning and self.num_timesteps >= self.config.learning_starts:
            self._learning = True
            # The first updates compile (JAX) and warm up: say so, or the bar looks frozen.
            self.bar.set_postfix_str("learning starts: first updates take a while", refresh=True)
        rows = self.evaluations.rows
        if len(rows) > self._shown:
            self._shown = len(rows)
            last = rows[-1]
            self.bar.set_postfix_str(
                f"test error {last['test_error']:.2f} rad, success {last['success_rate']:.0%}"
            )
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class _EvaluateAndCheckpoint(BaseCallback):
    """Every ``eval_every`` steps: the test trajectories; every ``checkpoint_every``: a save.

    The two share one callback so that a checkpoint's row in ``eval.csv``
    is the evaluation of exactly the saved weights.
    """

    def __init__(self, config: TrainConfig, run: Path, start: float) -> None:
        super().__init__()
        self.config, self.run, self.start = config, run, start
        self.log = _CsvLog(run / "eval.csv")
        self.checkpoints: list[dict] = []
        self.final: dict | None = None

    def _on_step(self) -> bool:
        step, config = self.num_timesteps, self.config
        last = step == config.total_steps  # the final model is always evaluated and kept
        if last or step % config.eval_every == 0:
            self._evaluate(self.model, checkpoint=last or step % config.checkpoint_every == 0)
        return True

    def _train_reward(self, model) -> float | None:
        returns = [ep["r"] for ep in list(model.ep_info_buffer)[-10:]]
        return float(np.mean(returns)) if returns else None

    def _evaluate(self, model, checkpoint: bool) -> dict:
        step = int(model.num_timesteps)
        test = evaluate_policy(
            model,
            self.config.system,
            n_trajectories=self.config.eval_trajectories,
            threshold=self.config.success_threshold,
            env_kwargs=self.config.env_kwargs(),
        )
        row = {
            "step": step,
            "test_error": test.test_error,
            "test_error_std": test.test_error_std,
            "success_rate": test.success_rate,
            "train_reward": self._train_reward(model),
            "seconds": round(time.perf_counter() - self.start, 2),
        }
        self.log.append(row)
        entry = {"step": step, **test.summary(), "train_reward": row["train_reward"]}
        if checkpoint:
            path = self.run / "checkpoints" / f"step_{step:07d}.zip"
            with atomic_path(path) as tmp:
                model.save(tmp)
            entry["path"] = str(path.relative_to(self.run))
            self.checkpoints.append(entry)
        return entry

    def finish(self, model) -> None:
        """Save and evaluate the final model unless the last step did (stopped early)."""
        last = self.checkpoints[-1] if self.checkpoints else None
        if last is None or last["step"] != model.num_timesteps:
            self._evaluate(model, checkpoint=True)
        self.final = self.checkpoints[-1]


def _result(
    config: TrainConfig,
    ev: _EvaluateAndCheckpoint,
    seconds: tuple[float, float],
    refits: _CsvLog | None,
) -> dict:
    scored = [c for c in ev.checkpoints if c["train_reward"] is not None]
    # Ties go to the later checkpoint: it has trained longer on the same evidence.
    best = max(reversed(scored), key=lambda c: c["train_reward"]) if scored else None
    return {
        "format": _RESULT_FORMAT,
        "status": "finished",
        "config": config.to_dict(),
        "label": config.label,
        "evaluated_model": "final",
        "final": ev.final,
        "best_by_train_reward": best,
        "checkpoints": ev.checkpoints,
        "evaluations": ev.log.rows,
        "refits": None if refits is None else refits.rows,
        "train_seconds": round(seconds[0], 2),
        "train_cpu_seconds": round(seconds[1], 2),
        "steps_per_second": round(config.total_steps / seconds[0], 1),
        "steps_per_cpu_second": round(config.total_steps / seconds[1], 1),
        "versions": {
            "lyapest": lyapest.__version__,
            **versions(config.algorithm),
            "python": platform.python_version(),
        },
    }
