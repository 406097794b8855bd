"""A robot added without touching any file of the project: its system, its env, the registry.

The toy robot is a damped pendulum with its own coordinate names, defined here:
its system carries its facts (units, ranges, horizon, action limit, control
step), its environment says how to observe it, and two ``register`` calls make
it known. Spectra, landscapes, rewards and environment steps then work as
for the built-in robots.
"""

from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

from lyapest import model_spectrum, suple, systems
from lyapest.landscape import compute_landscape
from lyapest.systems import FlowSystem, SystemFacts
from rl import tasks
from rl.envs.base import LyapestEnv
from rl.rewards import make_reward

ENV_ID = "lyapest-test/ToyPendulum-v0"


@dataclass(frozen=True, eq=False)
class ToyPendulum(FlowSystem):
    """``phi'' = u - c phi' - (g / l) sin(phi)``, unit mass, ``phi`` from hanging down."""

    name: ClassVar[str] = "toy_pendulum"
    state_names: ClassVar[tuple[str, ...]] = ("phi", "phi_dot")
    action_names: ClassVar[tuple[str, ...]] = ("torque",)
    state_periods: ClassVar[tuple] = (2 * np.pi, None)
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Toy pendulum",
        units={"phi": "rad", "phi_dot": "rad/s"},
        ranges={"phi_dot": (-8.0, 8.0)},
        horizon_seconds=0.4,
        action_limit=1.0,
        control_dt=0.1,
    )

    gravity: float = 9.81
    length: float = 1.0
    damping: float = 0.05
    dt: float = 0.01

    def vector_field(self, x, u):
        phi, omega = x[:, 0], x[:, 1]
        alpha = u[:, 0] - self.damping * omega - self.gravity / self.length * np.sin(phi)
        return np.stack([omega, alpha], axis=1)

    def jacobian(self, x, u):
        jac = np.zeros((x.shape[0], 2, 2))
        jac[:, 0, 1] = 1.0
        jac[:, 1, 0] = -self.gravity / self.length * np.cos(x[:, 0])
        jac[:, 1, 1] = -self.damping
        return jac

    def action_jacobian(self, x, u):
        jac = np.zeros((x.shape[0], 2, 1))
        jac[:, 1, 0] = 1.0
        return jac

    def energy(self, x):
        x = np.asarray(x, dtype=float)
        return 0.5 * x[..., 1] ** 2 + self.gravity / self.length * (1 - np.cos(x[..., 0]))

    @property
    def upright(self):
        return np.array([np.pi, 0.0])


class ToyPendulumEnv(LyapestEnv):
    """Swing the toy pendulum up; observations ``(cos phi, sin phi, phi_dot)``."""

    system_name = "toy_pendulum"
    observation_limits = {"phi_dot": 16.0}


@pytest.fixture(scope="module")
def toy():
    systems.register(ToyPendulum)
    task = tasks.register(
        tasks.Task("toy_pendulum", ENV_ID, ToyPendulumEnv, reward_grid=21, online_grid=11)
    )
    yield task
    # Leave the registries as they were: later tests list the robots and the tasks.
    from gymnasium.envs.registration import registry

    del systems._REGISTRY["toy_pendulum"], tasks._TASKS["toy_pendulum"], registry[ENV_ID]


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
    # phi spans one period around upright by itself; phi_dot's range and the
    # horizon are given because lyapest.landscape still reads its name-keyed
    # defaults on this branch (facts.ranges / facts.horizon_seconds hold the same).
    land = compute_landscape(system, "phi=21,phi_dot=-8:8:21", horizon=4)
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
