"""Rosenstein and Wolf maximum-exponent estimators against literature values."""

import numpy as np
import pytest

from lyapest import systems
from lyapest.classic import linear_region, max_lyapunov, rosenstein, wolf
from lyapest.embedding import delay_embed

LORENZ_L1 = 0.9056
HENON_L1 = 0.41922
LOGISTIC_L1 = np.log(2.0)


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


@pytest.fixture(scope="module")
def logistic_x():
    return _series("logistic", 5000)


# -- defaults that work: only dt given -------------------------------------------------
@pytest.mark.parametrize(
    "fixture, reference",
    [("lorenz_x", LORENZ_L1), ("henon_x", HENON_L1), ("logistic_x", LOGISTIC_L1)],
)
def test_max_lyapunov_defaults_within_5_percent(request, fixture, reference):
    x, dt = request.getfixturevalue(fixture)
    res = max_lyapunov(x, dt)
    assert res.exponent == pytest.approx(reference, rel=0.05)


def test_default_choices_are_the_expected_embeddings(lorenz_x, henon_x, logistic_x):
    lorenz = max_lyapunov(*lorenz_x)
    assert (lorenz.dim, lorenz.subsample) == (3, True)
    assert 12 <= lorenz.lag <= 20  # first AMI minimum of Lorenz x near 0.16 time units
    assert (max_lyapunov(*henon_x).dim, max_lyapunov(*henon_x).lag) == (2, 1)
    logistic = max_lyapunov(*logistic_x)
    assert (logistic.dim, logistic.lag, logistic.subsample) == (1, 1, False)


@pytest.mark.parametrize(
    "fixture, reference, rel",
    [
        ("lorenz_x", LORENZ_L1, 0.10),
        ("henon_x", HENON_L1, 0.05),
        ("logistic_x", LOGISTIC_L1, 0.05),
    ],
)
def test_wolf_defaults(request, fixture, reference, rel):
    x, dt = request.getfixturevalue(fixture)
    res = wolf(x, dt)
    assert res.exponent == pytest.approx(reference, rel=rel)
    assert res.n_replacements > 0
    assert res.log_stretch.size > 100


def test_wolf_replacements_are_aligned(lorenz_x):
    assert wolf(*lorenz_x).median_angle < 0.3


# -- the result object ------------------------------------------------------------------
def test_rosenstein_result_fields(henon_x):
    x, dt = henon_x
    res = rosenstein(x, dt)
    start, stop = res.fit_range
    assert 1 <= start < stop <= res.divergence.size
    assert res.time.shape == res.divergence.shape == res.n_pairs.shape
    np.testing.assert_allclose(res.time, np.arange(res.divergence.size) * dt)
    # The fitted line passes through the curve over the fit range.
    line = res.intercept + res.exponent * res.time[start:stop]
    assert np.max(np.abs(line - res.divergence[start:stop])) < 0.3
    # The curve saturates: the last quarter rises far less than the fitted part.
    assert res.divergence[-1] - res.divergence[3 * res.divergence.size // 4] < 0.5
    assert res.n_pairs[0] > 0.95 * (x.size - res.dim + 1)


def test_divergence_matches_brute_force_reference():
    """The batched curve equals a direct O(N^2) implementation of Rosenstein's method."""
    x, _ = _series("henon", 600)
    dim, lag, theiler, n_steps = 2, 1, 3, 12
    res = rosenstein(x, dim=dim, lag=lag, theiler=theiler, n_steps=n_steps, subsample=False)
    y = delay_embed(x, dim, lag)
    m = y.shape[0]
    dist = np.linalg.norm(y[:, None, :] - y[None, :, :], axis=-1)
    idx = np.arange(m)
    dist[np.abs(idx[:, None] - idx[None, :]) <= theiler] = np.inf
    nn = np.argmin(dist, axis=1)
    expected = []
    for k in range(n_steps + 1):
        ok = np.maximum(idx, nn) + k < m
        d = np.linalg.norm(y[idx[ok] + k] - y[nn[ok] + k], axis=1)
        expected.append(np.mean(np.log(d[d > 0])))
    np.testing.assert_allclose(res.divergence, expected, rtol=1e-12, atol=1e-12)


def test_invariant_to_scale_and_offset(henon_x):
    x, _ = henon_x
    a = rosenstein(x)
    b = rosenstein(3.0 * x + 7.0)
    assert (a.dim, a.lag, a.fit_range) == (b.dim, b.lag, b.fit_range)
    assert b.exponent == pytest.approx(a.exponent, rel=1e-9)


def test_exponent_is_per_unit_time(henon_x):
    x, _ = henon_x
    assert rosenstein(x, dt=0.5).exponent == pytest.approx(2.0 * rosenstein(x).exponent)


def test_deterministic(lorenz_x):
    assert max_lyapunov(*lorenz_x).exponent == max_lyapunov(*lorenz_x).exponent


def test_periodic_signal_reports_no_chaos():
    t = np.arange(5000) * 0.05
    with pytest.warns(RuntimeWarning, match="pairs of nearest neighbours stay close"):
        res = rosenstein(np.sin(t), 0.05)
    assert res.exponent == 0.0
    assert res.verdict.status == "no chaos detected"


@pytest.mark.parametrize(
    "series",
    [
        pytest.param(np.sin(2 * np.pi * np.arange(20000) / 100), id="sine-100-samples-per-period"),
        pytest.param(
            systems.get("logistic", r=3.2).rollout([0.3], n_steps=3000)[500:, 0], id="period-2-map"
        ),
    ],
)
def test_exactly_periodic_data_say_no_chaos_instead_of_crashing(series):
    # Every delay vector has an exact copy a period later: no pair separates.
    with pytest.warns(RuntimeWarning, match="no chaos detected"):
        res = max_lyapunov(series)
    assert res.exponent == 0.0
    assert res.verdict.status == "no chaos detected"
    assert res.verdict.reasons


def test_chaotic_series_verdict_is_reliable(henon_x):
    res = max_lyapunov(henon_x[0])
    assert res.verdict.status == "reliable" and res.verdict.reasons == ()
    assert set(res.verdict.checks) >= {"dimension", "halves", "separation"}
    assert "delay" not in res.verdict.checks  # a map's delay is 1: nothing to double


def test_explicit_fit_range_and_n_steps(henon_x):
    x, dt = henon_x
    res = rosenstein(x, dt, n_steps=20, fit_range=(2, 9))
    assert res.divergence.size == 21
    assert res.fit_range == (2, 9)
    assert res.exponent == pytest.approx(HENON_L1, rel=0.05)


def test_linear_region_finds_the_ramp():
    rng = np.random.default_rng(0)
    y = np.r_[np.linspace(0.0, 1.0, 10) ** 2, 1.0 + 0.5 * np.arange(1, 41), np.full(30, 21.0)]
    y = y + 1e-3 * rng.standard_normal(y.size)
    start, stop = linear_region(y, window=3)
    assert 8 <= start <= 12 and 48 <= stop <= 52


def test_linear_region_none_for_a_flat_curve():
    assert linear_region(np.zeros(50), window=2) is None


# -- bad input ---------------------------------------------------------------------------
def test_nan_rejected():
    x = np.sin(np.arange(500) * 0.1)
    x[17] = np.nan
    with pytest.raises(ValueError, match=r"NaN or infinite values \(samples \[17\]"):
        max_lyapunov(x, 0.1)
    with pytest.raises(ValueError, match="NaN or infinite"):
        wolf(x, 0.1)


def test_too_short_for_embedding():
    with pytest.raises(ValueError, match="too short for an embedding with dim=5, lag=10"):
        rosenstein(np.arange(30.0), dim=5, lag=10, theiler=0)


def test_too_short_for_curve():
    with pytest.raises(ValueError, match="and 200 further steps"):
        rosenstein(np.random.default_rng(0).random(100), dim=2, lag=1, theiler=1, n_steps=200)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dt": 0.0}, r"dt=0.0 must be a finite positive number"),
        ({"dt": -1.0}, r"dt=-1.0 must be a finite positive number"),
        ({"dim": 0}, r"dim=0 must be a positive whole number"),
        ({"lag": 1.5}, r"lag=1.5 must be a positive whole number"),
        ({"theiler": -2}, r"theiler=-2 must be a non-negative whole number"),
        ({"n_steps": 0}, r"n_steps=0 must be a positive whole number"),
        ({"fit_range": (5, 2)}, r"fit_range=\(5, 2\) must satisfy"),
    ],
)
def test_bad_rosenstein_parameters(henon_x, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rosenstein(henon_x[0], **kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"evolve": 0}, r"evolve=0 must be a positive whole number"),
        ({"max_distance": -1.0}, r"max_distance=-1.0 must be a finite positive number"),
        ({"min_distance": 5.0, "max_distance": 1.0}, r"min_distance=5.0 must be non-negative"),
        ({"n_candidates": 0}, r"n_candidates=0 must be a positive whole number"),
    ],
)
def test_bad_wolf_parameters(henon_x, kwargs, match):
    with pytest.raises(ValueError, match=match):
        wolf(henon_x[0], **kwargs)


def test_two_dimensional_input_rejected():
    with pytest.raises(ValueError, match=r"x must have shape \(N,\)"):
        max_lyapunov(np.zeros((100, 2)))
