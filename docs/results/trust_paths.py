"""Where the trust options' bound comes from: start and path coverage on a grid.

For one built-in dataset (``trust_calibration.CASES``), on the calibration's
grid: the dataset SuPLE with the path the local predictor followed from every
grid state, the model's SuPLE, and the coverage ratio of the start state and
the largest along the path. Prints where the covered maximum ``M`` lies and
what the model says there, the largest values outside coverage, and what a
cap by the path-covered states' maximum (start and whole path covered) would
pay outside coverage, with the change of the inside Spearman against the model.

    PYTHONPATH=.:docs/results .venv/bin/python docs/results/trust_paths.py NAME

About 5 CPU-minutes for ``fully_actuated_double_pendulum-rest``, 12 for
``double_pendulum-paper``, 1 for ``pendulum-rest`` (2 shared cores).
"""

from __future__ import annotations

import sys
import tempfile

import numpy as np
from scipy.stats import spearmanr
from trust_calibration import CASES

import rl.tasks
from lyapest.compare import Coverage
from lyapest.conventions import seconds_to_steps
from lyapest.datasets import load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.landscape import data_estimator_params
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from rl.algorithms import one_thread
from rl.landscape_cache import cached_model_landscape


def main(name: str) -> None:
    """Print the coverage facts of one dataset's grid."""
    one_thread()
    task, profile_name, seconds, grid = CASES[name]
    profile = rl.tasks.get(task).profile(profile_name)
    system = profile.make_system()
    model_system = profile.landscape_system(system)
    data = load_builtin(name)
    horizon = seconds_to_steps(seconds, system.dt, exact=True)
    with tempfile.TemporaryDirectory(prefix="trust-") as cache:
        model_land = cached_model_landscape(model_system, horizon, grid, cache_dir=cache)
    states = model_land.states().reshape(-1, system.state_dim)
    model = model_land.suple.ravel()
    est = SampleLyapunov(**data_estimator_params(None, horizon)).fit(data)
    coverage = Coverage(data, est.maps_.n_neighbors_)
    spectra, fits = est.spectrum(states, None, horizon, return_diagnostics=True)
    values = suple(spectra)
    start, path = coverage.ratio(states), coverage.largest_ratio(fits.path)
    upright = float(suple(ModelEstimator(model_system, horizon).fit().spectrum(system.upright)))
    inside, path_inside = start <= 1.0, path <= 1.0
    top = int(np.argmax(np.where(inside, values, -np.inf)))
    print(
        f"{name}: {inside.mean():.1%} of the grid covered, {path_inside.mean():.1%} with the path"
    )
    print(
        f"covered maximum M = {values[top]:.3f} nat/s ({values[top] / upright:.3f} x upright "
        f"{upright:.3f}) at {np.round(states[top], 2)}: model {model[top]:.3f}, start ratio "
        f"{start[top]:.2f}, path ratio {path[top]:.3g}"
    )
    out = ~inside
    if out.any():
        ratios = np.quantile(start[out], [0, 0.5, 1]).round(2)
        # On a face of the grid box: an end value of a coordinate that is not an angle.
        ends = [d for d in model_land.dims if system.periods[d] is None]
        lo, hi = states[:, ends].min(axis=0), states[:, ends].max(axis=0)
        face = np.any((states[:, ends] == lo) | (states[:, ends] == hi), axis=1)
        print(f"outside on a face of the grid box (rates, cart): {face[out].mean():.1%}")
        agree = np.median(values[out] / np.maximum(model[out], 1e-12))
        print(
            f"outside ({out.sum()}): start ratio min, median, max {ratios}; data / model median "
            f"{agree:.2f}; above upright: data {np.sum(values[out] > upright)}, model "
            f"{np.sum(model[out] > upright)}; model max {model[out].max() / upright:.3f} x upright"
        )
    above = inside & (values > upright)
    print(
        f"covered states paying more than upright: {above.sum()}; the model above upright at "
        f"{np.sum(above & (model > upright))}; the path leaving at {np.sum(above & ~path_inside)}"
    )
    top_path = values[path_inside].max()
    capped = np.where(inside & path_inside, values, np.minimum(values, top_path))
    change = (
        spearmanr(capped[inside], model[inside]).statistic
        - spearmanr(values[inside], model[inside]).statistic
    )
    print(
        f"cap by the path-covered maximum, {top_path / upright:.3f} x upright, wherever the start "
        f"or the path is uncovered: largest outside {capped[out].max() / upright:.3f}, anywhere "
        f"{capped.max() / upright:.3f} x upright; inside Spearman change {change:.1e}"
    )


if __name__ == "__main__":
    main(sys.argv[1])
