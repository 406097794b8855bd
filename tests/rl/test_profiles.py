"""Task profiles: the physical and paper tasks on one environment code path."""

import gymnasium as gym
import numpy as np
import pytest

from lyapest import systems
from lyapest.integrate import euler_step
from rl.config import TrainConfig
from rl.rewards import make_reward
from rl.tasks import get as get_task

IDS = {"pendulum": "lyapest/Pendulum-v0", "cartpole": "lyapest/CartPole-v0"}
IDS["double_pendulum"] = "lyapest/DoublePendulum-v0"


def _authors_cartpole_field(x0, force):
    """The authors' cart-pole equations, copied from their cartpole_le_v0.py (lines 83-94)."""
    s, c = np.sin(x0[2]), np.cos(x0[2])
    den = 0.01 * c**2 - 0.22
    f = np.array(
        [
            x0[1],
            (0.011 * x0[3] ** 2 * s + 0.098 * c * s) / den,
            x0[3],
            (-1.96 * s - 0.01 * x0[3] ** 2 * c * s) / den,
        ]
    )
    g = np.array([0.0, 0.11 / den, 0.0, -0.1 * c / den])
    return f + g * force


@pytest.mark.parametrize("name", sorted(IDS))
def test_unknown_profile_lists_the_valid_ones(name):
    valid = "physical, elbow, paper" if name == "double_pendulum" else "physical, paper"
    with pytest.raises(
        ValueError, match=f"unknown profile 'papr' for {name}; valid profiles: {valid}"
    ):
        gym.make(IDS[name], profile="papr")
    with pytest.raises(ValueError, match=f"valid profiles: {valid}"):
        TrainConfig(system=name, reward="quadratic", profile="papr")


def test_double_pendulum_physical_is_fully_actuated_and_old_runs_are_elbow_only():
    env = gym.make(IDS["double_pendulum"]).unwrapped
    assert env.system.name == "fully_actuated_double_pendulum" and env.action_space.shape == (2,)
    elbow = gym.make(IDS["double_pendulum"], profile="elbow").unwrapped
    assert elbow.system.name == "double_pendulum" and elbow.max_action == 2.0
    old = TrainConfig(system="double_pendulum", reward="sparse", profile="elbow").to_dict()
    del old["profile"]
    assert TrainConfig.from_dict(old).profile == "elbow"


def test_physical_is_the_default_and_old_configs_read_as_physical():
    env = gym.make(IDS["pendulum"]).unwrapped
    assert env.profile.name == "physical"
    assert env.system.substeps == 10 and env.system.integrator == "rk4"
    old = TrainConfig(system="pendulum", reward="sparse").to_dict()
    del old["profile"]  # a config.json written before profiles existed
    assert TrainConfig.from_dict(old).profile == "physical"
    paper = TrainConfig(system="cartpole", reward="sparse", profile="paper")
    assert str(paper.path) == "runs/cartpole-paper/sparse/seed0"
    assert paper.env_kwargs() == {"profile": "paper"}


def test_paper_cartpole_is_the_authors_equations():
    system = systems.get("cartpole_paper")
    rng = np.random.default_rng(0)
    for _ in range(20):
        theirs = rng.uniform(-3.0, 3.0, 4)  # (x, x_dot, theta from upright, theta_dot)
        force = rng.uniform(-2.0, 2.0)
        ours = np.array([-theirs[0], -theirs[1], theirs[2] + np.pi, theirs[3]])
        field = system.vector_field(ours[None], np.array([[force]]))[0]
        expected = _authors_cartpole_field(theirs, force) * [-1.0, -1.0, 1.0, 1.0]
        np.testing.assert_allclose(field, expected, rtol=1e-12, atol=1e-12)


def test_euler_step_and_its_exact_tangent():
    dp = systems.get("double_pendulum", dt=0.1, substeps=1, integrator="euler")
    rng = np.random.default_rng(1)
    x, u = rng.uniform(-2, 2, (4, 4)), rng.uniform(-7, 7, (4, 1))
    f, a, b = dp.dynamics(x, u, True)
    nxt, jac, jac_u = dp.step_with_tangent(x, u, action_tangent=True)
    np.testing.assert_allclose(nxt, x + 0.1 * f)
    np.testing.assert_allclose(jac, np.eye(4) + 0.1 * a)
    np.testing.assert_allclose(jac_u, 0.1 * b)
    out, d, e = euler_step(dp.dynamics, x, u, 0.05, tangent=True, action_tangent=True)
    np.testing.assert_allclose(out, x + 0.05 * f)
    with pytest.raises(
        ValueError, match="integrator='midpoint' is unknown; valid: 'rk4', 'euler'"
    ):
        systems.get("pendulum", integrator="midpoint")


def test_paper_pendulum_resets_and_clips():
    env = gym.make(IDS["pendulum"], profile="paper").unwrapped
    starts = np.array([env.reset(seed=s)[1]["state"] for s in range(200)])
    assert np.abs(starts[:, 0]).max() <= np.pi / 64
    assert np.abs(starts[:, 1]).max() <= 8.0 and np.abs(starts[:, 1]).max() > 7.0
    assert env.system.substeps == 1 and env.max_action == 1.25
    env.reset(options={"state": [np.pi - 0.1, 7.9]})
    _, _, _, _, info = env.step(np.array([1.0]))
    assert info["state"][1] == 8.0  # clipped, as theirs: bound(newx[1], -8, 8)


def test_paper_cartpole_clamps_x_without_a_wall():
    env = gym.make(IDS["cartpole"], profile="paper").unwrapped
    free = env.system.step([1.99, 1.0, 0.3, 0.0], [0.0])
    env.reset(options={"state": [1.99, 1.0, 0.3, 0.0]})
    state = env.step(np.array([0.0]))[4]["state"]
    assert state[0] == 2.0
    np.testing.assert_allclose(state[1:], free[1:])  # velocity untouched, pole unaffected
    starts = np.array([env.reset(seed=s)[1]["state"] for s in range(200)])
    assert np.abs(starts[:, 2]).max() <= np.pi / 2  # pole in the lower half
    assert np.abs(starts[:, 3]).max() > 7.0


def test_paper_double_pendulum_is_euler_clipped_and_folded():
    env = gym.make(IDS["double_pendulum"], profile="paper").unwrapped
    assert env.system.integrator == "euler" and env.max_action == 7.0
    starts = np.array([env.reset(seed=s)[1]["state"] for s in range(100)])
    assert np.abs(starts[:, 0]).max() <= np.pi / 64
    assert np.abs(np.abs(starts[:, 2]) - np.pi).max() <= np.pi / 64  # elbow folded
    env.reset(options={"state": [0.0, 3.9, 0.5, 0.9]})
    state = env.step(np.array([1.0]))[4]["state"]
    assert abs(state[1]) <= 4.0 and abs(state[3]) == 1.0
    randoms = np.array(
        [env.reset(seed=s, options={"random_reset": True})[1]["state"] for s in range(100)]
    )
    assert np.abs(randoms[:, [1, 3]]).max() <= 4.0 and np.abs(randoms[:, 0]).max() > 2.5


def test_paper_sparse_rewards_are_the_authors_cosine_forms():
    pend = make_reward(
        "sparse", systems.get("pendulum"), **get_task("pendulum").profile("paper").sparse
    )
    # -cos(theta) >= 0.999  <=>  |theta - pi| <= arccos(0.999) = 0.0447 rad
    assert pend([[np.pi - 0.044, 0.0], [np.pi + 0.046, 0.0]]).tolist() == [1.0, 0.0]
    options = get_task("double_pendulum").profile("paper").sparse
    dp = make_reward("sparse", systems.get("double_pendulum"), **options)
    # Their sin(t1) + sin(t1 - t2) >= 1.999 in our angles: -cos(th1) - cos(th1 - th2).
    states = np.array([[np.pi - 0.03, 0, -0.03, 0], [np.pi - 0.03, 0, 0.03, 0]])
    theirs = -np.cos(states[:, 0]) - np.cos(states[:, 0] - states[:, 2]) >= 1.999
    assert dp(states).tolist() == theirs.astype(float).tolist() == [1.0, 0.0]


def test_paper_quadratic_weighs_only_the_pole_rate_on_the_cart_pole():
    reward = make_reward(
        "quadratic",
        systems.get("cartpole_paper"),
        **get_task("cartpole").profile("paper").quadratic,
    )
    value = reward([[1.0, 3.0, np.pi - 0.5, 2.0]], [[1.0]])
    np.testing.assert_allclose(value, -(0.25 + 0.020051244039549988 * 4.0))


def test_paper_lyapunov_reward_is_log2_at_the_nearest_grid_point(tmp_path):
    from lyapest.model import model_spectrum
    from lyapest.spectrum import suple

    env = gym.make(IDS["pendulum"], profile="paper").unwrapped
    options = env.profile.lyapunov_options("model")
    reward = make_reward("suple", env.system, source="model", cache_dir=tmp_path, **options)
    grid = np.linspace(0.0, 2 * np.pi, 41)  # one period about upright, both ends
    speeds = np.linspace(-8.0, 8.0, 41)
    on_grid = np.array([[grid[7], speeds[30]]])
    off_grid = on_grid + [0.3 * (grid[1] - grid[0]), -0.3 * (speeds[1] - speeds[0])]
    # 0.4 s as the authors: 400 RK4 steps of 1 ms, in bits per second.
    fine = systems.get("pendulum", dt=0.1, substeps=100)
    expected = suple(model_spectrum(fine, on_grid, horizon=4, base=2))
    np.testing.assert_allclose(reward(on_grid), expected, rtol=1e-9)
    np.testing.assert_allclose(reward(off_grid), expected, rtol=1e-9)  # nearest point


def test_paper_double_pendulum_dataset_grid_holds_every_node_a_visited_state_reads():
    from lyapest.grid import parse_grid

    profile = get_task("double_pendulum").profile("paper")
    system = profile.make_system()
    options = profile.lyapunov_options("dataset")
    assert options["grid"] == profile.lyapunov.dataset_grid
    assert profile.lyapunov_options("model")["grid"] == profile.lyapunov.grid
    full = parse_grid(profile.lyapunov.grid, system)
    part = parse_grid(profile.lyapunov.dataset_grid, system)
    velocity, _ = profile.limit_arrays(system)
    clip = velocity[system.state_names.index("theta2_dot")]
    for name in system.state_names:
        axis = full[name]
        reachable = axis[np.abs(axis) <= clip + 1e-12] if name == "theta2_dot" else axis
        np.testing.assert_allclose(part[name], reachable, atol=1e-12)
    # A clipped rate's nearest node of the full axis is a node of the part.
    rates = np.linspace(-clip, clip, 101)
    nearest = full["theta2_dot"][np.abs(rates[:, None] - full["theta2_dot"]).argmin(axis=1)]
    assert np.isin(np.round(nearest, 9), np.round(part["theta2_dot"], 9)).all()


@pytest.mark.parametrize("name", ["pendulum", "cartpole", "double_pendulum"])
def test_paper_datasets_are_recorded_on_the_profiles_task(name):
    from lyapest.datasets import BUILTIN, load_builtin

    profile = get_task(name).profile("paper")
    system = profile.make_system()
    velocity, position = profile.limit_arrays(system)
    for dataset, centre, half in [
        (profile.dataset, profile.reset_centre, profile.reset_half_width),
        (f"{profile.dataset}-random", profile.random_centre, profile.random_half_width),
    ]:
        recipe = BUILTIN[dataset].recipe
        assert recipe.make_system().__repr__() == system.__repr__()
        assert recipe.max_action == profile.action_limit
        np.testing.assert_allclose(recipe.box, (centre, half))
        np.testing.assert_array_equal(recipe.state_limits, np.minimum(velocity, position))
    ds = load_builtin(profile.dataset)  # checksum-verified
    limits = np.minimum(velocity, position)
    # Every state after a step is clipped (a reset's rates may exceed them: theirs too).
    stepped = np.r_[False, ds.episode_ids[1:] == ds.episode_ids[:-1]]
    assert np.all(np.abs(ds.states[stepped]) <= limits.astype(np.float32) + 1e-6)
