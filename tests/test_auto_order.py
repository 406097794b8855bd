"""``SampleLyapunov(order="auto")``: the local-map order chosen from held-out predictions.

Every order up to the default fits the same neighbourhoods, and the one whose
maps best predict each sample's successor with the sample left out is kept
(:func:`lyapest.map_choices.choose_order`). On clean Lorenz data the cubic default
predicts best and is kept; with 0.5 % measurement noise the quadratic and
cubic terms fit the noise, the linear maps predict better, and lambda_1 goes
from 10.3 (default, +1040 %) to 0.48 (-47 %): far less wrong, still low, and
flagged (``docs/validation.md``, "A local-map order from the data").
"""

import warnings

import numpy as np
import pytest

from lyapest import LocalLinearMaps, SampleLyapunov, TrajectoryDataset, record, systems
from lyapest.map_choices import ORDER_ERROR_FLOOR, ORDER_MARGIN, choose_order
from tests.conftest import LORENZ_LAMBDA1, fit_global


def test_on_clean_data_auto_keeps_the_default_order_and_its_estimate(lorenz):
    x, dt = lorenz
    x = x[:5000]
    # The rule's neighbour count throughout: the order alone is chosen here.
    default, g0 = fit_global(x, dt, checks="fast", n_neighbors=None)
    auto, g1 = fit_global(x, dt, order="auto", checks="fast", n_neighbors=None)
    assert auto.order_ == default.order_ == 3
    assert [order for order, _ in auto.order_path_] == [1, 2, 3]
    errors = [err for _, err in auto.order_path_]
    assert errors[0] > 100 * max(errors[1:]) and max(errors[1:]) < ORDER_ERROR_FLOOR
    np.testing.assert_array_equal(g1.exponents, g0.exponents)
    assert default.order_path_ is None


def test_on_noisy_data_auto_takes_the_order_that_predicts_best(lorenz):
    x, dt = lorenz
    noisy = x + 0.005 * x.std(0) * np.random.default_rng(0).standard_normal(x.shape)
    _, g0 = fit_global(noisy, dt, checks="fast", n_neighbors=None)
    auto, g1 = fit_global(noisy, dt, order="auto", checks="fast", n_neighbors=None)
    errors = dict(auto.order_path_)
    assert auto.order_ == 1
    assert errors[1] * (1 + ORDER_MARGIN) < min(errors[2], errors[3])
    # Every order fitted the default order's neighbourhoods.
    assert auto.maps_.n_neighbors_ == 40
    assert g0.exponents[0] > 5 * LORENZ_LAMBDA1  # the default stretches the noise
    assert 0.3 < g1.exponents[0] < LORENZ_LAMBDA1  # measured 0.48: low, not 10x high


def test_the_verdict_refits_keep_the_chosen_order(lorenz):
    x, dt = lorenz
    noisy = x[:5000] + 0.005 * x.std(0) * np.random.default_rng(1).standard_normal((5000, 3))
    auto, g_auto = fit_global(noisy, dt, order="auto", n_neighbors=None)
    assert auto.order_ < 3  # not the default: a refit with order=None would differ
    fixed, g_fixed = fit_global(noisy, dt, order=auto.order_, n_neighbors=auto.maps_.n_neighbors_)
    assert g_auto.verdict.checks == g_fixed.verdict.checks
    np.testing.assert_array_equal(g_auto.exponents, g_fixed.exponents)


def test_with_auto_neighbours_the_orders_share_the_ladders_count(lorenz):
    x, dt = lorenz
    noisy = x[:5000] + 0.005 * x.std(0) * np.random.default_rng(0).standard_normal((5000, 3))
    est, _ = fit_global(noisy, dt, order="auto", n_neighbors="auto", checks="fast")
    counts = [k for k, _ in est.n_neighbors_path_]
    # The ladder ran at the default (cubic) order: it starts from the cubic's 40.
    assert counts[0] == 40 and est.maps_.n_neighbors_ in counts[1:]
    assert [order for order, _ in est.order_path_] == [1, 2, 3]
    assert est.order_ == choose_order(est.order_path_)
    # Every order was compared at the ladder's count, the one the maps use.
    k = est.maps_.n_neighbors_
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = TrajectoryDataset(noisy, dt=dt)
        linear = LocalLinearMaps(n_neighbors=k, order=1).fit(ds)
    assert est.order_path_[0][1] == np.nanmedian(linear.holdout_errors(linear.along(ds)))


def test_choose_order_keeps_the_highest_order_within_the_margin():
    assert choose_order([(1, 0.10), (2, 0.12), (3, 0.13)]) == 1
    assert choose_order([(1, 0.10), (2, 0.105), (3, 0.13)]) == 2
    assert choose_order([(1, 1e-3), (2, 1e-8), (3, 1e-12)]) == 3
    # Below the floor, rounding decides nothing: the highest order stays.
    assert choose_order([(1, 1e-15), (2, 2e-16), (3, 5e-16)]) == 3
    assert choose_order([(1, 0.1), (2, np.nan), (3, 0.5)]) == 1
    assert choose_order([(1, np.nan), (2, np.nan)]) == 2


def test_holdout_errors_are_the_noise_a_fit_cannot_predict():
    # x' = A x + e with e ~ N(0, sigma^2 I): the held-out miss is e plus the
    # fit's own error, so its median is the noise's, a little inflated.
    a = np.array([[0.9, 0.3], [-0.2, 0.7]])
    rng = np.random.default_rng(0)
    sigma = 0.02
    x = np.zeros((20_001, 2))
    x[0] = [1.0, 0.0]
    noise = sigma * rng.standard_normal((20_000, 2))
    for t in range(20_000):
        x[t + 1] = a @ x[t] + noise[t]
    ds = TrajectoryDataset(x, dt=1.0)
    maps = LocalLinearMaps(n_neighbors=30).fit(ds)
    errors = maps.holdout_errors(maps.along(ds))
    assert errors.shape == (20_000,)
    scale = x[:-1].std(0)
    step = np.sqrt(np.mean(np.sum((np.diff(x, axis=0) / scale) ** 2, axis=1)))
    expected = np.median(np.linalg.norm(noise / scale, axis=1)) / step
    assert expected < np.median(errors) < 1.15 * expected

    exact = record(systems.LinearMap(A=a), rng.normal(size=(40, 2)), 50, seed=0)
    exact_maps = LocalLinearMaps().fit(exact)
    assert np.nanmax(exact_maps.holdout_errors(exact_maps.along(exact))) < 1e-9


def test_holdout_errors_refuse_in_sample_fits_and_other_fits():
    a = np.array([[0.5, 0.1], [0.0, 0.8]])
    ds = record(systems.LinearMap(A=a), np.random.default_rng(0).normal(size=(20, 2)), 30)
    maps = LocalLinearMaps(theiler_window=None).fit(ds)
    with pytest.raises(ValueError, match="theiler_window >= 0"):
        maps.holdout_errors(maps.along(ds))
    maps = LocalLinearMaps().fit(ds)
    with pytest.raises(ValueError, match="fits along the fitted dataset"):
        maps.holdout_errors(maps.local_fit(ds.states[:10]))
    with pytest.raises(ValueError, match="theiler_window >= 0"):
        SampleLyapunov(order="auto", theiler_window=None).fit(ds)


def test_order_takes_auto_and_nothing_else():
    ds = record(systems.LinearMap(A=[[0.5]]), np.ones((5, 1)), 20)
    with pytest.raises(ValueError, match="order"):
        SampleLyapunov(order="best").fit(ds)
