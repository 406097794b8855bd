"""The verdict on a CI-sized subset of the zoo: bad estimates are caught, good ones trusted.

Four systems at 100 points per mean period and N = 5000 (the series of
``benchmarks/bench_zoo.py``, references from ``benchmarks/zoo_references.json``),
full state. Measured (``benchmarks/bench_verdict.py --systems standard henon_3d
rossler_hyperchaos chua --n 5000``): Rössler hyperchaos +2433 % is flagged
unreliable (neighbours / evolution step), Hénon 3-D (+0.4 %), Chua (+3.6 %)
and the standard map are reliable (the standard map was +36 % and flagged
before the local fits wrapped the successors relative to each other).
"""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from lyapest import SampleLyapunov, TrajectoryDataset, max_lyapunov
from lyapest.embedding import default_lag, mean_period, mutual_information_lag
from lyapest.reliability import RELIABLE, SCALAR_LIMITS, UNRELIABLE
from lyapest.systems import zoo

REFERENCES = json.loads(
    (Path(__file__).resolve().parents[2] / "benchmarks" / "zoo_references.json").read_text()
)


def zoo_series(name: str, n: int = 5000, rate: float = 100.0):
    """``n + 1`` states on the attractor at ``rate`` points per mean period, and ``dt``."""
    base = zoo.get(name)
    if base.is_flow:
        dt = REFERENCES[name]["mean_period"] / rate
        s = zoo.get(name, dt=dt, substeps=max(1, math.ceil(dt / base.dt - 1e-9)))
        transient = int(round(20 * rate))
        start = base.rollout(base.typical_state, n_steps=int(100.0 / base.dt))[-1]
    else:
        dt, s, transient = 1.0, base, 1000
        start = base.rollout(base.typical_state, n_steps=1000)[-1]
    with np.errstate(all="ignore"):
        x = s.wrap(s.rollout(start, n_steps=transient + n)[transient:])
    return TrajectoryDataset(x, dt=dt, periods=s.periods)


@pytest.mark.parametrize(
    "name, status, rel_error",
    [
        ("henon_3d", RELIABLE, 0.02),
        ("chua", RELIABLE, 0.10),
        ("standard", RELIABLE, 0.05),  # was +36 % before the successors' wrap was mended
        ("rossler_hyperchaos", UNRELIABLE, None),  # +2433 %
    ],
)
def test_full_state_verdict_on_zoo_subset(name, status, rel_error):
    ds = zoo_series(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = SampleLyapunov(random_state=0).fit(ds).global_spectrum()
    reference = REFERENCES[name]["exponents"][0]
    error = abs(res.exponents[0] - reference) / reference
    assert res.verdict.status == status, (res.exponents[0], reference, res.verdict)
    if rel_error is not None:
        assert error < rel_error, (res.exponents[0], reference)
    else:
        assert error > 0.25 and res.verdict.reasons  # a bad number, and it says why


@pytest.mark.parametrize(
    "name, status, rel_error",
    [
        ("lozi", RELIABLE, 0.10),  # -5.6 %
        # Weak chaos (lambda_1 T = 0.26): the slope fitted from step 1 is the
        # pairs' initial transient (+1066 %), which passed every other check
        # ("reliable") before the transient check.
        ("moore_spiegel", UNRELIABLE, None),
    ],
)
def test_scalar_verdict_on_zoo_subset(name, status, rel_error):
    ds = zoo_series(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(ds.states[:, 0], ds.dt)
    reference = REFERENCES[name]["exponents"][0]
    error = abs(res.exponent - reference) / reference
    assert res.verdict.status == status, (res.exponent, reference, res.verdict)
    if rel_error is not None:
        assert error < rel_error, (res.exponent, reference)
    else:
        assert res.exponent > 0 and res.verdict.checks["transient"] > 0.75, res.verdict


@pytest.mark.parametrize(
    "name, status",
    [
        # +34 % (lambda_1 0.729 against 0.546): a slope that mixes the two
        # positive exponents passed every other check; twice the delay moves
        # it by 62 %.
        ("chen_hyperchaos", UNRELIABLE),
        ("lu", RELIABLE),  # -3.2 %, twice the delay moves it by 6 %
    ],
)
def test_scalar_estimate_that_depends_on_the_delay_is_flagged(name, status):
    ds = zoo_series(name, n=20_000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(ds.states[:, 0], ds.dt)
    limit = SCALAR_LIMITS["delay"][0]
    reference = REFERENCES[name]["exponents"][0]
    error = abs(res.exponent - reference) / reference
    assert res.verdict.status == status, (res.exponent, reference, res.verdict)
    if status == UNRELIABLE:
        assert error > 0.25 and res.verdict.checks["delay"] > limit, res.verdict
        assert "twice the delay" in str(res.verdict), res.verdict
    else:
        assert error < 0.10 and res.verdict.checks["delay"] < limit / 2, res.verdict


def test_weak_chaos_is_not_reported_as_no_chaos():
    """Moore-Spiegel (lambda_1 T = 0.26) at N = 2e4 used to read "no chaos detected".

    Its divergence curve was cut at four mean periods as saturated (its last
    quarter rose little), with the pairs still e^-2.5 of the attractor's size
    apart; extended, it shows the divergence. The slope fitted is still the
    pairs' initial transient (+786 %), and the verdict says so.
    """
    ds = zoo_series("moore_spiegel", n=20_000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(ds.states[:, 0], ds.dt, checks=False)
    assert res.verdict.status == UNRELIABLE, res.verdict
    assert "first mean period" in str(res.verdict), res.verdict
    assert res.exponent > 0 and res.verdict.checks["separation"] > -2.0, res.verdict


def test_weak_chaos_behind_strong_contraction_is_not_read_as_no_chaos():
    """Hindmarsh-Rose (lambda_1 = 0.0102, lambda_3 = -8.49) at N = 2e4, full state.

    "No chaos" used to mean lambda_1 under 1 % of the largest |lambda_i|: here
    0.085, above the true lambda_1, so even an exact estimate read "no chaos".
    On a flow the bar is now also at most 1 % of an e-fold per mean period
    (0.0011). The record holds 18 Lyapunov times. At the rule's 40
    neighbours the estimate (0.0042) moves with twice the neighbours; the
    default count from the data (80) gives 0.0096 (-6 %), whose second exponent
    (-0.25) is not the flow's zero: neither is trustworthy, and the verdict
    says why instead of claiming no chaos.
    """
    ds = zoo_series("hindmarsh_rose", n=20_000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rule = SampleLyapunov(random_state=0, n_neighbors=None).fit(ds).global_spectrum()
        auto = SampleLyapunov(random_state=0).fit(ds).global_spectrum()
    for res in (rule, auto):
        assert res.exponents[0] > 0
        assert res.exponents[0] < 0.01 * np.max(np.abs(res.exponents))  # the old "no chaos"
        assert res.verdict.status == UNRELIABLE, res.verdict
    assert "twice the neighbours" in str(rule.verdict), rule.verdict
    assert "no exponent near 0" in str(auto.verdict), auto.verdict
    reference = REFERENCES["hindmarsh_rose"]["exponents"][0]
    assert abs(auto.exponents[0] / reference - 1) < 0.10 < abs(rule.exponents[0] / reference - 1)


@pytest.mark.parametrize(
    "name, rel_error",
    [
        # Both read "unreliable" with exponent NaN before the map rules of
        # choose_embedding: delays of 77 and 12 iterations (minima of the
        # mutual information's noise) and dimension 10.
        ("duffing_map", 0.20),  # -14.5 %
        ("burgers", 0.20),  # -12.6 %
        # Its angle cut at 2 pi kept 2-4 % false neighbours in every
        # dimension, so the dimension was 10 (-88 %).
        ("standard", 0.05),  # -0.5 %
    ],
)
def test_scalar_path_on_maps_it_used_to_miss(name, rel_error):
    ds = zoo_series(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(ds.states[:, 0], ds.dt)
    reference = REFERENCES[name]["exponents"][0]
    assert (res.dim, res.lag) == (2, 1)
    assert res.verdict.status == RELIABLE, res.verdict
    assert abs(res.exponent - reference) / reference < rel_error, (res.exponent, reference)


def test_a_fit_the_curve_outgrows_is_flagged():
    """Sprott E (lambda_1 T = 0.31) at N = 2e4: the fit ends where the curve rises again.

    Its slope is fitted to a stretch after the pairs' initial jump that the
    curve leaves for a second, slower rise (-48 %); about half of the curve's
    rise comes after the fit, which the after_fit check reports.
    """
    ds = zoo_series("sprott_e", n=20_000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(ds.states[:, 0], ds.dt, checks=False)
    reference = REFERENCES["sprott_e"]["exponents"][0]
    assert abs(res.exponent - reference) / reference > 0.25  # the premise: a bad estimate
    assert res.verdict.status == UNRELIABLE
    assert res.verdict.checks["after_fit"] > SCALAR_LIMITS["after_fit"][0]
    assert "after the fit range" in str(res.verdict)


def test_a_flow_delay_is_at_most_a_quarter_of_its_mean_period():
    """Hyperchaotic Rössler at N = 2e4: the mutual information's first minimum
    lies beyond two mean periods (252 samples against a period of 106).

    Delay coordinates that far apart fold the attractor: the benchmark's
    series gave -31 % with the mutual information's 76 samples. At a quarter
    period (26 samples) the estimate is -1.4 %.
    """
    ds = zoo_series("rossler_hyperchaos", n=20_000)
    x = ds.states[:, 0]
    period = mean_period(x)
    assert mutual_information_lag(x) > period  # the premise: a delay past the mean period
    assert default_lag(x) == round(0.25 * period)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(x, ds.dt)
    reference = REFERENCES["rossler_hyperchaos"]["exponents"][0]
    assert res.lag == default_lag(x)
    assert abs(res.exponent - reference) / reference < 0.10, (res.exponent, reference)


def test_a_fit_within_the_first_lyapunov_time_of_a_strongly_chaotic_flow_is_trusted():
    """Chua's flow (lambda_1 T = 2.8) at N = 2e4: its exponential stage lies in the first period.

    The fit starts at 0.19 of a mean period, which the transient check
    measured against the period alone and flagged (+7.4 %, a good estimate);
    against the Lyapunov time (0.32 of a period) the fit starts after the turn.
    """
    ds = zoo_series("chua", n=20_000)
    x = ds.states[:, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = max_lyapunov(x, ds.dt)
    reference = REFERENCES["chua"]["exponents"][0]
    assert res.fit_range[0] < 0.25 * mean_period(x)  # the premise: early in the first period
    assert abs(res.exponent - reference) / reference < 0.10, (res.exponent, reference)
    assert res.verdict.status == RELIABLE, res.verdict
    assert res.verdict.checks["transient"] < SCALAR_LIMITS["transient"][0]
