"""Training runs on disk: which models a run folder holds, and evaluating them again.

A run folder is written by :func:`rl.train.train` (its layout is described
there): ``config.json`` first, checkpoints as training goes, ``result.json``
last. This module reads such folders, finished or still running, and
re-evaluates their models with :func:`rl.evaluate.evaluate_policy`:
``suple evaluate RUN_DIR`` (:func:`evaluate_run`) writes ``evaluation.json``
and ``evaluation.png`` (distance to upright against time) into the run.

It sits above both :mod:`rl.train` and :mod:`rl.evaluate`, so that neither
of them imports the other's caller.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lyapest.atomic import atomic_path
from rl import tasks
from rl.config import TrainConfig
from rl.evaluate import N_TEST_TRAJECTORIES, SUCCESS_THRESHOLD, evaluate_policy
from rl.train import checkpoint_paths

__all__ = ["evaluate_run", "saved_models"]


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
