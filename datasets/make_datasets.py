"""Regenerate the built-in datasets of ``datasets/`` from their recipes.

The recipes (system, start distribution, episodes, seed, exploration) live in
:data:`lyapest.datasets.BUILTIN`; this script records them, writes each file
with :func:`lyapest.datasets.save_compact` (float32, compressed, fixed
timestamps: the same data give the same bytes) and prints its size,
checksums and coverage, as ``datasets/README.md`` lists them.

Usage::

    python datasets/make_datasets.py                 # every file, into datasets/
    python datasets/make_datasets.py --only pendulum-rest
    python datasets/make_datasets.py --check         # regenerate in memory, compare
    python datasets/make_datasets.py --out /tmp/ds   # somewhere else

``--check`` writes nothing: it records every recipe again and says whether
the arrays are identical to the committed files' (their content sha256).
Recording is deterministic for a seed on one platform; the double
pendulum is chaotic, so another CPU or libm can change the last bits of its
trajectories, and the check then reports the largest difference.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from lyapest.compare import coverage_summary
from lyapest.dataset import TrajectoryDataset
from lyapest.datasets import (
    BUILTIN,
    builtin_names,
    content_digest,
    file_digest,
    load_builtin,
    recipe_meta,
    save_compact,
)

HERE = Path(__file__).resolve().parent


def _row(name: str, ds, path: Path | None) -> dict:
    entry = BUILTIN[name]
    cov = coverage_summary(entry.recipe.system, ds)
    row = {
        "name": name,
        "samples": ds.n_samples,
        "episodes": ds.n_episodes,
        "content_sha256": content_digest(ds),
        "e50": cov["energy_ratio"]["p50"],
        "e90": cov["energy_ratio"]["p90"],
        "e99": cov["energy_ratio"]["p99"],
        "emax": cov["energy_ratio"]["max"],
        "above": cov["fraction_above_upright_energy"],
        "dmin": cov["distance_to_upright"]["min"],
        "near": cov["fraction_near_upright"],
    }
    if path is not None:
        row["sha256"] = file_digest(path)
        row["bytes"] = path.stat().st_size
    return row


def _print(row: dict) -> None:
    size = f"{row['bytes'] / 1e6:.2f} MB" if "bytes" in row else ""
    print(
        f"{row['name']}: {row['samples']:,} samples, {row['episodes']} episodes {size}\n"
        f"  E/E_up median {row['e50']:.3f}, 90% {row['e90']:.3f}, 99% {row['e99']:.3f}, "
        f"max {row['emax']:.3f}; >= 0.9 E_up: {row['above']:.3f}; "
        f"min distance to upright {row['dmin']:.3f} rad; near upright {row['near']:.4f}\n"
        f"  sha256          {row.get('sha256', '')}\n"
        f"  content sha256  {row['content_sha256']}"
    )


def main(argv: list[str] | None = None) -> int:
    """Record the chosen datasets and write or check them; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", choices=builtin_names(), default=None)
    parser.add_argument("--out", type=Path, default=HERE, help="folder (default: datasets/)")
    parser.add_argument(
        "--check", action="store_true", help="compare with the files, write nothing"
    )
    args = parser.parse_args(argv)
    failures = 0
    for name in args.only or builtin_names():
        entry = BUILTIN[name]
        start = time.perf_counter()
        ds = entry.recipe.record()
        print(f"[{name}] {entry.recipe.describe()} ({time.perf_counter() - start:.1f} s)")
        if args.check:
            fresh = content_digest(_as_stored(ds))
            if fresh == entry.content_sha256:
                print("  identical to the recorded dataset")
                continue
            failures += 1
            committed = load_builtin(name, verify=False)
            diff = np.abs(_as_stored(ds).states - committed.states).max()
            print(f"  DIFFERS from the recorded dataset: largest state difference {diff:.3g}")
            continue
        path = args.out / entry.filename
        save_compact(ds, path, meta=recipe_meta(name))
        _print(_row(name, TrajectoryDataset.load(path), path))
    return 1 if failures else 0


def _as_stored(ds):
    """The dataset as its file holds it (float32 samples), for digests and differences."""
    return TrajectoryDataset(
        ds.states.astype(np.float32),
        ds.actions.astype(np.float32),
        dt=ds.dt,
        episode_ids=ds.episode_ids,
        state_names=ds.state_names,
        action_names=ds.action_names,
        periods=ds.periods,
    )


if __name__ == "__main__":
    sys.exit(main())
