"""systems.from_step: any step function as a system; state spectra need no action Jacobian."""

import pickle
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import lyapest
from lyapest import compute_landscape, global_spectrum, model_spectrum, systems
from lyapest.systems import MapSystem, from_step

HENON = systems.get("henon")


def henon_row(x, u):
    """The Hénon map on one state (module level: picklable)."""
    return np.array([1.0 - 1.4 * x[0] ** 2 + x[1], 0.3 * x[0]])


def henon_batch(x, u):
    """The Hénon map on a batch."""
    return np.c_[1.0 - 1.4 * x[:, 0] ** 2 + x[:, 1], 0.3 * x[:, 0]]


@pytest.mark.parametrize("vectorized", [False, True])
def test_central_differences_match_the_exact_jacobian(vectorized):
    system = from_step(henon_batch if vectorized else henon_row, 2, vectorized=vectorized)
    x = np.random.default_rng(0).uniform(-1.0, 1.0, (50, 2))
    _, jac = system.step_with_tangent(x)
    _, exact = HENON.step_with_tangent(x)
    np.testing.assert_allclose(jac, exact, atol=1e-9)
    res = global_spectrum(system, x0=[0.1, 0.1], n_steps=3000, transient=100)
    on_attractor = HENON.rollout(HENON.typical_state, n_steps=200)[100::10]
    # Over a short horizon the orbits agree (a long one parts them at rounding level).
    np.testing.assert_allclose(
        model_spectrum(system, on_attractor, 20),
        model_spectrum(HENON, on_attractor, 20),
        atol=1e-9,
    )
    np.testing.assert_allclose(res.exponents, [0.41922, -1.62319], atol=0.02)


def test_given_jacobian_is_used_and_the_system_pickles():
    calls = []

    def jacobian(x, u):
        calls.append(1)
        return HENON.step_with_tangent(x[None])[1][0]

    system = from_step(henon_row, 2, jacobian=jacobian, name="my-henon", state_names=("a", "b"))
    x = np.array([[0.3, 0.1], [-0.2, 0.05]])
    np.testing.assert_array_equal(system.step_with_tangent(x)[1], HENON.step_with_tangent(x)[1])
    assert len(calls) == 2 and system.name == "my-henon" and system.state_names == ("a", "b")
    facts = systems.SystemFacts(units={"a": "m"}, ranges={"b": (-1.0, 1.0)})
    plain = pickle.loads(pickle.dumps(from_step(henon_row, 2, dt=0.5, facts=facts)))
    assert plain.facts == facts
    np.testing.assert_array_equal(plain.step(x), HENON.step(x))
    assert plain.dt == 0.5 and plain.action_dim == 0 and not plain.is_flow


def _rotor(x, u):
    """A kicked rotor whose step wraps the angle into [-pi, pi) itself."""
    w = x[1] + 0.8 * np.sin(x[0]) + u[0]
    return np.array([(x[0] + w + np.pi) % (2 * np.pi) - np.pi, w])


def test_periodic_coordinates_differentiate_across_the_seam():
    system = from_step(_rotor, 2, 1, periods=(2 * np.pi, None))
    # theta + omega lands on the seam at pi: an unwrapped difference would be 2 pi / 2h.
    x = np.array([[3.0, 0.1414], [-3.1, -0.04], [0.5, 0.2]])
    _, jac, jac_u = system.step_with_tangent(x, [[0.0]] * 3, action_tangent=True)
    c = 0.8 * np.cos(x[:, 0])
    exact = np.stack([np.c_[1 + c, np.ones(3)], np.c_[c, np.ones(3)]], axis=1)
    np.testing.assert_allclose(jac, exact, atol=1e-8)
    np.testing.assert_allclose(jac_u[:, :, 0], np.ones((3, 2)), atol=1e-8)


def test_state_spectra_compute_no_action_jacobian():
    calls = {"n": 0}

    def step(x, u):
        calls["n"] += x.shape[0]
        return np.c_[x[:, 0] + 0.1 * x[:, 1], x[:, 1] - 0.1 * np.sin(x[:, 0]) + 0.1 * u[:, 0]]

    system = from_step(step, 2, 1, 0.1, vectorized=True)
    model_spectrum(system, np.zeros((7, 2)), horizon=3)
    # Per state and step: the step itself and 2n = 4 shifted states, none for the action.
    assert calls["n"] == 7 * 3 * (1 + 2 * 2)


@dataclass(frozen=True, eq=False)
class _NoActionJacobian(MapSystem):
    """A user's map with an action and no action_jacobian (issue 18, item 3)."""

    name: ClassVar[str] = "user-map"
    state_names: ClassVar[tuple[str, ...]] = ("x0", "x1")
    action_names: ClassVar[tuple[str, ...]] = ("u",)

    def vector_field(self, x, u):
        return np.c_[2.0 * x[:, 0] + u[:, 0], 0.5 * x[:, 1]]

    def jacobian(self, x, u):
        return np.broadcast_to(np.diag([2.0, 0.5]), (x.shape[0], 2, 2)).copy()


@dataclass(frozen=True, eq=False)
class _FlowNoActionJacobian(systems.FlowSystem):
    """The flow x' = (ln 2 x0 + u, -ln 2 x1), with an action and no action_jacobian."""

    name: ClassVar[str] = "user-flow"
    state_names: ClassVar[tuple[str, ...]] = ("x0", "x1")
    action_names: ClassVar[tuple[str, ...]] = ("u",)

    def vector_field(self, x, u):
        return np.c_[np.log(2.0) * x[:, 0] + u[:, 0], -np.log(2.0) * x[:, 1]]

    def jacobian(self, x, u):
        return np.broadcast_to(np.diag([np.log(2.0), -np.log(2.0)]), (x.shape[0], 2, 2)).copy()


@pytest.mark.parametrize(
    "system, exponents, atol",
    [
        (_NoActionJacobian(), [np.log(2.0), np.log(0.5)], 1e-12),
        # RK4 of a linear flow: exact up to its local error, (h ln 2)^5 / 120 per step.
        (_FlowNoActionJacobian(dt=0.1, substeps=20), [np.log(2.0), -np.log(2.0)], 1e-10),
    ],
)
def test_a_system_with_actions_needs_no_action_jacobian_for_spectra(system, exponents, atol):
    lam = model_spectrum(system, np.zeros((3, 2)), horizon=10, action=[0.3])
    np.testing.assert_allclose(lam, np.tile(exponents, (3, 1)), atol=atol)
    with pytest.raises(NotImplementedError, match="action_jacobian"):
        system.step_with_tangent(np.zeros((1, 2)), action_tangent=True)


def _pendulum_v1(x, u):
    """Pendulum-v1's step (gymnasium) with its velocity clip at 8 rad/s."""
    w = np.clip(x[:, 1] + (15.0 * np.sin(x[:, 0]) + 3.0 * u[:, 0]) * 0.05, -8.0, 8.0)
    return np.c_[x[:, 0] + w * 0.05, w]


def test_clipped_states_warn_about_minus_infinity_once():
    system = from_step(_pendulum_v1, 2, 1, 0.05, periods=(2 * np.pi, None), vectorized=True)
    states = np.array([[0.0, 7.999], [1.0, 0.0], [-2.0, -8.0], [0.5, 3.0]])
    with pytest.warns(RuntimeWarning, match=r"2 of 4 states have an exponent of -inf") as rec:
        lam = model_spectrum(system, states, horizon=4)
    assert len(rec) == 1 and "clip" in str(rec[0].message)
    assert np.isneginf(lam[[0, 2], 1]).all() and np.isfinite(lam[[1, 3]]).all()


def test_landscapes_take_a_step_system(tmp_path):
    system = from_step(
        _pendulum_v1, 2, 1, 0.05, periods=(2 * np.pi, None), vectorized=True,
        state_names=("theta", "theta_dot"), upright=[0.0, 0.0],
        facts=systems.SystemFacts(ranges={"theta_dot": (-2.0, 2.0)}, horizon_seconds=0.4),
    )  # fmt: skip
    land = compute_landscape(system, grid=9)
    direct = model_spectrum(system, land.states().reshape(-1, 2), horizon=8)
    np.testing.assert_allclose(land.spectra.reshape(-1, 2), direct, atol=1e-12)
    # Base state upright (0 here, gymnasium's convention): the periodic axis is centred on it.
    assert land.axes[0][0] == pytest.approx(-np.pi) and land.system == "step"
    # The file records plain values: the step function by its import path.
    land.save(tmp_path / "land.npz")
    loaded = lyapest.Landscape.load(tmp_path / "land.npz")
    np.testing.assert_array_equal(loaded.suple, land.suple)
    assert loaded.parameters["step"].endswith("test_from_step:_pendulum_v1")


def test_acrobot_v1_is_the_double_pendulum_reordered_without_its_clip():
    gym = pytest.importorskip("gymnasium")
    acrobot = gym.make("Acrobot-v1").unwrapped
    acrobot.reset(seed=0)

    def step(x, u):
        acrobot.state = np.array(x)
        acrobot.step(int(round(u[0])) + 1)
        return acrobot.state

    gym_sys = from_step(step, 4, 1, 0.2, periods=(2 * np.pi, 2 * np.pi, None, None))
    dp = systems.get("double_pendulum", dt=0.2, substeps=1)
    order = [0, 2, 1, 3]
    rng = np.random.default_rng(0)
    x = rng.uniform([-np.pi, -np.pi, -3, -6], [np.pi, np.pi, 3, 6], (200, 4))
    u = rng.choice([-1.0, 0.0, 1.0], (200, 1))
    diff = gym_sys.step(x, u) - dp.step(x[:, order], u)[:, order]
    np.testing.assert_allclose(lyapest.wrap_periodic(diff, gym_sys.periods), 0.0, atol=1e-14)
    # Near its velocity clip (9 pi rad/s for the elbow) Acrobot-v1 departs from the equations.
    fast = np.array([[0.0, 0.0, 0.0, 9 * np.pi - 0.01]])
    assert gym_sys.step(fast, [[1.0]])[0, 3] == pytest.approx(9 * np.pi)
    assert dp.step(fast[:, order], [[1.0]])[0, 3] > 9 * np.pi + 0.05


def test_bad_step_functions_are_refused_with_the_fix():
    with pytest.raises(ValueError, match="must be a function step"):
        from_step("henon", 2)
    with pytest.raises(ValueError, match="state_dim=0"):
        from_step(henon_row, 0)
    with pytest.raises(ValueError, match=r"periods=.* must have one entry per state coordinate"):
        from_step(henon_row, 2, periods=(2 * np.pi,))
    rows = from_step(henon_row, 2, vectorized=True)  # takes one state, said to take batches
    with pytest.raises(ValueError, match=r"returned shape \(2, 2\) .* expected \(3, 2\)"):
        rows.step(np.zeros((3, 2)))
    wide = from_step(lambda x, u: np.r_[x, 0.0], 2)
    with pytest.raises(ValueError, match=r"shape \(3,\) per state, expected \(2,\)"):
        wide.step(np.zeros(2))
