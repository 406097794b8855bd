"""record_env: any gymnasium-API environment into a TrajectoryDataset; from_minari(state=)."""

import numpy as np
import pytest

from lyapest import TrajectoryDataset, from_minari, record_env, wrap_periodic

gym = pytest.importorskip("gymnasium")

PERIODS = (2 * np.pi, None)


def _pendulum_state(env, obs, info):
    return env.unwrapped.state


def _pendulum_v1_step(x, u):
    """Pendulum-v1's equations (gymnasium 1.x source), written out independently."""
    g, m, length, dt = 10.0, 1.0, 1.0, 0.05
    # The torque term is float32 there: a float32 action times a Python float.
    torque = 3.0 / (m * length**2) * np.clip(u, -2.0, 2.0).astype(np.float32)
    w = x[:, 1] + (3 * g / (2 * length) * np.sin(x[:, 0]) + torque) * dt
    w = np.clip(w, -8.0, 8.0)
    return np.c_[x[:, 0] + w * dt, w]


def test_pendulum_states_follow_the_environments_equations_and_episodes_split():
    env = gym.make("Pendulum-v1")  # episodes truncated after 200 steps
    ds = record_env(env, 450, state=_pendulum_state, periods=PERIODS, seed=0)
    assert ds.dt == pytest.approx(0.05) and ds.periods == PERIODS
    # 200 + 200 + 50 transitions: three episodes of 201, 201 and 51 samples.
    assert ds.episode_lengths().tolist() == [201, 201, 51]
    assert ds.n_transitions == 450
    tr = ds.transitions()
    pred = wrap_periodic(_pendulum_v1_step(tr.states, tr.actions[:, 0]), PERIODS)
    np.testing.assert_allclose(wrap_periodic(pred - tr.next_states, PERIODS), 0.0, atol=1e-12)
    # The last sample's action (never used) repeats the episode's last action.
    for sl in ds.episodes():
        assert ds.actions[sl][-1] == ds.actions[sl][-2]
    assert np.all(np.abs(ds.actions) <= 2.0)


def test_same_seed_same_data_other_seed_other_data():
    env = gym.make("Pendulum-v1")
    a = record_env(env, 300, state=_pendulum_state, periods=PERIODS, seed=3)
    b = record_env(env, 300, state=_pendulum_state, periods=PERIODS, seed=3)
    c = record_env(env, 300, state=_pendulum_state, periods=PERIODS, seed=4)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.actions, b.actions)
    assert np.abs(a.states - c.states).max() > 0.1


def test_reset_hook_start_is_the_first_recorded_state():
    # The trap of issue 18: setting unwrapped.state after reset leaves reset's
    # observation stale; the first recorded state must be the hook's.
    env = gym.make("Pendulum-v1")
    starts = []

    def hook(env, rng):
        start = rng.uniform([-np.pi, -6.0], [np.pi, 6.0])
        env.unwrapped.state = start
        starts.append(start)

    ds = record_env(env, 30, state=_pendulum_state, periods=PERIODS, reset_hook=hook, seed=1)
    np.testing.assert_allclose(ds.states[0], wrap_periodic(starts[0], PERIODS), atol=1e-15)
    first = _pendulum_v1_step(ds.states[:1], ds.actions[:1, 0])
    np.testing.assert_allclose(wrap_periodic(first - ds.states[1], PERIODS), 0.0, atol=1e-12)

    # States from observations and a hook that returns nothing: refused, with the fix.
    with pytest.raises(ValueError, match=r"return \(obs, info\) of the new state"):
        record_env(env, 30, reset_hook=hook, seed=1)

    # A hook that returns the new observation: its first state is that observation.
    def hook_obs(env, rng):
        hook(env, rng)
        theta, w = env.unwrapped.state
        return np.array([np.cos(theta), np.sin(theta), w]), {}

    obs_ds = record_env(env, 30, reset_hook=hook_obs, seed=1)
    theta, w = starts[-1]
    np.testing.assert_allclose(obs_ds.states[0], [np.cos(theta), np.sin(theta), w], rtol=1e-6)


def test_acrobot_action_index_recorded_as_torque_and_whole_episodes():
    env = gym.make("Acrobot-v1", max_episode_steps=40)
    torque = env.unwrapped.AVAIL_TORQUE
    ds = record_env(
        env,
        n_episodes=3,
        state=lambda env, obs, info: env.unwrapped.state,
        action=lambda a: [torque[a]],
        periods=(2 * np.pi, 2 * np.pi, None, None),
        seed=0,
    )
    assert ds.n_episodes == 3 and ds.episode_lengths().tolist() == [41, 41, 41]
    assert set(np.unique(ds.actions)) == {-1.0, 0.0, 1.0}
    assert ds.dt == pytest.approx(0.2)


class _LogisticEnv:
    """A duck-typed environment (no gymnasium): the logistic map, ending at x > 0.99."""

    class _Space:
        def seed(self, seed):
            self.rng = np.random.default_rng(seed)

        def sample(self):
            return self.rng.uniform(-0.01, 0.01, 1)

    def __init__(self):
        self.action_space = self._Space()

    def reset(self, seed=None):
        self.x = np.random.default_rng(seed).uniform(0.2, 0.8)
        return np.array([self.x]), {}

    def step(self, a):
        self.x = float(np.clip(4 * self.x * (1 - self.x) + a[0], 0.0, 1.0))
        return np.array([self.x]), 0.0, self.x > 0.99, False, {}


def test_duck_typed_env_terminates_episodes_and_needs_dt():
    env = _LogisticEnv()
    with pytest.raises(ValueError, match="give dt"):
        record_env(env, 100)
    counts = []
    ds = record_env(env, 500, dt=1.0, seed=0, progress=counts.append)
    assert sum(counts) == 500 and ds.n_transitions == 500
    tr = ds.transitions()
    pred = np.clip(4 * tr.states * (1 - tr.states) + tr.actions, 0.0, 1.0)
    np.testing.assert_allclose(tr.next_states, pred, atol=1e-15)
    # Every episode but the last (cut at 500) ends at its termination, x > 0.99.
    ends = [ds.states[sl][-1, 0] for sl in ds.episodes()]
    assert ds.n_episodes > 2 and all(e > 0.99 for e in ends[:-1])
    # A policy of the observation: its actions are recorded, whole episodes counted.
    steered = record_env(env, n_episodes=4, dt=1.0, policy=lambda obs: 0.01 * obs, seed=0)
    assert steered.n_episodes == 4
    tr = steered.transitions()
    np.testing.assert_array_equal(tr.actions, 0.01 * tr.states)


def test_bad_arguments_name_the_fix():
    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match="exactly one of n_steps"):
        record_env(env)
    with pytest.raises(ValueError, match="exactly one of n_steps"):
        record_env(env, 10, n_episodes=1)
    with pytest.raises(ValueError, match="n_steps=0"):
        record_env(env, 0)
    with pytest.raises(ValueError, match="state at reset of episode 0 .* is not numeric"):
        record_env(env, 5, state=lambda env, obs, info: "theta")
    with pytest.raises(
        ValueError, match=r"state 1 of episode 0 has 3 entries where the first had 2"
    ):
        calls = iter(range(100))
        record_env(env, 5, state=lambda e, o, i: e.unwrapped.state if next(calls) == 0 else o)


def test_nan_last_actions_are_refused_with_the_padding_fix():
    states = np.zeros((6, 1))
    actions = np.array([0.1, 0.2, np.nan, 0.3, 0.4, np.nan])
    with pytest.raises(ValueError, match="repeat the episode's previous action there"):
        TrajectoryDataset(states, actions, episode_ids=[0, 0, 0, 1, 1, 1])


# minari 0.5's DataCollector leaks a TemporaryDirectory (see test_datasets.py).
@pytest.mark.filterwarnings("ignore:Implicitly cleaning up:ResourceWarning")
def test_from_minari_state_function_gives_pendulum_states(tmp_path, monkeypatch):
    pytest.importorskip("minari")
    from minari import DataCollector

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    collector = DataCollector(gym.make("Pendulum-v1"))
    rng = np.random.default_rng(0)
    for episode in range(3):
        collector.reset(seed=episode)
        for _ in range(40):
            collector.step(rng.uniform(-2, 2, 1).astype(np.float32))
    mds = collector.create_dataset(
        "lyapest-test/pendulum-states-v0",
        eval_env="Pendulum-v1",
        algorithm_name="uniform random actions",
        author="lyapest tests",
        author_email="tests@example.invalid",
        code_permalink="tests/test_record_env.py",
        description="tiny test recording",
        ref_min_score=0.0,
        ref_max_score=1.0,
    )
    collector.close()
    tmp = getattr(collector, "_tmp_dir", None)
    if tmp is not None:
        tmp._finalizer.detach()

    def angle_state(obs, infos):
        return np.c_[np.arctan2(obs[:, 1], obs[:, 0]), obs[:, 2]]

    ds = from_minari(mds, state=angle_state, periods=PERIODS, state_names=("theta", "w"))
    assert ds.state_dim == 2 and ds.periods == PERIODS and ds.n_samples == 3 * 41
    # The states obey Pendulum-v1's equations (to the observations' float32 precision).
    tr = ds.transitions()
    pred = _pendulum_v1_step(tr.states, tr.actions[:, 0])
    np.testing.assert_allclose(wrap_periodic(pred - tr.next_states, PERIODS), 0.0, atol=2e-5)
    with pytest.raises(ValueError, match="not both"):
        from_minari(mds, state=angle_state, info_key="state")
    with pytest.raises(ValueError, match="return one state per observation"):
        from_minari(mds, state=lambda obs, infos: obs[1:], periods=None)
