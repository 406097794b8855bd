"""Trust-aware dataset rewards: bounded outside the data, unchanged inside."""

import numpy as np
import pytest

from lyapest import record
from lyapest.datasets import load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.landscape import Landscape
from lyapest.spectrum import suple
from rl import tasks
from rl.config import TrainConfig
from rl.landscape_cache import cached_dataset_landscape
from rl.lyapunov_rewards import LandscapeReward, OnlineLandscapeReward
from rl.rewards import make_reward
from rl.trust_rewards import TRUST_OPTIONS, goal_node, grid_coverage_ratio, trust_transform


def test_transforms_leave_covered_values_and_follow_their_formulas():
    values = np.array([1.0, 3.0, 2.0, 50.0, 0.5, 2.5])
    ratio = np.array([0.2, 1.0, 0.9, 4.0, 2.0, 1.5])
    inside = ratio <= 1
    top, mid = 3.0, 2.0  # max and median of the covered values
    expected = {
        "none": values,
        "cap": [1, 3, 2, top, 0.5, 2.5],
        "shrink": [
            1,
            3,
            2,
            mid + (top - mid) * np.exp(-3.0),
            mid + (0.5 - mid) * np.exp(-1.0),
            mid + 0.5 * np.exp(-0.5),
        ],
        "zero_outside": [1, 3, 2, 0, 0, 0],
        "optimistic": [1, 3, 2, top, top, top],
    }
    for trust in TRUST_OPTIONS:
        out = trust_transform(values, ratio, trust)
        np.testing.assert_allclose(out, expected[trust], rtol=1e-12, err_msg=trust)
        np.testing.assert_array_equal(out[inside], values[inside])


def test_a_covered_goal_bounds_what_unexplored_states_pay():
    values = np.array([1.0, 3.0, 2.0, 50.0, 0.5])
    ratio = np.array([0.2, 1.0, 0.9, 4.0, 2.0])
    # Goal at index 0, covered: M = min(3, 1) = 1, m = min(2, M) = 1.
    expected = {
        "none": values,
        "cap": [1, 3, 2, 1, 0.5],
        "shrink": [1, 3, 2, 1, 1 + (0.5 - 1) * np.exp(-1.0)],
        "zero_outside": [1, 3, 2, 0, 0],
        "optimistic": [1, 3, 2, 1, 1],
    }
    for trust in TRUST_OPTIONS:
        out = trust_transform(values, ratio, trust, goal=(0,))
        np.testing.assert_allclose(out, expected[trust], rtol=1e-12, err_msg=trust)
    # An uncovered goal's value is an extrapolation: the covered maximum stays.
    np.testing.assert_array_equal(
        trust_transform(values, ratio, "cap", goal=(4,)), trust_transform(values, ratio, "cap")
    )
    with pytest.raises(ValueError, match=r"goal=\(0, 1\) must index one node of the 1-D grid"):
        trust_transform(values, ratio, "cap", goal=(0, 1))


def test_goal_node_is_the_nearest_grid_node_with_angles_wrapped():
    system = tasks.get("pendulum").make_system()
    grid = Landscape(
        system="pendulum",
        parameters={},
        state_names=system.state_names,
        dims=(0, 1),
        axes=(np.linspace(0.0, 2 * np.pi, 9), np.linspace(-8.0, 8.0, 5)),
        base_state=np.zeros(2),
        spectra=np.zeros((9, 5, 2)),
        horizon=1,
        dt=system.dt,
    )
    assert goal_node(grid, system.upright, system.periods) == (4, 2)
    # -0.1 rad is nearest the node at 2 pi (the same angle as 0), 7 rad/s the top one.
    assert goal_node(grid, [-0.1, 7.0], system.periods) == (8, 4)


def test_fully_actuated_cap_holds_where_the_data_pay_more_than_upright(tmp_path):
    # The fully actuated double pendulum's rest-start recording (first 200 of
    # its 900 episodes here) reaches states whose SuPLE is above upright's,
    # and the data estimate them: the covered maximum alone let 1.10 times
    # the model's upright value (3.574 nat/s at 1 s) through outside coverage
    # on this 3^4 grid (1.80 on 11^4, all 900 episodes). The data cover
    # upright (coverage ratio 0.63) and pay 2.41 there, which bounds the rest.
    system = tasks.get("fully_actuated_double_pendulum").make_system()
    data = load_builtin("fully_actuated_double_pendulum-rest").subset(np.arange(200))
    capped = LandscapeReward.from_dataset(
        system, data, grid=3, horizon_seconds=1.0, cache_dir=tmp_path, trust="cap"
    )
    land = cached_dataset_landscape(system, data, capped.horizon, 3, cache_dir=tmp_path)
    k = capped.estimator.maps_.n_neighbors_
    ratio = grid_coverage_ratio(land, data, k, cache_dir=tmp_path)
    upright = float(suple(ModelEstimator(system, capped.horizon).fit().spectrum(system.upright)))
    assert upright == pytest.approx(3.574, abs=1e-3)
    goal = goal_node(land, system.upright, system.periods)
    values, inside = land.suple, ratio <= 1
    assert ratio[goal] <= 1 and values[goal] < upright
    assert values[inside].max() > upright  # covered states do pay more than upright
    assert trust_transform(values, ratio, "cap")[~inside].max() > upright  # without the goal
    paid = capped(land.states().reshape(-1, system.state_dim)).reshape(land.shape)
    assert paid[~inside].max() <= values[goal] + 1e-12
    np.testing.assert_allclose(paid[inside], values[inside], rtol=1e-9)


def test_paper_profile_dataset_reward_is_capped_in_bits_at_the_nearest_node(tmp_path):
    # The authors' form: log2 exponents read at the nearest node of a 41² grid,
    # 0.4 s, from their pendulum recording (random rates at reset).
    system = tasks.get("pendulum").profile("paper").make_system()
    options = tasks.get("pendulum").profile("paper").lyapunov_options("dataset")
    assert options["method"] == "nearest" and options["base"] == 2.0
    plain, capped = (
        make_reward(
            "suple",
            system,
            source="dataset",
            dataset="pendulum-paper",
            cache_dir=tmp_path,
            trust=trust,
            **options,
        )
        for trust in ("none", "cap")
    )
    data = load_builtin("pendulum-paper")
    land = cached_dataset_landscape(system, data, capped.horizon, 41, cache_dir=tmp_path)
    k = capped.estimator.maps_.n_neighbors_
    ratio = grid_coverage_ratio(land, data, k, cache_dir=tmp_path)
    bits, inside = land.suple / np.log(2.0), ratio <= 1
    goal = goal_node(land, system.upright, system.periods)
    top = bits[inside].max() if ratio[goal] > 1 else min(bits[inside].max(), bits[goal])
    grid = trust_transform(bits, ratio, "cap", goal=goal)
    # The plain landscape pays more than the bound outside coverage, so the cap
    # has something to cut: 8.53 against 6.05 bits/s with the blended predictor
    # (the default; these outside states lie near the data, where the blend
    # applies), over 5x with the per-state local fit.
    assert bits[~inside].max() > top
    assert grid[~inside].max() <= top
    # Every state reads its nearest node of the transformed grid, so the bound
    # holds everywhere, and the cap never pays more than the plain reward.
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(0, 2 * np.pi, 2000), rng.uniform(-8, 8, 2000)])
    for reward, values in ((capped, grid), (plain, bits)):
        gap = np.abs(reward(states)[:, None] - values.ravel()[None, :]).min(axis=1)
        assert gap.max() <= 1e-12 * values.max()
    assert (capped(states) <= plain(states)).all()
    assert (capped(states) < plain(states)).any()
    assert capped.base == 2.0 and "trust='cap'" in repr(capped)


def test_no_covered_state_warns_and_pays_nothing_outside():
    with pytest.warns(UserWarning, match="no grid state is covered"):
        out = trust_transform(np.array([5.0, 7.0]), np.array([2.0, 3.0]), "cap")
    np.testing.assert_array_equal(out, 0.0)


@pytest.fixture(scope="module", params=["local_fit", "blend"])
def pendulum_rewards(request, tmp_path_factory):
    cache = tmp_path_factory.mktemp("landscapes")
    system = tasks.get("pendulum").make_system()
    data = load_builtin("pendulum-rest")
    params = {"predictor": request.param}
    plain, capped = (
        LandscapeReward.from_dataset(
            system,
            data,
            grid=41,
            horizon_seconds=1.0,
            cache_dir=cache,
            trust=trust,
            estimator_params=params,
        )
        for trust in ("none", "cap")
    )
    return system, data, plain, capped, cache, params


def test_outside_coverage_no_state_pays_more_than_the_model_upright(pendulum_rewards):
    # pendulum-rest at 1 s on 41²: outside coverage the plain landscape pays up
    # to 13x the model's upright SuPLE (3.63 nat/s), with either predictor (far
    # from the data the blend hands over to the local fit); capped, at most
    # upright's value.
    system, data, plain, capped, cache, params = pendulum_rewards
    upright = float(suple(ModelEstimator(system, 10).fit().spectrum(system.upright)))
    interp = plain.interpolator
    grid = np.stack(np.meshgrid(*interp.axes, indexing="ij"), axis=-1).reshape(-1, 2)
    land = cached_dataset_landscape(
        system, data, plain.horizon, plain.grid, cache_dir=cache, estimator_params=params
    )
    k = plain.estimator.maps_.n_neighbors_
    ratio = grid_coverage_ratio(land, data, k, cache_dir=cache).ravel()
    outside = ratio > 1
    assert 0.01 < np.mean(~outside) < 0.5
    assert plain(grid)[outside].max() > 10 * upright
    assert capped(grid)[outside].max() <= upright
    np.testing.assert_allclose(capped(grid)[~outside], plain(grid)[~outside], rtol=1e-12)
    assert capped.trust == "cap" and "trust='cap'" in repr(capped)


@pytest.mark.parametrize(
    "build",
    [
        lambda s: LandscapeReward.from_dataset(s, load_builtin("pendulum-rest"), trust="bogus"),
        lambda s: OnlineLandscapeReward(s, trust="lower"),
    ],
)
def test_unknown_trust_option_is_refused(build):
    with pytest.raises(ValueError, match=r"trust=.* must be one of \['none', 'cap'"):
        build(tasks.get("pendulum").make_system())


def test_trust_in_a_train_config():
    cfg = TrainConfig(system="pendulum", reward="suple", source="dataset", trust="shrink")
    assert cfg.label == "suple-dataset+shrink"
    assert TrainConfig(system="pendulum", reward="suple", source="online").label == "suple-online"
    with pytest.raises(ValueError, match="trust='cap' applies only to source='dataset' or"):
        TrainConfig(system="pendulum", reward="suple", trust="cap")
    with pytest.raises(ValueError, match="trust='x' must be one of"):
        TrainConfig(system="pendulum", reward="suple", source="dataset", trust="x")


def test_online_refit_applies_the_trust_option():
    system = tasks.get("pendulum").make_system()
    starts = np.random.default_rng(0).uniform(-0.05, 0.05, size=(5, 2))
    data = record(system, starts, 200, action_scale=1.25, seed=0)
    plain = OnlineLandscapeReward(system, grid=21, horizon_seconds=1.0)
    capped = OnlineLandscapeReward(system, grid=21, horizon_seconds=1.0, trust="cap")
    for reward in (plain, capped):
        reward.refit(data)
    axes = capped.current.interpolator.axes
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    # Unchanged: the covered states, and outside them those below the covered maximum.
    unchanged = capped.current(grid) == plain.current(grid)
    top = plain.current(grid)[unchanged].max()
    assert capped.current.trust == "cap" and "trust='cap'" in repr(capped)
    assert capped(grid).max() <= top + 1e-12 < plain(grid).max()
