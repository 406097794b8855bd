r"""Tip heights of the trust-aware double-pendulum cells against the plain ones (issue 14).

For every finished run of the given cells, the final model's five test
trajectories from rest (:func:`rl.evaluate.evaluate_policy`, the table's
evaluation): the test error, which must equal the run's ``result.json`` and
the committed copy of it (a check that the right model was loaded), the
tip's highest point and its mean height over the last quarter of each
trajectory (2 m is upright, -2 m hanging).
Prints one markdown row per cell (mean ± std over runs × trajectories) and one
per run.

The checkpoints are not in git; they stay in the clones the sweeps ran from,
so each cell's runs are looked for under every ``--roots`` folder (the first
that holds a finished run of that seed wins):

    PYTHONPATH=$PWD .venv/bin/python docs/results/trust_tips.py \
        --roots /work/sweep3 /work/sweep5 /work/sweep6 /work/sweep7
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rl.algorithms import load_agent, one_thread
from rl.evaluate import evaluate_policy
from rl.runs import saved_models

RUNS = Path("docs/results/runs/physical_double_pendulum/double_pendulum")
CELLS = (
    "suple-dataset",
    "suple-dataset+cap",
    "suple-dataset+optimistic",
    "suple-online",
    "suple-online+cap",
    "suple-online+optimistic",
    "quadratic",
)


def find_run(roots: list[Path], cell: str, seed: int) -> Path | None:
    """The first finished run of ``cell``, seed ``seed``, under the roots."""
    for root in roots:
        run = root / RUNS / cell / f"seed{seed}"
        if (run / "result.json").exists() and (run / "checkpoints").is_dir():
            return run
    return None


def tips(run: Path) -> dict:
    """Test error and tip heights of a run's final model, checked against its result."""
    config, chosen = saved_models(run, "final")
    model = load_agent(config.algorithm, chosen["final"][1])
    ev = evaluate_policy(model, config.system, env_kwargs=config.env_kwargs())
    # The run's own record, and the committed copy of it (the table's row) where there is one.
    records = [run / "result.json", RUNS / run.parent.name / run.name / "result.json"]
    for record in filter(Path.exists, records):
        recorded = json.loads(record.read_text())["final"]["test_error"]
        if not np.isclose(ev.test_error, recorded, rtol=1e-6, atol=1e-9):
            raise RuntimeError(f"{run}: test error {ev.test_error}, {recorded} in {record}")
    return {
        "test_error": ev.test_error,
        "success": int(ev.success.sum()),
        "tip_max": ev.tip_max,
        "tip_last_quarter": ev.tip_last_quarter,
    }


def main(argv=None) -> None:
    """Print the cells' and the runs' rows."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--roots", nargs="+", type=Path, required=True)
    p.add_argument("--cells", nargs="+", default=list(CELLS))
    args = p.parse_args(argv)
    one_thread()
    print("| reward | runs | test error (rad) | success | tip max (m) | tip, last quarter (m) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    per_run = []
    for cell in args.cells:
        found = [(s, find_run(args.roots, cell, s)) for s in range(3)]
        rows = [(s, run, tips(run)) for s, run in found if run is not None]
        if not rows:
            continue
        top = np.concatenate([r["tip_max"] for _, _, r in rows])
        last = np.concatenate([r["tip_last_quarter"] for _, _, r in rows])
        print(
            f"| {cell} | {len(rows)} | {np.mean([r['test_error'] for _, _, r in rows]):.3f} | "
            f"{sum(r['success'] for _, _, r in rows)}/{5 * len(rows)} | "
            f"{top.mean():.2f} ± {top.std():.2f} | {last.mean():.2f} ± {last.std():.2f} |"
        )
        per_run += [(cell, s, run, r) for s, run, r in rows]
    print()
    for cell, seed, run, r in per_run:
        print(
            f"{cell} seed {seed} ({run.parents[6]}): test error {r['test_error']:.3f}, tip max "
            f"{r['tip_max'].max():.2f} m, last quarter {r['tip_last_quarter'].mean():.2f} m"
        )


if __name__ == "__main__":
    main()
