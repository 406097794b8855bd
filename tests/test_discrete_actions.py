"""Discrete actions: neighbours matched on the action, no spurious degenerate flags (issue 18)."""

import pickle
import warnings

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import (
    LocalLinearMaps,
    SampleLyapunov,
    TrajectoryDataset,
    compute_landscape,
    model_spectrum,
    record,
    suple,
    systems,
)
from lyapest.discrete_actions import MAX_DISCRETE_VALUES, action_values, default_action

HORIZON = 10  # 2 s at Acrobot-v1's control step


def discrete_record(system, n_episodes, n_steps, seed, values=(-1.0, 0.0, 1.0)):
    """Episodes from uniform random starts, a fresh random action value at every step."""
    rng = np.random.default_rng(seed)
    hi = np.array([np.pi, 4.0, np.pi, 8.0])
    x = rng.uniform(-hi, hi, size=(n_episodes, 4))
    states = np.empty((n_steps + 1, n_episodes, 4))
    actions = rng.choice(values, size=(n_steps + 1, n_episodes, 1))
    for k in range(n_steps + 1):
        states[k] = x
        x = system.step(x, actions[k])
    return TrajectoryDataset(
        states.transpose(1, 0, 2).reshape(-1, 4),
        actions.transpose(1, 0, 2).reshape(-1, 1),
        dt=system.dt,
        episode_ids=np.repeat(np.arange(n_episodes), n_steps + 1),
        periods=system.periods,
    )


@pytest.fixture(scope="module")
def acrobot():
    """Acrobot-v1's step (dt 0.2 s, one RK4 step) with torques {-1, 0, 1}: 30k samples."""
    system = systems.get("double_pendulum", dt=0.2, substeps=1)
    data = discrete_record(system, 150, 200, seed=0)
    held_out = discrete_record(system, 300, 5, seed=1).states[::6]  # 300 other states
    return system, data, held_out


@pytest.fixture(scope="module")
def acrobot_fit(acrobot):
    _, data, _ = acrobot
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no degenerate warning, no coordinate warning
        return SampleLyapunov(horizon=HORIZON).fit(data)


def test_discrete_torques_fit_without_degenerate_flags_and_match_the_model(acrobot, acrobot_fit):
    system, data, held_out = acrobot
    est = acrobot_fit
    assert est.maps_.discrete_actions_
    np.testing.assert_array_equal(est.maps_.action_values_, [[-1.0], [0.0], [1.0]])
    assert est.fit_diagnostics_.degenerate.mean() == 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectra, diag = est.spectrum(held_out, return_diagnostics=True)
    assert diag.degenerate.mean() == 0.0
    model = model_spectrum(system, held_out, HORIZON, action=np.zeros(1))
    # Measured 0.945 (data seeds 2 and 3: 0.942, 0.944; fitted as continuous 0.945).
    rho = spearmanr(suple(spectra), suple(model)).statistic
    assert rho >= 0.92


def test_continuous_treatment_of_the_same_data_flags_nearly_every_fit(acrobot):
    # The behaviour before discrete matching: the action Jacobian of a torque-0
    # query is unidentifiable, so (almost) every neighbourhood is degenerate.
    _, data, held_out = acrobot
    est = SampleLyapunov(horizon=HORIZON, action_kind="continuous", on_degenerate="ignore")
    est.fit(data.subset(range(50)))
    assert not est.maps_.discrete_actions_
    assert est.fit_diagnostics_.degenerate.mean() > 0.99
    _, diag = est.spectrum(held_out[:50], return_diagnostics=True)
    assert diag.degenerate.mean() > 0.99


def test_action_jacobian_is_nan_and_the_state_jacobian_finite(acrobot_fit, acrobot):
    _, _, held_out = acrobot
    A, B = acrobot_fit.maps_.jacobians(held_out[:20], np.ones((20, 1)))
    assert B.shape == (20, 4, 1) and np.isnan(B).all()
    assert np.isfinite(A).all()


def test_an_action_never_recorded_is_refused(acrobot_fit, acrobot):
    _, _, held_out = acrobot
    with pytest.raises(ValueError, match=r"action=0.5 is not one of the recorded .*\[-1, 0, 1\]"):
        acrobot_fit.spectrum(held_out[:3], action=0.5)
    with pytest.raises(ValueError, match="action_kind='continuous'"):
        acrobot_fit.maps_.local_fit(held_out[:3], np.full((3, 1), 2.0))


def test_action_indices_need_an_explicit_action_and_then_agree(acrobot, acrobot_fit):
    # gymnasium's Acrobot records the index {0, 1, 2} of torque {-1, 0, 1}.
    _, data, held_out = acrobot
    indices = TrajectoryDataset(
        data.states,
        data.actions + 1,
        dt=data.dt,
        episode_ids=data.episode_ids,
        periods=data.periods,
    )
    est = SampleLyapunov(horizon=HORIZON).fit(indices)
    with pytest.raises(ValueError, match="action=None is ambiguous.*indices.*e.g. action=\\[1\\]"):
        est.spectrum(held_out[:3])
    # Index 1 is torque 0: the same samples per action value, the same spectra.
    np.testing.assert_array_equal(est.spectrum(held_out, action=1), acrobot_fit.spectrum(held_out))


def test_bang_bang_data_have_no_zero_default():
    pend = systems.get("pendulum", dt=0.05)
    rng = np.random.default_rng(0)
    starts = rng.uniform([-np.pi, -6.0], [np.pi, 6.0], size=(60, 2))
    ds = record(pend, starts, 100, seed=0)
    ds = TrajectoryDataset(
        ds.states, np.sign(ds.actions), dt=ds.dt, episode_ids=ds.episode_ids, periods=ds.periods
    )
    est = SampleLyapunov(horizon=10).fit(ds)
    with pytest.raises(ValueError, match="zero was never recorded"):
        est.spectrum([0.1, 0.0])
    assert np.all(np.isfinite(est.spectrum([0.1, 0.0], action=1.0)))


def test_the_auto_rule_counts_distinct_action_values():
    pend = systems.get("pendulum")
    ds = record(pend, [[0.3, 0.0], [1.0, 0.5]], 200, seed=0)  # OU torques: all distinct
    assert action_values(ds) is None
    assert action_values(ds, "discrete").shape == (ds.n_transitions, 1)
    assert action_values(ds, "continuous") is None
    for n_levels in (MAX_DISCRETE_VALUES, MAX_DISCRETE_VALUES + 1):
        levels = 0.5 * (np.arange(ds.n_samples) % n_levels)  # quantised torques
        qd = TrajectoryDataset(ds.states, levels, dt=ds.dt, episode_ids=ds.episode_ids)
        assert (action_values(qd) is not None) == (n_levels <= MAX_DISCRETE_VALUES)
    # The last action of each episode is never applied: a padded value does not count.
    signs = np.where(ds.steps_left() == 0, 7.0, np.sign(ds.actions[:, 0]))
    padded = TrajectoryDataset(ds.states, signs, dt=ds.dt, episode_ids=ds.episode_ids)
    np.testing.assert_array_equal(action_values(padded), [[-1.0], [1.0]])


def test_padded_last_actions_and_pickling(acrobot, acrobot_fit):
    # A recorder pads each episode's last, unused action, here with a value never applied.
    _, data, held_out = acrobot
    padded = np.where(data.steps_left()[:, None] == 0, 99.0, data.actions)
    ds = TrajectoryDataset(
        data.states, padded, dt=data.dt, episode_ids=data.episode_ids, periods=data.periods
    )
    est = SampleLyapunov(horizon=HORIZON).fit(ds)
    np.testing.assert_array_equal(est.maps_.action_values_, [[-1.0], [0.0], [1.0]])
    along = est.spectra_along()
    np.testing.assert_allclose(along.compressed(), acrobot_fit.spectra_along().compressed())
    clone = pickle.loads(pickle.dumps(acrobot_fit))
    x = held_out[:20]
    np.testing.assert_array_equal(clone.spectrum(x), acrobot_fit.spectrum(x))


def test_default_action_rule():
    np.testing.assert_array_equal(default_action(np.array([[-1.0], [0.0], [1.0]])), [0.0])
    np.testing.assert_array_equal(default_action(np.array([[0.0]])), [0.0])
    for values in ([[0.0], [1.0], [2.0]], [[-2.0], [2.0]], [[0.0], [1.0]]):
        with pytest.raises(ValueError, match="ambiguous"):
            default_action(np.array(values))


def test_bad_action_kind_and_thin_action_values_are_refused():
    henon = systems.get("henon")
    auto = record(henon, henon.typical_state, 300)
    with pytest.raises(ValueError, match="action_kind='discrete' but the dataset has no actions"):
        LocalLinearMaps(action_kind="discrete").fit(auto)
    with pytest.raises(ValueError, match="action_kind='sometimes' must be one of"):
        SampleLyapunov(action_kind="sometimes").fit(auto)
    pend = systems.get("pendulum", dt=0.05)
    ds = record(pend, [[0.3, 0.0]], 300, seed=0)
    rare = np.zeros((ds.n_samples, 1))
    rare[:5] = 1.0  # torque 1 at five samples only
    ds = TrajectoryDataset(ds.states, rare, dt=ds.dt, periods=ds.periods)
    with pytest.raises(ValueError, match=r"action value \[1.0\] has 5 usable transitions"):
        LocalLinearMaps().fit(ds)


def test_landscapes_apply_the_same_default_action_rule(acrobot, acrobot_fit):
    system, data, _ = acrobot
    kw = {"grid": 5, "horizon": HORIZON, "vary": ("theta1", "theta1_dot")}
    # {-1, 0, 1}: no action given means torque 0, the model's default too.
    land = compute_landscape(system, spectra=acrobot_fit, **kw)
    np.testing.assert_array_equal(land.action, [0.0])
    indices = TrajectoryDataset(
        data.states,
        data.actions + 1,
        dt=data.dt,
        episode_ids=data.episode_ids,
        periods=data.periods,
    )
    est = SampleLyapunov(horizon=HORIZON).fit(indices)
    with pytest.raises(ValueError, match="action=None is ambiguous"):
        compute_landscape(system, spectra=est, **kw)
    np.testing.assert_array_equal(
        compute_landscape(system, spectra=est, action=[1.0], **kw).spectra, land.spectra
    )
