"""Periodic wrapping and seconds-to-steps: the two conventions every module shares."""

import numpy as np
import pytest

import lyapest
from lyapest import systems
from lyapest.conventions import seconds_to_steps, wrap_periodic


def test_wrap_periodic_lands_in_the_half_open_period_and_keeps_the_angle():
    rng = np.random.default_rng(0)
    x = rng.uniform(-50, 50, (1000, 3))
    periods = (2 * np.pi, None, 1.0)
    w = wrap_periodic(x, periods)
    assert np.all((w[:, 0] >= -np.pi) & (w[:, 0] < np.pi))
    assert np.all((w[:, 2] >= -0.5) & (w[:, 2] < 0.5))
    np.testing.assert_array_equal(w[:, 1], x[:, 1])  # not periodic: untouched
    # The same angle: sine and cosine unchanged, and whole turns removed.
    np.testing.assert_allclose(np.sin(w[:, 0]), np.sin(x[:, 0]), atol=1e-12)
    np.testing.assert_allclose(np.cos(w[:, 0]), np.cos(x[:, 0]), atol=1e-12)
    turns = (x[:, 2] - w[:, 2]) / 1.0
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
    # +p/2 maps to -p/2 (half-open), and the input is not modified.
    edge = np.array([np.pi, 0.0, 0.5])
    np.testing.assert_array_equal(wrap_periodic(edge, periods), [-np.pi, 0.0, -0.5])
    assert edge[0] == np.pi


def test_wrap_periodic_is_what_systems_and_datasets_use():
    dp = systems.get("double_pendulum")
    x = np.array([[7.0, 8.0, -7.0, 9.0]])
    np.testing.assert_array_equal(dp.wrap(x), wrap_periodic(x, dp.periods))
    ds = lyapest.TrajectoryDataset(np.zeros((3, 4)), dt=0.1, periods=dp.periods)
    np.testing.assert_array_equal(ds.wrap(x), wrap_periodic(x, dp.periods))
    assert lyapest.wrap_periodic is wrap_periodic


def test_wrap_periodic_bad_periods():
    with pytest.raises(ValueError, match="periods has 1 entries but the states have"):
        wrap_periodic(np.zeros((2, 3)), (1.0,))
    with pytest.raises(ValueError, match="must be positive numbers or None"):
        wrap_periodic(np.zeros(2), (-1.0, None))


@pytest.mark.parametrize(
    "seconds, dt, steps",
    [
        (0.4, 0.1, 4),
        (2.0, 0.1, 20),
        (0.4, 0.01, 40),
        (1.0, 0.1, 10),
        (0.3, 0.1, 3),
        (0.01, 0.1, 1),
    ],
)
def test_seconds_to_steps_rounds_to_the_nearest_step_and_at_least_one(seconds, dt, steps):
    assert seconds_to_steps(seconds, dt) == steps
    assert lyapest.seconds_to_steps is seconds_to_steps


def test_seconds_to_steps_ties_round_to_even_as_round_does():
    assert seconds_to_steps(0.25, 0.1) == round(0.25 / 0.1) == 2
    assert seconds_to_steps(0.35, 0.1) == round(0.35 / 0.1)


def test_exact_seconds_to_steps_needs_whole_steps():
    assert seconds_to_steps(0.4, 0.1, exact=True) == 4
    with pytest.raises(ValueError, match=r"horizon_seconds=0.45 must be a positive whole number"):
        seconds_to_steps(0.45, 0.1, exact=True, name="horizon_seconds")
    with pytest.raises(ValueError, match=r"h=0.01 must be a positive whole number of control"):
        seconds_to_steps(0.01, 0.1, exact=True, name="h")


@pytest.mark.parametrize("seconds", [0.0, -1.0, float("inf"), float("nan"), "soon"])
def test_seconds_to_steps_refuses_non_durations(seconds):
    with pytest.raises(ValueError, match="must be a finite positive number of seconds"):
        seconds_to_steps(seconds, 0.1)
    with pytest.raises(ValueError, match="dt=0 must be a finite positive number"):
        seconds_to_steps(1.0, 0)
