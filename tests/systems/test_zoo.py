"""The benchmark zoo: registry, Jacobians, literature spectra and exact identities."""

import os

import numpy as np
import pytest

import lyapest
from lyapest import systems
from lyapest.systems import zoo
from tests.systems.test_jacobians import assert_close_relative, central_difference

ALL = zoo.available()
FLOWS = zoo.available(kind="flow")
MAPS = zoo.available(kind="map")


def attractor_states(system, batch=16, spacing=7, seed=0):
    """States on the attractor: a short transient from ``typical_state``, then every few steps.

    Each state is nudged by 1e-6 (periodic coordinates re-wrapped by the next
    step), so that long runs from them are independent orbits rather than
    shifted copies of one orbit, and their spread is an honest standard error.
    """
    transient = 300 if system.is_flow else 100
    traj = system.rollout(system.typical_state, n_steps=transient + batch * spacing)
    x = traj[transient + spacing :: spacing][:batch]
    return x + 1e-6 * np.random.default_rng(seed).standard_normal(x.shape)


# -- registry -----------------------------------------------------------------------------
def test_zoo_has_its_own_namespace():
    assert len(FLOWS) >= 25 and len(MAPS) >= 12
    assert not set(systems.available()) & {f"zoo.{n}" for n in ALL}
    assert not set(systems.available()) & set(ALL)
    s = systems.get("zoo.chua")
    assert isinstance(s, zoo.circuits.Chua) and s.name == "zoo.chua"
    assert systems.get("ZOO.Pwl-Jerk", dt=0.05).dt == 0.05
    assert zoo.get("chua").name == systems.get("zoo.chua").name


def test_unknown_zoo_name_lists_the_zoo():
    with pytest.raises(ValueError, match="unknown zoo system 'zoo.chuaa'.*chua"):
        systems.get("zoo.chuaa")
    with pytest.raises(ValueError, match="bad parameters for zoo system 'chua'"):
        zoo.get("chua", alfa=1.0)
    with pytest.raises(ValueError, match="kind='flows'"):
        zoo.available(kind="flows")


def test_every_system_names_its_source_and_families_cover_the_brief():
    rows = zoo.table()
    assert [r["name"] for r in rows] == ALL
    for row in rows:
        assert row["equations"], row["name"]
        if row["exponents"] is not None:
            assert row["exponents_source"] and row["tolerance"] > 0, row["name"]
            assert list(row["exponents"]) == sorted(row["exponents"], reverse=True)
    families = {r["family"] for r in rows}
    assert {"circuit", "hyperchaotic", "jerk", "oscillator", "conservative map"} <= families
    assert min(r["dim"] for r in rows if r["kind"] == "flow") >= 3


# -- Jacobians ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_jacobian_matches_finite_differences(name):
    s = zoo.get(name)
    x = attractor_states(s)
    u = np.zeros((x.shape[0], 0))
    _, jac, _ = s.dynamics(x, u, True)
    assert_close_relative(jac, central_difference(lambda z: s.dynamics(z, u)[0], x))


@pytest.mark.parametrize("name", FLOWS)
def test_step_tangent_matches_finite_differences(name):
    s = zoo.get(name, substeps=2)
    x = attractor_states(s)
    _, a = s.step_with_tangent(x)
    assert_close_relative(a, central_difference(s.step, x))


# -- literature spectra -------------------------------------------------------------------
def _model_reference(system, time_units, n_traj=4):
    steps = int(time_units / system.dt) if system.is_flow else int(time_units)
    # Starts one run length apart on one orbit: the runs cover disjoint stretches
    # of it, so their spread is an honest standard error even where nearby
    # orbits take longer than the run to separate (Thomas: ln(1e6)/0.035 = 400).
    x0 = attractor_states(system, batch=n_traj, spacing=steps)
    transient = int(20 / system.dt) if system.is_flow else 100
    return lyapest.global_spectrum(system, x0, n_steps=steps, transient=transient)


WITH_LITERATURE = [n for n in ALL if zoo.get(n).facts.exponents is not None]
#: Checked in every run: the maps and two cheap flows (the exact spectra have
#: tests of their own below); the other flows are
#: checked by the slow test (``LYAPEST_RUN_SLOW=1 pytest -m slow``, 5 min).
LITERATURE_FAST = [
    n
    for n in WITH_LITERATURE
    if (not zoo.get(n).is_flow and not zoo.get(n).facts.exact)
    or n in ("chua", "diffusionless_lorenz")
]
LITERATURE_SLOW = [
    n for n in WITH_LITERATURE if n not in LITERATURE_FAST and not zoo.get(n).facts.exact
]


def _check_literature(name, time_units, iterations, n_traj):
    s = zoo.get(name)
    facts = s.facts
    res = _model_reference(s, time_units if s.is_flow else iterations, n_traj)
    k = len(facts.exponents)
    lam, se = res.exponents[:k], res.stderr[:k]
    # The literature's quoted precision plus three standard errors of our own run.
    tol = facts.tolerance + 3 * se
    np.testing.assert_array_less(np.abs(lam - np.array(facts.exponents)), tol)


@pytest.mark.parametrize("name", LITERATURE_FAST)
def test_model_spectrum_matches_literature(name):
    _check_literature(name, 100.0, 20_000, 4)


@pytest.mark.slow
@pytest.mark.skipif(
    not os.environ.get("LYAPEST_RUN_SLOW"),
    reason="5 min of long model runs: set LYAPEST_RUN_SLOW=1 to run them",
)
@pytest.mark.parametrize("name", LITERATURE_SLOW)
def test_model_spectrum_matches_literature_long(name):
    _check_literature(name, 500.0, 100_000, 8)


# -- exact identities ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_sum_of_exponents_is_the_mean_volume_rate(name):
    s = zoo.get(name)
    x0 = attractor_states(s, batch=1)[0]
    n = 1000
    res = lyapest.global_spectrum(s, x0, n_steps=n, transient=0, n_checkpoints=1)
    traj = s.rollout(x0, n_steps=n)
    jac = s.jacobian(traj, np.zeros((traj.shape[0], 0)))
    if s.is_flow:
        # sum(lambda) = time average of div F (Liouville); trapezoidal average over the run.
        div = np.trace(jac, axis1=1, axis2=2)
        rate = 0.5 * (div[:-1] + div[1:]).mean()
        assert res.exponents.sum() == pytest.approx(rate, rel=2e-3, abs=2e-3)
    else:
        # sum(lambda) = mean log|det J| along the orbit (the product's determinant).
        rate = np.log(np.abs(np.linalg.det(jac[:-1]))).mean()
        assert res.exponents.sum() == pytest.approx(rate, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    ("name", "log_det"),
    [
        ("lozi", np.log(0.5)),
        ("duffing_map", np.log(0.2)),
        ("dissipative_standard", np.log(0.1)),
        ("henon_3d", np.log(0.1)),
        ("zaslavsky", -3.0),
        ("ikeda", 2 * np.log(0.9)),
        ("kaplan_yorke", np.log(3 * 0.2)),
        ("standard", 0.0),
        ("gingerbreadman", 0.0),
        ("cat", 0.0),
    ],
)
def test_constant_determinant_maps(name, log_det):
    res = lyapest.global_spectrum(zoo.get(name), n_steps=5000, transient=100)
    assert res.exponents.sum() == pytest.approx(log_det, abs=1e-9)


@pytest.mark.parametrize(
    ("name", "div"),
    [
        ("chen", -35.0 - 3.0 + 28.0),
        ("diffusionless_lorenz", -1.0),
        ("thomas", -3 * 0.18),
        ("halvorsen", -3 * 1.27),
        ("burke_shaw", -10.0 - 1.0),
        ("rucklidge", -2.0 - 1.0),
        ("quadratic_jerk", -2.017),
        ("windmi", -0.7),
        ("sprott_s", -1.0),
        ("ueda", -0.05),
    ],
)
def test_constant_divergence_flows(name, div):
    # div F is constant: the exponents sum to it (to the RK4 step's accuracy).
    res = lyapest.global_spectrum(zoo.get(name), n_steps=1000, transient=100)
    assert res.exponents.sum() == pytest.approx(div, rel=1e-5)


def test_standard_map_exponents_come_in_a_plus_minus_pair():
    res = lyapest.global_spectrum(zoo.get("standard"), n_steps=20000, transient=100)
    lam1, lam2 = res.exponents
    assert lam1 > 0.5  # strongly chaotic at K = 6
    assert lam1 + lam2 == pytest.approx(0.0, abs=1e-9)


def test_cat_map_spectrum_is_log_abs_eigenvalues():
    s = zoo.get("cat")
    eig = np.log(np.abs(np.linalg.eigvals(s.jacobian(s.typical_state[None], None)[0])))
    res = lyapest.global_spectrum(s, n_steps=1000, transient=10)
    np.testing.assert_allclose(res.exponents, np.sort(eig)[::-1], atol=1e-9)
    np.testing.assert_allclose(res.exponents, s.facts.exponents, atol=s.facts.tolerance)


def test_kaplan_yorke_spectrum_is_its_diagonal():
    # Triangular Jacobians: exponents ln a and ln b, up to the O(1/n) alignment
    # transient of the frame; their sum is exact at every step.
    s = zoo.get("kaplan_yorke")
    n = 20_000
    res = lyapest.global_spectrum(s, n_steps=n, transient=0)
    np.testing.assert_allclose(res.exponents, s.facts.exponents, atol=1.0 / n)
    assert res.exponents.sum() == pytest.approx(sum(s.facts.exponents), abs=1e-9)


@pytest.mark.parametrize("name", ["tent", "bernoulli"])
def test_piecewise_constant_slope_maps_are_exact(name):
    s = zoo.get(name)
    res = lyapest.global_spectrum(s, n_steps=5000, transient=100)
    np.testing.assert_allclose(res.exponents, s.facts.exponents, atol=s.facts.tolerance)


def test_forced_oscillator_phase_is_periodic_and_neutral():
    s = zoo.get("ueda")
    assert s.periods == (None, None, 2 * np.pi)
    res = lyapest.global_spectrum(s, n_steps=2000, transient=500)
    assert np.min(np.abs(res.exponents)) < 1e-9  # d phi' / d anything = 0
