r"""Tabulate and plot a sweep's finished runs: ``suple table RESULTS_DIR``.

Reads every ``result.json`` under ``RESULTS_DIR`` (unfinished runs have
none and are left out, and counted) and writes, into ``--out`` (default
``RESULTS_DIR``):

``table.md``
    One row per system and reward: runs, the final models' test error as
    mean ± std over models × test trajectories (the paper's statistic, rad),
    the success rate over those trajectories, the runs whose final model
    succeeded on every test trajectory, the steps to the first evaluation
    at which every test trajectory succeeded (median over the runs that got
    there: steps-to-solve), and the test error of the
    best-by-training-reward checkpoints (:mod:`rl.train`).
``runs.csv``
    The raw per-run results: one row per run.
``curves.csv``
    Every evaluation of every run (step, test error, success rate, training
    reward).
``learning_curves_<system>.png``
    Test error and success rate against training steps, one line per reward
    (mean over seeds, the band spans the seeds' min to max), as in the
    paper's Figures 2 (pendulum), 4 (cart-pole) and 5 (double pendulum).
``rollout_<system>_<reward>.png`` (``--rollouts``)
    For the best run of each reward (lowest final test error), its final
    model on the first test trajectory (:mod:`rl.rollout`): frames, distance
    to upright, tip height. Needs the run's checkpoints, which are not in
    git: runs without them are skipped and listed.
"""

from __future__ import annotations

import csv
import json
import os
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lyapest.atomic import atomic_path
from rl import tasks
from rl.train import RESULT_FILE

__all__ = ["RunRow", "load_results", "markdown_table", "write_table", "LABEL_ORDER"]

#: Suffix of a reward's row label for runs trained from random resets.
RANDOM_RESET = "+random-reset"

#: Order of the rewards in tables and legends (with random resets after the
#: rest); others follow alphabetically.
LABEL_ORDER = (
    "suple-model",
    "suple-dataset",
    "suple-online",
    "maxle-model",
    "maxle-dataset",
    "maxle-online",
    "quadratic",
    "sparse",
)


@dataclass(frozen=True)
class RunRow:
    """One finished run, as read from its ``result.json``.

    Attributes
    ----------
    path : Path
        The run folder.
    system, label : str
    seed : int
    random_reset : bool
    steps : int
        Training steps of the final model.
    errors : ndarray of shape (n_trajectories,)
        Final model's test error per trajectory, rad.
    success : ndarray of bool of shape (n_trajectories,)
    best_errors : ndarray of shape (n_trajectories,) or None
        The best-by-training-reward checkpoint's.
    best_step : int or None
    steps_per_second : float
    curve : list of dict
        The run's ``eval.csv`` rows.
    profile : str
    cpu_seconds : float or None
        CPU time of the training process (``train_cpu_seconds``), s; None for
        runs written before it was recorded. Landscapes computed before
        training (and cached) are not in it.
    source : str
        The run's ``source`` (``"model"``, ``"dataset"`` or ``"online"``;
        ``"model"`` for task rewards too, as :class:`rl.config.TrainConfig`
        records it); empty for runs without one.
    """

    path: Path
    system: str
    label: str
    seed: int
    random_reset: bool
    steps: int
    errors: np.ndarray
    success: np.ndarray
    best_errors: np.ndarray | None
    best_step: int | None
    steps_per_second: float
    curve: list[dict]
    profile: str = "physical"
    cpu_seconds: float | None = None
    source: str = ""

    @property
    def group(self) -> str:
        """The reward label, with ``+random-reset`` for the ablation."""
        return self.label + (RANDOM_RESET if self.random_reset else "")

    @property
    def first_solved(self) -> int | None:
        """Steps at the first evaluation where every test trajectory succeeded, or None."""
        return next((int(p["step"]) for p in self.curve if float(p["success_rate"]) >= 1.0), None)


def load_results(
    results_dir: str | os.PathLike, rewards: Sequence[str] | None = None
) -> tuple[list[RunRow], int]:
    """Every finished run under a folder.

    Parameters
    ----------
    results_dir : str or PathLike
    rewards : sequence of str, optional
        Only the runs of these rewards (labels as in the table, e.g.
        ``"suple-dataset+cap"``); default all.

    Returns
    -------
    rows : list of RunRow
        Sorted by system, reward, seed.
    unfinished : int
        Run folders (with ``config.json``) of those rewards that have no
        ``result.json`` yet.

    Raises
    ------
    ValueError
        If the folder does not exist or holds no run at all, or no finished
        run of a reward asked for (naming those it has).
    """
    root = Path(results_dir)
    if not root.is_dir():
        raise ValueError(f"results folder {root}: no such folder")
    rows = [_row(path) for path in sorted(root.rglob(RESULT_FILE))]
    started = {p.parent for p in root.rglob("config.json")} - {r.path for r in rows}
    if not rows and not started:
        raise ValueError(f"{root} holds no training run (no result.json or config.json below it)")
    rows.sort(
        key=lambda r: (
            _rank(r.system, tasks.available()),  # robots in their tasks' order
            r.random_reset,  # the ablation after the main rows, in the same reward order
            _rank(r.label, LABEL_ORDER),
            r.seed,
        )
    )
    if rewards is not None:
        found = dict.fromkeys(r.group for r in rows)
        if missing := [name for name in rewards if name not in found]:
            raise ValueError(
                f"{root} has no finished run of {', '.join(missing)}; its rewards: "
                f"{', '.join(found)}"
            )
        chosen = set(rewards)
        rows = [r for r in rows if r.group in chosen]
        # An unfinished run has no row yet: its folder (system/label/seedN) names the label.
        labels = {name.removesuffix(RANDOM_RESET) for name in chosen}
        started = {run for run in started if run.parent.name in labels}
    return rows, len(started)


def _row(path: Path) -> RunRow:
    try:
        result = json.loads(path.read_text())
        config, final, best = result["config"], result["final"], result["best_by_train_reward"]
        return RunRow(
            path=path.parent,
            system=config["system"],
            label=result["label"],
            seed=int(config["seed"]),
            random_reset=bool(config["random_reset"]),
            steps=int(final["step"]),
            errors=np.asarray(final["errors"], dtype=float),
            success=np.asarray(final["success"], dtype=bool),
            best_errors=None if best is None else np.asarray(best["errors"], dtype=float),
            best_step=None if best is None else int(best["step"]),
            steps_per_second=float(result["steps_per_second"]),
            curve=list(result["evaluations"]),
            profile=str(config.get("profile") or _legacy_profile(config["system"])),
            cpu_seconds=_optional_float(result.get("train_cpu_seconds")),
            source=str(config.get("source") or ""),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path} is not a result of suple train ({exc!r})") from None


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)


#: Profiles whose episodes start at rest (plus noise); others start from their own reset.
REST_PROFILES = {"physical", "elbow"}


def _legacy_profile(system: str) -> str:
    """The profile of a run written before profiles existed (``Task.legacy_profile``)."""
    return tasks.TASKS[system].legacy_profile if system in tasks.TASKS else "physical"


def _rank(name: str, order: Sequence[str]) -> tuple[int, str]:
    return (order.index(name), "") if name in order else (len(order), name)


def _groups(rows: Sequence[RunRow]) -> dict[tuple[str, str], list[RunRow]]:
    groups: dict[tuple[str, str], list[RunRow]] = defaultdict(list)
    for row in rows:
        groups[row.system, row.group].append(row)
    return groups


def markdown_table(rows: Sequence[RunRow]) -> str:
    """The summary table in Markdown.

    Parameters
    ----------
    rows : sequence of RunRow

    Returns
    -------
    str
    """
    lines = [
        "| system | reward | runs | steps | test error (rad) | success rate | runs solved "
        "| first solved at (steps) | best-by-train-reward test error (rad) "
        "| training CPU-min per run |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for (system, group), runs in _groups(rows).items():
        errors = np.concatenate([r.errors for r in runs])
        success = np.concatenate([r.success for r in runs])
        solved = sum(bool(r.success.all()) for r in runs)
        best = [r.best_errors for r in runs if r.best_errors is not None]
        best_text = _mean_std(np.concatenate(best)) if best else "n/a"
        steps = sorted({r.steps for r in runs})
        steps_text = "/".join(f"{s:,}" for s in steps)
        lines.append(
            f"| {system} | {group} | {len(runs)} | {steps_text} | {_mean_std(errors)} "
            f"| {success.mean():.0%} ({success.sum()}/{success.size}) | {solved}/{len(runs)} "
            f"| {_first_solved_text(runs)} | {best_text} | {_cpu_minutes_text(runs)} |"
        )
    return "\n".join(lines) + "\n"


def _cpu_minutes_text(runs: Sequence[RunRow]) -> str:
    """Median training CPU-minutes per run (n/a where no run recorded it)."""
    minutes = [r.cpu_seconds / 60 for r in runs if r.cpu_seconds is not None]
    return f"{np.median(minutes):.1f}" if minutes else "n/a"


def compute_note(rows: Sequence[RunRow]) -> str:
    """One sentence on the training compute of these runs (the table's accounting).

    Parameters
    ----------
    rows : sequence of RunRow

    Returns
    -------
    str
        Total training CPU-hours, how many runs recorded it, and the share of
        the online runs (their landscape refits happen during training).
    """
    timed = [r for r in rows if r.cpu_seconds is not None]
    if not timed:
        return "Training compute: not recorded by these runs."
    total = sum(r.cpu_seconds for r in timed) / 3600
    online = sum(r.cpu_seconds for r in timed if r.source == "online") / 3600
    untimed = len(rows) - len(timed)
    return (
        f"Training compute: {total:.2f} CPU-hours over {len(timed)} run(s)"
        + (f" ({untimed} without a record)" if untimed else "")
        + (f", {online:.2f} of them in the online runs" if online else "")
        + "; landscapes computed once before training (and cached) are not included."
    )


def _first_solved_text(runs: Sequence[RunRow]) -> str:
    """Median steps to the first all-success evaluation, over the runs that had one."""
    steps = [r.first_solved for r in runs if r.first_solved is not None]
    if not steps:
        return "never"
    return f"{int(np.median(steps)):,} ({len(steps)}/{len(runs)} runs)"


def _mean_std(values: np.ndarray) -> str:
    return f"{values.mean():.3f} ± {values.std():.3f}"


def write_table(
    results_dir: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    plots: bool = True,
    rollouts: bool = False,
    rewards: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Write ``table.md``, ``runs.csv``, ``curves.csv`` and the learning-curve plots.

    Parameters
    ----------
    results_dir : str or PathLike
    out : str or PathLike, optional
        Default ``results_dir``.
    plots : bool, default=True
    rollouts : bool, default=False
        Also draw the best run of each reward (see the module docstring).
    rewards : sequence of str, optional
        Only these rows, in the table's order (see :func:`load_results`).

    Returns
    -------
    dict
        ``table`` (the Markdown), ``files`` (paths written), ``runs``,
        ``unfinished``, ``skipped`` (runs not drawn: no checkpoint).
    """
    rows, unfinished = load_results(results_dir, rewards)
    out_dir = Path(results_dir if out is None else out)
    table = markdown_table(rows)
    note = (
        f"\n{len(rows)} finished run(s), {unfinished} unfinished (not included). Test error: "
        f"mean ± std over the final models × 5 test trajectories {_starts(rows)}; success: mean "
        "distance to upright over the last quarter of the episode below 0.2 rad "
        f"(docs/rl.md). {compute_note(rows)}\n"
    )
    files = [out_dir / "table.md", out_dir / "runs.csv", out_dir / "curves.csv"]
    with atomic_path(files[0]) as tmp:
        tmp.write_text(table + note)
    _write_csv(files[1], [_run_record(r, Path(results_dir)) for r in rows])
    _write_csv(
        files[2],
        [
            {"system": r.system, "reward": r.group, "seed": r.seed, **point}
            for r in rows
            for point in r.curve
        ],
    )
    if plots:
        for system in dict.fromkeys(r.system for r in rows):
            path = out_dir / f"learning_curves_{system}.png"
            _plot_curves(path, [r for r in rows if r.system == system], system)
            files.append(path)
    skipped = []
    if rollouts:
        from rl.rollout import rollout_run
        from rl.train import checkpoint_paths

        for (system, group), runs in _groups(rows).items():
            best = min(runs, key=lambda r: (float(r.errors.mean()), r.seed))
            if not checkpoint_paths(best.path):
                skipped.append(str(best.path))
                continue
            files.append(rollout_run(best.path, out_dir / f"rollout_{system}_{group}.png"))
    return {
        "table": table + note,
        "files": files,
        "runs": len(rows),
        "unfinished": unfinished,
        "skipped": skipped,
    }


def _run_record(row: RunRow, root: Path) -> dict[str, Any]:
    return {
        "system": row.system,
        "reward": row.group,
        "seed": row.seed,
        "steps": row.steps,
        "test_error": float(row.errors.mean()),
        "test_error_std": float(row.errors.std()),
        "success_rate": float(row.success.mean()),
        "first_solved_step": row.first_solved,
        "best_step": row.best_step,
        "best_test_error": None if row.best_errors is None else float(row.best_errors.mean()),
        "steps_per_second": row.steps_per_second,
        "train_cpu_seconds": row.cpu_seconds,
        "errors": " ".join(f"{e:.4f}" for e in row.errors),
        "run_dir": str(row.path.relative_to(root)) if row.path.is_relative_to(root) else "",
    }


def _write_csv(path: Path, records: list[dict]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        if records:
            writer = csv.DictWriter(fh, fieldnames=list(records[0]))
            writer.writeheader()
            writer.writerows(records)


def _plot_curves(path: Path, rows: Sequence[RunRow], system: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_err, ax_ok) = plt.subplots(
        2, 1, figsize=(9.5, 6), sharex=True, layout="constrained", height_ratios=(2, 1)
    )
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, ((_, group), runs) in enumerate(_groups(rows).items()):
        steps, err, ok = _aligned(runs)
        colour = colours[k % len(colours)]
        label = f"{group} ({len(runs)} seed{'s' if len(runs) > 1 else ''})"
        ax_err.plot(steps, err.mean(axis=0), color=colour, lw=1.8, label=label)
        ax_err.fill_between(steps, err.min(axis=0), err.max(axis=0), color=colour, alpha=0.15)
        ax_ok.plot(steps, ok.mean(axis=0), color=colour, lw=1.8)
    profiles = {r.profile for r in rows}
    reference = None
    if system in tasks.TASKS and len(profiles) == 1:  # one profile's scripted swing-up
        reference = tasks.TASKS[system].profile(profiles.pop()).reference_test_error
    if reference is not None:
        ax_err.axhline(reference, color="0.4", ls="--", lw=1, label="scripted swing-up")
    ax_err.set(ylabel="test error (rad)", ylim=(0, None), title=_curves_title(rows, system))
    # Outside the axes: the curves end where a legend inside would sit.
    ax_err.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax_ok.set(xlabel="training steps", ylabel="success rate", ylim=(-0.03, 1.03))
    for ax in (ax_err, ax_ok):
        ax.grid(alpha=0.3)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def _starts(rows: Sequence[RunRow]) -> str:
    """Where the runs' episodes start: rest, or a profile's own reset (``paper``: the authors')."""
    profiles = sorted({row.profile for row in rows})
    if set(profiles) <= REST_PROFILES:
        return "from rest"
    return f"from the {', '.join(profiles)} profile's reset"


def _curves_title(rows: Sequence[RunRow], system: str) -> str:
    """Say how the plotted runs were trained; every test starts from the profile's reset."""
    resets = {row.random_reset for row in rows}
    starts = _starts(rows)
    if len(resets) > 1:
        trained = f"{starts} and with random resets"
    else:
        trained = "with random resets" if True in resets else starts
    return f"{system}: SAC trained {trained}, tested {starts}"


def _aligned(runs: Sequence[RunRow]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Evaluation steps every run of a group has, and their values, shape (runs, steps)."""
    common = sorted(set.intersection(*({int(p["step"]) for p in r.curve} for r in runs)))
    err = np.array([[_at(r, s, "test_error") for s in common] for r in runs])
    ok = np.array([[_at(r, s, "success_rate") for s in common] for r in runs])
    return np.array(common), err, ok


def _at(row: RunRow, step: int, key: str) -> float:
    return next(float(p[key]) for p in row.curve if int(p["step"]) == step)
