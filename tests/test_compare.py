"""Model against sample: coverage, metrics, the comparison, its report and its CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from lyapest import LocalLinearMaps, SampleLyapunov, TrajectoryDataset, systems
from lyapest import compare as cmp
from lyapest.cli import main
from lyapest.compare import (
    Coverage,
    PlaneComparison,
    compare,
    distance_to_upright,
    energy_ratio,
    error_metrics,
    write_report,
)
from lyapest.compare import metrics as cmp_metrics
from lyapest.compare import report as cmp_report
from lyapest.datasets import record_exploration
from lyapest.landscape import compute_landscape
from lyapest.plotting.reports import FIGURES as FIGURE_FILES
from lyapest.sample import predictor_spectra

PEND = systems.get("pendulum", dt=0.1, substeps=10)
FIGURES = sorted(FIGURE_FILES.values())


def _random_pendulum(n_episodes=60, n_steps=60, seed=0):
    rng = np.random.default_rng(seed)
    starts = np.column_stack(
        [rng.uniform(-np.pi, np.pi, n_episodes), rng.uniform(-8, 8, n_episodes)]
    )
    return record_exploration(PEND, starts, n_steps, max_action=1.25, seed=seed + 1)


@pytest.fixture(scope="module")
def small():
    return _random_pendulum()


@pytest.fixture(scope="module")
def result(small):
    return compare(
        PEND,
        small,
        grid=11,
        n_test=300,
        learning_fractions=(0.25, 1.0),
        neighbor_factors=(1.5, 2.0),
        dataset_kind="random",
        dataset_info={"name": "tiny-pendulum"},
    )


@pytest.fixture(scope="module")
def report_dir(result, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    write_report(result, out, command="lyapest compare --system pendulum ...")
    return out


# -- physical measures ------------------------------------------------------------------
def test_energy_and_distance_to_upright_are_zero_and_one_where_they_should_be():
    for name in cmp.robot_names():
        system = systems.get(name)
        up = system.upright
        assert energy_ratio(system, up[None])[0] == pytest.approx(1.0)
        assert energy_ratio(system, np.zeros((1, system.state_dim)))[0] == pytest.approx(0.0)
        assert distance_to_upright(system, up[None])[0] == 0.0
    dp = systems.get("double_pendulum")
    # Rest is pi from upright in the first link; wrapping: -pi is upright too.
    assert distance_to_upright(dp, np.zeros((1, 4)))[0] == pytest.approx(np.pi)
    assert distance_to_upright(dp, [[-np.pi, 5.0, 0.3, -2.0]])[0] == pytest.approx(0.3)
    assert distance_to_upright(dp, [[-np.pi, 5.0, 0.3, -2.0]], dims=[0])[0] == pytest.approx(0)


def test_coverage_marks_data_and_wraps_angles():
    rng = np.random.default_rng(0)
    # Data only near theta = +-pi (the seam) and small rates.
    theta = np.pi + rng.uniform(-0.3, 0.3, 4000)
    states = np.column_stack([theta, rng.uniform(-1, 1, 4000)])
    ds = TrajectoryDataset(states, dt=0.1, periods=(2 * np.pi, None))
    cov = Coverage(ds, n_neighbors=20)
    assert cov.covered([[np.pi, 0.0], [-np.pi + 0.1, 0.2], [np.pi - 0.1, -0.2]]).all()
    assert not cov.covered([[0.0, 0.0], [np.pi, 5.0]]).any()
    # By construction 95% of the recorded states are covered when each does not count
    # itself (a little more when it does, as a query does).
    assert 0.95 <= cov.covered(ds.states).mean() <= 0.98


def test_error_metrics_against_known_offsets():
    model = np.array([[2.0, -2.0], [1.0, -1.0], [3.0, -3.0], [0.5, -0.5]])
    sample = model + [0.1, -0.2]
    m = error_metrics(sample, model)
    assert m["exponents"][0]["mae"] == pytest.approx(0.1)
    assert m["exponents"][1]["bias"] == pytest.approx(-0.2)
    assert m["exponents"][0]["relative_error"] == pytest.approx(0.1 / 1.625)
    assert m["suple"]["bias"] == pytest.approx(0.1)
    assert m["suple_spearman"] == pytest.approx(1.0)
    # An exponent that is zero everywhere (the cart's) has no relative error.
    zero = error_metrics(np.column_stack([model[:, 0], 1e-7 * model[:, 1]]), model * [1, 1e-6])
    assert np.isnan(zero["exponents"][1]["relative_error"])


# -- the estimate with diagnostics is SampleLyapunov.spectrum ---------------------------------
def test_spectrum_with_diagnostics_is_the_estimators_spectrum(small):
    est = SampleLyapunov(horizon=10, on_degenerate="ignore").fit(small)
    states = small.states[::97]
    expected = est.spectrum(states)
    via_est, diag = est.spectrum(states, return_diagnostics=True)
    maps = LocalLinearMaps(**est.maps_.get_params()).fit(small)
    via_maps = predictor_spectra(maps, states, None, 10)
    np.testing.assert_array_equal(via_est, expected)
    np.testing.assert_array_equal(via_maps, expected)
    # The path starts at the states themselves; no coverage without a Coverage.
    assert diag.path.shape == (states.shape[0], 10, 2) and not diag.degenerate.any()
    np.testing.assert_array_equal(diag.path[:, 0], states)


# -- the comparison ---------------------------------------------------------------------------
def test_pendulum_from_data_matches_the_model(result):
    m = result.metrics
    assert m["suple_spearman"] > 0.98, m["suple_spearman"]
    assert m["held_out"]["covered"]["suple"]["median_ae"] < 0.05
    assert m["parameters"]["horizon_seconds"] == pytest.approx(1.0)
    assert m["parameters"]["landscape_horizon_seconds"] == pytest.approx(0.4)
    # Random starts cover upright: both maxima at upright (grid cell 0.63 rad here).
    (plane,) = m["landscapes"]
    assert plane["covered"]["distance_cells"] <= 1
    assert plane["covered"]["model_argmax"] == pytest.approx([np.pi, 0.0])
    assert plane["covered"]["sample_argmax_angle_distance"] <= 0.2
    ids = {t["id"]: t for t in m["targets"]}
    assert ids["suple_spearman"]["passed"] and ids["argmax_upright:theta-theta_dot"]["passed"]
    # The learning curve: more data, smaller error.
    first, last = m["learning_curve"][0], m["learning_curve"][-1]
    assert last["n_transitions"] > 3 * first["n_transitions"]
    assert last["suple_median_ae"] < first["suple_median_ae"]
    assert [r["n_neighbors"] for r in m["neighbor_curve"]] == [30, 40]
    json.dumps(m, allow_nan=False)


def test_rest_start_data_do_not_cover_upright():
    starts = np.random.default_rng(0).uniform(-0.05, 0.05, (60, 2))
    ds = record_exploration(PEND, starts, 60, max_action=1.25, seed=1)
    res = compare(
        PEND,
        ds,
        grid=11,
        n_test=200,
        learning_fractions=(1.0,),
        neighbor_factors=(2.0,),
        dataset_kind="rest",
    )
    c = res.metrics["coverage"]
    assert c["energy_ratio"]["max"] < 0.7 and c["fraction_near_upright"] == 0.0
    (plane,) = res.metrics["landscapes"]
    assert plane["covered_fraction"] < 0.2
    # Over the covered cells (around rest) both maxima agree; no upright target for rest data.
    assert plane["covered"]["distance_cells"] <= 1
    assert not any(t["id"].startswith("argmax_upright") for t in res.metrics["targets"])


def test_grid_cells_wrap_on_a_full_period():
    land = compute_landscape(PEND, 5, 2, vary=("theta", "theta_dot"))
    assert cmp_metrics._grid_cells(land, PEND, (0, 2), (4, 2)) == 0  # theta = 0 and 2 pi
    assert cmp_metrics._grid_cells(land, PEND, (0, 0), (3, 4)) == 4  # theta_dot does not wrap


def test_argmax_distance_counts_mirror_images_of_the_model_maximum():
    land = compute_landscape(PEND, 9, 2, vary=("theta", "theta_dot"))
    spectra = np.zeros_like(land.spectra)
    spectra[2, 3, 0] = spectra[6, 5, 0] = 5.0  # two exactly tied model maxima
    model = dataclasses.replace(land, spectra=spectra)
    sample_spectra = np.zeros_like(spectra)
    sample_spectra[6, 6, 0] = 4.0  # one cell from the second tie, far from the first
    sample = dataclasses.replace(land, spectra=sample_spectra)
    ones = np.ones(land.shape)
    pc = PlaneComparison(model, sample, ones > 0, ones, ones, ones, ones < 0)
    c = cmp_metrics._analyse_plane(pc, PEND)["covered"]
    assert c["model_argmax_ties"] == 2 and c["distance_cells"] == 1
    assert c["model_shortfall"] == pytest.approx(1.0)  # the model is 0 at the sample's max


def test_bad_inputs_are_refused(small):
    cart = systems.get("cartpole", dt=0.1, substeps=10)
    with pytest.raises(ValueError, match=r"2 state and 1 action.*cartpole has 4"):
        compare(cart, small)
    with pytest.raises(ValueError, match="recorded every 0.1 s.*dt=0.05"):
        compare(systems.get("pendulum", dt=0.05), small)
    # Any system is accepted, but it must be the one recorded, with two coordinates or more.
    with pytest.raises(ValueError, match=r"2 state and 1 action.*lorenz has 3"):
        compare(systems.get("lorenz"), small)
    with pytest.raises(ValueError, match="needs at least two"):
        compare(systems.get("logistic"), small)
    flat = TrajectoryDataset(small.states, small.actions, dt=0.1, episode_ids=small.episode_ids)
    with pytest.raises(ValueError, match="periodic coordinates"):
        compare(PEND, flat)


# -- the report ---------------------------------------------------------------------------------
def test_report_files(report_dir):
    names = sorted(p.name for p in report_dir.iterdir())
    assert names == sorted([*FIGURES, "metrics.json", "report.html", "report.md"])
    metrics = json.loads((report_dir / "metrics.json").read_text())
    assert metrics["system"] == "pendulum" and metrics["dataset"]["name"] == "tiny-pendulum"
    md = (report_dir / "report.md").read_text()
    for name in FIGURES:
        assert f"]({name})" in md
    html = (report_dir / "report.html").read_text()
    # Self-contained: every image inline, nothing fetched from elsewhere.
    assert html.count('src="data:image/png;base64,') == len(FIGURES)
    assert "http://" not in html and "https://" not in html
    for name in FIGURES:
        assert (report_dir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_failure_while_rendering_writes_nothing(result, tmp_path, monkeypatch):
    # Fail at the last step before writing (the figures are faked to keep this fast).
    def boom(*_):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(cmp_report, "render_figures", lambda _: dict.fromkeys(FIGURES, b"png"))
    monkeypatch.setattr(cmp_report, "render_html", boom)
    (tmp_path / "keep.txt").write_text("mine")
    with pytest.raises(RuntimeError):
        write_report(result, tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


# -- the command line ---------------------------------------------------------------------------
_FAST = ["--grid", "9", "--n-test", "150", "--sizes", "0.5,1", "--neighbor-factors", "2"]


def test_cli_writes_a_report(small, tmp_path, capsys):
    data = tmp_path / "pend.npz"
    small.save(data)
    out = tmp_path / "out"
    code = main(
        [
            "compare",
            "--system",
            "pendulum",
            "--dataset",
            str(data),
            "--out",
            str(out),
            "--quiet",
            *_FAST,
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "SuPLE Spearman" in text and "wrote" in text
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["suple_spearman"] > 0.95
    assert metrics["dataset"]["content_sha256"]
    assert "lyapest compare --system pendulum --dataset" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["--system", "pendula"], 2, "unknown system 'pendula'"),
        (["--system", "lorenz"], 2, "lorenz has no built-in recording; give a .npz"),
        (["--system", "pendulum", "--dataset", "cartpole-rest"], 2, "recording of cartpole"),
        (["--system", "pendulum", "--dataset", "nowhere.npz"], 1, "no such file"),
        (["--system", "pendulum", "--sizes", "1/0"], 2, "--sizes"),
        (["--system", "pendulum", "--sizes", "1/4,2"], 2, "at most 1"),
    ],
)
def test_cli_bad_arguments(args, code, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", *args, "--out", str(out), "--quiet"]) == code
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_wrong_dimension_and_corrupt_file_leave_nothing(small, tmp_path, capsys):
    out = tmp_path / "out"
    data = tmp_path / "pend.npz"
    small.save(data)
    assert (
        main(
            [
                "compare",
                "--system",
                "cartpole",
                "--dataset",
                str(data),
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 1
    )
    assert "2 state and 1 action coordinate(s), but cartpole has 4" in capsys.readouterr().err
    blob = data.read_bytes()
    data.write_bytes(blob[: len(blob) // 3])
    assert (
        main(
            [
                "compare",
                "--system",
                "pendulum",
                "--dataset",
                str(data),
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 1
    )
    assert "truncated or corrupt" in capsys.readouterr().err
    assert (
        main(
            [
                "compare",
                "--system",
                "pendulum",
                "--dataset",
                str(data),
                "--param",
                "dt=0.05",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 1
    )
    assert not out.exists()


# -- the HTML renders in a headless browser ----------------------------------------------------
def test_report_html_renders_without_errors(report_dir, render_html):
    dom = render_html(report_dir / "report.html")
    # The page's own script counts the images that decoded.
    assert f"images decoded: {len(FIGURES)} of {len(FIGURES)}" in dom, dom[-500:]
    assert "<h1>Model against sample: pendulum, tiny-pendulum</h1>" in dom
