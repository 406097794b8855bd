"""Trust-aware dataset rewards: bounded outside the data, unchanged inside."""

import numpy as np
import pytest

from lyapest import record
from lyapest.datasets import load_builtin
from lyapest.estimator import ModelEstimator
from lyapest.spectrum import suple
from rl import tasks
from rl.config import TrainConfig
from rl.landscape_cache import cached_dataset_landscape
from rl.lyapunov_rewards import LandscapeReward, OnlineLandscapeReward
from rl.trust_rewards import TRUST_OPTIONS, grid_coverage_ratio, trust_transform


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
    # to 20x the model's upright SuPLE (3.63 nat/s) with the per-state local fit,
    # 1.3x with the blended maps (which extrapolate more tamely); capped, at
    # most upright's value with either.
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
    spike = 10 if params["predictor"] == "local_fit" else 1
    assert plain(grid)[outside].max() > spike * upright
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
