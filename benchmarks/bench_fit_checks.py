"""What the checks at fit guard against, and discrete actions before and after (issue 18).

Two measurements, all in this run (about a minute on one core):

1. Coordinate traps, pendulum at gymnasium Pendulum-v1's step (dt = 0.05 s,
   2 RK4 substeps), 200 episodes x 100 steps from uniform random states with
   Ornstein–Uhlenbeck torques: SuPLE over 1 s at four states from the model,
   from the data with the period declared, without it, and with the angle given
   as (cos θ, sin θ) (the last two fitted with ``check_coordinates="ignore"``),
   with the degenerate fraction of each fit and what the check says.
2. Discrete actions, Acrobot-v1's step (``double_pendulum``, dt = 0.2 s, one
   RK4 step) with a random torque in {-1, 0, 1} at every step, 150 episodes x
   200 steps, three data seeds: the degenerate fraction of the fits along the
   data and at 300 held-out states, and the Spearman correlation of SuPLE over
   2 s with ``model_spectrum`` there, fitted as continuous (the behaviour
   before) and as discrete (``action_kind="auto"``), with fit times.

Run:  .venv/bin/python benchmarks/bench_fit_checks.py
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.stats import spearmanr

from lyapest import SampleLyapunov, TrajectoryDataset, model_spectrum, record, suple, systems
from lyapest.coordinate_checks import find_coordinate_issues


def coordinate_traps() -> None:
    pend = systems.get("pendulum", dt=0.05, substeps=2)
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 200), rng.uniform(-8, 8, 200)])
    ds = record(pend, starts, 100, seed=1)
    horizon = 20
    q = np.array([[np.pi - 0.05, 0.0], [-np.pi + 0.05, 0.0], [np.pi - 0.3, 0.5], [1.0, 0.0]])
    no_period = TrajectoryDataset(ds.states, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids)
    theta = ds.states[:, 0]
    obs = np.column_stack([np.cos(theta), np.sin(theta), ds.states[:, 1]])
    cos_sin = TrajectoryDataset(obs, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids)
    q_obs = np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0]), q[:, 1]])
    print(f"1. pendulum dt={ds.dt}, {ds.n_samples} samples, SuPLE over {horizon * ds.dt:g} s")
    print("   states: " + ", ".join(f"({a:.2f}, {b:.1f})" for a, b in q))
    print(f"   {'model':<22}" + "".join(f"{v:9.2f}" for v in suple(model_spectrum(pend, q, 20))))
    for label, data, queries in (
        ("data, periods given", ds, q),
        ("data, no period", no_period, q),
        ("data as (cos, sin, w)", cos_sin, q_obs),
    ):
        est = SampleLyapunov(horizon=horizon, check_coordinates="ignore", on_degenerate="ignore")
        est.fit(data)
        values = suple(est.spectrum(queries))
        kinds = [i.kind for i in find_coordinate_issues(data)] or ["none"]
        print(
            f"   {label:<22}"
            + "".join(f"{v:9.2f}" for v in values)
            + f"   degenerate {est.fit_diagnostics_.degenerate.mean():.1%}, check: {kinds}"
        )


def discrete_record(system, n_episodes, n_steps, seed, values=(-1.0, 0.0, 1.0)):
    """Episodes from uniform random starts, a fresh random action value at every step."""
    rng = np.random.default_rng(seed)
    hi = np.array([np.pi, 4.0, np.pi, 8.0])
    x = rng.uniform(-hi, hi, size=(n_episodes, 4))
    states = np.empty((n_steps + 1, n_episodes, 4))
    actions = rng.choice(values, size=(n_steps + 1, n_episodes, 1))
    for k in range(n_steps + 1):
        states[k] = x
        x = system.step(x, actions[k])
    return TrajectoryDataset(
        states.transpose(1, 0, 2).reshape(-1, 4),
        actions.transpose(1, 0, 2).reshape(-1, 1),
        dt=system.dt,
        episode_ids=np.repeat(np.arange(n_episodes), n_steps + 1),
        periods=system.periods,
    )


def discrete_actions() -> None:
    system = systems.get("double_pendulum", dt=0.2, substeps=1)
    held_out = discrete_record(system, 300, 5, seed=1).states[::6]
    horizon = 10
    model = suple(model_spectrum(system, held_out, horizon, action=np.zeros(1)))
    print(f"\n2. Acrobot-v1 step, torques {{-1, 0, 1}}, {held_out.shape[0]} held-out states")
    print(
        f"   {'seed':>4} {'kind':<11} {'degenerate along':>17} {'at states':>10} "
        f"{'Spearman':>9} {'fit + spectra':>14}"
    )
    for seed in (0, 2, 3):
        data = discrete_record(system, 150, 200, seed=seed)
        for kind in ("continuous", "auto"):
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                est = SampleLyapunov(horizon=horizon, action_kind=kind).fit(data)
                spectra, diag = est.spectrum(held_out, np.zeros(1), return_diagnostics=True)
            elapsed = time.perf_counter() - t0
            rho = spearmanr(suple(spectra), model).statistic
            print(
                f"   {seed:>4} {kind:<11} {est.fit_diagnostics_.degenerate.mean():>17.2%} "
                f"{diag.degenerate.mean():>10.2%} {rho:>9.3f} {elapsed:>12.1f} s"
            )


if __name__ == "__main__":
    coordinate_traps()
    discrete_actions()
