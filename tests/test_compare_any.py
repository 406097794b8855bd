"""compare, its report and landscapes for any estimator, any system, any dataset file.

The user's system (``user_systems.py``, beside this file) is a damped kicked
rotor with a torque and no facts at all: no ranges, no horizon, no upright,
no energy. It runs through the API as an object and through the command line
by import path, as ``--system mypackage.module:name``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import SampleLyapunov, record, systems
from lyapest.cli import main
from lyapest.compare import Coverage, compare, write_report
from lyapest.datasets import record_exploration
from lyapest.estimator import ModelEstimator
from lyapest.landscape import Landscape, compute_landscape, data_landscape
from lyapest.plotting.reports import FIGURES as FIGURE_FILES

sys.path.insert(0, str(Path(__file__).parent))  # where a user's module would be importable
from user_systems import ROTOR, DampedRotor  # noqa: E402

FIGURES = sorted(FIGURE_FILES.values())
PEND = systems.get("pendulum", dt=0.1, substeps=10)
# The held-out and landscape horizon of the rotor (a map: steps, dt = 1).
HORIZON = 3


@pytest.fixture(scope="module")
def rotor_data():
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 100), rng.uniform(-3, 3, 100)])
    return record(ROTOR, starts, 200, action_scale=0.3, seed=1)


@pytest.fixture(scope="module")
def rotor_file(rotor_data, tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "rotor.npz"
    rotor_data.save(path)
    return path


@pytest.fixture(scope="module")
def rotor(rotor_data):
    return compare(
        DampedRotor(),
        rotor_data,
        horizon=HORIZON,
        grid=15,
        n_test=300,
        learning_fractions=(0.25, 1.0),
        neighbor_factors=(1.5, 2.0),
    )


@pytest.fixture(scope="module")
def pendulum_data():
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 60), rng.uniform(-8, 8, 60)])
    return record_exploration(PEND, starts, 60, max_action=1.25, seed=1)


_PENDULUM_RUN = dict(grid=11, n_test=300, learning_fractions=(0.25, 1.0), neighbor_factors=(2.0,))


# -- any estimator ------------------------------------------------------------------------------
def test_the_model_as_the_estimator_agrees_with_itself(pendulum_data, tmp_path):
    # A second estimator through compare and the report writer: the model itself
    # must rank the held-out states exactly as the model does, with no error.
    res = compare(PEND, pendulum_data, estimator=ModelEstimator(PEND), **_PENDULUM_RUN)
    m = res.metrics
    assert isinstance(res.estimator, ModelEstimator)
    assert m["suple_spearman"] == pytest.approx(1.0, abs=1e-12)
    for region in ("covered", "all"):
        assert m["held_out"][region]["suple"]["mae"] <= 1e-12
        assert max(e["mae"] for e in m["held_out"][region]["exponents"]) <= 1e-12
    for row in m["learning_curve"]:  # every refit (a clone) is exact too
        assert row["suple_mae"] <= 1e-12
    assert m["neighbor_curve"] == []  # the model has no neighbourhood to vary
    assert m["parameters"]["estimator"]["system"] == "pendulum"
    assert (
        m["parameters"]["n_neighbors"] is None
        and m["reliability"]["degenerate_fraction_held_out"] == 0
    )
    (plane,) = m["landscapes"]
    assert plane["grid"]["distance_cells"] == 0
    written = write_report(res, tmp_path)
    assert sorted(Path(p).name for p in written) == sorted(
        [*FIGURES, "metrics.json", "report.html", "report.md"]
    )
    assert "(`ModelEstimator`) against the exact ones" in (tmp_path / "report.md").read_text()


def test_an_estimator_given_is_cloned_not_fitted_in_place(pendulum_data):
    # The default estimator spelled out gives the same numbers as the default, and
    # the object given stays unfitted: compare fits copies of it.
    given = SampleLyapunov(horizon=10, on_degenerate="ignore")
    explicit = compare(PEND, pendulum_data, estimator=given, **_PENDULUM_RUN).metrics
    default = compare(PEND, pendulum_data, **_PENDULUM_RUN).metrics
    assert not hasattr(given, "maps_")
    assert explicit["held_out"] == default["held_out"]
    assert explicit["learning_curve"] == default["learning_curve"]
    assert explicit["neighbor_curve"] == default["neighbor_curve"]
    assert explicit["landscapes"] == default["landscapes"]


def test_bad_estimators_are_refused(pendulum_data):
    with pytest.raises(ValueError, match="estimator=str is not an estimator"):
        compare(PEND, pendulum_data, estimator="SampleLyapunov")
    with pytest.raises(ValueError, match="apply to the default SampleLyapunov only"):
        compare(
            PEND, pendulum_data, estimator=SampleLyapunov(), estimator_params={"n_neighbors": 30}
        )


# -- any system ---------------------------------------------------------------------------------
def test_a_users_system_without_facts(rotor, rotor_data):
    m = rotor.metrics
    assert m["system"] == "damped_rotor"
    assert m["suple_spearman"] > 0.95, m["suple_spearman"]
    assert m["held_out"]["covered"]["suple"]["median_ae"] < 1e-3
    # The model side is exact: det J = damping everywhere, so each spectrum sums to log b.
    np.testing.assert_allclose(rotor.held_out_model.sum(axis=1), np.log(ROTOR.damping), atol=1e-12)
    # No facts: the landscape horizon is the held-out one, omega spans the data,
    # theta one period around the data's circular mean, the planes pass through it.
    assert m["parameters"]["landscape_horizon_steps"] == HORIZON
    (pc,) = rotor.planes
    theta, omega = pc.model.axes
    assert (omega[0], omega[-1]) == (rotor_data.states[:, 1].min(), rotor_data.states[:, 1].max())
    assert theta[-1] - theta[0] == pytest.approx(2 * np.pi)
    phase = rotor_data.states[:, 0]
    mean_angle = np.arctan2(np.sin(phase).mean(), np.cos(phase).mean())
    np.testing.assert_allclose(
        pc.model.base_state, [mean_angle, np.median(rotor_data.states[:, 1])]
    )
    assert theta[theta.size // 2] == pytest.approx(mean_angle)
    # Not a robot: no energy or distance to upright, no upright target.
    assert m["coverage"]["energy_ratio"] is None and rotor.train_energy_ratio is None
    assert all(not t["id"].startswith("argmax_upright") for t in m["targets"])
    assert pc.analysis["covered"]["sample_argmax_angle_distance"] is None


def test_the_report_of_a_users_system(rotor, tmp_path):
    write_report(rotor, tmp_path, command="lyapest compare --system user_systems:DampedRotor ...")
    text = (tmp_path / "report.md").read_text()
    assert "# Model against sample: damped_rotor" in text
    assert "E / E(upright)" not in text
    assert "(covered, nat/step)" in text  # a map: exponents per step
    assert "SuPLE over grids through the base state (theta=" in text
    json.loads((tmp_path / "metrics.json").read_text())


# -- data-side landscapes ------------------------------------------------------------------------
def test_data_landscape_without_a_model_system(pendulum_data):
    land, diag = data_landscape(pendulum_data, 15, 4, return_diagnostics=True, label="swing")
    assert isinstance(land, Landscape) and land.system == "swing"
    assert land.names == ("theta", "theta_dot") and land.shape == (15, 15)
    # No system, no facts: theta_dot spans the recording, theta one period.
    theta, theta_dot = land.axes
    speeds = pendulum_data.states[:, 1]
    assert (theta_dot[0], theta_dot[-1]) == (speeds.min(), speeds.max())
    assert theta[-1] - theta[0] == pytest.approx(2 * np.pi)
    # The same grid through the model: where the predicted path stays in the data
    # (the report's reliability test) the two agree.
    axes = dict(zip(land.names, land.axes, strict=True))
    model = compute_landscape(PEND, axes, 4, at=land.base_state)
    inside = Coverage(pendulum_data, 40).largest_ratio(diag.path) <= 1.0
    assert inside.mean() > 0.4
    rho = spearmanr(land.suple[inside], model.suple[inside]).statistic
    assert rho > 0.99, rho
    assert np.abs(land.suple - model.suple)[inside].max() < 0.1


def test_data_landscape_is_the_one_builder_with_the_systems_facts(pendulum_data):
    # With a system: its ranges and base state (upright), spectra from the data.
    land = data_landscape(pendulum_data, 9, 4, system=PEND)
    est = SampleLyapunov(horizon=4, on_degenerate="ignore", predictor="blend").fit(pendulum_data)
    same = compute_landscape(PEND, 9, 4, spectra=est)
    np.testing.assert_array_equal(land.spectra, same.spectra)
    np.testing.assert_array_equal(land.base_state, PEND.upright)
    assert land.system == "pendulum"


def test_data_landscape_needs_a_horizon_and_a_dataset(rotor_data):
    with pytest.raises(ValueError, match="no default horizon for 'data'"):
        data_landscape(rotor_data, 5)
    with pytest.raises(ValueError, match="dataset must be a TrajectoryDataset"):
        data_landscape(rotor_data.states, 5, 3)
    with pytest.raises(ValueError, match="is it a recording of another system"):
        data_landscape(rotor_data, 5, 3, system="lorenz")


# -- the command line, by import path ----------------------------------------------------------
@pytest.fixture(scope="module")
def cli_report(rotor_file, tmp_path_factory):
    """``lyapest compare`` on the user's system by import path and a dataset file."""
    out = tmp_path_factory.mktemp("cli") / "report"
    args = ["compare", "--system", "user_systems:DampedRotor", "--dataset", str(rotor_file)]
    fast = ["--horizon", str(HORIZON), "--grid", "11", "--n-test", "200", "--sizes", "0.5,1"]
    code = main([*args, *fast, "--neighbor-factors", "2", "--out", str(out), "--quiet"])
    return code, out


def test_cli_compare_by_import_path(cli_report):
    code, out = cli_report
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["system"] == "damped_rotor" and metrics["dataset"]["name"] == "rotor"
    assert metrics["suple_spearman"] > 0.9
    assert "--system user_systems:DampedRotor" in (out / "report.md").read_text()


def test_cli_report_of_a_users_system_renders(cli_report, render_html):
    _, out = cli_report
    dom = render_html(out / "report.html")
    assert f"images decoded: {len(FIGURES)} of {len(FIGURES)}" in dom, dom[-500:]
    assert "<h1>Model against sample: damped_rotor, rotor</h1>" in dom


def test_cli_landscape_and_spectrum_by_import_path(rotor_file, tmp_path, capsys):
    out = tmp_path / "land"
    assert (
        main(
            [
                "landscape",
                "--system",
                "user_systems:make_rotor",
                "--dataset",
                str(rotor_file),
                "--grid",
                "9",
                "--horizon",
                str(HORIZON),
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    (npz,) = out.glob("*.npz")
    land = Landscape.load(npz)
    assert land.shape == (9, 9) and land.names == ("theta", "omega")
    # omega has no facts range: the grid spans the recording.
    states = np.load(rotor_file)["states"]
    assert land.axes[1][0] == states[:, 1].min() and land.axes[1][-1] == states[:, 1].max()
    capsys.readouterr()
    # The fixed point (0, 0): the global spectrum is log|eigenvalues| of J(0).
    assert (
        main(
            [
                "spectrum",
                "--system",
                "user_systems:ROTOR",
                "--x0",
                "0,0",
                "--steps",
                "50",
                "--no-progress",
            ]
        )
        == 0
    )
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    estimate = [float(r[1]) for r in rows if r and r[0].startswith("lambda_")]
    jac = [[1 + ROTOR.kick, ROTOR.damping], [ROTOR.kick, ROTOR.damping]]
    exact = np.sort(np.log(np.abs(np.linalg.eigvals(jac))))[::-1]
    np.testing.assert_allclose(estimate, exact, atol=1e-5)  # printed to 5 decimals


@pytest.mark.parametrize(
    ("system", "message"),
    [
        ("user_systemz:DampedRotor", "module 'user_systemz' not found; run from the folder"),
        (
            "user_systems:Rotor",
            "'Rotor' (systems and factories it defines: DampedRotor, ROTOR, make_rotor)",
        ),
        ("user_systems:NOT_A_SYSTEM", "NOT_A_SYSTEM is of type int, not a system"),
        ("user_systems:", "an import path is package.module:name"),
    ],
)
def test_cli_import_path_errors_name_the_problem(system, message, rotor_file, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["compare", "--system", system, "--dataset", str(rotor_file), "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_cli_import_path_params_and_missing_dataset(rotor_file, tmp_path, capsys):
    args = ["compare", "--system", "user_systems:ROTOR", "--out", str(tmp_path / "o")]
    assert main(args) == 2
    assert (
        "--dataset: give the recording to compare with user_systems:ROTOR"
        in capsys.readouterr().err
    )
    bad = [*args, "--dataset", str(rotor_file), "--param", "spin=2"]
    assert main(bad) == 2
    assert (
        "has no parameter 'spin'; its parameters are dt, kick, damping" in capsys.readouterr().err
    )
