"""Reference controllers: the pendulum, cart-pole and fully actuated double pendulum tasks
are solvable from rest."""

import gymnasium as gym
import numpy as np
import pytest

from lyapest import systems
from rl.controllers import decode_observations, lqr_gain, reference_controller
from rl.evaluate import evaluate_policy
from rl.tasks import get as get_task


@pytest.mark.parametrize(
    "name", ["pendulum", "cartpole", "double_pendulum", "fully_actuated_double_pendulum"]
)
def test_decode_inverts_the_environment_observation(name):
    env = gym.make(get_task(name).env_id).unwrapped
    rng = np.random.default_rng(0)
    # Within every observation clip limit (the cart-pole's track is ±2.4 m).
    states = env.system.wrap(rng.uniform(-2.0, 2.0, size=(20, env.system.state_dim)))
    decoded = decode_observations(env.system, env.observations(states))
    np.testing.assert_allclose(decoded, states, atol=1e-6)  # float32 observations


def test_decode_rejects_wrong_width():
    with pytest.raises(ValueError, match="observations have 4 columns; pendulum"):
        decode_observations(systems.get("pendulum"), np.zeros((2, 4)))


def test_lqr_gain_stabilises_the_linearised_step_map():
    pend = systems.get("pendulum", dt=0.1, substeps=10)
    upright = np.array([np.pi, 0.0])
    gain = lqr_gain(pend, upright, [1.0, 1.0])
    _, a, b = pend.step_with_tangent(upright[None], np.zeros((1, 1)), action_tangent=True)
    closed = a[0] - b[0] @ gain
    assert np.abs(np.linalg.eigvals(a[0])).max() > 1.0  # upright is unstable open loop
    assert np.abs(np.linalg.eigvals(closed)).max() < 1.0


@pytest.mark.parametrize(
    ("name", "max_error"),
    # Measured test errors: 1.068, 0.665 and 1.012 rad, all 5/5 (SAC with the quadratic
    # reward: 1.058, 0.772 on the first two); docs/results/reference_controllers.md.
    [("pendulum", 1.1), ("cartpole", 0.7), ("fully_actuated_double_pendulum", 1.05)],
)
def test_reference_controller_swings_up_and_balances(name, max_error):
    env = gym.make(get_task(name).env_id)
    result = evaluate_policy(reference_controller(env), name)
    assert result.success.sum() >= 4
    assert result.test_error < max_error
    summary = result.summary()
    if name == "fully_actuated_double_pendulum":
        # Balanced, the tip stands l1 + l2 = 2 m above the pivot; it starts 2 m below.
        assert result.tip_height.shape == result.distances.shape
        assert result.tip_height[:, 0] == pytest.approx(-2.0, abs=0.05)
        assert np.median(summary["tip_last_quarter"]) == pytest.approx(2.0, abs=0.02)
        assert max(summary["tip_max"]) <= 2.0 + 1e-9
    else:
        assert result.tip_height is None and "tip_max" not in summary


def test_unknown_system_is_named():
    class Fake:
        system = systems.get("lorenz")
        max_action = 1.0

    with pytest.raises(ValueError, match="no reference controller for system 'lorenz'"):
        reference_controller(Fake())


@pytest.mark.parametrize(
    ("name", "min_successes", "max_error"),
    # Measured from the authors' resets: 5/5 at 0.303, 5/5 at 0.621, 4/5 at 1.179 rad.
    [("pendulum", 5, 0.35), ("cartpole", 5, 0.65), ("double_pendulum", 4, 1.25)],
)
def test_paper_profile_reference_controllers(name, min_successes, max_error):
    env = gym.make(get_task(name).env_id, profile="paper")
    result = evaluate_policy(reference_controller(env), name, env_kwargs={"profile": "paper"})
    assert result.success.sum() >= min_successes
    assert result.test_error < max_error


def test_saturated_lqr_holds_the_authors_acrobot():
    # The fact: with Euler steps, clipped rates and 7 N·m, a saturated
    # LQR holds every start within ±0.3 rad / ±0.5 rad/s of upright.
    env = gym.make(get_task("double_pendulum").env_id, profile="paper").unwrapped
    system = env.system
    upright = np.asarray(system.upright, dtype=float)
    gain = lqr_gain(system, upright, [10.0, 1.0, 10.0, 1.0])
    rng = np.random.default_rng(0)
    x = upright + rng.uniform(-1.0, 1.0, (50, 4)) * [0.3, 0.5, 0.3, 0.5]
    for _ in range(100):
        u = np.clip(-system.wrap(x - upright) @ gain.T, -7.0, 7.0)
        x = np.stack([env.constrain(s) for s in system.step(x, u)])
    assert np.abs(system.wrap(x - upright)).max() < 0.05


def test_fully_actuated_controller_fails_below_its_limit():
    # At 2 N·m per joint the shoulder pump has not brought the energy in after
    # 20 s (0/5, test error 2.610); the task's 4 N·m is the margin above 3 N·m,
    # the smallest limit measured to solve it.
    name = "fully_actuated_double_pendulum"
    env = gym.make(get_task(name).env_id, max_torque=2.0)
    result = evaluate_policy(reference_controller(env), name, env_kwargs={"max_torque": 2.0})
    assert result.success.sum() == 0
    assert result.test_error > 2.5


def test_fully_actuated_controller_needs_two_torques():
    from rl.controllers import DoublePendulumSwingUp

    acrobot = systems.get("double_pendulum", dt=0.1, substeps=10)
    with pytest.raises(ValueError, match="needs torques at both joints; 'double_pendulum' has 1"):
        DoublePendulumSwingUp(acrobot, 2.0)


def test_evaluation_from_random_resets_is_opt_in():
    class Idle:
        def predict(self, obs, deterministic=True):
            return np.zeros((len(obs), 1)), None

    rest = evaluate_policy(Idle(), "pendulum", env_kwargs={"random_reset": True})
    assert np.all(rest.distances > np.pi - 0.07)  # the env's own random_reset is overridden
    spread = evaluate_policy(Idle(), "pendulum", random_reset=True, n_trajectories=20)
    # Uniform angles and speeds up to 8 rad/s: some start near upright or go over it.
    assert spread.distances[:, 0].min() < 1.0 and spread.distances[:, 0].std() > 0.5


def test_fully_actuated_controller_from_random_resets():
    # For the record (docs/results/reference_controllers.md): 17 of 20 at 4 N·m.
    name = "fully_actuated_double_pendulum"
    env = gym.make(get_task(name).env_id)
    result = evaluate_policy(reference_controller(env), name, random_reset=True, n_trajectories=20)
    assert result.success.sum() >= 16  # one of margin: chaotic starts, last bits of libm
