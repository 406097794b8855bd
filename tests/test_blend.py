"""The blended predictor (SampleLyapunov(predictor="blend"), lyapest.predictors.BlendedMaps)."""

import numpy as np
import pytest
from scipy.stats import spearmanr
from sklearn.base import clone

from lyapest import SampleLyapunov, model_spectrum, record, suple, systems
from lyapest.lstsq import polynomial_features
from lyapest.predictors.blend import BlendedMaps
from lyapest.predictors.polynomials import monomial_derivatives
from tests.conftest import discrete_action_double_pendulum


@pytest.fixture(scope="module")
def pendulum_blend(pendulum_case):
    _, ds, _ = pendulum_case
    return SampleLyapunov(horizon=50, predictor="blend").fit(ds)


def test_monomial_derivatives_match_the_features():
    rng = np.random.default_rng(0)
    for d, order, n in ((3, 3, 2), (5, 2, 4), (2, 1, 2)):
        source, mult = monomial_derivatives(d, order, n)
        v = rng.normal(size=(6, d))

        def psi(v, order=order):
            return np.concatenate([np.ones((len(v), 1)), polynomial_features(v, order)], axis=1)

        for c in range(n):
            e = np.zeros(d)
            e[c] = 1e-6
            numeric = (psi(v + e) - psi(v - e)) / 2e-6
            np.testing.assert_allclose(mult[c] * psi(v)[:, source[c]], numeric, atol=1e-8)


def test_linear_map_is_predicted_exactly():
    # Every local fit of a linear map is exact, so is every blend of them: the
    # truncated spectra are the model's to rounding.
    a = np.array([[0.9, 0.3], [-0.2, 0.6]])
    sys = systems.LinearMap(A=a, B=[[0.0], [1.0]], dt=0.5)
    ds = record(sys, np.random.default_rng(0).normal(size=(150, 2)), 15, seed=1)
    est = SampleLyapunov(horizon=5, order=2, predictor="blend").fit(ds)
    states = np.random.default_rng(2).normal(size=(20, 2)) * 0.5
    np.testing.assert_allclose(est.spectrum(states), model_spectrum(sys, states, 5), atol=1e-9)


@pytest.mark.parametrize("where", ["inside", "seam"])
def test_jacobian_is_the_derivative_of_the_blended_prediction(pendulum_blend, where):
    blend = pendulum_blend.blend_
    rng = np.random.default_rng(5)
    theta = rng.uniform(-3, 3, 30) if where == "inside" else np.pi - rng.uniform(0, 0.03, 30)
    x = np.column_stack([theta, rng.uniform(-4, 4, 30)])
    u = np.zeros((30, 1))
    _, jac, *_ = blend.step(x, u)
    h = 1e-6
    for c in range(2):
        e = np.zeros(2)
        e[c] = h
        plus, minus = blend.step(x + e, u)[0], blend.step(x - e, u)[0]
        diff = plus - minus
        diff[:, 0] -= 2 * np.pi * np.round(diff[:, 0] / (2 * np.pi))  # across the seam
        # Central differences of a smooth function: error O(h^2) plus rounding ~1e-10 / h.
        np.testing.assert_allclose(jac[:, :, c], diff / (2 * h), atol=2e-6)


def test_pendulum_suple_agrees_with_the_model_as_the_local_fit_does(
    pendulum_case, pendulum_reference, pendulum_blend
):
    model, local = pendulum_reference
    blend = suple(pendulum_blend.spectrum(pendulum_case[2]))
    rho_blend = spearmanr(blend, model).statistic
    rho_local = spearmanr(local, model).statistic
    # Measured: Spearman 0.999976 (blend) and 0.999978 (local fit); mean |error|
    # 7.0e-4 and 7.9e-4 1/s (SuPLE itself spans 0 to about 3 1/s).
    assert rho_blend >= 0.9995
    assert abs(rho_blend - rho_local) <= 0.005  # the compare reports' criterion
    assert np.mean(np.abs(blend - model)) <= 1e-3


def test_discrete_actions_blend_within_their_action_value():
    system, ds, rng = discrete_action_double_pendulum()
    base = SampleLyapunov(horizon=5, on_degenerate="ignore")
    local = clone(base).fit(ds)
    blend = clone(base).set_params(predictor="blend").fit(ds)
    assert blend.maps_.discrete_actions_
    held = ds.states[rng.choice(ds.n_samples, 300, replace=False)] + 0.01
    model = suple(model_spectrum(system, held, 5, action=np.zeros(1)))
    rho_local = spearmanr(suple(local.spectrum(held)), model).statistic
    rho_blend = spearmanr(suple(blend.spectrum(held)), model).statistic
    # Measured: local fit 0.967, blend 0.974.
    assert rho_local >= 0.95
    assert rho_blend >= rho_local - 0.005
    with pytest.raises(ValueError, match="action"):
        blend.spectrum(held[:2], action=[0.5])


def test_the_fits_along_the_data_are_the_local_fits(pendulum_case, pendulum_blend):
    _, ds, _ = pendulum_case
    local = SampleLyapunov(horizon=50, on_degenerate="ignore").fit(ds)
    np.testing.assert_array_equal(pendulum_blend.jacobians_, local.jacobians_)
    np.testing.assert_array_equal(
        pendulum_blend.spectra_along().spectra, local.spectra_along().spectra
    )
    assert local.blend_ is None and isinstance(pendulum_blend.blend_, BlendedMaps)


def test_diagnostics_and_path(pendulum_case, pendulum_blend):
    _, _, states = pendulum_case
    spectra, diag = pendulum_blend.spectrum(states[:10], return_diagnostics=True)
    assert spectra.shape == (10, 2) and diag.path.shape == (10, 50, 2)
    np.testing.assert_array_equal(diag.path[:, 0], states[:10])
    assert np.all(diag.radius > 0) and np.all(np.isfinite(diag.relative_residual))
    far, diag_far = pendulum_blend.spectrum([[0.0, 60.0]], return_diagnostics=True)
    assert diag_far.radius[0] > 5 * np.median(diag.radius)  # a start far outside the data


@pytest.mark.parametrize(
    ("params", "match"),
    [
        (
            {"predictor": "nearest"},
            r"predictor='nearest' must be one of \['local_fit', 'blend', 'lattice'\]",
        ),
        ({"n_blend": 0}, "n_blend=0 must be a whole number >= 1"),
        ({"n_blend": 2.5}, "n_blend=2.5 must be a whole number"),
    ],
)
def test_parameter_errors(pendulum_case, params, match):
    _, ds, _ = pendulum_case
    with pytest.raises(ValueError, match=match):
        SampleLyapunov(**params).fit(ds)


def test_more_blended_maps_than_samples_is_refused():
    sys = systems.LinearMap(A=[[0.5, 0.0], [0.0, 0.8]], dt=1.0)
    ds = record(sys, np.random.default_rng(0).normal(size=(3, 2)), 10, seed=0)
    with pytest.raises(ValueError, match="n_blend=40 exceeds the 30 fitted samples"):
        SampleLyapunov(n_neighbors=12, order=1, predictor="blend", n_blend=40).fit(ds)


def test_polynomials_are_fitted_where_used_once_and_travel_with_a_pickle(pendulum_case):
    import pickle

    _, ds, states = pendulum_case
    # The rule's count, as for spectra at states: n_neighbors="auto" fits every
    # polynomial in its ladder's global spectra, and fit keeps them.
    params = {"horizon": 10, "predictor": "blend", "n_neighbors": None}
    eager = SampleLyapunov(**params, on_degenerate="warn").fit(ds)
    lazy = SampleLyapunov(**params, on_degenerate="ignore").fit(ds)
    n_rows = lazy.blend_.sample_index_.size
    assert eager.blend_.n_fitted_ == n_rows and lazy.blend_.n_fitted_ == 0
    first = lazy.spectrum(states[:20])
    used = lazy.blend_.n_fitted_
    assert 0 < used < n_rows
    copy = pickle.loads(pickle.dumps(lazy))  # what a process pool's worker receives
    assert copy.blend_.n_fitted_ == used
    np.testing.assert_array_equal(copy.spectrum(states[:20]), first)
    assert copy.blend_.n_fitted_ == used  # nothing fitted twice
    np.testing.assert_array_equal(eager.spectrum(states[:20]), first)


def test_outside_the_data_the_local_fit_takes_over():
    # Rest-start pendulum data (|omega| below about 1.5 rad/s); queries at 12
    # rad/s lie far outside, where a polynomial evaluated far from its sample
    # grows without bound: the blend hands those queries to the local fit.
    pend = systems.get("pendulum")
    rng = np.random.default_rng(3)
    starts = np.column_stack([rng.normal(0, 0.3, 40), rng.normal(0, 0.3, 40)])
    ds = record(pend, starts, 200, action_scale=1.0, seed=4)
    blend = SampleLyapunov(horizon=20, predictor="blend", on_degenerate="ignore").fit(ds)
    local = SampleLyapunov(horizon=20, on_degenerate="ignore").fit(ds)
    far = np.column_stack([np.linspace(-3, 3, 7), np.full(7, 12.0)])
    u = blend.maps_.query_actions(None, len(far))
    step = blend.blend_.step(far, u)
    fit = local.maps_.local_fit(far, u, report=False)
    np.testing.assert_array_equal(step[0], fit.prediction)
    np.testing.assert_array_equal(step[1], fit.A)
    assert np.all(np.isfinite(blend.spectrum(far)))
    # Near the data it is the blend, not the local fit.
    near = ds.states[:5]
    np.testing.assert_raises(
        AssertionError,
        np.testing.assert_array_equal,
        blend.blend_.step(near, u[:5])[0],
        local.maps_.local_fit(near, u[:5], report=False).prediction,
    )
