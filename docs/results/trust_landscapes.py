"""Pictures of the trust-aware dataset SuPLE next to the model's and today's.

For the elbow-only double pendulum (the angles plane at zero velocities, and
the first link's angle and rate), the fully actuated one (the rates plane at
upright: its rest-start data cover every angles plane), and the cart-pole
(pole angle and rate, the cart at rest), at the RL horizons (1 s, 2 s), from
the built-in rest-start recordings: the model's SuPLE, today's
dataset SuPLE (``trust="none"``), and ``trust="cap"`` and
``trust="optimistic"``, on one colour scale (clipped at 1.5 times the model's
upright value: today's spikes go far beyond it); the white line is the
coverage boundary (ratio 1).

    PYTHONPATH=. .venv/bin/python docs/results/trust_landscapes.py [system ...]

Writes ``docs/results/trust/<system>_trust_landscapes.png``, about 3 CPU-minutes
a system.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lyapest.compare import Coverage
from lyapest.conventions import seconds_to_steps
from lyapest.datasets import load_builtin
from lyapest.landscape import compute_landscape, data_estimator_params
from lyapest.model import model_spectrum
from lyapest.plotting.landscapes import coordinate_label, save_figure
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from rl import tasks
from rl.algorithms import one_thread
from rl.trust_rewards import goal_node, trust_transform

CASES = {
    "double_pendulum": (1.0, (("theta1", "theta2"), ("theta1", "theta1_dot")), 61),
    "fully_actuated_double_pendulum": (1.0, (("theta1_dot", "theta2_dot"),), 61),
    "cartpole": (2.0, (("theta", "theta_dot"),), 61),
}
SHOWN = ("none", "cap", "optimistic")
OUT = Path(__file__).with_name("trust")


def main(names: list[str]) -> None:
    """Draw one figure per named system (all by default), a row of four panels per plane."""
    one_thread()
    OUT.mkdir(exist_ok=True)
    for name in names or list(CASES):
        seconds, pairs, n = CASES[name]
        system = tasks.get(name).make_system()
        data = load_builtin(f"{name}-rest")
        horizon = seconds_to_steps(seconds, system.dt, exact=True)
        est = SampleLyapunov(**data_estimator_params(None, horizon)).fit(data)
        fig, rows = plt.subplots(
            len(pairs),
            1 + len(SHOWN),
            figsize=(4.0 * (1 + len(SHOWN)), 3.6 * len(pairs)),
            squeeze=False,
            layout="constrained",
        )
        # One colour scale: 1.5 times the model's upright value.
        vmax = 1.5 * float(suple(model_spectrum(system, system.upright, horizon)))
        for pair, axes in zip(pairs, rows, strict=True):
            mesh = draw_plane(system, data, est, horizon, pair, n, axes, vmax)
        fig.colorbar(mesh, ax=rows, label="SuPLE (nat/s)", extend="max", shrink=0.8)
        fig.suptitle(
            f"{system.title}: SuPLE at {seconds:g} s from {name}-rest "
            "(white line: coverage boundary; +: upright)"
        )
        save_figure(fig, OUT / f"{name}_trust_landscapes.png")
        plt.close(fig)


def draw_plane(system, data, est, horizon, pair, n, axes, vmax):
    """The model's, today's and the trust-aware landscapes of one plane, one per axis."""
    model = compute_landscape(system, n, horizon, vary=pair)
    sample = compute_landscape(system, n, horizon, vary=pair, spectra=est)
    states = sample.states().reshape(-1, system.state_dim)
    ratio = Coverage(data, est.maps_.n_neighbors_).ratio(states).reshape(sample.shape)
    panels = {"model": model.suple}
    goal = goal_node(sample, system.upright, system.periods)
    panels |= {
        f"data, trust={t!r}": trust_transform(sample.suple, ratio, t, goal=goal) for t in SHOWN
    }
    x, y = model.axes
    for ax, (title, values) in zip(axes, panels.items(), strict=True):
        mesh = ax.pcolormesh(x, y, values.T, vmin=0, vmax=vmax, cmap="viridis", shading="auto")
        ax.contour(x, y, ratio.T, levels=[1.0], colors="white", linewidths=1.2)
        peak = float(values.max())
        ax.set(
            title=f"{title}\nlargest {peak:.1f} nat/s", xlabel=coordinate_label(system, pair[0])
        )
        ax.plot(*system.upright[list(model.dims)], "w+", ms=10)
    axes[0].set_ylabel(coordinate_label(system, pair[1]))
    print(
        f"{system.name} {pair}: model max {model.suple.max():.2f}, data max "
        f"{sample.suple.max():.2f}, covered {np.mean(ratio <= 1):.1%}, upright's ratio "
        f"{ratio[goal]:.2f}, data there {sample.suple[goal]:.2f}"
    )
    return mesh


if __name__ == "__main__":
    main(sys.argv[1:])
