import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lyapest import TrajectoryDataset, record, systems
from lyapest.dataset import check_matches


def small_dataset(with_actions=True):
    rng = np.random.default_rng(0)
    states = [rng.normal(size=(n, 2)) for n in (5, 3, 4)]
    actions = [rng.normal(size=(n, 1)) for n in (5, 3, 4)] if with_actions else None
    return TrajectoryDataset.from_episodes(
        states, actions, dt=0.1, state_names=("a", "b"), periods=(2 * np.pi, None)
    )


def test_from_episodes_layout():
    ds = small_dataset()
    assert (ds.n_samples, ds.state_dim, ds.action_dim, ds.n_episodes) == (12, 2, 1, 3)
    assert ds.episodes() == [slice(0, 5), slice(5, 8), slice(8, 12)]
    np.testing.assert_array_equal(ds.episode_ids, [0] * 5 + [1] * 3 + [2] * 4)
    np.testing.assert_array_equal(ds.time_index(), [0, 1, 2, 3, 4, 0, 1, 2, 0, 1, 2, 3])
    np.testing.assert_array_equal(ds.steps_left(), [4, 3, 2, 1, 0, 2, 1, 0, 3, 2, 1, 0])
    assert ds.n_transitions == 9
    assert ds.state_names == ("a", "b") and ds.action_names == ("u0",)
    assert ds.periods == (2 * np.pi, None)


def test_transitions_never_cross_episodes():
    ds = small_dataset()
    tr = ds.transitions()
    np.testing.assert_array_equal(tr.index, [0, 1, 2, 3, 5, 6, 8, 9, 10])
    np.testing.assert_array_equal(tr.next_states, ds.states[tr.index + 1])
    np.testing.assert_array_equal(tr.actions, ds.actions[tr.index])
    two = ds.transitions(2)
    np.testing.assert_array_equal(two.index, [0, 1, 2, 5, 8, 9])
    s, a, s_next, index = ds.transitions()  # unpacks as (s, a, s_next, index)
    assert s.shape == (9, 2) and a.shape == (9, 1)


def test_periodic_coordinates_are_wrapped():
    ds = TrajectoryDataset([[3.5, 0.0], [-3.5, 1.0], [7.0, 2.0]], periods=(2 * np.pi, None))
    assert np.all(ds.states[:, 0] >= -np.pi) and np.all(ds.states[:, 0] < np.pi)
    np.testing.assert_allclose(ds.states[:, 0], [3.5 - 2 * np.pi, 2 * np.pi - 3.5, 7 - 2 * np.pi])
    np.testing.assert_array_equal(ds.states[:, 1], [0.0, 1.0, 2.0])


def test_autonomous_dataset_has_empty_actions():
    ds = small_dataset(with_actions=False)
    assert ds.action_dim == 0 and ds.actions.shape == (12, 0) and ds.action_names == ()


def test_subset_keeps_repeats_as_separate_episodes():
    ds = small_dataset()
    sub = ds.subset([1, 1, 0])
    assert sub.n_episodes == 3 and sub.n_samples == 3 + 3 + 5
    np.testing.assert_array_equal(sub.states[:3], ds.states[5:8])
    np.testing.assert_array_equal(sub.states[3:6], ds.states[5:8])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(2, 12), min_size=1, max_size=8), st.integers(1, 3))
def test_transitions_property(lengths, n_steps):
    rng = np.random.default_rng(len(lengths))
    states = [rng.normal(size=(n, 3)) for n in lengths]
    ds = TrajectoryDataset.from_episodes(states, dt=0.5)
    tr = ds.transitions(n_steps)
    assert tr.index.size == sum(max(n - n_steps, 0) for n in lengths)
    # Every successor is n_steps later in the same episode.
    assert np.all(ds.episode_ids[tr.index] == ds.episode_ids[tr.index + n_steps])
    np.testing.assert_array_equal(tr.next_states, ds.states[tr.index + n_steps])


# -- validation -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"states": [[0.0, np.nan], [1.0, 2.0]]}, "states contain NaN or infinite"),
        ({"states": [[0.0, np.inf], [1.0, 2.0]]}, "states contain NaN or infinite"),
        ({"actions": [[0.0], [np.nan]]}, "actions contain NaN or infinite"),
        ({"actions": [[0.0], [1.0], [2.0]]}, r"actions must have shape \(N, m\) with N=2"),
        ({"states": np.zeros((2, 2, 2))}, r"states must have shape \(N, n\)"),
        ({"dt": 0.0}, "dt=0.0 must be a finite positive number"),
        ({"dt": -0.1}, "dt=-0.1 must be a finite positive number"),
        ({"dt": np.nan}, "dt=nan must be a finite positive number"),
        ({"episode_ids": [0, 0, 0]}, r"episode_ids must have shape \(2,\)"),
        ({"episode_ids": [0, 1]}, r"episode\(s\) \[0, 1\] have fewer than 2 samples"),
        ({"states": [[0.0, 0.0]]}, "fewer than 2 samples"),
        ({"periods": (0.0, None)}, r"periods\[0\]=0.0 must be a finite positive number"),
        ({"periods": (-1.0, None)}, r"periods\[0\]=-1.0 must be a finite positive number"),
        ({"periods": (np.inf, None)}, r"periods\[0\]=inf must be a finite positive number"),
        ({"periods": ("x", None)}, r"periods\[0\]='x' must be a positive number or None"),
        ({"periods": (1.0,)}, "periods must have one entry per state coordinate"),
        ({"state_names": ("a",)}, "state_names must have 2 entries"),
        ({"state_names": ("a", "a")}, "state_names must be distinct"),
        ({"episode_ids": [0.5, 0.5]}, "episode_ids must be whole numbers"),
    ],
)
def test_constructor_errors(kwargs, match):
    args = {"states": [[0.0, 0.0], [1.0, 2.0]], **kwargs}
    with pytest.raises(ValueError, match=match):
        TrajectoryDataset(**args)


def test_non_contiguous_episodes_are_rejected():
    with pytest.raises(ValueError, match=r"contiguous runs of rows; episode\(s\) \[0\]"):
        TrajectoryDataset(np.zeros((6, 1)), episode_ids=[0, 0, 1, 1, 0, 0])


def test_from_episodes_errors():
    with pytest.raises(ValueError, match="states_list is empty"):
        TrajectoryDataset.from_episodes([])
    with pytest.raises(ValueError, match="same n"):
        TrajectoryDataset.from_episodes([np.zeros((3, 2)), np.zeros((3, 3))])
    with pytest.raises(ValueError, match="actions_list has 1 episodes but states_list has 2"):
        TrajectoryDataset.from_episodes([np.zeros((3, 2))] * 2, [np.zeros((3, 1))])
    with pytest.raises(ValueError, match=r"episode 0: actions must have shape \(3, m\)"):
        TrajectoryDataset.from_episodes([np.zeros((3, 2))], [np.zeros((2, 1))])


# -- input/output -------------------------------------------------------------------
@pytest.mark.parametrize("ext", ["npz", "csv"])
@pytest.mark.parametrize("with_actions", [True, False])
def test_save_load_roundtrip(tmp_path, ext, with_actions):
    ds = small_dataset(with_actions)
    path = tmp_path / f"data.{ext}"
    ds.save(path)
    back = TrajectoryDataset.load(path)
    np.testing.assert_array_equal(back.states, ds.states)
    np.testing.assert_array_equal(back.actions, ds.actions)
    np.testing.assert_array_equal(back.episode_ids, ds.episode_ids)
    assert back.dt == ds.dt and back.periods == ds.periods
    assert back.state_names == ds.state_names and back.action_names == ds.action_names


def test_csv_column_convention(tmp_path):
    ds = small_dataset()
    path = tmp_path / "data.csv"
    ds.save(path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# lyapest-dataset v1; dt=0.1; periods=6.283185307179586,none")
    assert lines[1] == "episode,t,a,b,u0"
    first = np.array(lines[2].split(","), dtype=float)
    np.testing.assert_array_equal(first, [0, 0.0, *ds.states[0], *ds.actions[0]])
    # A file another tool wrote by the same convention loads too.
    hand = tmp_path / "hand.csv"
    hand.write_text(
        "# lyapest-dataset v1; dt=0.5; periods=none; n_states=1\n"
        "episode,t,x,force\n7,0,1.0,0.1\n7,0.5,2.0,0.2\n7,1.0,3.0,0.3\n"
    )
    got = TrajectoryDataset.load(hand)
    assert got.dt == 0.5 and got.state_names == ("x",) and got.action_names == ("force",)
    np.testing.assert_array_equal(got.states[:, 0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("ext", ["npz", "csv"])
def test_truncated_files_give_clear_errors(tmp_path, ext):
    ds = record(systems.get("pendulum"), np.zeros((3, 2)), 50, seed=1)
    path = tmp_path / f"data.{ext}"
    ds.save(path)
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match=rf"data\.{ext}"):
        TrajectoryDataset.load(path)


def test_csv_truncated_at_a_row_boundary(tmp_path):
    ds = small_dataset()
    path = tmp_path / "data.csv"
    ds.save(path)
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:-3]))
    with pytest.raises(ValueError, match=r"data\.csv.*n_rows=12: it is truncated"):
        TrajectoryDataset.load(path)


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("a.csv", "episode,t,x\n0,0,1\n", "first line must be the metadata comment"),
        ("b.csv", "# lyapest-dataset v1; dt=1; n_states=1\nepisode,t,x\n", "lacks 'periods='"),
        (
            "c.csv",
            "# lyapest-dataset v1; dt=1; periods=none; n_states=1\nep,t,x\n0,0,1\n0,1,2\n",
            "header row must be",
        ),
        (
            "d.csv",
            "# lyapest-dataset v1; dt=0; periods=none; n_states=1\nepisode,t,x\n0,0,1\n0,1,2\n",
            "dt=0.0 must be a finite positive number",
        ),
        ("e.npz", "not a zip file", r"e\.npz.*truncated or corrupt"),
        ("f.txt", "", "extension must be .npz or .csv"),
    ],
)
def test_bad_files(tmp_path, name, content, match):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(ValueError, match=match):
        TrajectoryDataset.load(path)


def test_missing_file_and_bad_arrays(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        TrajectoryDataset.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "x.npz", states=np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"x\.npz.*missing arrays"):
        TrajectoryDataset.load(tmp_path / "x.npz")
    with pytest.raises(ValueError, match="extension must be .npz or .csv"):
        small_dataset().save(os.fspath(tmp_path / "x.json"))


# -- recording ----------------------------------------------------------------------
def test_record_shapes_names_and_determinism():
    pend = systems.get("pendulum")
    starts = np.array([[0.0, 0.0], [1.0, 0.5], [3.0, -1.0]])
    ds = record(pend, starts, 40, action_scale=0.5, seed=3)
    assert ds.n_samples == 3 * 41 and ds.n_episodes == 3 and ds.dt == pend.dt
    assert ds.state_names == pend.state_names and ds.action_names == pend.action_names
    assert ds.periods == pend.periods
    np.testing.assert_array_equal(ds.states[ds.episodes()[1]][0], starts[1])
    again = record(pend, starts, 40, action_scale=0.5, seed=3)
    np.testing.assert_array_equal(again.states, ds.states)
    np.testing.assert_array_equal(again.actions, ds.actions)
    other = record(pend, starts, 40, action_scale=0.5, seed=4)
    assert not np.array_equal(other.actions, ds.actions)


def test_record_follows_the_system_episode_by_episode():
    pend = systems.get("pendulum")
    starts = np.array([[0.2, 0.0], [2.0, 1.0]])
    ds = record(pend, starts, 30, seed=0)
    for sl in ds.episodes():
        x, u = ds.states[sl], ds.actions[sl]
        np.testing.assert_allclose(pend.wrap(pend.step(x[:-1], u[:-1])), x[1:], atol=1e-12)


def test_record_ornstein_uhlenbeck_statistics():
    lin = systems.LinearMap(A=0.5 * np.eye(1), B=np.ones((1, 1)), dt=0.1)
    ds = record(lin, np.zeros((400, 1)), 200, action_scale=2.0, correlation_time=0.5, seed=0)
    u = ds.actions[:, 0].reshape(400, 201)
    assert abs(u.std() - 2.0) < 0.05
    lag1 = np.mean(u[:, 1:] * u[:, :-1]) / np.mean(u**2)
    assert abs(lag1 - np.exp(-0.1 / 0.5)) < 0.01


def test_record_transient_and_autonomous():
    henon = systems.get("henon")
    ds = record(henon, henon.typical_state, 10, transient=5, seed=0)
    x = henon.typical_state
    for _ in range(5):
        x = henon.step(x)
    np.testing.assert_allclose(ds.states[0], x)
    assert ds.action_dim == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"action_scale": -1.0}, "action_scale=-1.0 must be finite and non-negative"),
        ({"correlation_time": 0.0}, "correlation_time=0.0 must be a finite positive number"),
        ({"n_steps": 0}, "n_steps=0 must be a positive whole number"),
        ({"starts": [0.0, 0.0, 0.0]}, "starts must have shape"),
        ({"transient": -1}, "transient=-1 must be a non-negative whole number"),
    ],
)
def test_record_errors(kwargs, match):
    args = {"starts": [0.0, 0.0], "n_steps": 5, **kwargs}
    starts, n_steps = args.pop("starts"), args.pop("n_steps")
    with pytest.raises(ValueError, match=match):
        record(systems.get("pendulum"), starts, n_steps, **args)


def test_record_divergence_is_reported():
    lin = systems.LinearMap(A=1e200 * np.eye(1))
    with pytest.raises(ValueError, match=r"diverged after 1 step\(s\)"):
        record(lin, [1e200], 5)


# -- one check that a dataset can stand for a system --------------------------------
def test_check_matches_names_each_mismatch():
    pend = systems.get("pendulum", dt=0.1)
    ds = record(pend, np.zeros((2, 2)), 5, seed=0)
    check_matches(pend, ds)  # a recording of the system itself
    with pytest.raises(ValueError, match=r"2 state and 1 action coordinate\(s\), but cartpole"):
        check_matches(systems.get("cartpole", dt=0.1), ds)
    with pytest.raises(ValueError, match="recorded every 0.1 s, the reward needs .* dt=0.05 s"):
        check_matches(systems.get("pendulum", dt=0.05), ds, purpose="the reward")
    flat = TrajectoryDataset(ds.states, ds.actions, dt=0.1, episode_ids=ds.episode_ids)
    with pytest.raises(ValueError, match=r"periodic coordinates \[False, False\] differ"):
        check_matches(pend, flat)
    with pytest.raises(ValueError, match="expected a TrajectoryDataset, got ndarray"):
        check_matches(pend, ds.states)
