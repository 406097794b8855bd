"""Delay embedding, the choice of its parameters, and spectra of embedded series."""

import numpy as np
import pytest

import lyapest.embedded_spectra as embedded_spectra
import lyapest.embedding as embedding
from lyapest import TrajectoryDataset, systems
from lyapest.embedded_spectra import embedded_spectrum, match_reversed
from lyapest.embedding import (
    cao_dimension,
    choose_embedding,
    delay_embed,
    embed_dataset,
    false_nearest_neighbors,
    mean_period,
    mutual_information,
    mutual_information_lag,
    nearest_neighbors,
)

LORENZ = np.array([0.9056, 0.0, -14.5723])
HENON = np.array([0.41922, -1.62319])


def _series(name, n, transient=1000):
    system = systems.get(name)
    traj = system.rollout(system.typical_state, n_steps=n + transient - 1)
    return traj[transient:, 0], system.dt


@pytest.fixture(scope="module")
def lorenz_x():
    return _series("lorenz", 20000, transient=2000)


@pytest.fixture(scope="module")
def henon_x():
    return _series("henon", 5000)


# -- delay_embed --------------------------------------------------------------------------
def test_delay_embed_scalar():
    x = np.arange(10.0)
    y = delay_embed(x, dim=3, lag=2)
    assert y.shape == (6, 3)
    np.testing.assert_array_equal(y[0], [0, 2, 4])
    np.testing.assert_array_equal(y[-1], [5, 7, 9])
    y[0, 0] = -1.0  # a copy, not a view of x
    assert x[0] == 0.0


def test_delay_embed_channels():
    x = np.stack([np.arange(6.0), 10 + np.arange(6.0)], axis=1)
    y = delay_embed(x, dim=2, lag=3)
    assert y.shape == (3, 4)
    np.testing.assert_array_equal(y[1], [1, 4, 11, 14])


def test_delay_embed_dim_one_is_identity():
    x = np.random.default_rng(0).random(20)
    np.testing.assert_array_equal(delay_embed(x, 1, 5)[:, 0], x)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dim": 0, "lag": 1}, "dim=0 must be a positive whole number"),
        ({"dim": 2, "lag": 0}, "lag=0 must be a positive whole number"),
        ({"dim": True, "lag": 1}, "dim=True must be a positive whole number"),
        ({"dim": 2.0, "lag": 1}, r"dim=2.0 must be a positive whole number"),
        (
            {"dim": 4, "lag": 5},
            r"too short for an embedding with dim=4, lag=5: it needs at least 17",
        ),
    ],
)
def test_delay_embed_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        delay_embed(np.arange(16.0), **kwargs)


def test_delay_embed_bad_input():
    with pytest.raises(ValueError, match=r"NaN or infinite values \(samples \[3\]"):
        delay_embed([0.0, 1.0, 2.0, np.inf, 4.0], 2, 1)
    with pytest.raises(ValueError, match="is empty"):
        delay_embed([], 2, 1)
    with pytest.raises(ValueError, match=r"shape \(N,\) or \(N, c\)"):
        delay_embed(np.zeros((3, 3, 3)), 2, 1)


# -- the delay -------------------------------------------------------------------------
def test_mutual_information_of_a_gaussian_process():
    """AR(1) with coefficient rho: I(tau) = -ln(1 - rho^(2 tau)) / 2 nats."""
    rng = np.random.default_rng(1)
    n, rho = 20000, 0.9
    x = np.empty(n)
    x[0] = rng.standard_normal()
    for i in range(1, n):
        x[i] = rho * x[i - 1] + np.sqrt(1 - rho**2) * rng.standard_normal()
    mi = mutual_information(x, 6)
    # The histogram bias is the same for every lag: measure it on independent pairs.
    floor = mutual_information(rng.standard_normal(n), 1)[1]
    lags = np.arange(1, 7)
    np.testing.assert_allclose(mi[1:] - floor, -0.5 * np.log(1 - rho ** (2 * lags)), rtol=0.12)
    assert mi[0] > mi[1]  # I(0) is the entropy of the binned series


def test_mutual_information_lag_lorenz(lorenz_x):
    x, dt = lorenz_x
    # The first AMI minimum of Lorenz x lies near 0.16-0.17 time units.
    assert 0.12 <= mutual_information_lag(x) * dt <= 0.20


def test_mutual_information_lag_of_maps_is_one(henon_x):
    assert mutual_information_lag(henon_x[0]) == 1
    assert mutual_information_lag(_series("logistic", 5000)[0]) == 1


def test_mutual_information_bad_input():
    with pytest.raises(ValueError, match="max_lag=10 must be below the series length"):
        mutual_information(np.arange(10.0), 10)
    with pytest.raises(ValueError, match="x is constant"):
        mutual_information_lag(np.ones(100))
    with pytest.raises(ValueError, match="bins=1 must be at least 2"):
        mutual_information(np.arange(100.0), 3, bins=1)


def test_mean_period_of_a_sine():
    t = np.arange(10000)
    assert mean_period(np.sin(2 * np.pi * t / 50.0)) == pytest.approx(50.0, rel=0.01)


# -- neighbours -------------------------------------------------------------------------
@pytest.mark.parametrize("theiler, k", [(0, 1), (3, 2), (40, 1)])
def test_nearest_neighbors_match_brute_force(monkeypatch, theiler, k):
    monkeypatch.setattr(embedding, "_CHUNK", 37)  # exercise the chunking
    x, _ = _series("lorenz", 400)
    y = delay_embed(x, 3, 8)
    dist, idx = nearest_neighbors(y, theiler, k=k)
    full = np.linalg.norm(y[:, None] - y[None, :], axis=-1)
    rows = np.arange(y.shape[0])
    full[np.abs(rows[:, None] - rows[None, :]) <= theiler] = np.inf
    expected = np.sort(full, axis=1)[:, :k]
    np.testing.assert_allclose(dist, expected, rtol=1e-12)
    np.testing.assert_allclose(full[rows[:, None], idx], expected, rtol=1e-12)
    assert np.all(np.abs(idx - rows[:, None]) > theiler)


def test_nearest_neighbors_window_too_large():
    with pytest.raises(ValueError, match="fewer than k=1 neighbours outside a Theiler window"):
        nearest_neighbors(np.random.default_rng(0).random((20, 2)), 10)


# -- the dimension ----------------------------------------------------------------------
def test_false_nearest_neighbors(henon_x, lorenz_x):
    fnn = false_nearest_neighbors(henon_x[0], lag=1, max_dim=4)
    assert fnn[0] > 0.5 and np.all(fnn[1:] < 0.01)
    x, _ = lorenz_x
    fnn = false_nearest_neighbors(x, lag=16, max_dim=4)
    assert fnn[0] > 0.5 and fnn[1] > 0.01 and np.all(fnn[2:] < 0.01)


def test_false_nearest_neighbors_stop_below(henon_x):
    fnn = false_nearest_neighbors(henon_x[0], lag=1, max_dim=5, stop_below=0.01)
    assert np.isfinite(fnn[:2]).all() and np.isnan(fnn[2:]).all()


def test_cao_dimension(henon_x):
    e1, e2 = cao_dimension(henon_x[0], lag=1, max_dim=5)
    assert e1[0] < 0.5 and np.all(e1[1:] > 0.9)  # saturates from m = 2
    assert np.any(np.abs(e2 - 1.0) > 0.1)  # deterministic, not noise


def test_choose_embedding(henon_x, lorenz_x):
    assert (choose_embedding(henon_x[0]).dim, choose_embedding(henon_x[0]).lag) == (2, 1)
    assert choose_embedding(henon_x[0], method="cao").dim == 2
    choice = choose_embedding(lorenz_x[0])
    assert choice.dim == 3 and choice.method == "fnn"
    assert choose_embedding(lorenz_x[0], dim=5, lag=7).dim == 5


def _zoo_first_coordinate(name, n=5000, transient=1000):
    s = systems.get(f"zoo.{name}")
    return s.wrap(s.rollout(s.typical_state, n_steps=n + transient)[transient:])[:, 0]


@pytest.mark.parametrize("name", ["duffing_map", "burgers"])
def test_choose_embedding_gives_a_map_lag_one(name):
    """A map's iterates are not oversampled: the delay is 1, not a minimum of the MI's noise."""
    x = _zoo_first_coordinate(name)
    # The premise: a spurious first minimum far from 1. Where it falls depends on the
    # series' last bits, which a chaotic map's rollout takes from the CPU's floating
    # point (Holmes' Duffing map: 42 on one machine, 46 on another; Burgers: 12).
    assert mutual_information_lag(x) >= 10
    choice = choose_embedding(x)
    assert (choice.lag, choice.dim) == (1, 2)


@pytest.mark.parametrize("name", ["cat", "standard"])
def test_choose_embedding_fnn_fallback_on_an_angle_cut_at_two_pi(name):
    """An angle taken mod 2 pi keeps a floor of false neighbours in every dimension."""
    x = _zoo_first_coordinate(name)
    choice = choose_embedding(x)
    assert np.all(choice.statistic[1:] >= 0.01)  # the premise: no dimension below 1 %
    assert choice.dim == 2 and choice.statistic[1] < 0.05
    assert choose_embedding(x, fnn_fallback=0.01).dim == 10  # the old rule: max_dim


def test_choose_embedding_bad_method(henon_x):
    with pytest.raises(ValueError, match="method='pca' must be 'fnn' or 'cao'"):
        choose_embedding(henon_x[0], method="pca")


# -- datasets ---------------------------------------------------------------------------
def test_embed_dataset_shapes_and_names():
    x = np.sin(0.1 * np.arange(200)) + 0.3 * np.cos(0.37 * np.arange(200))
    ds = embed_dataset(x, dt=0.1, dim=3, lag=4, name="v")
    assert isinstance(ds, TrajectoryDataset)
    assert ds.states.shape == (192, 3) and ds.dt == 0.1
    assert ds.state_names == ("v(t)", "v(t+4)", "v(t+8)")
    np.testing.assert_array_equal(ds.states, delay_embed(x, 3, 4))


def test_embed_dataset_keeps_episodes_apart():
    x = np.arange(30.0)
    ids = np.repeat([0, 1], [20, 10])
    ds = embed_dataset(x, dim=2, lag=3, episode_ids=ids)
    assert ds.n_episodes == 2 and ds.n_samples == 17 + 7
    # No vector mixes samples of both episodes.
    assert np.all(ds.states[:, 1] - ds.states[:, 0] == 3)


def test_embed_dataset_errors():
    with pytest.raises(ValueError, match="episode 1 has 4 samples, too short for dim=2, lag=3"):
        embed_dataset(np.arange(24.0), dim=2, lag=3, episode_ids=np.repeat([0, 1], [20, 4]))
    with pytest.raises(ValueError, match="x has 2 channels: give dim"):
        embed_dataset(np.random.default_rng(0).random((100, 2)))
    with pytest.raises(ValueError, match="episode_ids must have shape"):
        embed_dataset(np.arange(24.0), dim=2, lag=1, episode_ids=[0, 1])


# -- spectra of embedded series and spurious exponents ------------------------------------
def test_match_reversed():
    forward = np.array([6.7, 0.93, -0.1, -15.4])
    backward = np.array([15.0, 0.92, -0.03, -13.9])
    np.testing.assert_array_equal(match_reversed(forward, backward), [-1, 1, 2, 3])
    # Nothing in common: nothing matched.
    assert np.all(match_reversed([5.0, 1.0], [-3.0, -9.0]) == -1)


def test_lorenz_from_x_alone(lorenz_x):
    """Must-show: Lorenz x, N = 20000: lambda_1 within 5 %, no spurious positive exponent."""
    x, dt = lorenz_x
    res = embedded_spectrum(x, dt)
    assert res.dim == 3 and not res.spurious.any()
    assert res.exponents[0] == pytest.approx(LORENZ[0], rel=0.05)
    assert abs(res.exponents[1]) < 0.05
    assert res.exponents[2] == pytest.approx(LORENZ[2], rel=0.05)
    assert (res.exponents > 0.05).sum() == 1
    assert res.ci_low[0] <= LORENZ[0] <= res.ci_high[0]


def test_lorenz_spurious_positive_exponent_is_flagged(lorenz_x):
    """A 4-dimensional embedding has one spurious exponent, here large and positive."""
    x, dt = lorenz_x
    res = embedded_spectrum(x, dt, dim=4)
    assert res.spurious.sum() == 1
    assert res.forward[res.spurious][0] > 2.0  # what the forward fit alone would report
    assert res.exponents.size == 3
    assert (res.exponents > 0.2).sum() == 1  # only lambda_1 is reported as positive
    assert res.exponents[0] == pytest.approx(LORENZ[0], rel=0.07)


def test_henon_from_x_with_extra_dimensions(henon_x):
    x, _ = henon_x
    res = embedded_spectrum(x, dim=3)
    assert res.spurious.sum() == 1
    np.testing.assert_allclose(res.exponents, HENON, rtol=0.02)
    # Rosenstein on the same embedding agrees within 25 %: the verdict trusts it.
    assert res.verdict.status == "reliable" and res.verdict.checks["methods"] < 0.25


def test_embedded_spectrum_warns_when_nothing_matches(monkeypatch, henon_x):
    monkeypatch.setattr(embedded_spectra, "match_reversed", lambda f, b, r, a: np.full(len(f), -1))
    with pytest.warns(RuntimeWarning, match="no exponent of the embedded series passes"):
        res = embedded_spectrum(henon_x[0][:2000])
    assert res.exponents.size == 0 and res.max_exponent == -np.inf
