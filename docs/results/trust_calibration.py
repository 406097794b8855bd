"""Calibration of the trust measures and the trust-aware rewards on the rest-start datasets.

For each built-in rest-start dataset, at the RL horizon of its system, and
for the authors' datasets (``-paper``: their resets, their step maps; the
``paper`` profile's horizons, 0.4 s and 2 s):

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
   the whole grid; and where the bound comes from: the covered maximum, the
   data's value at upright where upright is covered (the bound of
   :func:`rl.trust_rewards.trust_transform` with ``goal``), the model's
   maximum over the grid and outside coverage, and ``cap`` without the goal
   bound (the covered maximum alone).

    PYTHONPATH=. .venv/bin/python docs/results/trust_calibration.py [--rewards] [name ...]

``--rewards`` keeps the stored calibration of step 1 (it does not depend on
the ``trust`` options) and remeasures step 2 only. Prints Markdown tables and
writes ``docs/results/trust_calibration.json``. About 12 CPU-minutes for the
four rest-start datasets and 10 for the three ``-paper`` ones (2 shared cores).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

import rl.tasks
from lyapest.conventions import seconds_to_steps
from lyapest.datasets import load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.landscape import data_estimator_params
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from lyapest.trust import trusted_spectrum
from rl.algorithms import one_thread
from rl.landscape_cache import (
    cached_dataset_landscape,
    cached_model_landscape,
    grid_box,
)
from rl.trust_rewards import TRUST_OPTIONS, goal_node, grid_coverage_ratio, trust_transform

#: The paper profile's double-pendulum grid (41 points there) at 11 points.
PAPER_DP_GRID = "11,theta1_dot=-4:4,theta2_dot=-4:4"
#: Task, profile, the RL horizon (docs/results/sweep_*.yaml; the paper profile's
#: own) and the grid measured here (the paper's double pendulum: its rate ranges).
CASES = {
    "pendulum-rest": ("pendulum", "physical", 1.0, 101),
    "cartpole-rest": ("cartpole", "physical", 2.0, 101),
    "double_pendulum-rest": ("double_pendulum", "elbow", 1.0, 13),
    "fully_actuated_double_pendulum-rest": ("fully_actuated_double_pendulum", "physical", 1.0, 11),
    "pendulum-paper": ("pendulum", "paper", 0.4, 41),
    "cartpole-paper": ("cartpole", "paper", 0.4, 41),
    "double_pendulum-paper": ("double_pendulum", "paper", 2.0, PAPER_DP_GRID),
}
N_HELD_OUT, N_BOX, N_BOOTSTRAP, SEED = 1000, 2000, 3, 0
OUT = Path(__file__).with_name("trust_calibration.json")


def rho(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation (nan for fewer than three points or a constant)."""
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(spearmanr(a, b).statistic)


def calibrate(system, model_system, dataset, horizon: int, grid) -> dict:
    """Spearman of every measure against |sample - model| at held-out and box states."""
    rng = np.random.default_rng(SEED)
    order = rng.permutation(dataset.n_episodes)
    n_test = dataset.n_episodes // 5
    train, test = dataset.subset(np.sort(order[n_test:])), dataset.subset(np.sort(order[:n_test]))
    est = SampleLyapunov(**data_estimator_params(None, horizon)).fit(train)
    model = ModelEstimator(model_system, horizon).fit()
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


def rewards(system, model_system, dataset, horizon: int, grid, cache: str) -> dict:
    """Per trust option: outside maximum over upright, Spearman against the model."""
    params = data_estimator_params(None, horizon)
    data = cached_dataset_landscape(system, dataset, horizon, grid, cache_dir=cache)
    model = cached_model_landscape(model_system, horizon, grid, cache_dir=cache).suple
    k = SampleLyapunov(**params).fit(dataset).maps_.n_neighbors_
    ratio = grid_coverage_ratio(data, dataset, k, cache_dir=cache)
    inside = ratio <= 1.0
    goal = goal_node(data, system.upright, system.periods)
    upright = float(suple(ModelEstimator(model_system, horizon).fit().spectrum(system.upright)))

    def largest_outside(v: np.ndarray) -> float:
        return float(v[~inside].max() / upright) if (~inside).any() else float("nan")

    out = {
        "upright_model": upright,
        "covered_fraction": float(inside.mean()),
        "covered_max_over_upright": float(data.suple[inside].max() / upright),
        "goal_ratio": float(ratio[goal]),
        "goal_data_over_upright": float(data.suple[goal] / upright),
        "model_max_over_upright": float(model.max() / upright),
        "model_max_outside_over_upright": largest_outside(model),
        "cap_without_goal_over_upright": largest_outside(
            trust_transform(data.suple, ratio, "cap")
        ),
        "options": {},
    }
    for trust in TRUST_OPTIONS:
        v = trust_transform(data.suple, ratio, trust, goal=goal)
        out["options"][trust] = {
            "max_outside_over_upright": largest_outside(v),
            "spearman_inside": rho(v[inside], model[inside]),
            "spearman_outside": rho(v[~inside], model[~inside]),
            "spearman_all": rho(v.ravel(), model.ravel()),
        }
    return out


def main(args: list[str]) -> None:
    """Measure the named datasets (all by default) and print the tables."""
    one_thread()
    keep_calibration = "--rewards" in args
    names = [a for a in args if a != "--rewards"] or list(CASES)
    results = json.loads(OUT.read_text()) if OUT.exists() else {}
    with tempfile.TemporaryDirectory(prefix="trust-") as cache:
        for name in names:
            task, profile_name, seconds, grid = CASES[name]
            t0 = time.perf_counter()
            profile = rl.tasks.get(task).profile(profile_name)
            system = profile.make_system()
            model_system = profile.landscape_system(system)
            dataset = load_builtin(name)
            horizon = seconds_to_steps(seconds, system.dt, exact=True)
            stored = results.get(name, {}).get("calibration")
            if not (keep_calibration and stored):
                stored = calibrate(system, model_system, dataset, horizon, grid)
            results[name] = {
                "profile": profile_name,
                "horizon_seconds": seconds,
                "grid": grid,
                "calibration": stored,
                "rewards": rewards(system, model_system, dataset, horizon, grid, cache),
            }
            results[name]["seconds"] = time.perf_counter() - t0
            print(f"{name}: {results[name]['seconds']:.0f} s", flush=True)
            OUT.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    print_tables(results)


def _cell(x: float, digits: int) -> str:
    return "—" if np.isnan(x) else f"{x:.{digits}f}"


def _grid_label(name: str) -> str:
    """``101²``, ``13⁴``: points per varied coordinate, and how many are varied."""
    task, profile, _, grid = CASES[name]
    system = rl.tasks.get(task).profile(profile).make_system()
    varied = len(set(system.state_names) - set(system.facts.invariant_coordinates))
    return f"{str(grid).split(',')[0]}{'²' if varied == 2 else '⁴'}"


def print_tables(results: dict) -> None:
    """The three Markdown tables of docs/rl.md, in the order of :data:`CASES`."""
    names = [n for n in CASES if n in results]
    measures = ("start_ratio", "path_ratio", "relative_residual", "radius", "bootstrap")
    print(
        "\n| dataset | states | covered | median error (nat/s) | "
        + " | ".join(f"`{m}`" for m in measures)
        + " |"
    )
    print("| --- | --- | ---: | ---: |" + " ---: |" * len(measures))
    for name in names:
        for where in ("held_out", "box"):
            c = results[name]["calibration"][where]
            cells = " | ".join(_cell(c["spearman"][m], 2) for m in measures)
            label = "held-out" if where == "held_out" else "box"
            print(
                f"| `{name}` | {label} ({c['n_states']}) | {c['covered_fraction']:.0%} | "
                f"{c['median_error']:.2f} | {cells} |"
            )
    print(
        "\n| dataset (grid) | model upright (nat/s) | grid covered | `trust` | "
        "max outside / upright | Spearman inside | outside | whole grid |"
    )
    print("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    for name in names:
        w = results[name]["rewards"]
        for k, trust in enumerate(TRUST_OPTIONS):
            o = w["options"][trust]
            label = f"`{name}` ({_grid_label(name)})" if k == 0 else ""
            print(
                f"| {label} | {w['upright_model']:.2f} | {w['covered_fraction']:.1%} "
                f"| `{trust}` | {_cell(o['max_outside_over_upright'], 2)} "
                f"| {_cell(o['spearman_inside'], 3)} | {_cell(o['spearman_outside'], 3)} "
                f"| {_cell(o['spearman_all'], 3)} |"
            )
    print(
        "\n| dataset | covered max / upright | upright's coverage ratio | data at upright "
        "/ upright | model max / upright: grid | outside | `cap` without goal | `cap` |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in names:
        w = results[name]["rewards"]
        print(
            f"| `{name}` | {w['covered_max_over_upright']:.2f} | {w['goal_ratio']:.2f} "
            f"| {w['goal_data_over_upright']:.2f} | {w['model_max_over_upright']:.2f} "
            f"| {_cell(w['model_max_outside_over_upright'], 2)} "
            f"| {_cell(w['cap_without_goal_over_upright'], 3)} "
            f"| {_cell(w['options']['cap']['max_outside_over_upright'], 3)} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
