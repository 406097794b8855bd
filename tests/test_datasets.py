"""Built-in datasets, their checksums, the bounded recorder, and Minari interop."""

from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import SampleLyapunov, TrajectoryDataset, model_spectrum, suple, systems
from lyapest import datasets as bd
from lyapest.datasets import (
    BUILTIN,
    content_digest,
    file_digest,
    from_minari,
    load_builtin,
    record_exploration,
    save_compact,
)


# -- the committed files ----------------------------------------------------------------
def test_every_committed_file_matches_its_checksum():
    total = 0
    for entry in BUILTIN.values():
        path = bd.builtin_path(entry.name)
        assert file_digest(path) == entry.sha256, entry.name
        total += path.stat().st_size
    assert total < 30e6  # the folder's budget


def test_rest_start_dataset_is_what_the_environment_would_record():
    ds = load_builtin("pendulum-rest")
    entry = BUILTIN["pendulum-rest"]
    assert ds.n_samples == entry.n_samples == 200 * 201
    assert ds.dt == pytest.approx(0.1)
    assert ds.periods == (2 * np.pi, None)
    # Every episode starts at rest within the reset noise, actions within the RL limit.
    firsts = ds.states[[sl.start for sl in ds.episodes()]]
    assert np.abs(firsts).max() <= bd.REST_NOISE + 1e-7
    assert np.abs(ds.actions).max() <= 1.25 + 1e-6
    # Bang-bang exploration: about a third of the actions at the limits (OU std = limit).
    at_limit = np.mean(np.abs(ds.actions) >= 1.25 - 1e-6)
    assert 0.2 < at_limit < 0.45
    # The prototype's finding: torque-limited random pushes from rest stay below the top.
    pend = systems.get("pendulum")
    assert pend.energy(ds.states).max() < 0.75 * pend.energy(pend.upright[None])[0]


def test_regenerating_a_recipe_gives_the_committed_arrays():
    entry = BUILTIN["pendulum-rest"]
    fresh = entry.recipe.record()
    stored = TrajectoryDataset(
        fresh.states.astype(np.float32),
        fresh.actions.astype(np.float32),
        dt=fresh.dt,
        episode_ids=fresh.episode_ids,
        periods=fresh.periods,
        state_names=fresh.state_names,
        action_names=fresh.action_names,
    )
    assert content_digest(stored) == entry.content_sha256


def test_fully_actuated_recording_regenerates_and_drives_both_joints():
    entry = BUILTIN["fully_actuated_double_pendulum-rest"]
    ds = load_builtin(entry.name)
    assert ds.action_names == ("shoulder_torque", "elbow_torque")
    firsts = ds.states[[sl.start for sl in ds.episodes()]]
    assert np.abs(firsts).max() <= bd.REST_NOISE + 1e-7
    # Independent OU pushes on each joint, a third of them at the 4-N·m limit.
    at_limit = np.mean(np.abs(ds.actions) >= 4.0 - 1e-6, axis=0)
    assert np.all((0.2 < at_limit) & (at_limit < 0.45))
    assert abs(np.corrcoef(ds.actions.T)[0, 1]) < 0.05
    # The shoulder torque makes the top reachable by chance: 49% of the samples
    # carry 0.9 of the upright state's energy or more (the elbow-only recording: 1.2%).
    s = systems.get(entry.recipe.system)
    ratio = s.energy(ds.states) / s.energy(s.upright[None])[0]
    assert 0.4 < np.mean(ratio >= 0.9) < 0.6
    fresh = entry.recipe.record()
    stored = TrajectoryDataset(
        fresh.states.astype(np.float32),
        fresh.actions.astype(np.float32),
        dt=fresh.dt,
        episode_ids=fresh.episode_ids,
        periods=fresh.periods,
        state_names=fresh.state_names,
        action_names=fresh.action_names,
    )
    assert content_digest(stored) == entry.content_sha256


@pytest.mark.parametrize("name", list(BUILTIN))
def test_each_file_is_recorded_under_its_systems_task(name):
    # The file's own metadata against the system's facts, which the RL tasks read too.
    ds = load_builtin(name)
    entry = BUILTIN[name]
    system = systems.get(entry.recipe.system)
    facts = system.facts
    assert ds.dt == pytest.approx(facts.control_dt, rel=1e-12)
    assert ds.state_names == system.state_names and ds.action_names == system.action_names
    assert ds.periods == system.periods
    assert ds.n_samples == entry.n_samples
    assert np.all(ds.episode_lengths() == bd.EPISODE_STEPS + 1)
    # Actions within the actuator limit, and the limit reached (OU std = limit).
    limit = entry.recipe.max_action  # the facts' unless the recipe (a profile) sets its own
    assert np.abs(ds.actions).max() <= limit * (1 + 1e-6)
    assert np.abs(ds.actions).max() >= limit * (1 - 1e-6)


# -- corrupt, truncated, regenerated ----------------------------------------------------
@pytest.fixture
def root(tmp_path):
    shutil.copy(bd.builtin_path("pendulum-rest"), tmp_path / "pendulum-rest.npz")
    return tmp_path


def test_load_from_another_root(root):
    assert load_builtin("pendulum-rest", root=root).n_episodes == 200


def test_truncated_file_is_reported_as_corrupt(root):
    path = root / "pendulum-rest.npz"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt or truncated.*git checkout"):
        load_builtin("pendulum-rest", root=root)


def test_flipped_bytes_are_reported_as_corrupt(root):
    path = root / "pendulum-rest.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="corrupt or truncated"):
        load_builtin("pendulum-rest", root=root)


def test_a_different_recording_is_reported_as_regenerated(root):
    other = BUILTIN["pendulum-rest"].recipe.__class__("pendulum", "rest", 200, seed=999)
    save_compact(other.record(), root / "pendulum-rest.npz")
    with pytest.raises(ValueError, match="regenerated differently.*verify=False"):
        load_builtin("pendulum-rest", root=root)
    assert load_builtin("pendulum-rest", root=root, verify=False).n_episodes == 200


def test_same_arrays_other_compression_still_load(root):
    # Another zlib (or another zip writer) gives other bytes for the same arrays.
    path = root / "pendulum-rest.npz"
    with zipfile.ZipFile(path) as zf:
        members = {name: zf.read(name) for name in zf.namelist()}
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, blob in members.items():
            zf.writestr(name, blob)
    assert file_digest(path) != BUILTIN["pendulum-rest"].sha256
    ds = load_builtin("pendulum-rest", root=root)
    assert content_digest(ds) == BUILTIN["pendulum-rest"].content_sha256


def test_missing_and_unknown(tmp_path):
    with pytest.raises(ValueError, match="missing.*make_datasets.py --only cartpole-rest"):
        load_builtin("cartpole-rest", root=tmp_path)
    with pytest.raises(ValueError, match="unknown built-in dataset 'lorenz'.*pendulum-rest"):
        load_builtin("lorenz")


def test_save_compact_is_reproducible_and_readable(tmp_path):
    pend = systems.get("pendulum", dt=0.1, substeps=10)
    ds = record_exploration(pend, np.zeros((3, 2)), 20, max_action=1.25, seed=0)
    save_compact(ds, tmp_path / "a.npz", meta={"note": "x"})
    save_compact(ds, tmp_path / "b.npz", meta={"note": "x"})
    assert file_digest(tmp_path / "a.npz") == file_digest(tmp_path / "b.npz")
    back = TrajectoryDataset.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(back.states, ds.states.astype(np.float32))
    assert back.state_names == ds.state_names and back.dt == ds.dt
    with pytest.raises(ValueError, match=r"\.npz"):
        save_compact(ds, tmp_path / "a.csv")


# -- the recorder -----------------------------------------------------------------------
def test_exploration_is_an_ou_process_when_not_clipped():
    # Truth: an OU process sampled every dt has lag-1 correlation exp(-dt/tau) and
    # the stationary std it was given.
    lin = systems.LinearMap(A=[[0.5]], B=[[1.0]])
    ds = record_exploration(
        lin,
        np.zeros((200, 1)),
        400,
        max_action=1e6,
        action_scale=0.7,
        correlation_time=5.0,
        seed=1,
    )
    a = ds.actions[:, 0].reshape(200, 401)
    lag1 = np.mean(a[:, 1:] * a[:, :-1]) / np.mean(a**2)
    assert lag1 == pytest.approx(np.exp(-1.0 / 5.0), abs=0.01)
    assert a.std() == pytest.approx(0.7, rel=0.05)
    # The recorded action is the one applied: s' = 0.5 s + a exactly.
    s = ds.states[:, 0].reshape(200, 401)
    np.testing.assert_allclose(s[:, 1:], 0.5 * s[:, :-1] + a[:, :-1], atol=1e-12)


def test_exploration_clips_and_applies_feedback():
    lin = systems.LinearMap(A=[[1.0]], B=[[1.0]])
    ds = record_exploration(
        lin, [[5.0]], 50, max_action=0.3, action_scale=1e-9, feedback=[[1.0]], seed=0
    )
    # Nearly no noise: a = clip(-x, -0.3, 0.3) walks the state back at 0.3 a step.
    np.testing.assert_allclose(ds.actions[:5, 0], -0.3, atol=1e-6)
    assert abs(ds.states[-1, 0]) < 0.31
    with pytest.raises(ValueError, match=r"feedback must be .* shape \(1, 1\)"):
        record_exploration(lin, [[0.0]], 5, max_action=1.0, feedback=[[1.0, 2.0]])
    with pytest.raises(ValueError, match="max_action"):
        record_exploration(lin, [[0.0]], 5, max_action=-1.0)


# -- Minari -----------------------------------------------------------------------------
# minari 0.5's DataCollector replaces its TemporaryDirectory in create_dataset (and its
# close() removes the folder with rmtree) without cleaning the old object up, which then
# warns when collected: a ResourceWarning from minari, not from lyapest.
_minari_tmp_leak = pytest.mark.filterwarnings("ignore:Implicitly cleaning up:ResourceWarning")


def _collect(env, n_episodes, n_steps, seed):
    from minari import DataCollector

    collector = DataCollector(env, record_infos=True)
    rng = np.random.default_rng(seed)
    for ep in range(n_episodes):
        collector.reset(seed=seed + ep)
        for _ in range(n_steps):
            action = rng.uniform(-1, 1, size=env.action_space.shape).astype(np.float32)
            collector.step(action)
    return collector


def _close(collector):
    collector.close()
    # The last TemporaryDirectory would warn whenever it is collected, maybe in another
    # test: its folder is gone already (close() removed it), so detach its finaliser.
    tmp = getattr(collector, "_tmp_dir", None)
    if tmp is not None:
        tmp._finalizer.detach()


def _create(collector, dataset_id, eval_env):
    # Every provenance field given: minari warns about each one left out.
    return collector.create_dataset(
        dataset_id,
        eval_env=eval_env,
        algorithm_name="uniform random actions",
        author="lyapest tests",
        author_email="tests@example.invalid",
        code_permalink="tests/test_datasets.py",
        description="tiny test recording",
        ref_min_score=0.0,
        ref_max_score=1.0,
    )


@_minari_tmp_leak
def test_from_minari_reads_a_classic_control_recording(tmp_path, monkeypatch):
    pytest.importorskip("minari")
    import gymnasium as gym
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    collector = _collect(gym.make("Pendulum-v1"), 4, 30, seed=3)
    mds = _create(collector, "lyapest-test/pendulum-random-v0", "Pendulum-v1")
    _close(collector)
    # By id, by folder and as an object: the same data.
    by_id = from_minari("lyapest-test/pendulum-random-v0")
    by_path = from_minari(tmp_path / "lyapest-test" / "pendulum-random-v0")
    by_obj = from_minari(minari.load_dataset("lyapest-test/pendulum-random-v0"))
    for ds in (by_id, by_path, by_obj):
        assert ds.dt == pytest.approx(0.05)  # Pendulum-v1's dt, recovered from the env
        assert (ds.n_episodes, ds.state_dim, ds.action_dim) == (4, 3, 1)
        assert ds.n_samples == 4 * 31
    episode = mds[2]
    sl = by_id.episodes()[2]
    np.testing.assert_array_equal(by_id.states[sl], episode.observations)
    np.testing.assert_array_equal(by_id.actions[sl][:-1], episode.actions)
    with pytest.raises(ValueError, match="no local Minari dataset 'nope/none-v0'"):
        from_minari("nope/none-v0")
    with pytest.raises(ValueError, match="no info 'state'"):
        from_minari(mds, info_key="state")


@_minari_tmp_leak
def test_from_minari_on_our_environment_gives_spectra_like_the_model(tmp_path, monkeypatch):
    pytest.importorskip("minari")
    import gymnasium as gym

    import rl.envs  # noqa: F401  (registers lyapest/Pendulum-v0)

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    env = gym.make("lyapest/Pendulum-v0", random_reset=True)
    collector = _collect(env, 40, 60, seed=0)
    _create(collector, "lyapest-test/pendulum-ours-v0", "lyapest/Pendulum-v0")
    _close(collector)
    # The raw state (with its angle) is in info["state"]; dt comes from env.system.dt.
    ds = from_minari("lyapest-test/pendulum-ours-v0", info_key="state", periods=(2 * np.pi, None))
    assert ds.dt == pytest.approx(0.1) and ds.state_dim == 2 and ds.n_samples == 40 * 61
    pend = systems.get("pendulum", dt=0.1, substeps=10)
    est = SampleLyapunov(horizon=10, on_degenerate="ignore").fit(ds)
    states = ds.states[np.random.default_rng(1).choice(ds.n_samples, 300, replace=False)]
    rho = spearmanr(suple(est.spectrum(states)), suple(model_spectrum(pend, states, 10)))
    assert rho.statistic > 0.95, rho


def test_from_minari_without_minari_says_how_to_install(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "minari", None)
    with pytest.raises(ImportError, match=r"pip install 'lyapest\[minari\]'"):
        from_minari("anything")


# -- a file or a built-in name -----------------------------------------------------
def test_resolve_dataset_takes_a_dataset_a_file_or_a_builtin_name(tmp_path):
    builtin = bd.resolve_dataset("Pendulum-Rest")
    assert content_digest(builtin) == BUILTIN["pendulum-rest"].content_sha256
    assert bd.resolve_dataset(builtin) is builtin
    path = tmp_path / "mine.npz"
    small = builtin.subset([0, 1])
    small.save(path)
    loaded = bd.resolve_dataset(path)
    np.testing.assert_array_equal(loaded.states, small.states)
    assert bd.find_builtin("double-pendulum-rest.npz") is BUILTIN["double_pendulum-rest"]
    assert (
        bd.find_builtin("Fully-Actuated-Double-Pendulum-random")
        is BUILTIN["fully_actuated_double_pendulum-random"]
    )
    assert bd.find_builtin("lorenz-rest") is None
    with pytest.raises(ValueError, match=r"dataset='nope/none.npz': no such file"):
        bd.resolve_dataset("nope/none.npz")
    with pytest.raises(ValueError, match=r"data='lorenz' is neither a .npz/.csv file nor a built"):
        bd.resolve_dataset("lorenz", name="data")
