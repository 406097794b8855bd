"""The checks at fit for embedded angles and undeclared periodic coordinates (issue 18)."""

import warnings

import numpy as np
import pytest

from lyapest import (
    CoordinateError,
    CoordinateWarning,
    LocalLinearMaps,
    SampleLyapunov,
    TrajectoryDataset,
    load_builtin,
    model_spectrum,
    record,
    suple,
    systems,
)
from lyapest.coordinate_checks import check_coordinates, find_coordinate_issues
from lyapest.datasets import builtin_names

HORIZON = 20  # 1 s at dt = 0.05 s (gymnasium's Pendulum-v1 step)
# Near upright, on both sides of the seam at +-pi, and two ordinary states.
QUERIES = np.array([[np.pi - 0.05, 0.0], [-np.pi + 0.05, 0.0], [1.0, 0.0], [0.0, 0.0]])


@pytest.fixture(scope="module")
def pendulum_data():
    pend = systems.get("pendulum", dt=0.05, substeps=2)
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 200), rng.uniform(-8, 8, 200)])
    return pend, record(pend, starts, 100, seed=1)


def as_observations(ds):
    """(cos theta, sin theta, omega): gymnasium Pendulum-v1's observation."""
    theta = ds.states[:, 0]
    obs = np.column_stack([np.cos(theta), np.sin(theta), ds.states[:, 1]])
    return TrajectoryDataset(obs, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids)


def without_periods(ds, states=None):
    states = ds.states if states is None else states
    return TrajectoryDataset(states, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids)


# -- embedded angles ------------------------------------------------------------------
@pytest.mark.parametrize("estimator", [SampleLyapunov, LocalLinearMaps])
def test_cos_sin_observation_is_refused_with_the_arctan2_fix(pendulum_data, estimator):
    _, ds = pendulum_data
    with pytest.raises(CoordinateError) as err:
        estimator().fit(as_observations(ds))
    msg = str(err.value)
    assert "coordinates 0 (x0) and 1 (x1) lie on the unit circle" in msg
    assert "theta0 = np.arctan2(states[:, 1], states[:, 0])" in msg
    assert "angles = np.column_stack([theta0, states[:, 2]])" in msg
    assert "periods=[2 * np.pi, None]" in msg
    assert "check_coordinates='ignore'" in msg
    assert isinstance(err.value, ValueError)


def test_following_the_message_gives_the_model_spectrum(pendulum_data):
    pend, ds = pendulum_data
    obs = as_observations(ds)
    # The fix the message shows, verbatim but for the variable names.
    states, actions, episode_ids = obs.states, obs.actions, obs.episode_ids
    theta0 = np.arctan2(states[:, 1], states[:, 0])
    angles = np.column_stack([theta0, states[:, 2]])
    dataset = TrajectoryDataset(
        angles, actions, dt=0.05, episode_ids=episode_ids, periods=[2 * np.pi, None]
    )
    fixed = suple(SampleLyapunov(horizon=HORIZON).fit(dataset).spectrum(QUERIES))
    model = suple(model_spectrum(pend, QUERIES, HORIZON))
    np.testing.assert_allclose(fixed, model, rtol=0.05, atol=0.05)
    # Ignoring the check gives the silently wrong answer the check is there for:
    # measured SuPLE 0.51 at upright against the model's 3.57, 0% degenerate.
    est = SampleLyapunov(horizon=HORIZON, check_coordinates="ignore").fit(obs)
    q = np.column_stack([np.cos(QUERIES[:, 0]), np.sin(QUERIES[:, 0]), QUERIES[:, 1]])
    wrong = suple(est.spectrum(q))
    assert est.fit_diagnostics_.degenerate.mean() == 0.0
    assert abs(wrong[0] - model[0]) > 0.5 * model[0]


def test_two_embedded_angles_anywhere_in_the_state():
    # Acrobot-v1's observation order, shuffled: (w1, cos t1, w2, sin t1, cos t2, sin t2).
    rng = np.random.default_rng(0)
    t1, t2 = rng.uniform(-np.pi, np.pi, (2, 500))
    w1, w2 = rng.normal(size=(2, 500))
    states = np.column_stack([w1, np.cos(t1), w2, np.sin(t1), np.cos(t2), np.sin(t2)])
    states = states.astype(np.float32)  # gymnasium's observations are float32
    ds = TrajectoryDataset(states, dt=0.2, episode_ids=np.repeat(np.arange(10), 50))
    issues = find_coordinate_issues(ds)
    assert [i.coordinates for i in issues] == [(1, 3), (4, 5)]
    with pytest.raises(CoordinateError) as err:
        check_coordinates(ds)
    msg = str(err.value)
    assert "theta0 = np.arctan2(states[:, 3], states[:, 1])" in msg
    assert "theta1 = np.arctan2(states[:, 5], states[:, 4])" in msg
    assert "np.column_stack([states[:, 0], theta0, states[:, 2], theta1])" in msg
    assert "episode_ids=episode_ids, periods=[None, 2 * np.pi, None, 2 * np.pi])" in msg


# -- undeclared periods --------------------------------------------------------------
def test_forgotten_period_is_refused_with_the_periods_fix(pendulum_data):
    _, ds = pendulum_data
    with pytest.raises(CoordinateError) as err:
        SampleLyapunov().fit(without_periods(ds))
    msg = str(err.value)
    assert "state coordinate 0 (x0) has no declared period" in msg
    assert "angle of period 2 * np.pi" in msg
    assert (
        "TrajectoryDataset(states, actions, dt=0.05, episode_ids=episode_ids, "
        "periods=[2 * np.pi, None])" in msg
    )


def test_forgotten_period_in_degrees(pendulum_data):
    _, ds = pendulum_data
    degrees = np.column_stack([np.degrees(ds.states[:, 0]), ds.states[:, 1]])
    with pytest.raises(CoordinateError, match=r"periods=\[360.0, None\]"):
        LocalLinearMaps().fit(without_periods(ds, degrees))
    declared = TrajectoryDataset(
        degrees, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids, periods=[360.0, None]
    )
    assert find_coordinate_issues(declared) == []


def test_forgotten_period_gives_spurious_exponents_at_the_seam(pendulum_data):
    pend, ds = pendulum_data
    with pytest.warns(CoordinateWarning, match="no declared period"):
        est = SampleLyapunov(horizon=HORIZON, check_coordinates="warn", on_degenerate="ignore")
        est.fit(without_periods(ds))
    # Just below theta = pi, where the recorded paths jump across the undeclared
    # seam, the iterated predictor's value is arbitrary: it moves between 0 and
    # 80 with a 1e-9 change of the query or a different (exact) neighbour search's
    # rounding, so the test asks for many wrong states, not for one value.
    # Measured, 8 states from pi - 0.15 to pi - 0.01: 6 of 8 more than 50 % off,
    # the largest 57.6 (83.6 with median-split trees) against the model's 3.1-3.6.
    seam = np.column_stack([np.linspace(np.pi - 0.15, np.pi - 0.01, 8), np.zeros(8)])
    wrong = suple(est.spectrum(seam))  # the only other sign: a generic degenerate flag
    model = suple(model_spectrum(pend, seam, HORIZON))
    assert (np.abs(wrong - model) > 0.5 * model).sum() >= 5
    assert wrong.max() > 5 * model.max()
    # Fine away from the seam.
    away = suple(est.spectrum(QUERIES[2:]))
    np.testing.assert_allclose(
        away, suple(model_spectrum(pend, QUERIES[2:], HORIZON)), rtol=0.05, atol=0.05
    )


def test_opt_out_and_its_validation(pendulum_data):
    _, ds = pendulum_data
    obs = as_observations(ds)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        LocalLinearMaps(check_coordinates="ignore").fit(obs)
    with pytest.warns(CoordinateWarning, match="unit circle"):
        LocalLinearMaps(check_coordinates="warn").fit(obs)
    with pytest.raises(ValueError, match="check_coordinates='no' must be one of"):
        SampleLyapunov(check_coordinates="no").fit(ds)
    assert check_coordinates(obs, "ignore") == []


# -- no false alarms -------------------------------------------------------------------
@pytest.mark.parametrize("name", builtin_names())
def test_no_false_alarm_on_the_builtin_datasets(name):
    assert find_coordinate_issues(load_builtin(name)) == []


def test_no_false_alarm_on_the_benchmark_systems():
    names = [f"zoo.{n}" for n in systems.zoo.available()]
    names += ["lorenz", "henon", "rossler", "logistic"]
    for name in names:
        system = systems.get(name)
        ds = record(system, system.typical_state, 2000, transient=200)
        assert find_coordinate_issues(ds) == [], name


def test_no_false_alarm_on_robot_recordings(pendulum_data):
    # Pendulum, cart-pole, double pendulum from random starts with their periods.
    _, ds = pendulum_data
    assert find_coordinate_issues(ds) == []
    rng = np.random.default_rng(0)
    for name in ("cartpole", "double_pendulum"):
        system = systems.get(name, dt=0.1, substeps=10)
        hi = np.array([2.0 if p is None else np.pi for p in system.periods])
        starts = rng.uniform(-1, 1, size=(50, system.state_dim)) * hi
        assert find_coordinate_issues(record(system, starts, 100, seed=0)) == [], name


def test_estimate_command_refuses_and_opts_out(pendulum_data, tmp_path, capsys):
    from lyapest.cli import main

    _, ds = pendulum_data
    path = tmp_path / "obs.npz"
    as_observations(ds.subset(range(40))).save(path)
    assert main(["estimate", str(path), "--horizon", "10"]) == 1
    err = capsys.readouterr().err
    assert "lie on the unit circle" in err and "np.arctan2(states[:, 1], states[:, 0])" in err
    assert "Traceback" not in err
    assert main(["estimate", str(path), "--horizon", "10", "--check-coordinates", "ignore"]) == 0


def test_constant_columns_are_no_angle():
    # (1, 0) at every sample is on the unit circle but does not move: not an angle.
    rng = np.random.default_rng(0)
    x = np.column_stack([np.ones(200), np.zeros(200), rng.normal(size=200)])
    assert find_coordinate_issues(TrajectoryDataset(x, dt=1.0)) == []
