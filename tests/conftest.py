import os
import shutil
import subprocess
import tempfile
import warnings

import numpy as np
import pytest

from lyapest import systems


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_states(system, rng, batch=16):
    """States spread over the region a system visits (angles anywhere, moderate speeds)."""
    name = system.name
    if name == "lorenz":
        return system.typical_state + rng.normal(scale=[8.0, 8.0, 8.0], size=(batch, 3))
    if name == "rossler":
        return rng.normal(scale=[5.0, 5.0, 2.0], size=(batch, 3)) + [0.0, 0.0, 1.0]
    if name == "logistic":
        return rng.uniform(0.05, 0.95, size=(batch, 1))
    if name == "henon":
        return rng.uniform(-1.2, 1.2, size=(batch, 2))
    scale = np.where(system.periodic_mask, np.pi, 2.0)
    return rng.uniform(-1.0, 1.0, size=(batch, system.state_dim)) * scale


def random_actions(system, rng, batch=16):
    return rng.uniform(-2.0, 2.0, size=(batch, system.action_dim))


#: Lorenz's lambda_1 (Sprott 2003), for the tests of choices made from the data.
LORENZ_LAMBDA1 = 0.9056


@pytest.fixture(scope="session")
def lorenz():
    """10^4 states of the Lorenz flow after a transient, and its time step (0.01)."""
    s = systems.get("lorenz")
    x = s.rollout(s.typical_state, n_steps=12_000)[2000:]
    return x, s.dt


def fit_global(x, dt, **params):
    """``SampleLyapunov(random_state=0, **params)`` fitted to ``x`` and its global spectrum."""
    from lyapest import SampleLyapunov, TrajectoryDataset

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = SampleLyapunov(random_state=0, **params).fit(TrajectoryDataset(x, dt=dt))
        return est, est.global_spectrum()


@pytest.fixture(scope="module")
def pendulum_case():
    """Torque-driven pendulum (cubic local maps in (theta, omega, u)), fit and held-out states.

    The predictors' tests (blend, lattice) fit to it and predict at the held-out states.
    """
    from lyapest import record

    pend = systems.get("pendulum")
    rng = np.random.default_rng(0)

    def starts(count, omega=6.0):
        return np.column_stack(
            [rng.uniform(-np.pi, np.pi, count), rng.uniform(-omega, omega, count)]
        )

    ds = record(pend, starts(100), 100, action_scale=1.0, seed=1)
    held_out = record(pend, starts(50), 99, seed=2)
    states = held_out.states[rng.choice(held_out.n_samples, 500, replace=False)]
    return pend, ds, states


@pytest.fixture(scope="module")
def pendulum_reference(pendulum_case):
    """SuPLE at ``pendulum_case``'s held-out states: the model's and the local fit's (horizon 50).

    The references a predictor's SuPLE is held to: Spearman against the model, and
    within the compare reports' 0.005 of the local fit's.
    """
    from lyapest import SampleLyapunov, model_spectrum, suple

    pend, ds, states = pendulum_case
    model = suple(model_spectrum(pend, states, 50))
    local = suple(SampleLyapunov(horizon=50).fit(ds).spectrum(states))
    return model, local


def discrete_action_double_pendulum():
    """A double pendulum under torques {-1, 0, 1}: the system, 80 episodes and their generator.

    Returns
    -------
    system, dataset, rng
        ``rng`` as left by the recording, for drawing held-out states.
    """
    from lyapest import TrajectoryDataset

    system = systems.get("double_pendulum", dt=0.2, substeps=1)
    rng = np.random.default_rng(0)
    n_ep, n_steps = 80, 150
    x = rng.uniform(-1, 1, size=(n_ep, 4)) * [np.pi, 4.0, np.pi, 8.0]
    states = np.empty((n_steps + 1, n_ep, 4))
    actions = rng.choice([-1.0, 0.0, 1.0], size=(n_steps + 1, n_ep, 1))
    for k in range(n_steps + 1):
        states[k] = x
        x = system.step(x, actions[k])
    ds = TrajectoryDataset(
        states.transpose(1, 0, 2).reshape(-1, 4),
        actions.transpose(1, 0, 2).reshape(-1, 1),
        dt=system.dt,
        episode_ids=np.repeat(np.arange(n_ep), n_steps + 1),
        periods=system.periods,
    )
    return system, ds, rng


@pytest.fixture(params=[n for n in systems.available() if not n.startswith("linear")])
def named_system(request):
    return systems.get(request.param)


@pytest.fixture
def render_html():
    """``render(path) -> dom``: a page rendered in headless Chromium, with no console error.

    Skips where Chromium is not installed, fails there on CI (which must run it).
    """
    browser = next(
        (
            shutil.which(n)
            for n in ("chromium", "chromium-browser", "google-chrome")
            if shutil.which(n)
        ),
        None,
    )
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail(
                "chromium is missing: apt-get install -y chromium (the CI must run this test)"
            )
        pytest.skip("chromium is not installed (apt-get install -y chromium)")

    def render(path) -> str:
        with tempfile.TemporaryDirectory() as profile:
            proc = subprocess.run(
                [
                    browser,
                    "--headless",
                    "--no-sandbox",
                    "--disable-gpu",
                    "--disable-quic",
                    "--no-first-run",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                    "--enable-logging=stderr",
                    "--v=0",
                    f"--user-data-dir={profile}",
                    "--virtual-time-budget=10000",
                    "--dump-dom",
                    path.resolve().as_uri(),
                ],
                capture_output=True,
                text=True,
                timeout=120,
            )
        assert proc.returncode == 0, proc.stderr[-2000:]
        console = [
            line for line in proc.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line
        ]
        assert not console, console
        return proc.stdout

    return render
