"""The estimator protocol: the model and the data as estimators, and the one landscape builder."""

from __future__ import annotations

import concurrent.futures
import math
import pickle

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import SampleLyapunov, model_spectrum, systems
from lyapest.datasets import record_exploration
from lyapest.estimator import ModelEstimator, SpectrumDiagnostics, SpectrumEstimator
from lyapest.landscape import compute_landscape, landscape_dask, pairwise_landscapes

PEND = systems.get("pendulum", dt=0.1, substeps=10)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 60), rng.uniform(-8, 8, 60)])
    return record_exploration(PEND, starts, 60, max_action=1.25, seed=1)


@pytest.fixture(scope="module")
def sample(data):
    return SampleLyapunov(horizon=4, on_degenerate="ignore").fit(data)


def test_both_estimators_follow_the_protocol(sample):
    assert isinstance(ModelEstimator(PEND).fit(), SpectrumEstimator)
    assert isinstance(sample, SpectrumEstimator)
    assert not isinstance(PEND, SpectrumEstimator)


def test_model_estimator_is_model_spectrum():
    states = np.random.default_rng(1).uniform(-3, 3, (50, 2))
    est = ModelEstimator(PEND, 4).fit()
    np.testing.assert_array_equal(est.spectrum(states), model_spectrum(PEND, states, 4))
    np.testing.assert_array_equal(
        ModelEstimator(PEND, base=2.0).fit().spectrum(states, horizon=4),
        model_spectrum(PEND, states, 4, base=2.0),
    )
    lam, diag = est.spectrum(states, return_diagnostics=True)
    assert diag.path is None and not diag.degenerate.any() and lam.shape == (50, 2)
    # The default horizon is the system's (0.4 s: 4 steps of 0.1 s).
    np.testing.assert_array_equal(ModelEstimator(PEND).fit().spectrum(states), lam)


def test_model_estimator_fit_checks_the_dataset(data):
    assert ModelEstimator(PEND).fit(data).dt_ == pytest.approx(0.1)
    with pytest.raises(ValueError, match="recorded every 0.1 s.*dt=0.05"):
        ModelEstimator(systems.get("pendulum", dt=0.05)).fit(data)
    with pytest.raises(ValueError, match="cartpole has 4"):
        ModelEstimator(systems.get("cartpole", dt=0.1)).fit(data)
    with pytest.raises(ValueError, match="must be a System"):
        ModelEstimator("pendulum").fit()


def test_sample_diagnostics_follow_the_predicted_path(sample, data):
    states = data.states[::211]
    lam, diag = sample.spectrum(states, return_diagnostics=True)
    np.testing.assert_array_equal(lam, sample.spectrum(states))
    assert diag.path.shape == (states.shape[0], 4, 2)
    # The second state of each path is the local predictor's image of the first.
    step = sample.maps_.local_fit(states, np.zeros((states.shape[0], 1)), report=False)
    np.testing.assert_allclose(diag.path[:, 1], step.prediction)
    assert np.all(diag.relative_residual >= step.relative_residual)


def test_landscape_from_data_is_the_estimator_on_the_grid(sample):
    land, diag = compute_landscape(PEND, 9, 4, spectra=sample, return_diagnostics=True)
    states = land.states().reshape(-1, 2)
    np.testing.assert_array_equal(land.spectra.reshape(-1, 2), sample.spectrum(states))
    assert isinstance(diag, SpectrumDiagnostics) and diag.degenerate.shape == (9, 9)
    assert diag.path.shape == (9, 9, 4, 2)
    # Chunked, through an executor, and with a pickled copy: the same numbers (chunks of
    # at least spectrum.SMALL_BATCH states take the same QR path as the whole grid).
    land = compute_landscape(PEND, 8, 4, spectra=sample)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        chunked = compute_landscape(PEND, 8, 4, spectra=sample, chunk_size=32, executor=pool)
    np.testing.assert_array_equal(chunked.spectra, land.spectra)
    copy = pickle.loads(pickle.dumps(sample))
    np.testing.assert_array_equal(
        compute_landscape(PEND, 8, 4, spectra=copy).spectra, land.spectra
    )


def test_landscape_from_data_ranks_like_the_models(sample):
    model = compute_landscape(PEND, 15, 4)
    data = compute_landscape(PEND, 15, 4, spectra=sample)
    rho = spearmanr(model.suple.ravel(), data.suple.ravel()).statistic
    assert rho > 0.9, rho
    assert data.unit == model.unit == "nat/s"
    assert np.allclose(data.peak()[0], [np.pi, 0.0], atol=0.5)  # upright, as the model


def test_pairwise_and_dask_take_an_estimator(sample):
    cart = systems.get("cartpole", dt=0.1, substeps=10)
    est = ModelEstimator(cart, 4).fit()
    planes = pairwise_landscapes(cart, 5, 4, spectra=est, return_diagnostics=True)
    assert len(planes) == 6
    for land, diag in planes:
        np.testing.assert_array_equal(
            land.spectra, compute_landscape(cart, 5, 4, vary=land.names).spectra
        )
        assert diag.degenerate.shape == land.shape
    pytest.importorskip("dask")
    lazy = landscape_dask(PEND, 16, 4, spectra=sample, chunks=8, field="suple")  # 64 a block
    np.testing.assert_array_equal(
        lazy.compute(scheduler="synchronous"), compute_landscape(PEND, 16, 4, spectra=sample).suple
    )


class _Constant:
    """A toy estimator: the same spectrum everywhere (a linear map's, log 2 and log 1/2)."""

    base = None

    def fit(self, dataset=None):
        return self

    def spectrum(self, states, action=None, horizon=None, *, return_diagnostics=False):
        states = np.atleast_2d(states)
        lam = np.tile([math.log(2.0), math.log(0.5)], (states.shape[0], 1))
        return (lam, SpectrumDiagnostics.exact(states.shape[0])) if return_diagnostics else lam


def test_a_new_estimator_reaches_the_builder_by_the_protocol_alone():
    land = compute_landscape(PEND, 5, 4, spectra=_Constant().fit())
    np.testing.assert_allclose(land.suple, math.log(2.0))


def test_bad_estimators_are_refused(sample):
    with pytest.raises(ValueError, match="applies to the model only"):
        compute_landscape(PEND, 5, 4, spectra=sample, base=2)
    with pytest.raises(ValueError, match="is not an estimator"):
        compute_landscape(PEND, 5, 4, spectra=PEND)
    with pytest.raises(ValueError, match="fitted with dt=0.1"):
        compute_landscape(systems.get("pendulum"), 5, 4, spectra=sample)
