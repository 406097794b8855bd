"""The fully actuated double pendulum: the Acrobot's physics with a shoulder torque."""

import numpy as np
import pytest

from lyapest import model_spectrum, systems
from tests.systems.test_jacobians import assert_close_relative, central_difference

NAME = "fully_actuated_double_pendulum"


@pytest.fixture
def states():
    rng = np.random.default_rng(11)
    x = rng.uniform(-np.pi, np.pi, size=(16, 4))
    x[:, [1, 3]] *= 2.0
    return x


@pytest.fixture
def actions():
    return np.random.default_rng(12).uniform(-4.0, 4.0, size=(16, 2))


def test_registered_with_two_torques_and_the_acrobots_facts():
    s = systems.get(NAME)
    assert isinstance(s, systems.FullyActuatedDoublePendulum)
    assert isinstance(s, systems.DoublePendulum)
    assert s.action_names == ("shoulder_torque", "elbow_torque")
    facts, acrobot = s.facts, systems.DoublePendulum.facts
    assert facts.action_limit == 4.0 and facts.control_dt == 0.1
    assert facts.ranges == acrobot.ranges and facts.horizon_seconds == acrobot.horizon_seconds


def test_state_and_action_jacobians_match_central_differences(states, actions):
    s = systems.get(NAME)
    _, jac, jac_u = s.dynamics(states, actions, True)
    assert_close_relative(jac, central_difference(lambda z: s.dynamics(z, actions)[0], states))
    assert_close_relative(jac_u, central_difference(lambda v: s.dynamics(states, v)[0], actions))
    s = systems.get(NAME, dt=0.1, substeps=10)
    _, a, b = s.step_with_tangent(states, actions, action_tangent=True)
    assert_close_relative(a, central_difference(lambda z: s.step(z, actions), states))
    assert_close_relative(b, central_difference(lambda v: s.step(states, v), actions))


def test_zero_shoulder_torque_is_the_acrobot(states, actions):
    full = systems.get(NAME, dt=0.1, substeps=10)
    acrobot = systems.get("double_pendulum", dt=0.1, substeps=10)
    elbow_only = actions.copy()
    elbow_only[:, 0] = 0.0
    x_full, a_full, b_full = full.step_with_tangent(states, elbow_only, action_tangent=True)
    x_acro, a_acro, b_acro = acrobot.step_with_tangent(states, actions[:, 1:], action_tangent=True)
    np.testing.assert_array_equal(x_full, x_acro)
    np.testing.assert_array_equal(a_full, a_acro)
    # The action tangent goes through a (4, 2) instead of a (4, 1) product: rounding only.
    np.testing.assert_allclose(b_full[:, :, 1:], b_acro, rtol=1e-13, atol=1e-15)


def test_unforced_energy_conserved_with_rk4_at_a_small_step():
    s = systems.get(NAME, dt=0.01)
    traj = s.rollout(np.array([2.0, 1.0, -1.0, 2.0]), n_steps=2000)  # 20 s
    energy = s.energy(traj)
    assert np.abs(energy - energy[0]).max() / energy[0] < 1e-6


def test_power_of_the_torques_is_the_rate_of_change_of_energy(states, actions):
    # dE/dt = tau1 theta1_dot + tau2 theta2_dot: the shoulder torque does work on
    # the absolute angle, the elbow's on the relative one.
    s = systems.get(NAME)
    field = s.dynamics(states, actions)[0]
    grad = central_difference(lambda z: s.energy(z)[:, None], states)[:, 0]
    rate = np.einsum("bi,bi->b", grad, field)
    power = actions[:, 0] * states[:, 1] + actions[:, 1] * states[:, 3]
    np.testing.assert_allclose(rate, power, rtol=1e-6, atol=1e-6)


def test_sum_of_exponents_is_mean_log_det_through_model_spectrum(states, actions):
    s = systems.get(NAME, dt=0.1, substeps=10)
    horizon = 30
    lam = model_spectrum(s, states, horizon=horizon, action=actions)
    z, log_det = states, np.zeros(len(states))
    for _ in range(horizon):
        z, jac = s.step_with_tangent(z, actions)
        log_det += np.linalg.slogdet(jac)[1]
    # Not trivially zero: volume in (q, q') changes with det M(q) along the path.
    assert np.abs(log_det).max() > 0.05
    np.testing.assert_allclose(lam.sum(1), log_det / (horizon * s.dt), rtol=1e-8, atol=1e-10)
