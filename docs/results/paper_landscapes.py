"""Our paper-profile SuPLE landscapes against the authors' precomputed ones.

The authors ship their landscapes (GitHub ``phunguyen1195/TruncLE``,
``Precal_le/precal_<system>_0.001_400.npy`` and ``..._points_...npy``): the
truncated spectra in bits/s at 41 x 41 points, of the free dynamics over
0.4 s (RK4, 1-ms steps). This script computes ours at the same points with
the profile's landscape system (``rl.tasks``: ``paper``) and prints the
Spearman correlation of SuPLE and the largest difference. Their loop takes
399 steps and divides by 400 (``f_t`` in ``Precal_scripts/precal_*.py``);
we take 400.

    .venv/bin/python docs/results/paper_landscapes.py PATH/TO/Precal_le

The double pendulum's file (``precal_dp_40_200_0.01_full.npy``, 41^4 points)
is not in the stored copy of their repository this was run against, so only
the pendulum and the cart-pole are compared. A few seconds on one core.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from lyapest.model import model_spectrum
from lyapest.spectrum import suple
from rl.tasks import get as get_task

FILES = {
    "pendulum": ("precal_pendulum_0.001_400.npy", "precal_pendulum_points_0.001_400.npy"),
    "cartpole": ("precal_cartpole_0.001_400.npy", "precal_cartpole_points_0.001_400.npy"),
}


def ours_at(name: str, points: np.ndarray) -> np.ndarray:
    """Our SuPLE in bits/s at their points (their angles and cart axis mapped to ours)."""
    profile = get_task(name).profile("paper")
    system = profile.landscape_system()
    if name == "cartpole":  # theirs: theta = 0 upright, the cart axis reversed
        points = np.column_stack(
            [-points[:, 0], -points[:, 1], points[:, 2] + np.pi, points[:, 3]]
        )
    horizon = round(profile.lyapunov.horizon_seconds / system.dt)
    return suple(model_spectrum(system, points.astype(float), horizon=horizon, base=2))


def main(folder: Path) -> None:
    """Print one Markdown row per system."""
    print("| system | points | Spearman (SuPLE) | max abs difference (bits/s) |")
    print("| --- | ---: | ---: | ---: |")
    for name, (values, points) in FILES.items():
        le = np.load(folder / values)
        pts = np.load(folder / points)
        theirs = np.where(le > 0, le, 0.0).sum(axis=1)
        ours = ours_at(name, pts)
        rho = spearmanr(ours, theirs).statistic
        print(f"| {name} | {len(pts)} | {rho:.4f} | {np.abs(ours - theirs).max():.3f} |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: paper_landscapes.py PATH/TO/Precal_le (the authors' folder)")
    main(Path(sys.argv[1]))
