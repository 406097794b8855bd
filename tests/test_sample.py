from itertools import combinations_with_replacement

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import spearmanr
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from lyapest import (
    SampleLyapunov,
    TrajectoryDataset,
    model_spectrum,
    record,
    suple,
    systems,
    windowed_spectra,
)
from lyapest.map_choices import auto_order

LORENZ_REF = np.array([0.9056, 0.0, -14.5723])
HENON_REF = np.array([0.41922, -1.62319])


@pytest.fixture(scope="module")
def linear_case():
    a = np.array([[0.9, 0.3], [-0.2, 0.6]])
    sys = systems.LinearMap(A=a, B=[[0.0], [1.0]], dt=0.5)
    starts = np.random.default_rng(0).normal(size=(150, 2))
    return sys, record(sys, starts, 15, seed=1)


@pytest.fixture(scope="module")
def henon_fit():
    henon = systems.get("henon")
    ds = record(henon, henon.typical_state, 4999, transient=1000)
    return ds, SampleLyapunov(random_state=0, checks="fast").fit(ds)


@pytest.fixture(scope="module")
def lorenz_fit():
    lorenz = systems.get("lorenz")  # dt = 0.01
    ds = record(lorenz, lorenz.typical_state, 19999, transient=2000)
    assert ds.n_samples == 20000 and ds.dt == 0.01
    return ds, SampleLyapunov(random_state=0, checks="fast").fit(ds)


# -- exactness on linear maps -------------------------------------------------------
def test_linear_map_truncated_spectra_are_exact(linear_case):
    sys, ds = linear_case
    est = SampleLyapunov(horizon=10).fit(ds)
    np.testing.assert_allclose(
        est.jacobians_, np.broadcast_to(sys.A, est.jacobians_.shape), atol=1e-6
    )
    along = est.spectra_along()
    exact = model_spectrum(sys, ds.states[along.valid], 10)  # A is constant
    np.testing.assert_allclose(along.compressed(), exact, atol=1e-6)
    x = np.random.default_rng(3).normal(size=(20, 2))
    np.testing.assert_allclose(est.spectrum(x), model_spectrum(sys, x, 10), atol=1e-6)
    np.testing.assert_allclose(
        est.spectrum(x, action=0.3, horizon=4), model_spectrum(sys, x, 4), atol=1e-6
    )


def test_linear_map_global_spectrum_is_exact():
    # Triangular A: from the identity frame, R_ii = A_ii at every step exactly.
    a = np.array([[0.8, 0.5], [0.0, 0.4]])
    sys = systems.LinearMap(A=a)
    ds = record(sys, np.random.default_rng(0).normal(size=(100, 2)), 8)
    res = SampleLyapunov(horizon=4, random_state=0).fit(ds).global_spectrum()
    np.testing.assert_allclose(res.exponents, np.log([0.8, 0.4]), atol=1e-6)
    np.testing.assert_allclose(res.ci_low, np.log([0.8, 0.4]), atol=1e-6)
    np.testing.assert_allclose(res.ci_high, np.log([0.8, 0.4]), atol=1e-6)
    assert res.n_steps == 100 * 8 and res.degenerate_fraction == 0.0


@settings(max_examples=10, deadline=None)
@given(
    st.lists(st.floats(0.2, 1.3), min_size=2, max_size=2),
    st.floats(-0.5, 0.5),
    st.sampled_from([1, 2]),
)
def test_random_linear_maps_property(diag, off, tau):
    a = np.array([[diag[0], off], [0.0, -diag[1]]])
    sys = systems.LinearMap(A=a)
    ds = record(sys, np.random.default_rng(1).normal(size=(80, 2)), 6)
    est = SampleLyapunov(horizon=4, evolution_steps=tau, random_state=0).fit(ds)
    x = np.random.default_rng(2).normal(size=(5, 2))
    np.testing.assert_allclose(est.spectrum(x), model_spectrum(sys, x, 4), atol=1e-6)
    np.testing.assert_allclose(
        est.global_spectrum().exponents, np.sort(np.log(diag))[::-1], atol=1e-6
    )


# -- benchmarks with known spectra ----------------------------------------------------
def test_henon_global_spectrum(henon_fit):
    _, est = henon_fit
    res = est.global_spectrum()
    rel = np.abs(res.exponents - HENON_REF) / np.abs(HENON_REF)
    assert rel[0] < 0.02 and rel[1] < 0.05, res.exponents
    assert np.all(res.ci_low <= HENON_REF) and np.all(HENON_REF <= res.ci_high), (
        res.ci_low,
        res.ci_high,
    )


def test_henon_spectra_along_use_the_same_engine(henon_fit):
    ds, est = henon_fit
    along = est.spectra_along()
    assert np.array_equal(along.valid, ds.steps_left() >= est.horizon)
    assert np.all(np.isfinite(along.spectra)) and np.all(along.spectra[~along.valid] == 0)
    # Hénon is a quadratic map, so the local polynomial Jacobians are exact; the
    # windows must then equal the engine run on the exact Jacobians.
    _, exact_jac = systems.get("henon").step_with_tangent(ds.states)
    exact = windowed_spectra(exact_jac[:-1], est.horizon)
    np.testing.assert_allclose(along.compressed(), exact, atol=1e-6)


def test_lorenz_global_spectrum(lorenz_fit):
    _, est = lorenz_fit
    res = est.global_spectrum()
    lam = res.exponents
    assert abs(lam[0] - LORENZ_REF[0]) / LORENZ_REF[0] < 0.02, lam
    assert abs(lam[1]) < 0.05, lam
    assert abs(lam[2] - LORENZ_REF[2]) / abs(LORENZ_REF[2]) < 0.05, lam
    assert np.all(res.ci_low <= LORENZ_REF) and np.all(LORENZ_REF <= res.ci_high), (
        res.ci_low,
        res.ci_high,
    )
    assert res.degenerate_fraction == 0.0


def test_bootstrap_is_seeded(henon_fit):
    ds, est = henon_fit
    a = est.global_spectrum()
    b = clone(est).fit(ds).global_spectrum()
    np.testing.assert_array_equal(a.ci_low, b.ci_low)
    c = clone(est).set_params(random_state=1).fit(ds).global_spectrum()
    np.testing.assert_array_equal(a.exponents, c.exponents)
    assert not np.array_equal(a.ci_low, c.ci_low)
    assert len(a.block_steps) == a.per_block.shape[0] >= 20


def test_bootstrap_over_episodes():
    henon = systems.get("henon")
    starts = henon.typical_state + np.random.default_rng(0).uniform(-0.05, 0.05, (25, 2))
    ds = record(henon, starts, 199, transient=200)
    res = SampleLyapunov(block_length=1000, transient=10, random_state=0).fit(ds)
    res = res.global_spectrum()
    assert res.per_block.shape[0] == 25  # one block per episode
    assert np.all(res.block_steps == 199 - 10)
    assert np.all(res.ci_low <= HENON_REF) and np.all(HENON_REF <= res.ci_high)


# -- controlled data: the pendulum ------------------------------------------------
def test_pendulum_suple_ranks_like_the_model():
    pend = systems.get("pendulum")
    rng = np.random.default_rng(0)

    def random_starts(count):
        return np.column_stack([rng.uniform(-np.pi, np.pi, count), rng.uniform(-6, 6, count)])

    ds = record(pend, random_starts(100), 100, action_scale=1.0, seed=1)
    held_out = record(pend, random_starts(50), 99, seed=2)
    states = held_out.states[rng.choice(held_out.n_samples, 500, replace=False)]
    est = SampleLyapunov(horizon=50).fit(ds)
    sample = suple(est.spectrum(states))
    model = suple(model_spectrum(pend, states, 50))
    rho = spearmanr(sample, model).statistic
    assert rho >= 0.9, rho
    # Along a held-out recording (no Theiler window: not the fitted data).
    along = est.spectra_along(held_out)
    assert along.valid.sum() == 50 * (100 - 50)


# -- scikit-learn conventions ------------------------------------------------------------
def test_sklearn_conventions(linear_case):
    _, ds = linear_case
    est = SampleLyapunov(n_neighbors=25, horizon=5, order=2)
    assert clone(est).get_params() == est.get_params()
    est.set_params(horizon=6, n_bootstrap=50)
    assert est.horizon == 6 and est.n_bootstrap == 50
    for call in (est.spectra_along, est.global_spectrum, lambda: est.spectrum([0.0, 0.0])):
        with pytest.raises(NotFittedError):
            call()
    assert est.fit(ds) is est
    assert est.order_ == 2 and est.maps_.n_neighbors_ == 25
    assert not hasattr(clone(est), "maps_")


def test_auto_order():
    assert [auto_order(d) for d in (1, 2, 3, 4, 5, 6, 7)] == [3, 3, 3, 2, 2, 2, 1]


# -- bad input --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"horizon": 0}, "horizon=0 must be a whole number >= 1"),
        ({"horizon": 5, "evolution_steps": 2}, "horizon=5 must be a multiple of evolution"),
        ({"confidence": 1.5}, r"confidence=1.5 must be in \(0, 1\)"),
        ({"confidence": 0.0}, "confidence=0.0 must be > 0.0"),
        ({"n_bootstrap": 0}, "n_bootstrap=0 must be a whole number >= 1"),
        ({"block_length": 0}, "block_length=0 must be a whole number >= 1 or None"),
        ({"transient": -2}, "transient=-2 must be a whole number >= 0"),
        ({"base": 1.0}, "base=1.0 must be > 1.0"),
        ({"order": 5}, r"order=5 must be one of \[None, 'auto', 1, 2, 3\]"),
        ({"n_neighbors": 4}, "n_neighbors=4 must exceed the fit dimension 20"),
        ({"kernel": "flat"}, "kernel='flat' must be one of"),
    ],
)
def test_parameter_errors(linear_case, params, match):
    _, ds = linear_case
    with pytest.raises(ValueError, match=match):
        SampleLyapunov(**params).fit(ds)


def test_call_errors(linear_case):
    _, ds = linear_case
    est = SampleLyapunov(horizon=4).fit(ds)
    with pytest.raises(ValueError, match="fit expects a TrajectoryDataset"):
        SampleLyapunov().fit(ds.states)
    other = TrajectoryDataset(np.zeros((10, 3)), dt=0.5)
    with pytest.raises(ValueError, match="state_dim=3, action_dim=0 but the estimator"):
        est.spectra_along(other)
    wrong_dt = TrajectoryDataset(ds.states, ds.actions, dt=0.1, episode_ids=ds.episode_ids)
    with pytest.raises(ValueError, match="dt=0.1 but the fit used dt=0.5"):
        est.spectra_along(wrong_dt)
    with pytest.raises(ValueError, match="states must have shape"):
        est.spectrum(np.zeros(3))
    with pytest.raises(ValueError, match="horizon=0 must be a positive whole number"):
        est.spectrum(np.zeros(2), horizon=0)
    with pytest.raises(ValueError, match="transient=100 leaves no steps"):
        SampleLyapunov(horizon=4, transient=100).fit(ds).global_spectrum()


def test_short_episodes_are_absent_not_nan(linear_case):
    _, ds = linear_case
    along = SampleLyapunov(horizon=15).fit(ds).spectra_along()
    # Episodes of 16 samples: only the first has 15 future steps.
    assert along.valid.sum() == ds.n_episodes
    assert np.all(np.isfinite(along.spectra)) and not along.degenerate.any()
    assert along.horizon == 15 and along.dt == ds.dt


def test_constant_data_is_refused_at_fit_with_the_count():
    with pytest.raises(ValueError, match="only 1 distinct state.*50 samples"):
        SampleLyapunov(horizon=5).fit(TrajectoryDataset(np.ones((50, 2)), dt=1.0))


def test_degenerate_data_warn_once_and_never_give_nan():
    # A stuck stretch, then motion along a line: every neighbourhood is
    # degenerate (identical or rank-deficient points), yet the data move, so
    # the fit is not refused outright as a constant recording is.
    moving = 10.0 + np.arange(30)[:, None] * np.array([1.0, 2.0])
    ds = TrajectoryDataset(np.vstack([np.ones((50, 2)), moving]), dt=1.0)
    with pytest.warns(RuntimeWarning, match="80 of 80 neighbourhoods are degenerate"):
        est = SampleLyapunov(horizon=5).fit(ds)
    with pytest.warns(RuntimeWarning, match="1 of 1 neighbourhoods") as caught:
        lam = est.spectrum([1.0, 1.0])
    assert len(caught) == 1 and not np.any(np.isnan(lam))
    with pytest.raises(ValueError, match="degenerate"):
        SampleLyapunov(horizon=5, on_degenerate="raise").fit(ds)
    along = est.spectra_along()
    assert along.degenerate[along.valid].all() and not np.any(np.isnan(along.spectra))


# -- the iterated predictor against a per-state reference ----------------------------------
def _reference_local_map(est, ds, x, u):
    """One local fit by loops and np.linalg.lstsq (brute-force neighbours, intercept column)."""
    maps = est.maps_
    tr = ds.transitions()
    diff = (np.hstack([tr.states, tr.actions]) - np.r_[x, u]) / maps.scale_
    box = maps.boxsize_
    per = box > 0
    diff[:, per] -= box[per] * np.round(diff[:, per] / box[per])
    dist = np.sqrt((diff**2).sum(axis=1))
    nn = np.argsort(dist, kind="stable")[: maps.n_neighbors_]
    h = dist[nn[-1]]
    unit = diff[nn] / h
    columns = [np.ones(nn.size)]
    for degree in range(1, est.order_ + 1):
        for combo in combinations_with_replacement(range(unit.shape[1]), degree):
            columns.append(np.prod(unit[:, list(combo)], axis=1))
    design = np.column_stack(columns)
    n = ds.state_dim
    disp = maps._wrap_diff(tr.next_states[nn] - tr.states[nn])
    target = disp + diff[nn, :n] * maps.scale_[:n]
    sw = np.sqrt(np.clip(1.0 - (dist[nn] / h) ** 3, 0.0, None) ** 3)[:, None]
    coef = np.linalg.lstsq(design * sw, target * sw, rcond=None)[0]
    a = coef[1 : 1 + n].T / (h * maps.scale_[:n])
    return a, maps._wrap_state(x + coef[0])


def _reference_spectrum(est, ds, x, horizon):
    """The iterated predictor state by state, one numpy QR per step."""
    u = np.zeros(ds.action_dim)
    q, total = np.eye(ds.state_dim), np.zeros(ds.state_dim)
    for _ in range(horizon):
        a, x = _reference_local_map(est, ds, x, u)
        q, r = np.linalg.qr(a @ q)
        total += np.log(np.abs(np.diag(r)))
    return np.sort(total / (horizon * ds.dt))[::-1]


@pytest.mark.parametrize("order", [1, None])
def test_spectrum_matches_a_per_state_reference(order):
    pend = systems.get("pendulum", dt=0.1, substeps=10)
    rng = np.random.default_rng(3)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 40), rng.uniform(-5, 5, 40)])
    ds = record(pend, starts, 60, action_scale=1.0, seed=4)
    est = SampleLyapunov(horizon=6, order=order).fit(ds)
    # Starts on both sides of the angle seam and inside the data.
    states = np.array([[np.pi - 0.02, 0.5], [-np.pi + 0.02, -1.0], [0.4, 2.0], [-1.0, -3.0]])
    got = est.spectrum(states)
    for i, x in enumerate(states):
        np.testing.assert_allclose(
            got[i], _reference_spectrum(est, ds, x, 6), rtol=1e-8, atol=1e-8
        )


def test_fits_along_the_data_wait_for_their_first_use_when_nothing_is_reported(linear_case):
    _, ds = linear_case
    # The rule's count: n_neighbors="auto" computes the fits along the data in its
    # ladder (the global spectra it compares), and fit keeps them.
    eager = SampleLyapunov(horizon=5, on_degenerate="warn", n_neighbors=None).fit(ds)
    lazy = SampleLyapunov(horizon=5, on_degenerate="ignore", n_neighbors=None).fit(ds)
    assert lazy._along is None and eager._along is not None
    np.testing.assert_array_equal(lazy.spectrum([[0.1, 0.2]]), eager.spectrum([[0.1, 0.2]]))
    np.testing.assert_array_equal(lazy.jacobians_, eager.jacobians_)
    np.testing.assert_array_equal(lazy.spectra_along().spectra, eager.spectra_along().spectra)
    assert not hasattr(clone(lazy), "jacobians_")
