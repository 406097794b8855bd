import pickle

import numpy as np
import pytest

import rl.landscape_cache as cache
from lyapest import model_spectrum, record, suple, systems
from rl import tasks
from rl.landscape_cache import PeriodicGridInterpolator
from rl.rewards import REWARDS, SOURCES, make_reward, upright_error

# Interpolation tolerances of the small test grids, measured with
# LandscapeReward.check_interpolation over 3 x 300 random states (mean, 95th
# percentile of |interpolated - model_spectrum| in nat/s), with a 2x margin:
# pendulum 101²: 0.0028-0.0034, 0.009-0.013; cart-pole 101²: 0.0053-0.0061,
# 0.011-0.023; double pendulum 9⁴ at a 0.4 s horizon: 0.23-0.25, 0.61-0.76.
TOLERANCES = {
    "pendulum": (101, None, 0.007, 0.026),
    "cartpole": (101, None, 0.012, 0.046),
    "double_pendulum": (9, 0.4, 0.5, 1.5),
}


def make_system(name):
    return tasks.get(name).make_system()


@pytest.fixture(params=list(TOLERANCES))
def name(request):
    return request.param


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("landscapes")


def small_suple(name, cache_dir, kind="suple"):
    grid, horizon, _, _ = TOLERANCES[name]
    system = make_system(name)
    return make_reward(kind, system, grid=grid, horizon_seconds=horizon, cache_dir=cache_dir)


# -- quadratic and sparse --------------------------------------------------------------
def test_upright_error_is_the_wrapped_distance_of_the_angles():
    dp = make_system("double_pendulum")
    states = np.array(
        [[np.pi, 0.0, 0.0, 0.0], [0.0, 5.0, 0.0, 5.0], [np.pi + 0.1, 3.0, -0.1 + 2 * np.pi, 0.0]]
    )
    np.testing.assert_allclose(upright_error(dp, states), [0.0, np.pi, np.sqrt(0.02)])
    cart = make_system("cartpole")
    assert upright_error(cart, [2.0, 1.0, -np.pi, 0.0]) == pytest.approx(0.0, abs=1e-12)


def test_quadratic_is_maximal_upright(name, rng):
    system = make_system(name)
    reward = make_reward("quadratic", system)
    assert reward(system.upright) == 0.0
    assert reward(system.upright + np.where(system.periodic_mask, 2 * np.pi, 0.0)) == 0.0
    states = rng.uniform(-6, 6, size=(500, system.state_dim))
    actions = rng.uniform(-1, 1, size=(500, 1))
    assert np.all(reward(states, actions) < 0.0)
    # At rest only the first angle is pi from upright (the elbow is straight in both).
    assert reward(np.zeros(system.state_dim)) == pytest.approx(-(np.pi**2))


def test_quadratic_weights_velocities_and_actions():
    pend = make_system("pendulum")
    reward = make_reward("quadratic", pend, velocity_weight=0.5, action_weight=2.0)
    assert reward([np.pi, 2.0], [0.5]) == pytest.approx(-(0.5 * 4.0 + 2.0 * 0.25))


def test_sparse_is_one_upright_and_zero_at_rest(name):
    system = make_system(name)
    reward = make_reward("sparse", system, tolerance=0.2)
    assert reward(system.upright) == 1.0
    assert reward(np.zeros(system.state_dim)) == 0.0
    near = system.upright.copy()
    near[np.flatnonzero(system.periodic_mask)[0]] += 0.19
    far = system.upright.copy()
    far[np.flatnonzero(system.periodic_mask)[0]] -= 0.21
    np.testing.assert_array_equal(reward(np.stack([near, far])), [1.0, 0.0])


def test_batch_and_single_states_agree(name, rng, cache_dir):
    system = make_system(name)
    states = rng.uniform(-3, 3, size=(5, system.state_dim))
    for reward in (make_reward("quadratic", system), small_suple(name, cache_dir)):
        batch = reward(states)
        assert batch.shape == (5,)
        np.testing.assert_allclose([reward(s) for s in states], batch, rtol=1e-12)


# -- SuPLE and MaxLE from the model ------------------------------------------------------
def test_cached_suple_matches_model_spectrum_within_the_measured_tolerance(name, cache_dir):
    reward = small_suple(name, cache_dir)
    _, _, mean_tol, p95_tol = TOLERANCES[name]
    check = reward.check_interpolation(300, seed=11)
    assert check.mean_abs < mean_tol, str(check)
    assert check.p95_abs < p95_tol, str(check)
    # The check's reference is model_spectrum itself, not the code under test.
    x = check.states[:20]
    direct = suple(model_spectrum(reward.system, x, reward.horizon))
    np.testing.assert_allclose(check.direct[:20], direct, rtol=1e-12)


def test_interpolation_is_exact_at_grid_nodes_and_periodic(cache_dir):
    reward = small_suple("pendulum", cache_dir)
    axes = reward.interpolator.axes
    nodes = np.array([[axes[0][7], axes[1][60]], [axes[0][0], axes[1][3]]])
    exact = suple(model_spectrum(reward.system, nodes, reward.horizon))
    np.testing.assert_allclose(reward(nodes), exact, rtol=1e-12)
    turned = nodes + [[2 * np.pi, 0.0], [-4 * np.pi, 0.0]]
    np.testing.assert_allclose(reward(turned), exact, rtol=1e-9)


def test_suple_is_higher_upright_than_at_rest(name, cache_dir):
    system = make_system(name)
    for kind in ("suple", "maxle"):
        reward = small_suple(name, cache_dir, kind)
        assert reward(system.upright) > reward(np.zeros(system.state_dim)) > 0.0
    if name == "double_pendulum":  # also at the paper's 2 s horizon, directly
        lam = model_spectrum(system, np.stack([system.upright, np.zeros(4)]), 20)
        assert suple(lam[0]) > suple(lam[1])


def test_maxle_is_at_most_suple(cache_dir, rng):
    s, m = small_suple("cartpole", cache_dir), small_suple("cartpole", cache_dir, "maxle")
    states = rng.uniform(-3, 3, size=(200, 4))
    assert np.all(m(states) <= s(states) + 1e-12)


def test_cartpole_spectrum_does_not_depend_on_the_cart(rng):
    # Truth behind INVARIANT_COORDINATES: only (theta, theta_dot) enter the equations.
    system = make_system("cartpole")
    states = rng.uniform(-3, 3, size=(20, 4))
    moved = states.copy()
    moved[:, :2] = rng.uniform(-5, 5, size=(20, 2))
    np.testing.assert_allclose(
        model_spectrum(system, states, 4), model_spectrum(system, moved, 4), atol=1e-9
    )


def test_landscape_is_computed_once_and_then_read(tmp_path, monkeypatch):
    system = make_system("pendulum")
    first = make_reward("suple", system, grid=21, cache_dir=tmp_path)
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"  # no temporary file left behind

    def fail(*args, **kwargs):
        raise AssertionError("recomputed a cached landscape")

    monkeypatch.setattr(cache, "compute_landscape", fail)
    second = make_reward("suple", system, grid=21, cache_dir=tmp_path)
    states = np.array([[0.3, 1.0], [2.0, -3.0]])
    np.testing.assert_array_equal(first(states), second(states))
    with pytest.raises(AssertionError, match="recomputed"):
        make_reward("suple", system, grid=21, horizon_seconds=0.5, cache_dir=tmp_path)


def test_rewards_pickle(cache_dir):
    reward = small_suple("pendulum", cache_dir)
    again = pickle.loads(pickle.dumps(reward))
    states = np.array([[0.3, 1.0], [2.0, -3.0]])
    np.testing.assert_array_equal(again(states), reward(states))
    np.testing.assert_array_equal(again.direct(states), reward.direct(states))


def test_unreadable_cache_is_recomputed_with_a_warning(tmp_path):
    system = make_system("pendulum")
    make_reward("suple", system, grid=11, cache_dir=tmp_path)
    (path,) = tmp_path.iterdir()
    path.write_bytes(b"not a zip file")
    with pytest.warns(UserWarning, match="ignoring unreadable landscape cache"):
        reward = make_reward("suple", system, grid=11, cache_dir=tmp_path)
    assert reward(system.upright) > 0


def test_periodic_interpolator_wraps_angles_and_clips_the_rest():
    theta = np.linspace(-np.pi, np.pi, 201)
    speed = np.linspace(-2.0, 2.0, 5)
    values = np.cos(theta)[:, None] + speed[None, :]
    interp = PeriodicGridInterpolator([theta, speed], values, [0, 1], [2 * np.pi, None])
    q = np.array([[0.5, 1.0], [0.5 + 6 * np.pi, 1.0], [0.5, 9.0]])
    out = interp(q)
    assert out[0] == pytest.approx(np.cos(0.5) + 1.0, abs=1e-4)
    assert out[1] == pytest.approx(out[0], abs=1e-9)
    assert out[2] == pytest.approx(np.cos(0.5) + 2.0, abs=1e-4)  # clipped to the grid's edge


def test_periodic_axis_must_span_one_period():
    theta = np.linspace(0.0, np.pi, 11)
    with pytest.raises(ValueError, match="spans 3.14159, not one period 6.28319"):
        PeriodicGridInterpolator([theta], np.zeros(11), [0], [2 * np.pi])


# -- SuPLE from recorded data ---------------------------------------------------------------
@pytest.fixture(scope="module")
def pendulum_dataset(tmp_path_factory):
    system = make_system("pendulum")
    starts = np.random.default_rng(0).uniform(-0.05, 0.05, size=(20, 2))
    path = tmp_path_factory.mktemp("data") / "pendulum_rest.npz"
    record(system, starts, 150, action_scale=1.25, seed=0).save(path)
    return path


@pytest.mark.parametrize("predictor", ["local_fit", "blend"])
def test_dataset_suple_is_higher_upright_and_close_to_the_model(
    pendulum_dataset, cache_dir, predictor
):
    system = make_system("pendulum")
    reward = make_reward(
        "suple",
        system,
        source="dataset",
        dataset=pendulum_dataset,
        grid=31,
        cache_dir=cache_dir,
        estimator_params={"predictor": predictor},
    )
    assert reward.source == "dataset"
    assert reward(system.upright) > reward(np.zeros(2)) > 0.0
    model = make_reward("suple", system, grid=31, cache_dir=cache_dir)
    # Close to the model at rest, where a rest-start dataset is dense.
    assert reward(np.zeros(2)) == pytest.approx(model(np.zeros(2)), rel=0.02)
    if predictor == "local_fit":
        # Within 10% upright, which these 20 short episodes rarely reach. The
        # blend is not (5.44 against the model's 4.21 nat/s, +29%): its maps are
        # fitted at the few samples near upright and evaluated away from them,
        # where the local fit centres its neighbourhood on the query
        # (docs/performance.md).
        assert reward(system.upright) == pytest.approx(model(system.upright), rel=0.1)
    # At grid nodes the lookup is the estimator's own spectrum.
    nodes = np.array([[np.pi, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(reward(nodes), reward.direct(nodes), rtol=1e-9)


# -- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        (("banana",), {}, ValueError, "valid rewards: " + ", ".join(REWARDS)),
        (("suple",), {"source": "oracle"}, ValueError, "valid sources: " + ", ".join(SOURCES)),
        (("sparse",), {"source": "model"}, ValueError, "applies only to the Lyapunov rewards"),
        (("sparse",), {"tolerance": -1.0}, ValueError, r"tolerance=-1.0 must be in \(0, pi\)"),
        (("quadratic",), {"velocity_weight": -0.1}, ValueError, "velocity_weight=-0.1"),
        (("quadratic",), {"weight": 1.0}, ValueError, "bad option for reward 'quadratic'"),
        (("suple",), {"horizon_seconds": 0.25}, ValueError, "whole number of control steps"),
        (("suple",), {"source": "dataset"}, ValueError, "needs dataset=PATH"),
        (("suple",), {"source": "dataset", "dataset": "nope.npz"}, ValueError, "no such file"),
        (("suple",), {"source": "online", "dataset": "x.npz"}, ValueError, "bad option"),
    ],
)
def test_bad_reward_arguments_raise(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        make_reward(*args, make_system("pendulum"), **kwargs)


def test_dataset_with_another_control_step_is_refused(tmp_path):
    fine = systems.get("pendulum", dt=0.01)
    path = tmp_path / "fine.npz"
    record(fine, [[0.0, 0.0]], 50, seed=0).save(path)
    with pytest.raises(ValueError, match="recorded every 0.01 s, the reward needs .* dt=0.1 s"):
        make_reward("suple", make_system("pendulum"), source="dataset", dataset=path)


def test_bad_states_raise():
    reward = make_reward("quadratic", make_system("cartpole"))
    with pytest.raises(ValueError, match=r"with n=4, got shape \(3,\)"):
        reward([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="NaN"):
        reward([0.0, np.nan, 0.0, 0.0])
