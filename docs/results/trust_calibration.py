"""Calibration of the trust measures and the trust-aware rewards on the rest-start datasets.

For each built-in rest-start dataset, at the RL horizon of its system:

1. **Calibration** (:func:`lyapest.trust.trusted_spectrum`): fit on 80% of
   the episodes; at 1000 held-out recorded states and at 2000 states drawn
   uniformly from the reward grid's box, Spearman of each reliability measure
   against the actual error ``|sample SuPLE - model SuPLE|``.
2. **Rewards** (:func:`rl.trust_rewards.trust_transform`): the dataset
   landscape of the whole recording on a grid (101² for the pendulum and
   cart-pole, 13⁴ and 11⁴ for the double pendulums: the reward grids 201² and
   31⁴ cost 41 minutes a landscape here) and the model's on the same grid;
   per option, the largest value outside coverage over the model's value at
   upright, and Spearman against the model inside coverage, outside and over
   the whole grid.

    PYTHONPATH=. .venv/bin/python docs/results/trust_calibration.py [name ...]

Prints Markdown tables and writes ``docs/results/trust_calibration.json``.
About 12 CPU-minutes for all four datasets (2 shared cores).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

import rl.tasks
from lyapest.conventions import seconds_to_steps
from lyapest.datasets import load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from lyapest.trust import trusted_spectrum
from rl.algorithms import one_thread
from rl.landscape_cache import (
    cached_dataset_landscape,
    cached_model_landscape,
    grid_box,
    sample_estimator_params,
)
from rl.trust_rewards import TRUST_OPTIONS, grid_coverage_ratio, trust_transform

#: The RL horizon of each system (docs/results/sweep_*.yaml) and the grid measured here.
CASES = {
    "pendulum-rest": ("pendulum", 1.0, 101),
    "cartpole-rest": ("cartpole", 2.0, 101),
    "double_pendulum-rest": ("double_pendulum", 1.0, 13),
    "fully_actuated_double_pendulum-rest": ("fully_actuated_double_pendulum", 1.0, 11),
}
N_HELD_OUT, N_BOX, N_BOOTSTRAP, SEED = 1000, 2000, 3, 0
OUT = Path(__file__).with_name("trust_calibration.json")


def rho(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation (nan for fewer than three points or a constant)."""
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(spearmanr(a, b).statistic)


def calibrate(system, dataset, horizon: int, grid: int) -> dict:
    """Spearman of every measure against |sample - model| at held-out and box states."""
    rng = np.random.default_rng(SEED)
    order = rng.permutation(dataset.n_episodes)
    n_test = dataset.n_episodes // 5
    train, test = dataset.subset(np.sort(order[n_test:])), dataset.subset(np.sort(order[:n_test]))
    est = SampleLyapunov(**sample_estimator_params(None, horizon)).fit(train)
    model = ModelEstimator(system, horizon).fit()
    lo, hi = grid_box(system, grid)
    sets = {
        "held_out": test.states[np.sort(rng.choice(test.n_samples, N_HELD_OUT, replace=False))],
        "box": rng.uniform(lo, hi, (N_BOX, system.state_dim)),
    }
    out = {}
    for name, states in sets.items():
        trusted = trusted_spectrum(est, train, states, n_bootstrap=N_BOOTSTRAP, seed=SEED)
        error = np.abs(trusted.suple - suple(model.spectrum(states)))
        out[name] = {
            "n_states": int(states.shape[0]),
            "covered_fraction": float(trusted.covered.mean()),
            "median_error": float(np.median(error)),
            "spearman": {m: rho(v, error) for m, v in trusted.measures.items()},
        }
    return out


def rewards(system, dataset, horizon: int, grid: int, cache: str) -> dict:
    """Per trust option: outside maximum over upright, Spearman against the model."""
    params = sample_estimator_params(None, horizon)
    data = cached_dataset_landscape(system, dataset, horizon, grid, cache_dir=cache)
    model = cached_model_landscape(system, horizon, grid, cache_dir=cache).suple
    k = SampleLyapunov(**params).fit(dataset).maps_.n_neighbors_
    ratio = grid_coverage_ratio(data, dataset, k, cache_dir=cache)
    inside = ratio <= 1.0
    upright = float(suple(ModelEstimator(system, horizon).fit().spectrum(system.upright)))
    out = {"upright_model": upright, "covered_fraction": float(inside.mean()), "options": {}}
    for trust in TRUST_OPTIONS:
        v = trust_transform(data.suple, ratio, trust)
        out["options"][trust] = {
            "max_outside_over_upright": float(v[~inside].max() / upright)
            if (~inside).any()
            else float("nan"),
            "spearman_inside": rho(v[inside], model[inside]),
            "spearman_outside": rho(v[~inside], model[~inside]),
            "spearman_all": rho(v.ravel(), model.ravel()),
        }
    return out


def main(names: list[str]) -> None:
    """Measure the named datasets (all four by default) and print the tables."""
    one_thread()
    results = json.loads(OUT.read_text()) if OUT.exists() else {}
    with tempfile.TemporaryDirectory(prefix="trust-") as cache:
        for name in names or list(CASES):
            system_name, seconds, grid = CASES[name]
            t0 = time.perf_counter()
            system = gym.make(rl.tasks.get(system_name).env_id).unwrapped.system
            dataset = load_builtin(name)
            horizon = seconds_to_steps(seconds, system.dt, exact=True)
            results[name] = {
                "horizon_seconds": seconds,
                "grid": grid,
                "calibration": calibrate(system, dataset, horizon, grid),
                "rewards": rewards(system, dataset, horizon, grid, cache),
            }
            results[name]["seconds"] = time.perf_counter() - t0
            print(f"{name}: {results[name]['seconds']:.0f} s", flush=True)
            OUT.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    print_tables(results)


def print_tables(results: dict) -> None:
    """The two Markdown tables of docs/rl.md."""
    measures = ("start_ratio", "path_ratio", "relative_residual", "radius", "bootstrap")
    print("\n| dataset | states | covered | median error | " + " | ".join(measures) + " |")
    print("|---|---|---|---|" + "---|" * len(measures))
    for name, r in results.items():
        for where, c in r["calibration"].items():
            cells = " | ".join(f"{c['spearman'][m]:.2f}" for m in measures)
            print(
                f"| {name} | {where} ({c['n_states']}) | {c['covered_fraction']:.0%} | "
                f"{c['median_error']:.2f} | {cells} |"
            )
    print(
        "\n| dataset (grid) | upright | covered | trust | max outside / upright | "
        "Spearman inside | outside | all |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, r in results.items():
        w = r["rewards"]
        for trust, o in w["options"].items():
            print(
                f"| {name} ({r['grid']}) | {w['upright_model']:.2f} | {w['covered_fraction']:.1%} "
                f"| {trust} | {o['max_outside_over_upright']:.2f} | {o['spearman_inside']:.3f} "
                f"| {o['spearman_outside']:.3f} | {o['spearman_all']:.3f} |"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
