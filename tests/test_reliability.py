"""The verdict: no chaos on periodic and fixed-point data, reliable on known chaos."""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lyapest import SampleLyapunov, TrajectoryDataset, max_lyapunov, systems
from lyapest.reliability import (
    GLOBAL_LIMITS,
    NO_CHAOS,
    RELIABLE,
    UNRELIABLE,
    exact_repeat_fraction,
    global_verdict,
    halves_disagreement,
    judge,
    looks_like_flow,
    relative_change,
)


def van_der_pol(n=8000, dt=0.07, mu=1.0):
    """The limit cycle of van der Pol's oscillator (exponents 0 and negative)."""
    t = np.arange(n + 2000) * dt
    sol = solve_ivp(
        lambda _, z: [z[1], mu * (1 - z[0] ** 2) * z[1] - z[0]],
        (0, t[-1]),
        [2.0, 0.0],
        t_eval=t,
        rtol=1e-10,
        atol=1e-10,
    )
    return sol.y.T[2000:], dt


def damped_spiral(n=8000, dt=0.05, rate=0.05):
    """Linear focus converging to its fixed point: both exponents -rate."""
    t = np.arange(n) * dt
    return np.exp(-rate * t)[:, None] * np.c_[np.cos(t), np.sin(t)], dt


T = 0.05 * np.arange(8000)


# -- the pieces ---------------------------------------------------------------------------
def test_judge_fails_above_limit_and_on_inf_but_skips_nan():
    limits = {"a": (0.1, "a is {value:.0%}"), "b": (0.1, "b is {value}")}
    assert judge({"a": 0.05, "b": np.nan}, limits).status == RELIABLE
    v = judge({"a": 0.2, "b": np.inf}, limits)
    assert v.status == UNRELIABLE and v.reasons == ("a is 20%", "b is inf")
    v = judge({"a": 0.2}, limits, no_chaos="flat")
    assert v.status == NO_CHAOS and v.reasons == ("flat",) and v.checks == {"a": 0.2}
    assert str(v) == "no chaos detected: flat"


def test_relative_change():
    assert relative_change(2.0, 2.5) == pytest.approx(0.25)
    assert relative_change(2.0, np.nan) == np.inf
    assert relative_change(0.0, 0.0) == 0.0


def test_repeats_flow_and_halves():
    t = np.arange(4000) * 2 * np.pi / 100  # 100 samples per period, exactly
    circle = np.c_[np.cos(t), np.sin(t)]
    assert exact_repeat_fraction(circle) > 0.9  # 100 distinct of 4000, to rounding
    assert looks_like_flow(circle)
    henon = systems.get("henon").rollout([0.1, 0.1], n_steps=3000)[100:]
    assert exact_repeat_fraction(henon) == 0.0
    assert not looks_like_flow(henon)
    blocks = np.array([[1.0, -1.0], [1.0, -1.0], [1.2, -1.0], [1.2, -1.0]])
    assert halves_disagreement(blocks, np.ones(4)) == pytest.approx(0.2)


def test_on_a_flow_the_zero_bar_is_at_most_a_percent_of_an_e_fold_per_period():
    """A strongly contracting direction does not lift the "no chaos" bar above weak chaos."""
    from types import SimpleNamespace

    t = np.arange(4000) * 0.05
    flow = np.c_[np.cos(t), 0.5 * np.sin(t)]  # consecutive samples close: a flow
    fit = SimpleNamespace(degenerate=np.zeros(10, bool), relative_residual=np.full(10, 1e-3))
    blocks, steps = np.array([[0.012, -10.0], [0.012, -10.0]]), np.ones(2)
    weak = np.array([0.012, -10.0])  # 0.12 % of |lambda_2|, 7.5 % of an e-fold per period 2 pi
    old = global_verdict(weak, blocks, steps, fit, flow)
    assert old.status == NO_CHAOS and "largest |lambda_i|" in old.reasons[0]
    new = global_verdict(weak, blocks, steps, fit, flow, rate_scale=1 / (2 * np.pi))
    assert new.status != NO_CHAOS, new
    flat = global_verdict(np.array([1e-4, -10.0]), blocks, steps, fit, flow, rate_scale=0.16)
    assert flat.status == NO_CHAOS and "e-fold per mean period" in flat.reasons[0]
    # A map's iterations are its time unit: the rate scale is not used.
    jumps = np.random.default_rng(0).standard_normal((4000, 2))
    assert global_verdict(weak, blocks, steps, fit, jumps, rate_scale=0.16).status == NO_CHAOS


# -- periodic and fixed-point data say "no chaos detected" ------------------------------
@pytest.mark.parametrize("data", [van_der_pol, damped_spiral], ids=["limit-cycle", "fixed-point"])
def test_global_spectrum_says_no_chaos(data):
    x, dt = data()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = SampleLyapunov(random_state=0, checks="fast").fit(TrajectoryDataset(x, dt=dt))
        res = res.global_spectrum()
    assert res.verdict.status == NO_CHAOS, res.verdict
    assert res.exponents[0] < 1e-3
    assert not np.isinf(res.exponents).any()


def test_exactly_periodic_recording_gives_no_chaos_not_minus_inf():
    t = np.arange(8000) * 2 * np.pi / 100
    # An ellipse, not the unit circle: a (cos, sin) pair is refused at fit as an embedded angle.
    ds = TrajectoryDataset(np.c_[2 * np.cos(t), -np.sin(t)], dt=2 * np.pi / 100)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = SampleLyapunov(random_state=0).fit(ds).global_spectrum()
    assert res.verdict.status == NO_CHAOS and "repeat" in res.verdict.reasons[0]
    assert not np.isinf(res.exponents).any()


def test_damped_spiral_exponents_are_measured():
    x, dt = damped_spiral()
    res = SampleLyapunov(random_state=0, checks="fast").fit(TrajectoryDataset(x, dt=dt))
    np.testing.assert_allclose(res.global_spectrum().exponents, [-0.05, -0.05], atol=1e-3)


@pytest.mark.parametrize(
    "series",
    [
        pytest.param(lambda: van_der_pol()[0][:, 0], id="limit-cycle"),
        pytest.param(
            lambda: (
                np.cos(0.05 * np.arange(8000)) + 0.5 * np.cos(0.05 * np.sqrt(2) * np.arange(8000))
            ),
            id="quasi-periodic",
        ),
        pytest.param(lambda: damped_spiral(rate=0.002)[0][:, 0], id="fixed-point"),
    ],
)
def test_max_lyapunov_says_no_chaos(series):
    with pytest.warns(RuntimeWarning, match=NO_CHAOS):
        res = max_lyapunov(series(), 0.05)
    assert res.verdict.status == NO_CHAOS, res.verdict
    assert res.exponent == 0.0 and res.verdict.reasons


# -- chaos -------------------------------------------------------------------------------
def test_lorenz_full_state_is_reliable():
    lorenz = systems.get("lorenz")
    x = lorenz.rollout(lorenz.typical_state, n_steps=10_000)[1000:]
    res = SampleLyapunov(random_state=0).fit(TrajectoryDataset(x, dt=lorenz.dt)).global_spectrum()
    assert res.exponents[0] == pytest.approx(0.906, rel=0.05)
    assert res.verdict.status == RELIABLE, res.verdict
    assert set(res.verdict.checks) >= {"neighbours", "evolution", "halves", "zero_exponent"}
    assert all(res.verdict.checks[k] <= GLOBAL_LIMITS[k][0] for k in GLOBAL_LIMITS)
