import importlib

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import rl.envs
from lyapest import systems
from rl import tasks
from rl.envs.pendulum import PendulumEnv
from rl.rewards import make_reward
from rl.wrappers import LyapunovReward

IDS = [
    tasks.get(name).env_id
    for name in ("pendulum", "cartpole", "double_pendulum", "fully_actuated_double_pendulum")
]


@pytest.fixture(params=IDS)
def env_id(request):
    return request.param


def rollout(env, seed, n_steps=60):
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs, 0.0, info["state"])]
    for _ in range(n_steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append((obs, reward, info["state"]))
    return out


def test_gymnasium_check_env(env_id):
    gym_check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)


def test_stable_baselines3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    check_env(gym.make(env_id))


def test_registration_sets_the_episode_length_and_survives_reimport():
    # rl.tasks registers the environments; a second registration would warn, and
    # warnings are errors.
    importlib.reload(tasks)
    importlib.reload(rl.envs)
    for env_id in IDS:
        assert gym.spec(env_id).max_episode_steps == 200


def test_episode_runs_200_steps_then_truncates(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    for t in range(200):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        assert truncated == (t == 199)


def test_same_seed_gives_the_same_rollout(env_id):
    first, second = rollout(gym.make(env_id), 7), rollout(gym.make(env_id), 7)
    for (o1, r1, s1), (o2, r2, s2) in zip(first, second, strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(s1, s2)
        assert r1 == r2
    other = rollout(gym.make(env_id), 8)
    assert not np.array_equal(first[-1][2], other[-1][2])


def test_rest_start_is_near_zero(env_id):
    env = gym.make(env_id)
    states = np.array([env.reset(seed=s)[1]["state"] for s in range(50)])
    assert np.abs(states).max() <= 0.05
    assert states.std(axis=0).min() > 0.01  # noise, not a fixed point


def test_random_reset_covers_the_state_space(env_id):
    env = gym.make(env_id, random_reset=True)
    env.reset(seed=0)
    states = np.array([env.reset()[1]["state"] for _ in range(1000)])
    inner = env.unwrapped
    lo, hi = inner._random_lo, inner._random_hi
    assert np.all(states >= lo) and np.all(states <= hi)
    width = hi - lo
    # Uniform draws: every tenth of every coordinate's range is visited.
    for k in range(states.shape[1]):
        counts = np.histogram(states[:, k], bins=10, range=(lo[k], hi[k]))[0]
        assert counts.min() > 50, (k, counts)
    assert np.all(states.max(0) - states.min(0) > 0.95 * width)
    angles = states[:, inner.system.periodic_mask]
    assert angles.min() < -3.0 and angles.max() > 3.0


def test_reset_options_override_the_start(env_id):
    env = gym.make(env_id)
    n = env.unwrapped.system.state_dim
    _, info = env.reset(seed=0, options={"random_reset": True})
    assert np.abs(info["state"]).max() > 0.05
    start = np.linspace(0.1, 0.4, n)
    _, info = env.reset(options={"state": start})
    np.testing.assert_array_equal(info["state"], start)


def test_fully_actuated_env_drives_the_shoulder_with_the_first_action():
    env = gym.make("lyapest/FullyActuatedDoublePendulum-v0").unwrapped
    assert env.action_space.shape == (2,) and env.max_action == 4.0
    env.reset(options={"state": np.zeros(4)})
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    # The same state as the system's own step with 4 N·m at the shoulder, none at the elbow.
    expected = env.system.step(np.zeros(4), np.array([4.0, 0.0]))
    np.testing.assert_array_equal(env.state, expected)
    assert expected[1] > 0.1  # the first link starts to turn


def test_observation_is_cos_sin_of_angles_and_clipped_velocities(env_id):
    env = gym.make(env_id).unwrapped
    system = env.system
    state = np.array([2.0, 100.0, -1.0, -100.0])[: system.state_dim]
    obs, _ = env.reset(options={"state": state})
    assert env.observation_space.contains(obs)
    expected = []
    for value, periodic, name in zip(state, system.periodic_mask, system.state_names, strict=True):
        if periodic:
            expected += [np.cos(value), np.sin(value)]
        else:
            limit = env.observation_limits[name]
            expected.append(np.clip(value, -limit, limit))
    np.testing.assert_allclose(obs, expected, rtol=1e-6)


@pytest.mark.parametrize(
    "env_id, kwargs",
    [("lyapest/Pendulum-v0", {}), ("lyapest/DoublePendulum-v0", {"profile": "elbow"})],
)
def test_step_is_the_lyapest_system_step(env_id, kwargs):
    env = gym.make(env_id, **kwargs).unwrapped
    system = systems.get(env.system_name, dt=0.1, substeps=10)
    _, info = env.reset(seed=3)
    state = info["state"]
    _, _, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    expected = system.step(state, [0.5 * env.max_action])
    np.testing.assert_allclose(info["state"], expected, rtol=1e-12)


def test_actions_are_clipped_to_the_actuator_limit():
    env = gym.make("lyapest/Pendulum-v0").unwrapped
    env.reset(options={"state": [0.0, 0.0]})
    env.step(np.array([5.0]))
    big = env.state.copy()
    env.reset(options={"state": [0.0, 0.0]})
    env.step(np.array([1.0]))
    np.testing.assert_array_equal(env.state, big)


def pole_momentum(system, state):
    """Generalised momentum of the pole coordinate, m l cos(theta) x_dot + m l^2 theta_dot."""
    m, l = system.pole_mass, system.length
    return m * l * np.cos(state[2]) * state[1] + m * l * l * state[3]


def test_cartpole_wall_stops_the_cart_and_conserves_the_pole_momentum():
    env = gym.make("lyapest/CartPole-v0").unwrapped
    system = env.system
    start = np.array([2.3, 3.0, 0.7, 1.0])
    free = system.step(start, [0.0])  # what the cart would do without the wall
    assert free[0] > 2.4
    env.reset(options={"state": start})
    _, _, terminated, _, info = env.step(np.array([0.0], dtype=np.float32))
    after = info["state"]
    assert info["wall"] and not terminated
    assert after[0] == 2.4 and after[1] == 0.0
    # An impulse on the cart cannot change the momentum conjugate to theta.
    assert pole_momentum(system, after) == pytest.approx(pole_momentum(system, free), rel=1e-12)
    assert after[3] != free[3]


def test_cartpole_track_limit_bounds_every_state():
    env = gym.make("lyapest/CartPole-v0", max_force=50.0, track_limit=1.0)
    env.reset(seed=0)
    xs = [env.step(np.array([1.0], dtype=np.float32))[4]["state"][0] for _ in range(50)]
    assert max(xs) == 1.0


def test_render_returns_frames_that_follow_the_state(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    n = env.unwrapped.system.state_dim
    env.reset(options={"state": np.zeros(n)})
    rest = env.render()
    env.reset(options={"state": env.unwrapped.system.upright})
    upright = env.render()
    assert rest.dtype == np.uint8 and rest.ndim == 3 and rest.shape[2] == 3
    assert (rest < 255).any()
    assert not np.array_equal(rest, upright)
    # Hanging down the links are drawn below the pivot's row, upright above it.
    mid = rest.shape[0] // 2
    link = np.array([204, 77, 77])
    assert (rest[mid + 5 :] == link).all(-1).sum() > (rest[: mid - 5] == link).all(-1).sum()
    assert (upright[: mid - 5] == link).all(-1).sum() > (upright[mid + 5 :] == link).all(-1).sum()


def test_render_without_mode_warns_with_the_fix():
    env = gym.make("lyapest/Pendulum-v0").unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match='render_mode="rgb_array"'):
        assert env.render() is None


@pytest.mark.parametrize(
    ("env_id", "kwargs", "match"),
    [
        ("lyapest/Pendulum-v0", {"max_torque": -1.0}, "max_torque=-1.0 must be a positive number"),
        ("lyapest/CartPole-v0", {"max_force": 0.0}, "max_force=0.0"),
        ("lyapest/CartPole-v0", {"track_limit": -2}, "track_limit=-2.0"),
        ("lyapest/Pendulum-v0", {"reward": "suple"}, "LyapunovReward"),
    ],
)
def test_bad_arguments_raise(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)


def test_unsupported_render_mode_raises():
    # Directly: gymnasium.make would wrap "human" in its pygame HumanRendering wrapper.
    with pytest.raises(ValueError, match="render_mode='ansi' is not supported; valid: rgb_array"):
        PendulumEnv(render_mode="ansi")


def test_bad_reset_options_raise():
    env = gym.make("lyapest/Pendulum-v0")
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"sate": [0.0, 0.0]})
    with pytest.raises(ValueError, match=r"shape \(n,\) or \(batch, n\) with n=2"):
        env.reset(options={"state": [0.0, 0.0, 0.0]})


def test_task_reward_is_of_the_state_reached():
    env = gym.make("lyapest/Pendulum-v0", reward="sparse").unwrapped
    env.reset(options={"state": [np.pi, 0.0]})
    _, reward, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert reward == 1.0  # upright is an equilibrium: still there after the step


def test_lyapunov_reward_wrapper_rewards_the_reached_state():
    env = LyapunovReward(gym.make("lyapest/Pendulum-v0"), "quadratic", action_weight=0.0)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.3], dtype=np.float32))
    expected = make_reward("quadratic", env.unwrapped.system, action_weight=0.0)(info["state"])
    assert reward == pytest.approx(expected)
    assert "task_reward" in info


def test_lyapunov_reward_wrapper_checks_its_arguments():
    env = gym.make("lyapest/Pendulum-v0")
    other = systems.get("pendulum", dt=0.01)
    with pytest.raises(ValueError, match="dt=0.01 s, the environment steps pendulum with dt=0.1"):
        LyapunovReward(env, make_reward("sparse", other))
    with pytest.raises(ValueError, match="apply only when reward is a name"):
        LyapunovReward(env, make_reward("sparse", env.unwrapped.system), tolerance=0.1)
    with pytest.raises(ValueError, match="must be a name or an rl.rewards.Reward"):
        LyapunovReward(env, 3)
    with pytest.raises(ValueError, match="has no lyapest system"):
        LyapunovReward(gym.make("MountainCarContinuous-v0"), "sparse")


def test_vec_env_wrapper_computes_the_same_rewards_in_one_batch():
    from stable_baselines3.common.env_util import make_vec_env

    from rl.vec_env import VecLyapunovReward

    system = gym.make("lyapest/Pendulum-v0").unwrapped.system
    reward = make_reward("quadratic", system)
    venv = VecLyapunovReward(make_vec_env("lyapest/Pendulum-v0", n_envs=3, seed=0), reward)
    venv.reset()
    actions = np.array([[0.5], [-1.0], [0.0]], dtype=np.float32)
    for _ in range(3):
        _, rewards, _, infos = venv.step(actions)
    states = np.stack([info["state"] for info in infos])
    np.testing.assert_allclose(rewards, reward(states, actions), rtol=1e-6)
    assert all("task_reward" in info for info in infos)
    other = make_reward("quadratic", systems.get("pendulum", dt=0.01))
    with pytest.raises(ValueError, match="build the reward with env.unwrapped.system"):
        VecLyapunovReward(make_vec_env("lyapest/Pendulum-v0", n_envs=2), other)


@pytest.mark.parametrize(
    "system, kwargs",
    [
        ("pendulum", {}),
        ("cartpole", {"reward": "sparse"}),  # hits the walls under bang-bang pushes
        ("double_pendulum", {"random_reset": True}),  # fully actuated: two torques
        ("double_pendulum", {"profile": "paper"}),  # Euler steps, clipped rates
        ("cartpole", {"profile": "paper"}),  # clamped cart, no wall
    ],
)
def test_batched_vec_env_equals_a_dummy_vec_env_of_the_same_environments(system, kwargs):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from rl.vec_env import BatchedVecEnv

    task = tasks.get(system)

    n = 3
    batched = BatchedVecEnv(system, n, **kwargs)
    dummy = DummyVecEnv([lambda: gym.make(task.env_id, **kwargs)] * n)
    for venv in (batched, dummy):
        venv.seed(7)
    np.testing.assert_array_equal(batched.reset(), dummy.reset())
    rng = np.random.default_rng(0)
    walls = 0
    for t in range(task.episode_steps + 20):  # across the time limit and the automatic reset
        size = (n, batched.action_space.shape[0])
        actions = np.sign(rng.uniform(-1, 1, size=size)).astype(np.float32)
        obs_b, rew_b, done_b, info_b = batched.step(actions)
        obs_d, rew_d, done_d, info_d = dummy.step(actions)
        np.testing.assert_allclose(obs_b, obs_d, rtol=0, atol=1e-12)
        np.testing.assert_allclose(rew_b, rew_d, rtol=1e-12)
        np.testing.assert_array_equal(done_b, done_d)
        assert done_b.all() == (t == task.episode_steps - 1)
        for b, d in zip(info_b, info_d, strict=True):
            assert b.keys() == d.keys()
            np.testing.assert_allclose(b["state"], d["state"], rtol=0, atol=1e-12)
            assert b["TimeLimit.truncated"] == d["TimeLimit.truncated"]
            if "terminal_observation" in d:
                np.testing.assert_allclose(b["terminal_observation"], d["terminal_observation"])
            walls += bool(b.get("wall"))
    assert system != "cartpole" or walls > 0 or kwargs.get("profile") == "paper"


def test_batched_vec_env_refuses_bad_arguments():
    from rl.vec_env import BatchedVecEnv

    with pytest.raises(ValueError, match="system='acrobot' is unknown"):
        BatchedVecEnv("acrobot", 2)
    with pytest.raises(ValueError, match="n_envs=0 must be a whole number >= 1"):
        BatchedVecEnv("pendulum", 0)
    with pytest.raises(ValueError, match="reward='suple'"):
        BatchedVecEnv("pendulum", 2, reward="suple")


def test_a_rollout_of_a_hanging_policy_stays_at_rest_and_renders_its_frames(tmp_path):
    from rl.rollout import plot_rollout, rollout

    class Idle:
        def predict(self, obs, deterministic=True):
            return np.zeros((len(obs), 1)), None

    result = rollout(Idle(), "double_pendulum", n_frames=5, env_kwargs={"profile": "elbow"})
    assert result.states.shape == (201, 4) and result.actions.shape == (200, 1)
    np.testing.assert_array_equal(result.frame_steps, [0, 50, 100, 150, 200])
    assert len(result.frames) == 5 and result.frames[0].ndim == 3
    # From rest (±0.05 noise) with no torque the links hang: far from upright, tip near -2 m.
    assert result.distances.min() > 2.9 and result.tip_height.max() < -1.9
    path = plot_rollout(tmp_path / "idle.png", result, "idle")
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert rollout(Idle(), "pendulum").tip_height is None
    with pytest.raises(ValueError, match="n_frames=1 must be at least 2"):
        rollout(Idle(), "pendulum", n_frames=1)
