"""``SampleLyapunov(n_neighbors="auto")``: the neighbour count chosen from the data.

Measurement noise is what it is for. On Lorenz (``dt = 0.01``, N = 10^4) with
0.5 % noise the default 40 neighbours span a few noise widths and their maps
stretch the noise (``lambda_1`` 10.3 against 0.906); the count doubled until
``lambda_1`` at it and at twice it agree within the verdict's neighbours limit
is 160 (0.697, -23 %; ``docs/validation.md``, "Measurement noise"), which
the verdict flags for its dependence on the evolution step (24 %).
"""

import warnings

import numpy as np
import pytest

from lyapest import SampleLyapunov, TrajectoryDataset
from lyapest.reliability import GLOBAL_LIMITS, UNRELIABLE, relative_change
from tests.conftest import LORENZ_LAMBDA1, fit_global


def test_on_clean_data_auto_keeps_the_rules_count_and_its_estimate(lorenz):
    x, dt = lorenz
    x = x[:5000]
    rule, g0 = fit_global(x, dt, n_neighbors=None, checks="fast")
    auto, g1 = fit_global(x, dt, checks="fast")  # the default
    assert SampleLyapunov().n_neighbors == "auto"
    assert auto.maps_.n_neighbors_ == rule.maps_.n_neighbors_ == 40
    assert [k for k, _ in auto.n_neighbors_path_] == [40, 80]
    assert rule.n_neighbors_path_ is None
    np.testing.assert_array_equal(g1.exponents, g0.exponents)
    np.testing.assert_array_equal(g1.ci_low, g0.ci_low)
    assert g1.verdict == g0.verdict  # its neighbours check read from the path, not refitted


def test_auto_on_too_few_transitions_to_double_fits_once(monkeypatch):
    """Twice the rule's count beyond a tenth of the transitions: nothing to compare."""
    calls = []
    original = SampleLyapunov._refit
    monkeypatch.setattr(
        SampleLyapunov,
        "_refit",
        lambda self, *a, **kw: calls.append(kw) or original(self, *a, **kw),
    )
    x = np.random.default_rng(0).standard_normal((300, 2))
    est = SampleLyapunov(horizon=5, checks="fast").fit(TrajectoryDataset(x, dt=1.0))
    assert est.n_neighbors_path_ == [] and not calls
    rule = SampleLyapunov(horizon=5, checks="fast", n_neighbors=None).fit(
        TrajectoryDataset(x, dt=1.0)
    )
    assert est.maps_.n_neighbors_ == rule.maps_.n_neighbors_


def test_on_noisy_data_auto_finds_the_count_where_lambda1_settles(lorenz):
    x, dt = lorenz
    noisy = x + 0.005 * x.std(0) * np.random.default_rng(0).standard_normal(x.shape)
    _, g0 = fit_global(noisy, dt, n_neighbors=None)  # the rule's count
    assert g0.exponents[0] > 5 * LORENZ_LAMBDA1 and g0.verdict.status == UNRELIABLE
    auto, g1 = fit_global(noisy, dt, n_neighbors="auto")
    path = auto.n_neighbors_path_
    counts = [k for k, _ in path]
    assert counts == [40 * 2**i for i in range(len(counts))]
    k = auto.maps_.n_neighbors_
    i = counts.index(k)
    # The chosen count is the first that twice the count confirms.
    assert relative_change(path[i][1], path[i + 1][1]) <= GLOBAL_LIMITS["neighbours"][0]
    assert all(
        relative_change(a[1], b[1]) > GLOBAL_LIMITS["neighbours"][0]
        for a, b in zip(path[:i], path[1 : i + 1], strict=True)
    )
    assert g1.exponents[0] == pytest.approx(path[i][1])
    assert abs(g1.exponents[0] / LORENZ_LAMBDA1 - 1) < 0.3, g1.exponents
    # Settled in the neighbour count; the maps over twice the steps still
    # move it by 24 % (noise shrinks the fitted maps), which the verdict says.
    assert g1.verdict.checks["neighbours"] <= GLOBAL_LIMITS["neighbours"][0]
    assert g1.verdict.status == UNRELIABLE and "twice the steps" in str(g1.verdict)


def test_auto_is_the_only_word_n_neighbors_takes():
    with pytest.raises(ValueError, match="n_neighbors='many' must be one of"):
        SampleLyapunov(n_neighbors="many").fit(
            TrajectoryDataset(np.random.default_rng(0).standard_normal((200, 2)), dt=1.0)
        )


def test_a_refit_without_auto_forgets_the_path(lorenz):
    """The verdict reuses the path's lambda_1 at twice the count: never one of an older fit."""
    x, dt = lorenz
    est, _ = fit_global(x[:3000], dt, n_neighbors="auto", checks="fast")
    assert est.n_neighbors_path_
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est.set_params(n_neighbors=40, checks="full").fit(TrajectoryDataset(x[3000:6000], dt=dt))
        g = est.global_spectrum()
    assert est.n_neighbors_path_ is None
    fresh = SampleLyapunov(random_state=0, n_neighbors=40).fit(
        TrajectoryDataset(x[3000:6000], dt=dt)
    )
    assert g.verdict.checks["neighbours"] == fresh.global_spectrum().verdict.checks["neighbours"]


def test_comparison_reports_keep_the_rules_count():
    """Spectra at states were measured at the rule's count, and their fits are many."""
    from lyapest.compare.comparison import _prototype

    assert _prototype(None, None, 10).n_neighbors is None
    assert _prototype(None, {"n_neighbors": 60}, 10).n_neighbors == 60


def test_fit_keeps_the_ladders_maps_and_fits_along_the_data(lorenz):
    """Not fitted twice: the estimator at the chosen count is the ladder's own."""
    x, dt = lorenz
    ds = TrajectoryDataset(x[:5000], dt=dt)
    auto = SampleLyapunov(random_state=0, checks="fast", on_degenerate="ignore").fit(ds)
    assert auto._along is not None  # from the ladder's global spectrum
    rule = SampleLyapunov(random_state=0, checks="fast", on_degenerate="ignore", n_neighbors=40)
    rule.fit(ds)
    np.testing.assert_array_equal(auto.jacobians_, rule.jacobians_)
    assert auto.maps_.on_degenerate == "ignore" and auto.maps_.n_neighbors_ == 40
