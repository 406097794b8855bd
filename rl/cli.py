r"""The ``suple`` command line: train, evaluate, sweep, tabulate.

Usage::

    suple train --system pendulum --reward suple [--source model] --seed 0 --steps 100000
                [--random-reset] [--run-dir DIR] [--set KEY=VALUE ...]
    suple evaluate RUN_DIR [--checkpoints final|best|all]
    suple sweep CONFIG.yaml [--workers 2 | --dask tcp://HOST:8786] [--rewards LABEL ...]
                [--seeds N ...] [--dry-run]
    suple table RESULTS_DIR [--out DIR] [--rewards LABEL ...] [--rollouts]

A bad command line prints ``suple: error: ...`` and exits with status 2; a
value the library refuses (an unknown system, reward or source, a bad YAML
value, a missing dataset file) prints ``suple: error: ...`` and exits with
status 1; Ctrl-C exits with 130. No traceback for any of them. A sweep in
which some runs failed exits with 1 after the others finished.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from lyapest.cli_support import OneLineParser, UsageError, run_command

__all__ = ["main", "build_parser"]


# -- train -------------------------------------------------------------------------
def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train SAC with one reward", description=_doc("train"))
    p.add_argument("--system", required=True, help="pendulum, cartpole or double_pendulum")
    p.add_argument("--reward", required=True, help="suple, maxle, quadratic or sparse")
    p.add_argument("--source", help="suple/maxle only: model (default), dataset or online")
    p.add_argument(
        "--profile",
        default="physical",
        help="task profile: physical (default; rest starts, RK4) or paper (the authors' tasks)",
    )
    p.add_argument(
        "--algorithm", default="sac", help="SAC implementation: sac (SB3, default) or sbx-sac"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=100_000, help="environment steps (100000)")
    p.add_argument("--random-reset", action="store_true", help="train from random states")
    p.add_argument("--dataset", help="source=dataset: .npz/.csv file or built-in name")
    p.add_argument("--run-dir", help="run folder (default runs/SYSTEM/LABEL/seedK)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other TrainConfig field, the value read as YAML (e.g. --set grid=41)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=_run_train)


def _parse_sets(pairs: Sequence[str]) -> dict:
    import yaml

    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--set {pair!r} must be KEY=VALUE")
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise UsageError(f"--set {pair!r}: the value is not valid YAML") from None
    return out


def _run_train(args) -> int:
    from rl.train import TrainConfig, train

    values = {
        "system": args.system,
        "reward": args.reward,
        "source": args.source,
        "profile": args.profile,
        "algorithm": args.algorithm,
        "seed": args.seed,
        "total_steps": args.steps,
        "random_reset": args.random_reset,
        "dataset": args.dataset,
        "run_dir": args.run_dir,
        "progress": not args.no_progress,
    }
    extra = _parse_sets(args.set)
    clash = sorted(set(extra) & set(values))
    if clash:
        raise UsageError(f"--set {', '.join(clash)}: use the option of that name instead")
    outcome = train(TrainConfig.from_dict({**values, **extra}))
    res = outcome.result
    final, best = res["final"], res["best_by_train_reward"]
    if outcome.skipped:
        print(f"{outcome.run_dir}: already finished, not trained again")
    print(
        f"{outcome.run_dir}: final model (step {final['step']}): test error "
        f"{final['test_error']:.3f} ± {final['test_error_std']:.3f} rad, success "
        f"{sum(final['success'])}/{len(final['success'])}; {res['steps_per_second']:g} steps/s"
    )
    if best is not None:
        print(
            f"  best-by-training-reward checkpoint (step {best['step']}): test error "
            f"{best['test_error']:.3f} rad, success {sum(best['success'])}/{len(best['success'])}"
        )
    return 0


# -- evaluate -----------------------------------------------------------------------
def _add_evaluate(sub) -> None:
    p = sub.add_parser(
        "evaluate", help="test error of a run's models", description=_doc("evaluate")
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--checkpoints", choices=("final", "best", "all"), default="final")
    p.add_argument("--trajectories", type=int, default=5, help="test trajectories (5)")
    p.add_argument("--no-plot", action="store_true", help="do not write evaluation.png")
    p.set_defaults(run=_run_evaluate)


def _run_evaluate(args) -> int:
    from rl.algorithms import one_thread
    from rl.runs import evaluate_run

    one_thread()

    report = evaluate_run(
        args.run_dir,
        checkpoints=args.checkpoints,
        n_trajectories=args.trajectories,
        plot=not args.no_plot,
    )
    for name, m in report["models"].items():
        print(
            f"{name} (step {m['step']}): test error {m['test_error']:.3f} ± "
            f"{m['test_error_std']:.3f} rad, success {sum(m['success'])}/{len(m['success'])}"
        )
    print(f"wrote {Path(args.run_dir) / 'evaluation.json'}")
    return 0


# -- rollout --------------------------------------------------------------------------
def _add_rollout(sub) -> None:
    p = sub.add_parser(
        "rollout",
        help="frames and traces of a model's test trajectory",
        description=_doc("rollout"),
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--out", help="PNG file (default RUN_DIR/rollout.png)")
    p.add_argument("--checkpoint", choices=("final", "best"), default="final")
    p.add_argument("--frames", type=int, default=8, help="frames in the strip (8)")
    p.set_defaults(run=_run_rollout)


def _run_rollout(args) -> int:
    from rl.algorithms import one_thread
    from rl.rollout import rollout_run

    one_thread()
    path = rollout_run(args.run_dir, args.out, checkpoint=args.checkpoint, n_frames=args.frames)
    print(f"wrote {path}")
    return 0


# -- sweep ----------------------------------------------------------------------------
def _add_sweep(sub) -> None:
    p = sub.add_parser("sweep", help="train every run of a YAML sweep", description=_doc("sweep"))
    p.add_argument("config", metavar="CONFIG.yaml")
    p.add_argument("--workers", type=int, help="processes (default: the file's workers, or 2)")
    p.add_argument("--dask", metavar="ADDRESS", help="run on this Dask scheduler instead")
    p.add_argument(
        "--rewards", nargs="+", metavar="LABEL", help="only these of the file's rewards"
    )
    p.add_argument("--seeds", nargs="+", type=int, metavar="N", help="only these of its seeds")
    p.add_argument(
        "--results-dir",
        metavar="DIR",
        help="train into this folder instead of the file's results_dir (e.g. a fresh one)",
    )
    p.add_argument("--dry-run", action="store_true", help="list the runs and stop")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(run=_run_sweep)


def _run_sweep(args) -> int:
    import dataclasses

    from rl.sweep import SweepConfig, run_sweep
    from rl.train import RESULT_FILE

    sweep = SweepConfig.from_yaml(args.config)
    if args.workers is not None:
        if args.workers < 1:
            raise UsageError(f"--workers {args.workers} must be at least 1")
        sweep = dataclasses.replace(sweep, workers=args.workers)
    if args.results_dir is not None:
        sweep = dataclasses.replace(sweep, results_dir=args.results_dir)
    try:
        sweep = sweep.subset(rewards=args.rewards, seeds=args.seeds)
    except ValueError as exc:
        raise UsageError(f"{args.config}: {exc}") from None
    if args.dry_run:
        runs = sweep.runs()
        done = sum((c.path / RESULT_FILE).is_file() for c in runs)
        for c in runs:
            mark = "done" if (c.path / RESULT_FILE).is_file() else "todo"
            print(f"{mark}  {c.path}")
        print(f"{len(runs)} runs, {done} finished, {len(runs) - done} to train")
        return 0
    report = run_sweep(sweep, dask_address=args.dask, progress=not args.no_progress)
    print(
        f"sweep {args.config}: {len(report.finished)} trained, {len(report.skipped)} already "
        f"finished, {len(report.failed)} failed"
    )
    for path, message in report.failed.items():
        print(f"  failed: {path}: {message.strip().splitlines()[-1]}", file=sys.stderr)
    if report.skipped and not report.finished and not report.failed:
        print(
            f"  every run is already finished in {sweep.results_dir}; to train them again, "
            "give --results-dir with a fresh folder"
        )
    return 0 if report.ok else 1


# -- table ----------------------------------------------------------------------------
def _add_table(sub) -> None:
    p = sub.add_parser("table", help="Markdown table and plots", description=_doc("table"))
    p.add_argument("results_dir", metavar="RESULTS_DIR")
    p.add_argument("--out", help="output folder (default RESULTS_DIR)")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--rollouts", action="store_true", help="also draw the best run of each reward")
    p.add_argument(
        "--rewards", nargs="+", metavar="LABEL", help="only these rows (e.g. suple-dataset+cap)"
    )
    p.set_defaults(run=_run_table)


def _run_table(args) -> int:
    from rl.table import write_table

    if args.rollouts:
        from rl.algorithms import one_thread

        one_thread()
    written = write_table(
        args.results_dir,
        args.out,
        plots=not args.no_plots,
        rollouts=args.rollouts,
        rewards=args.rewards,
    )
    print(written["table"], end="")
    for path in written["files"]:
        print(f"wrote {path}")
    if written["skipped"]:
        # One line, not one per run: on a clone no run has its checkpoints (they stay out of git).
        print(
            f"not drawn: {len(written['skipped'])} run(s) have no checkpoint on this machine "
            f"(first: {written['skipped'][0]}); train them here to draw them"
        )
    return 0


def _doc(name: str) -> str:
    docs = {
        "train": "Train SAC on a swing-up task with one reward (rl.train).",
        "evaluate": "The paper's test error of a run's saved models, again (rl.evaluate).",
        "sweep": "Systems x rewards x seeds through a process pool or Dask (rl.sweep).",
        "table": "Markdown table and learning curves of a sweep's finished runs (rl.table).",
        "rollout": "A model's first test trajectory: frames, distance, tip height (rl.rollout).",
    }
    return docs[name]


#: Builders of the subcommands, in help order.
SUBCOMMANDS = (_add_train, _add_evaluate, _add_rollout, _add_sweep, _add_table)


def build_parser() -> argparse.ArgumentParser:
    """The ``suple`` argument parser."""
    parser = OneLineParser(
        prog="suple", description="SuPLE rewards for SAC: train, evaluate, draw, sweep, tabulate."
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``suple`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success, 2 for a bad command line, 1 when the library refuses
        the input (or a sweep run failed), 130 when interrupted.
    """
    return run_command(build_parser(), argv, expected=(ValueError, OSError, ImportError))


if __name__ == "__main__":
    sys.exit(main())
