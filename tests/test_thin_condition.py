"""``thin_condition``: thin directions of a neighbourhood enter its local fit linearly.

Hyperchaotic Rössler's z coordinate spends most of the time on a thin
sheet near 0, where the neighbourhoods' linear designs have condition
numbers of 10³–10⁵; the cubic or quadratic monomials of that coordinate
alias the curvature along the sheet into its slope, and λ1 comes out 21
times the model's at N = 5000 (52 times at 2·10⁴). Measured here (100
points per mean period, N = 5000, ``zoo_series``): default λ1 2.354
(+2035 %), ``thin_condition=100`` 0.1046 (−5.1 %); Chua 0.3230 → 0.3285
(−1.2 % → +0.5 %, 7 % of its neighbourhoods thin).
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lyapest import LocalLinearMaps, SampleLyapunov
from lyapest.lstsq import polynomial_features, unprojected
from tests.systems.test_zoo_verdict import REFERENCES, zoo_series


@pytest.fixture(scope="module")
def rossler_hyperchaos():
    return zoo_series("rossler_hyperchaos")


def _lambda1(ds, **params):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = SampleLyapunov(random_state=0, checks="fast", n_bootstrap=1, **params).fit(ds)
        return est, est.global_spectrum().exponents[0]


def test_thin_sheet_no_longer_blows_up_lambda1(rossler_hyperchaos):
    reference = REFERENCES["rossler_hyperchaos"]["exponents"][0]
    _, default = _lambda1(rossler_hyperchaos, n_neighbors=None)  # the rule's count
    est, thin = _lambda1(rossler_hyperchaos, thin_condition=100, n_neighbors=None)
    assert default > 10 * reference  # the failure this mends (+2035 %)
    assert abs(thin - reference) < 0.10 * reference, (thin, reference)
    # Most of its neighbourhoods are thin (the sheet): the rule is what changed the fits.
    assert np.mean(est.fit_diagnostics_.condition > 100) > 0.5


def test_neighbourhoods_no_thinner_are_fitted_as_without_it():
    ds = zoo_series("chua")
    plain = LocalLinearMaps(order=3, on_degenerate="ignore").fit(ds).along()
    thin = LocalLinearMaps(order=3, on_degenerate="ignore", thin_condition=100).fit(ds).along()
    wide = plain.condition <= 100
    assert 0 < (~wide).sum() < wide.sum()  # both kinds occur on Chua's attractor
    np.testing.assert_array_equal(thin.A[wide], plain.A[wide])
    np.testing.assert_array_equal(thin.condition, plain.condition)  # linear design unchanged
    assert not np.allclose(thin.A[~wide], plain.A[~wide])


def test_linear_maps_are_unaffected(rossler_hyperchaos):
    # Order 1 has no higher-order monomials to drop.
    a = LocalLinearMaps(on_degenerate="ignore").fit(rossler_hyperchaos).along().A
    b = LocalLinearMaps(on_degenerate="ignore", thin_condition=100)
    np.testing.assert_array_equal(b.fit(rossler_hyperchaos).along().A, a)


@pytest.mark.parametrize("value", [1.0, 0.5, -3.0, float("nan"), "100"])
def test_bad_thin_condition_is_named(rossler_hyperchaos, value):
    with pytest.raises((ValueError, TypeError), match="thin_condition"):
        LocalLinearMaps(order=2, thin_condition=value).fit(rossler_hyperchaos)


@given(
    d=st.integers(2, 6),
    order=st.integers(2, 3),
    data=st.data(),
    seed=st.integers(0, 2**32 - 1),
)
@settings(max_examples=40, deadline=None)
def test_unprojected_polynomial_is_the_same_function(d, order, data, seed):
    # sum_m c_m mono_m(P v) == sum_m c'_m mono_m(v) for every v: the thin fit's
    # polynomial evaluates (the blend, spectrum()) as any other fit's.
    rank = data.draw(st.integers(1, d - 1))
    rng = np.random.default_rng(seed)
    basis = np.linalg.qr(rng.standard_normal((3, d, d)))[0][..., :rank]
    projector = basis @ basis.transpose(0, 2, 1)
    q = polynomial_features(np.zeros((1, d)), order).shape[-1]
    coef = rng.standard_normal((3, q, 2))
    v = rng.uniform(-1, 1, size=(3, 40, d))
    projected = polynomial_features(v @ projector, order)
    projected[..., :d] = v  # the linear columns stay unprojected
    np.testing.assert_allclose(
        polynomial_features(v, order) @ unprojected(coef, projector, order),
        projected @ coef,
        atol=1e-9,
    )


def test_blend_uses_the_thin_fits(rossler_hyperchaos):
    # The blend's polynomials at the recorded samples are the thin fits.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        blend = SampleLyapunov(predictor="blend", thin_condition=100, checks="fast")
        local = SampleLyapunov(thin_condition=100, checks="fast")
        a = blend.fit(rossler_hyperchaos).jacobians_
        b = local.fit(rossler_hyperchaos).jacobians_
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
