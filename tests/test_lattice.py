"""The lattice predictor (SampleLyapunov(predictor="lattice"), lyapest.predictors.LatticeMaps)."""

import pickle
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import spearmanr
from sklearn.base import clone

from lyapest import SampleLyapunov, model_spectrum, record, suple, systems
from lyapest.predictors.lattice import LatticeMaps
from tests.conftest import discrete_action_double_pendulum


@pytest.fixture(scope="module")
def pendulum_lattice(pendulum_case):
    _, ds, _ = pendulum_case
    return SampleLyapunov(horizon=50, predictor="lattice", on_degenerate="ignore").fit(ds)


def test_linear_map_is_predicted_exactly():
    # Every local fit of a linear map is exact, so is every interpolation of them:
    # the truncated spectra are the model's (log |eigenvalues| as the horizon grows).
    a = np.array([[0.9, 0.3], [-0.2, 0.6]])
    sys = systems.LinearMap(A=a, B=[[0.0], [1.0]], dt=0.5)
    ds = record(sys, np.random.default_rng(0).normal(size=(150, 2)), 15, seed=1)
    est = SampleLyapunov(horizon=5, order=2, predictor="lattice").fit(ds)
    states = np.random.default_rng(2).normal(size=(20, 2)) * 0.5
    np.testing.assert_allclose(est.spectrum(states), model_spectrum(sys, states, 5), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-50, 50, allow_nan=False), min_size=3, max_size=3),
    st.integers(0, 2),
)
def test_simplex_weights_are_barycentric(point, periodic_dim):
    # Kuhn's simplex holds the point: weights >= 0, summing to one, and the
    # weighted nodes give the point back (linear precision), on the torus too.
    lattice = LatticeMaps.__new__(LatticeMaps)
    box = np.zeros(3)
    box[periodic_dim] = 7.0
    lattice._box, lattice._periodic, lattice._reach = box, box > 0, 2**11
    lattice._counts = np.where(box > 0, 10, 0)
    lattice.spacing_ = np.array([0.3, 0.7, 1.1])
    lattice.spacing_[periodic_dim] = 0.7
    z = np.array(point, dtype=float)[None]
    z[0, periodic_dim] %= 7.0
    cells, w = lattice._simplices(z)
    assert np.all(w >= -1e-12) and np.isclose(w.sum(), 1.0)
    nodes = cells[0] * lattice.spacing_
    offset = nodes - z[0]
    offset[:, periodic_dim] -= 7.0 * np.round(offset[:, periodic_dim] / 7.0)
    np.testing.assert_allclose(w[0] @ offset, 0.0, atol=1e-9)
    # The nodes are the corners of one unit cell, walked one coordinate at a time.
    walk = np.diff(cells[0], axis=0)
    walk[:, periodic_dim] %= 10
    np.testing.assert_array_equal(np.sort(walk.sum(axis=0)), np.ones(3))


def test_at_a_node_the_prediction_is_the_local_fit_there(pendulum_lattice):
    lattice = pendulum_lattice.lattice_
    maps = pendulum_lattice.maps_
    z_node = np.array([[7, -4, 0]]) * lattice.spacing_  # u = 0 lies on the lattice
    x = z_node[:, :2] * maps.scale_[:2]
    u = np.zeros((1, 1))
    prediction, jacobian, *_ = lattice.step(x, u)
    fit = maps.local_fit(x, u, report=False)
    np.testing.assert_allclose(prediction, fit.prediction, atol=1e-12)
    np.testing.assert_allclose(jacobian, fit.A, atol=1e-12)


def test_the_interpolation_is_continuous_across_cells(pendulum_lattice):
    # Either side of a cell face (and of a simplex face inside a cell) the
    # predictions differ by O(distance), not by a jump between nodes' fits.
    lattice = pendulum_lattice.lattice_
    scale = pendulum_lattice.maps_.scale_
    face = 5 * lattice.spacing_[1] * scale[1]  # omega on a lattice plane
    x = np.column_stack([np.linspace(-2, 2, 9), np.full(9, face)])
    u = np.zeros((9, 1))
    for eps in (1e-7, -1e-7):
        e = np.array([0.0, eps])
        moved = lattice.step(x + e, u)[0]
        np.testing.assert_allclose(moved, lattice.step(x, u)[0], atol=1e-5)


def test_the_interpolation_is_continuous_across_the_periodic_seam(pendulum_lattice):
    # theta = pi - eps and -pi + eps are neighbours on the torus: their
    # successors and Jacobians differ by O(eps) once the angle is wrapped.
    lattice = pendulum_lattice.lattice_
    omega = np.linspace(-3, 3, 7)
    u = np.zeros((7, 1))
    below = lattice.step(np.column_stack([np.full(7, np.pi - 1e-7), omega]), u)
    above = lattice.step(np.column_stack([np.full(7, -np.pi + 1e-7), omega]), u)
    gap = below[0] - above[0]
    gap[:, 0] -= 2 * np.pi * np.round(gap[:, 0] / (2 * np.pi))
    np.testing.assert_allclose(gap, 0.0, atol=1e-5)
    np.testing.assert_allclose(below[1], above[1], atol=1e-4)


def test_pendulum_suple_agrees_with_the_model_as_the_local_fit_does(
    pendulum_case, pendulum_reference, pendulum_lattice
):
    model, local = pendulum_reference
    lattice = suple(pendulum_lattice.spectrum(pendulum_case[2]))
    rho_lattice = spearmanr(lattice, model).statistic
    rho_local = spearmanr(local, model).statistic
    # Measured: Spearman 0.99989 (lattice) and 0.999978 (local fit); mean
    # |error| 1.05e-3 and 7.9e-4 1/s (SuPLE itself spans 0 to about 3 1/s).
    assert rho_lattice >= 0.9995
    assert abs(rho_lattice - rho_local) <= 0.005  # the compare reports' criterion
    assert np.mean(np.abs(lattice - model)) <= 2e-3


def test_nodes_are_fitted_where_used_once_and_travel_with_a_pickle(pendulum_case):
    _, ds, states = pendulum_case
    est = SampleLyapunov(horizon=10, predictor="lattice", n_neighbors=None).fit(ds)
    lattice = est.lattice_
    assert isinstance(lattice, LatticeMaps) and est.blend_ is None
    assert lattice.n_fitted_ == 0
    first = est.spectrum(states[:20])
    used = lattice.n_fitted_
    assert used > 0
    # At zero action every node used lies on the plane u = 0: the simplex's
    # weight-zero node off it is never fitted.
    np.testing.assert_array_equal(lattice._packed[:used, 2], 0.0)
    np.testing.assert_array_equal(est.spectrum(states[:20]), first)
    assert lattice.n_fitted_ == used  # nothing fitted twice
    copy = pickle.loads(pickle.dumps(est))  # what a process pool's worker receives
    assert copy.lattice_.n_fitted_ == used
    np.testing.assert_array_equal(copy.spectrum(states[:20]), first)
    assert copy.lattice_.n_fitted_ == used
    # Fitted in another order (more states first), the same spectra.
    other = clone(est).fit(ds)
    other.spectrum(states[:200])
    np.testing.assert_allclose(other.spectrum(states[:20]), first, rtol=0, atol=1e-12)


def test_discrete_actions_interpolate_within_their_action_value():
    system, ds, rng = discrete_action_double_pendulum()
    base = SampleLyapunov(horizon=5, on_degenerate="ignore", n_neighbors=None)
    local = clone(base).fit(ds)
    lattice = clone(base).set_params(predictor="lattice").fit(ds)
    assert lattice.maps_.discrete_actions_
    held = ds.states[rng.choice(ds.n_samples, 300, replace=False)] + 0.01
    model = suple(model_spectrum(system, held, 5, action=np.zeros(1)))
    rho_local = spearmanr(suple(local.spectrum(held)), model).statistic
    rho_lattice = spearmanr(suple(lattice.spectrum(held)), model).statistic
    # Measured: local fit 0.967, lattice 0.972.
    assert rho_local >= 0.95
    assert rho_lattice >= rho_local - 0.005
    # Each action value has its own nodes: the same cell under another torque.
    one = lattice.spectrum(held[:5], action=[1.0])
    assert not np.allclose(one, lattice.spectrum(held[:5]))
    with pytest.raises(ValueError, match="action"):
        lattice.spectrum(held[:2], action=[0.5])


def test_beyond_the_lattice_reach_the_local_fit_takes_over(pendulum_case, pendulum_lattice):
    lattice = pendulum_lattice.lattice_
    maps = pendulum_lattice.maps_
    far = np.array([[0.5, 2.0 * lattice._reach * lattice.spacing_[1] * maps.scale_[1]]])
    u = np.zeros((1, 1))
    step = lattice.step(np.vstack([far, [[0.1, 0.2]]]), np.vstack([u, u]))
    fit = maps.local_fit(far, u, report=False)
    np.testing.assert_array_equal(step[0][:1], fit.prediction)
    np.testing.assert_array_equal(step[1][:1], fit.A)
    assert np.all(np.isfinite(step[0]))
    # A diverged path's state, finite but beyond any int64 cell index: no overflow.
    huge = np.array([[0.5, 1e30]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        step = lattice.step(huge, u)
    np.testing.assert_array_equal(step[1], maps.local_fit(huge, u, report=False).A)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"lattice_spacing": 0.0}, "lattice_spacing=0.0 must be"),
        ({"lattice_spacing": -1}, "lattice_spacing=-1 must be"),
    ],
)
def test_parameter_errors(pendulum_case, params, match):
    _, ds, _ = pendulum_case
    with pytest.raises(ValueError, match=match):
        SampleLyapunov(predictor="lattice", **params).fit(ds)


def test_non_finite_states_are_refused(pendulum_lattice):
    with pytest.raises(ValueError, match="finite"):
        pendulum_lattice.spectrum([[np.nan, 0.0]])


def test_the_dataset_must_be_the_fitted_one(pendulum_case, pendulum_lattice):
    _, ds, _ = pendulum_case
    other = ds.subset(np.arange(10))
    with pytest.raises(ValueError, match="dataset must be the one"):
        LatticeMaps(pendulum_lattice.maps_, other)


def test_outside_the_data_the_local_fit_takes_over():
    # Rest-start pendulum data (|omega| below about 1.5 rad/s); queries at 12
    # rad/s lie far outside: their simplices' nodes are not fitted, and the
    # local fit at the query predicts there, as with the blend.
    pend = systems.get("pendulum")
    rng = np.random.default_rng(3)
    starts = np.column_stack([rng.normal(0, 0.3, 40), rng.normal(0, 0.3, 40)])
    ds = record(pend, starts, 200, action_scale=1.0, seed=4)
    est = SampleLyapunov(horizon=20, predictor="lattice", on_degenerate="ignore").fit(ds)
    lattice = est.lattice_
    far = np.column_stack([np.linspace(-3, 3, 7), np.full(7, 12.0)])
    u = est.maps_.query_actions(None, len(far))
    step = lattice.step(far, u)
    fit = est.maps_.local_fit(far, u, report=False)
    np.testing.assert_array_equal(step[0], fit.prediction)
    np.testing.assert_array_equal(step[1], fit.A)
    stored = lattice.n_fitted_
    d = lattice.spacing_.size
    assert stored > 0 and np.all(lattice._packed[:stored, d + 4] == 1)  # all far, none fitted
    assert np.all(np.isfinite(est.spectrum(far)))
    # Near the data it is the interpolation, not the local fit.
    near = ds.states[:5]
    np.testing.assert_raises(
        AssertionError,
        np.testing.assert_array_equal,
        lattice.step(near, u[:5])[0],
        est.maps_.local_fit(near, u[:5], report=False).prediction,
    )
