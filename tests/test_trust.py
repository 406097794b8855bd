"""The trust-aware spectrum: its measures rank the actual error (against the model)."""

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import systems
from lyapest.datasets import SUBSTEPS, load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from lyapest.trust import TRUST_MEASURES, trusted_spectrum

HORIZON = 10  # 1 s of the pendulum's 0.1 s step, the RL horizon


@pytest.fixture(scope="module")
def pendulum():
    system = systems.get("pendulum", dt=0.1, substeps=SUBSTEPS)
    data = load_builtin("pendulum-rest")
    est = SampleLyapunov(horizon=HORIZON, on_degenerate="ignore").fit(data)
    return system, data, est


def test_measures_rank_the_error_against_the_model(pendulum):
    # 300 seeded states of the reward grid's box (10% of them covered): the
    # measured Spearman against |sample - model| is start_ratio 0.85,
    # path_ratio 0.89 (docs/results/trust_calibration.py on 2000 states: 0.80,
    # 0.84); held at 0.75 for a margin.
    system, data, est = pendulum
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(0, 2 * np.pi, 300), rng.uniform(-8, 8, 300)])
    trusted = trusted_spectrum(est, data, states)
    error = np.abs(trusted.suple - suple(ModelEstimator(system, HORIZON).fit().spectrum(states)))
    assert set(trusted.measures) == set(TRUST_MEASURES) - {"bootstrap"}
    for name in ("start_ratio", "path_ratio"):
        assert spearmanr(trusted.measures[name], error).statistic > 0.75, name
    # Covered states carry tiny errors (measured at most 3.4e-5 nat/s), the
    # others large ones (median 0.096 nat/s).
    assert error[trusted.covered].max() < 1e-3
    assert np.median(error[~trusted.covered]) > 0.05


def test_bootstrap_spread_is_small_in_the_data_and_large_outside(pendulum):
    _, data, est = pendulum
    states = np.array([[0.0, 0.0], [np.pi, 6.0]])  # rest (covered), fast upright (not)
    trusted = trusted_spectrum(est, data, states, n_bootstrap=3, seed=1)
    assert trusted.covered.tolist() == [True, False]
    spread = trusted.measures["bootstrap"]
    # Measured: 5e-8 nat/s at rest, 22.7 nat/s upright and fast.
    assert spread[0] < 1e-3 and spread[1] > 1.0


def test_bad_bootstrap_counts_raise(pendulum):
    _, data, est = pendulum
    with pytest.raises(ValueError, match="n_bootstrap=-1"):
        trusted_spectrum(est, data, [[0.0, 0.0]], n_bootstrap=-1)
    with pytest.raises(ValueError, match="at least 4 episodes"):
        trusted_spectrum(est, data.subset([0, 1]), [[0.0, 0.0]], n_bootstrap=2)
