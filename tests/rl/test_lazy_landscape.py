"""The lazy landscape reads exactly as the whole grid computed at once."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lyapest import record
from lyapest.datasets import resolve_dataset
from lyapest.grid import grid_states
from rl import tasks
from rl.landscape_cache import PeriodicGridInterpolator, grid_request
from rl.lazy_landscape import LazyGridInterpolator
from rl.lyapunov_rewards import LandscapeReward, OnlineLandscapeReward


@pytest.fixture(autouse=True)
def landscape_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LYAPEST_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "landscapes"))


def field(states):
    """A smooth field with no symmetry, so that a wrong node shows."""
    x = states
    return np.sin(x[:, 0] + 0.3) * np.exp(0.1 * x[:, 1:].sum(axis=1)) + 0.05 * x[:, -1] ** 2


class Counting:
    """A node function that records every node state it is asked for."""

    def __init__(self):
        self.calls = []

    def __call__(self, states):
        self.calls.append(states.copy())
        return field(states)


def eager_and_lazy(name, points):
    system = tasks.get(name).make_system()
    request = grid_request(system, points)
    n_nodes = int(np.prod(request.shape))
    states = grid_states(request.base_state, request.dims, request.axes, 0, n_nodes)
    eager = PeriodicGridInterpolator(
        request.axes, field(states).reshape(request.shape), request.dims, system.periods
    )
    nodes = Counting()
    lazy = LazyGridInterpolator(
        request.axes, request.dims, system.periods, request.base_state, nodes, chunk_size=7
    )
    return system, request, eager, lazy, nodes


def probe_states(system, request, rng, n=300):
    """Random states in and beyond the box, grid nodes, the box's corners, angles a period on."""
    lo = np.array([a[0] for a in request.axes])
    hi = np.array([a[-1] for a in request.axes])
    span = hi - lo
    inside = rng.uniform(lo, hi, size=(n, lo.size))
    beyond = rng.uniform(lo - 0.5 * span, hi + 0.5 * span, size=(n, lo.size))
    on_nodes = np.column_stack([rng.choice(a, size=n) for a in request.axes])
    # Half the coordinates on a node, half between: a point on a cell's face.
    faces = np.where(rng.random((n, lo.size)) < 0.5, on_nodes, inside)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(lo.size, -1)
    varied = np.concatenate([inside, beyond, on_nodes, faces, corners.T])
    states = np.repeat(request.base_state[None, :], len(varied), axis=0)
    states[:, list(request.dims)] = varied
    periods = np.array([p or 0.0 for p in system.periods])
    turns = rng.integers(-2, 3, size=states.shape)
    return np.concatenate([states, states + turns * periods])


@pytest.mark.parametrize(
    ("name", "points"), [("pendulum", 13), ("cartpole", 6), ("double_pendulum", 5)]
)
def test_the_lazy_grid_reads_as_the_whole_grid(name, points, rng):
    system, request, eager, lazy, nodes = eager_and_lazy(name, points)
    states = probe_states(system, request, rng)
    for batch in np.array_split(states, 5):
        np.testing.assert_array_equal(lazy(batch), eager(batch))
    np.testing.assert_array_equal(lazy(states), eager(states))
    # Every node computed once, in chunks of at most chunk_size.
    asked = np.concatenate(nodes.calls)
    assert len(np.unique(asked, axis=0)) == len(asked) == lazy.n_computed
    assert max(len(c) for c in nodes.calls) <= 7


def test_a_lookup_computes_only_the_corners_it_reads():
    system, request, eager, lazy, nodes = eager_and_lazy("double_pendulum", 9)
    # One state inside a cell: its 2^4 corners; on a node in every coordinate: 3^4.
    inside = request.base_state.copy()
    inside[list(request.dims)] = [0.5 * (a[3] + a[4]) for a in request.axes]
    lazy(inside[None, :])
    assert lazy.n_computed == 16
    on_node = request.base_state.copy()
    on_node[list(request.dims)] = [a[6] for a in request.axes]
    lazy(on_node[None, :])
    assert lazy.n_computed == 16 + 81
    n_calls = len(nodes.calls)
    lazy(np.stack([inside, on_node]))
    assert len(nodes.calls) == n_calls  # nothing new to compute


@settings(max_examples=40, deadline=None)
@given(
    theta=st.floats(-20.0, 20.0, allow_nan=False),
    omega=st.floats(-30.0, 30.0, allow_nan=False),
)
def test_any_pendulum_state_reads_as_the_whole_grid(theta, omega):
    system, request, eager, lazy, _ = eager_and_lazy("pendulum", 11)
    states = np.array([[theta, omega]])
    np.testing.assert_array_equal(lazy(states), eager(states))


# A node computed in a smaller batch differs from the whole grid's by the
# rounding of the estimators' batched products (measured up to 2.4e-15 nat/s).
ROUNDING = {"rtol": 1e-12, "atol": 1e-12}
# On the double pendulum the blend's polynomials are fitted in other batches
# too, and the ill-conditioned fits far from 600 transitions amplify their
# rounding: measured up to 8.5e-9 relative, at 10 of 300 states.
AMPLIFIED = {"rtol": 1e-7, "atol": 1e-12}


@pytest.fixture(scope="module")
def pendulum_data():
    system = tasks.get("pendulum").make_system()
    return system, record(system, np.zeros((4, 2)), 200, action_scale=1.25, seed=1)


@pytest.mark.parametrize("name", ["pendulum", "double_pendulum"])
def test_a_lazy_data_reward_is_the_eager_one(name, pendulum_data, tmp_path, rng):
    if name == "pendulum":
        system, data = pendulum_data
        points, close = 21, ROUNDING
    else:
        system = tasks.get(name).make_system()
        data = resolve_dataset("double_pendulum-rest").subset([0, 1, 2])
        points, close = 7, AMPLIFIED
    params = {"predictor": "blend"}
    eager = LandscapeReward.from_dataset(
        system, data, grid=points, cache_dir=tmp_path, estimator_params=params
    )
    lazy = LandscapeReward.from_dataset(
        system, data, grid=points, estimator_params=params, lazy=True
    )
    assert lazy.source == "dataset" and lazy.horizon == eager.horizon
    # Near the recording first, a few states a call (what an environment step
    # reads), then anywhere.
    near = data.states[rng.choice(data.n_samples, 300)]
    near = near + rng.normal(0.0, 0.02, near.shape)
    got = np.concatenate([lazy(batch) for batch in np.array_split(near, 30)])
    np.testing.assert_allclose(got, eager(near), **close)
    assert lazy.interpolator.n_computed < points ** len(lazy.interpolator.dims)
    request = grid_request(system, points)
    anywhere = probe_states(system, request, rng, n=100)
    np.testing.assert_allclose(lazy(anywhere), eager(anywhere), **close)
    np.testing.assert_array_equal(lazy.direct(near), eager.direct(near))


def test_the_online_reward_is_the_same_lazy_or_not(pendulum_data, rng):
    system, data = pendulum_data
    lazy = OnlineLandscapeReward(system, grid=21)
    whole = OnlineLandscapeReward(system, grid=21, lazy=False)
    assert lazy.lazy and "lazy=True" in repr(lazy)
    states = rng.uniform(-4, 4, size=(500, 2))
    for part in (data.subset([0, 1]), data):
        lazy.refit(part)
        whole.refit(part)
        np.testing.assert_allclose(lazy(states), whole(states), **ROUNDING)
    assert isinstance(lazy.current.interpolator, LazyGridInterpolator)
    assert not isinstance(whole.current.interpolator, LazyGridInterpolator)
    # It pickles (a process pool's workers, a saved wrapper), nodes computed so far included.
    again = pickle.loads(pickle.dumps(lazy))
    np.testing.assert_array_equal(again(states), lazy(states))
    assert again.current.interpolator.n_computed == lazy.current.interpolator.n_computed
    # A trust option needs the whole grid, lazy or not.
    trusted = OnlineLandscapeReward(system, grid=21, trust="cap")
    trusted.refit(data)
    assert not isinstance(trusted.current.interpolator, LazyGridInterpolator)


def test_a_lazy_reward_reads_a_named_dataset_and_checks_it():
    system = tasks.get("pendulum").make_system()
    named = LandscapeReward.from_dataset(system, "pendulum-rest", grid=11, lazy=True)
    assert named.interpolator.n_computed == 0 and np.isfinite(named(np.zeros((2, 2)))).all()
    with pytest.raises(ValueError, match="neither a .npz/.csv file nor a built-in dataset"):
        LandscapeReward.from_dataset(system, "no-such-dataset", grid=11, lazy=True)
    with pytest.raises(ValueError, match="dimension|state"):
        LandscapeReward.from_dataset(system, "cartpole-rest", grid=11, lazy=True)
    with pytest.raises(ValueError, match="kind"):
        LandscapeReward.from_dataset(system, "pendulum-rest", "entropy", grid=11, lazy=True)
    with pytest.raises(ValueError, match="lazy=True interpolates linearly without a trust"):
        LandscapeReward.from_dataset(system, "pendulum-rest", grid=11, lazy=True, trust="cap")
