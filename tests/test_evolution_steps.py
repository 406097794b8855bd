"""choose_evolution_steps: about a fortieth of a mean period, and what it buys."""

import warnings

import numpy as np
import pytest

from lyapest import SampleLyapunov, TrajectoryDataset, systems
from lyapest.evolution_steps import choose_evolution_steps
from tests.systems.test_zoo_verdict import REFERENCES, zoo_series


def test_lorenz_and_a_map():
    lorenz = systems.get("lorenz")  # dt = 0.01: z's mean period is 77 samples
    x = lorenz.rollout(lorenz.typical_state, n_steps=5000)
    ds = TrajectoryDataset(x, dt=lorenz.dt)
    assert choose_evolution_steps(ds) == 2
    henon = systems.get("henon")
    h = henon.rollout(henon.typical_state, n_steps=2000)
    assert choose_evolution_steps(TrajectoryDataset(h, dt=1.0)) == 1


def test_horizon_gets_a_divisor():
    t = np.arange(4000)
    x = np.c_[np.sin(2 * np.pi * t / 280), np.cos(2 * np.pi * t / 280)]  # period 280: 7 steps
    ds = TrajectoryDataset(x, dt=1.0)
    assert choose_evolution_steps(ds) == 7
    assert choose_evolution_steps(ds, horizon=20) == 5
    assert choose_evolution_steps(ds, horizon=21) == 7


def test_periodic_coordinates_are_unwrapped():
    """A rotating angle wrapped to [-pi, pi) jumps once per turn; unwrapped it is a ramp."""
    t = np.arange(4000)
    angle = 0.02 * t  # one turn per 314 samples
    rate = 1 + 0.5 * np.sin(2 * np.pi * t / 400)  # period 400: 10 steps
    x = np.c_[np.mod(angle + np.pi, 2 * np.pi) - np.pi, rate]
    ds = TrajectoryDataset(x, dt=1.0, periods=[2 * np.pi, None])
    assert choose_evolution_steps(ds) == 10


def test_bad_input():
    with pytest.raises(ValueError, match="expected a TrajectoryDataset"):
        choose_evolution_steps(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="every state coordinate is constant"):
        choose_evolution_steps(TrajectoryDataset(np.ones((50, 2)), dt=1.0))


def test_finely_sampled_flow_is_measured_better():
    """Chen's flow at 200 points per mean period (N = 5000): one-step maps -89 %, 5 steps -33 %.

    At the rule's neighbour count; ``n_neighbors="auto"`` (the default) also mends
    the one-step maps here (-5 %).
    """
    ds = zoo_series("chen", n=5000, rate=200.0)
    ref = REFERENCES["chen"]
    steps = choose_evolution_steps(ds, horizon=20)
    assert steps == 5
    errors = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in (1, steps):
            est = SampleLyapunov(
                evolution_steps=k, random_state=0, checks="fast", n_neighbors=None
            ).fit(ds)
            errors.append(abs(est.global_spectrum().exponents[0] / ref["exponents"][0] - 1))
    assert errors[1] < 0.5 * errors[0], errors
