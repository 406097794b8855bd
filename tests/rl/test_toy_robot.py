"""A robot added in three files: its system file, its env, one ``rl.tasks.register`` call.

The toy robot is a damped pendulum with its own coordinate names. Its system
file (``toy_systems/toy_pendulum.py``, written as it would sit in
``lyapest/systems/``) carries its facts (units, ranges, horizon, action limit,
control step) and registers itself; this test puts its folder on the package
path of ``lyapest.systems``, so the registry discovers it with no edit to
``lyapest/systems/__init__.py``. Its environment says how to observe it, and
one ``tasks.register`` call makes the task known. Spectra, landscapes, rewards
and environment steps then work as for the built-in robots.
"""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import lyapest.systems
from lyapest import model_spectrum, suple, systems
from lyapest.landscape import compute_landscape
from rl import tasks
from rl.envs.base import LyapestEnv
from rl.rewards import make_reward

ENV_ID = "lyapest-test/ToyPendulum-v0"
SYSTEM_FILES = Path(__file__).parent / "toy_systems"
BUILT_IN = [
    "cartpole",
    "double_pendulum",
    "fully_actuated_double_pendulum",
    "henon",
    "linear_flow",
    "linear_map",
    "logistic",
    "lorenz",
    "pendulum",
    "rossler",
]


class ToyPendulumEnv(LyapestEnv):
    """Swing the toy pendulum up; observations ``(cos phi, sin phi, phi_dot)``."""

    system_name = "toy_pendulum"
    observation_limits = {"phi_dot": 16.0}


@pytest.fixture(scope="module")
def toy():
    # The system file joins the package as if it were lyapest/systems/toy_pendulum.py.
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lyapest.systems, "__path__", [*lyapest.systems.__path__, str(SYSTEM_FILES)])
        assert "toy_pendulum" in systems.available()  # discovered, not listed anywhere
        task = tasks.register(
            tasks.Task("toy_pendulum", ENV_ID, ToyPendulumEnv, reward_grid=21, online_grid=11)
        )
        yield task
    # Leave the registries as they were: later tests list the robots and the tasks.
    from gymnasium.envs.registration import registry

    systems.unregister("toy_pendulum")
    del sys.modules["lyapest.systems.toy_pendulum"], tasks._TASKS["toy_pendulum"], registry[ENV_ID]


def test_the_system_registers_itself_from_its_own_file(toy):
    system = systems.get("toy_pendulum")
    assert type(system).__module__ == "lyapest.systems.toy_pendulum"
    assert type(system).__name__ == "ToyPendulum"
    # The built-in names and the zoo's namespace are untouched by the discovery.
    assert [n for n in systems.available() if n != "toy_pendulum"] == BUILT_IN
    assert systems.get("zoo.chua").name == "zoo.chua"


def test_the_task_reads_the_systems_facts(toy):
    assert tasks.get("toy_pendulum") is toy
    assert toy.action_limit == 1.0 and toy.control_dt == 0.1
    system = toy.make_system()
    assert system.dt == 0.1 and system.substeps == toy.substeps
    assert system.title == "Toy pendulum" and system.has_energy
    np.testing.assert_array_equal(system.reference_state, [np.pi, 0.0])


def test_model_spectrum_at_upright_is_the_linearised_flow(toy):
    # At the upright equilibrium the tangent flow is exactly expm(J t) with the
    # constant J = [[0, 1], [g/l, -c]]: the first exponent is the growth of the
    # first frame vector, the sum the trace -c (Liouville), over any horizon.
    system = systems.get("toy_pendulum")
    c, w2 = system.damping, system.gravity / system.length
    seconds = 2.0
    flow = scipy.linalg.expm(np.array([[0.0, 1.0], [w2, -c]]) * seconds)
    lam1 = np.log(np.linalg.norm(flow[:, 0])) / seconds
    lam = model_spectrum(system, system.upright, horizon=round(seconds / system.dt))
    np.testing.assert_allclose(lam, [lam1, -c - lam1], rtol=1e-7)


def test_landscape_peaks_at_upright(toy):
    system = toy.make_system()
    # The grid and horizon come from the system's facts: phi spans one period around
    # upright, phi_dot its range (-8, 8); 0.4 s is 4 steps of dt = 0.1.
    land = compute_landscape(system, 21)
    assert land.horizon == 4 and (land.axes[1][0], land.axes[1][-1]) == (-8.0, 8.0)
    state, value = land.peak()
    np.testing.assert_allclose(state, system.upright, atol=1e-12)
    assert value == pytest.approx(suple(model_spectrum(system, system.upright, 4)), rel=1e-9)


def test_suple_reward_from_the_model(toy, tmp_path):
    system = toy.make_system()
    reward = make_reward("suple", system, grid="phi=21,phi_dot=-8:8:21", cache_dir=tmp_path)
    assert reward.horizon_seconds == pytest.approx(0.4)
    # Upright is a grid point: the interpolated reward is the model's value there.
    exact = suple(model_spectrum(system, system.upright, 4))
    assert float(reward(system.upright)) == pytest.approx(exact, rel=1e-9)
    assert float(make_reward("quadratic", system)(system.upright)) == 0.0


def test_environment_steps_the_systems_physics(toy):
    env = gym.make(ENV_ID)
    assert env.spec.max_episode_steps == toy.episode_steps
    unwrapped = env.unwrapped
    assert unwrapped.max_action == toy.action_limit
    _, info = env.reset(seed=0)
    state = info["state"]
    assert np.abs(state).max() <= toy.rest_noise
    obs, reward, terminated, truncated, info = env.step(np.array([0.5], dtype=np.float32))
    expected = toy.make_system().step(state, [0.5 * toy.action_limit])
    np.testing.assert_allclose(info["state"], expected, rtol=0, atol=0)
    np.testing.assert_allclose(
        obs, [np.cos(expected[0]), np.sin(expected[0]), expected[1]], rtol=1e-6, atol=1e-7
    )
    quadratic = make_reward("quadratic", unwrapped.system)
    assert reward == pytest.approx(float(quadratic(expected, [0.5])), rel=1e-12)
    assert not terminated and not truncated
    # Random resets span the system's facts: angles anywhere, phi_dot in its range.
    starts = np.array([env.reset(options={"random_reset": True})[1]["state"] for _ in range(200)])
    assert starts[:, 1].min() >= -8.0 and starts[:, 1].max() <= 8.0
    assert starts[:, 1].max() - starts[:, 1].min() > 12.0
    env.close()
