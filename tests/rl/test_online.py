import gymnasium as gym
import numpy as np
import pytest
from scipy.stats import spearmanr

pytest.importorskip("stable_baselines3")

from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.buffers import ReplayBuffer  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from lyapest import record  # noqa: E402
from lyapest.compare import Coverage  # noqa: E402
from rl import tasks  # noqa: E402
from rl.lyapunov_rewards import LandscapeReward, OnlineLandscapeReward  # noqa: E402
from rl.online import OnlineRefit, relabel, replay_dataset, states_from_observations  # noqa: E402
from rl.rewards import make_reward  # noqa: E402
from rl.wrappers import LyapunovReward  # noqa: E402


@pytest.fixture(autouse=True)
def landscape_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LYAPEST_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "landscapes"))


def wrapped_diff(system, a, b):
    return system.wrap(a - b)


class RecordStates(gym.Wrapper):
    """The true raw states of every episode, in order (the reset state first)."""

    def __init__(self, env):
        super().__init__(env)
        self.episodes = []

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.episodes.append([info["state"]])
        return obs, info

    def step(self, action):
        out = self.env.step(action)
        self.episodes[-1].append(out[4]["state"])
        return out


@pytest.mark.parametrize("name", ["pendulum", "cartpole", "double_pendulum"])
def test_states_are_recovered_from_observations(name, rng):
    env = gym.make(tasks.get(name).env_id).unwrapped
    system = env.system
    states = rng.uniform(-3, 3, size=(200, system.state_dim)) * 2  # some beyond the bounds
    obs = np.stack([env.observation(s) for s in states])
    back, clipped = states_from_observations(env, obs)
    limits = np.array(
        [env.observation_limits.get(n, np.inf) for n in system.state_names], dtype=np.float32
    )
    beyond = np.any(~system.periodic_mask & (np.abs(states) >= limits), axis=1)
    np.testing.assert_array_equal(clipped, beyond)
    err = wrapped_diff(system, back[~clipped], states[~clipped])
    assert np.abs(err).max() < 1e-5  # float32 observations


def sac_with_buffer(env, steps=450, **kwargs):
    """SAC that only collects (learning starts after the run): a buffer of random steps."""
    model = SAC("MlpPolicy", env, learning_starts=steps + 1, seed=0, device="cpu", **kwargs)
    model.learn(steps)
    return model


def test_replay_dataset_holds_the_true_episodes():
    env = RecordStates(gym.make("lyapest/Pendulum-v0"))
    model = sac_with_buffer(env, policy_kwargs={"net_arch": [8]})
    ds = replay_dataset(model.replay_buffer, env.unwrapped)
    true = [np.array(ep) for ep in env.episodes]
    assert ds.n_episodes == 3 and ds.episode_lengths().tolist() == [201, 201, 51]
    assert ds.dt == 0.1 and ds.periods == env.unwrapped.system.periods
    err = wrapped_diff(env.unwrapped.system, ds.states, np.concatenate(true)[: ds.n_samples])
    assert np.abs(err).max() < 1e-5
    # Actions in the actuator's units, as a recorded dataset has them.
    assert np.abs(ds.actions).max() <= 1.25 + 1e-6 and np.abs(ds.actions).max() > 1.0


def test_clipped_transitions_are_left_out_and_split_the_run():
    env = gym.make("lyapest/Pendulum-v0").unwrapped
    buffer = ReplayBuffer(50, env.observation_space, env.action_space, device="cpu")
    speeds = [0.0, 1.0, 2.0, 16.0, 3.0, 4.0, 5.0]  # 16 rad/s is the observation bound
    obs = [env.observation(np.array([0.1 * k, v])) for k, v in enumerate(speeds)]
    for k in range(len(obs) - 1):
        buffer.add(obs[k], obs[k + 1], np.array([0.5]), np.array([0.0]), np.array([False]), [{}])
    ds = replay_dataset(buffer, env)
    # Transitions 2->3 and 3->4 touch the clipped state: runs 0..2 and 4..6 remain.
    assert ds.episode_lengths().tolist() == [3, 3]
    np.testing.assert_allclose(ds.states[:, 1], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0], atol=1e-6)


def test_relabel_gives_the_reward_of_the_true_next_states():
    env = RecordStates(gym.make("lyapest/CartPole-v0"))
    model = sac_with_buffer(env, steps=250, policy_kwargs={"net_arch": [8]})
    system = env.unwrapped.system
    reward = make_reward("suple", system, grid=41)
    n = relabel(model.replay_buffer, env.unwrapped, reward)
    true_next = np.concatenate([np.array(ep[1:]) for ep in env.episodes])[:n]
    np.testing.assert_allclose(model.replay_buffer.rewards[:n, 0], reward(true_next), atol=1e-4)


def test_a_buffer_of_batched_environments_gives_each_ones_episodes_and_rewards():
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from rl.vec_env import BatchedVecEnv

    class RecordAll(VecEnvWrapper):
        """The true state each environment reached, per step (before any reset)."""

        def __init__(self, venv):
            super().__init__(venv)
            self.reached = []

        def reset(self):
            self.start = np.stack([env.state for env in self.venv.envs])
            return self.venv.reset()

        def step_wait(self):
            out = self.venv.step_wait()
            self.reached.append(np.stack([info["state"] for info in out[3]]))
            return out

    venv = RecordAll(BatchedVecEnv("pendulum", 3))
    model = sac_with_buffer(venv, steps=3 * 250, policy_kwargs={"net_arch": [8]})
    env = venv.venv.envs[0]
    ds = replay_dataset(model.replay_buffer, env)
    # 250 steps per environment: one full episode (201 samples) and the next one's 50 steps.
    assert ds.n_episodes == 6 and ds.episode_lengths().tolist() == [201, 51] * 3
    reached = np.stack(venv.reached, axis=1)  # (env, time, n)
    first = ds.states[ds.episodes()[2]]  # environment 1's first episode, from its reset
    err = wrapped_diff(env.system, first[1:], reached[1, :200])
    assert np.abs(err).max() < 1e-5
    reward = make_reward("quadratic", env.system)
    assert relabel(model.replay_buffer, env, reward) == 750
    actions = model.replay_buffer.actions[:250].astype(float)  # (time, env, 1)
    expected = np.stack([reward(reached[j], actions[:, j]) for j in range(3)], axis=1)
    np.testing.assert_allclose(model.replay_buffer.rewards[:250], expected, atol=1e-4)


def test_online_reward_is_zero_until_fitted_then_matches_the_dataset_source(tmp_path):
    system = tasks.get("pendulum").make_system()
    online = make_reward("suple", system, source="online", grid=21)
    assert isinstance(online, OnlineLandscapeReward) and online.n_fits == 0
    assert float(online(np.zeros(2))) == 0.0
    data = record(system, np.zeros((4, 2)), 200, action_scale=1.25, seed=1)
    online.refit(data)
    blend = {"predictor": "blend"}  # the online reward's default predictor
    direct = LandscapeReward.from_dataset(
        system, data, grid=21, cache_dir=tmp_path, estimator_params=blend
    )
    states = np.random.default_rng(0).uniform(-4, 4, size=(2000, 2))
    np.testing.assert_allclose(online(states), direct(states))
    # The same reward as the local fit's where the data are: over the 362 covered
    # states the two rank alike (measured Spearman 0.99999; 0.9995 against the model,
    # both). Outside, both extrapolate (against the model 0.966 blend, 0.902 local fit).
    local = LandscapeReward.from_dataset(system, data, grid=21, cache_dir=tmp_path)
    covered = Coverage(data, online.current.estimator.maps_.n_neighbors_).covered(states)
    assert covered.sum() > 300
    assert spearmanr(online(states)[covered], local(states)[covered]).statistic >= 0.9999
    assert online.n_fits == 1 and online.n_transitions == data.n_transitions
    assert "n_fits=1" in repr(online)


class NoPlaceholders(BaseCallback):
    """After every rollout from the first fit on, no stored reward is the 0 placeholder."""

    def __init__(self, first):
        super().__init__()
        self.first, self.checked = first, 0

    def _on_step(self):
        return True

    def _on_rollout_end(self):
        if self.num_timesteps >= self.first:
            buffer = self.model.replay_buffer
            assert np.all(buffer.rewards[: buffer.pos, 0] > 0)
            self.checked += 1


def test_refits_come_on_schedule_and_relabel_the_whole_buffer():
    system_env = gym.make("lyapest/Pendulum-v0")
    reward = make_reward("suple", system_env.unwrapped.system, source="online", grid=21)
    env = LyapunovReward(system_env, reward)
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=200,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [8]},
    )
    refit = OnlineRefit(reward, env.unwrapped, every=100, first=200)
    guard = NoPlaceholders(first=200)
    model.learn(400, callback=[refit, guard])
    assert [row["step"] for row in refit.history] == [200, 300, 400]
    assert [row["transitions"] for row in refit.history] == [200, 300, 400]
    assert reward.n_fits == 3 and guard.checked == 201
    buffer = model.replay_buffer
    next_states, _ = states_from_observations(env.unwrapped, buffer.next_observations[:400, 0])
    np.testing.assert_allclose(buffer.rewards[:400, 0], reward(next_states), rtol=1e-6)


def test_online_refit_checks_its_arguments():
    env = gym.make("lyapest/Pendulum-v0").unwrapped
    with pytest.raises(ValueError, match="must be an OnlineLandscapeReward"):
        OnlineRefit(make_reward("sparse", env.system), env, every=10, first=10)
    reward = make_reward("suple", env.system, source="online", grid=21)
    with pytest.raises(ValueError, match="every=0 and first=10 must be positive"):
        OnlineRefit(reward, env, every=0, first=10)
