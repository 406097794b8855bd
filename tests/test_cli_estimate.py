import warnings

import numpy as np
import pytest

from lyapest import record, systems
from lyapest.cli import main


@pytest.fixture(scope="module")
def henon_file(tmp_path_factory):
    h = systems.get("henon")
    path = tmp_path_factory.mktemp("data") / "henon.npz"
    record(h, h.typical_state, 4999, transient=1000).save(path)
    return path


def test_estimate_prints_interval_covering_literature_and_writes_spectra(
    henon_file, tmp_path, capsys
):
    out = tmp_path / "spectra.npz"
    assert main(["estimate", str(henon_file), "--horizon", "10", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rows = [line.split() for line in text.splitlines() if line.startswith("lambda_")]
    values = np.array([float(r[1]) for r in rows])
    lo = np.array([float(r[2].strip("[,")) for r in rows])
    hi = np.array([float(r[3].strip("]")) for r in rows])
    reference = np.array([0.41922, -1.62319])
    np.testing.assert_allclose(values, reference, rtol=0.02)
    assert np.all((lo <= reference) & (reference <= hi))
    assert "verdict: reliable" in text
    with np.load(out) as f:
        assert str(f["verdict"]) == "reliable"
        assert f["spectra"].shape == (5000, 2)
        assert f["valid"].sum() == 5000 - 10
        assert not np.isnan(f["spectra"]).any()


def test_estimate_bad_files_fail_cleanly(tmp_path, capsys):
    missing = tmp_path / "missing.npz"
    assert main(["estimate", str(missing)]) == 1
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"not a zip file")
    assert main(["estimate", str(corrupt)]) == 1
    err = capsys.readouterr().err
    assert "missing.npz" in err and "corrupt.npz" in err
    assert "Traceback" not in err


def test_estimate_neighbours_beyond_data_is_an_error(tmp_path, capsys):
    h = systems.get("henon")
    path = tmp_path / "tiny.npz"
    record(h, h.typical_state, 30, transient=100).save(path)
    assert main(["estimate", str(path), "--neighbors", "500"]) == 1
    assert "n_neighbors" in capsys.readouterr().err


def test_estimate_chooses_the_neighbour_count_with_auto(henon_file, capsys):
    assert main(["estimate", str(henon_file), "--checks", "fast"]) == 0  # auto: the default
    out = capsys.readouterr().out
    # Clean Henon data: the rule's 20 neighbours settle at once (checked against 40).
    assert "order-3 local maps of 20 neighbours" in out
    assert "neighbour count chosen where lambda_1 settles (lambda_1 at 20: 0.4" in out
    rows = [ln.split() for ln in out.splitlines() if ln.startswith("lambda_")]
    assert float(rows[0][1]) == pytest.approx(0.41922, rel=0.02)
    assert main(["estimate", str(henon_file), "--neighbors", "20", "--checks", "fast"]) == 0
    out_rule = capsys.readouterr().out
    assert "neighbour count chosen" not in out_rule
    assert [ln for ln in out_rule.splitlines() if ln.startswith("lambda_")] == [
        ln for ln in out.splitlines() if ln.startswith("lambda_")
    ]
    assert main(["estimate", str(henon_file), "--neighbors", "many"]) == 2
    assert "'many' is neither a whole number nor auto" in capsys.readouterr().err


def test_estimate_chooses_the_order_with_auto(henon_file, capsys):
    assert main(["estimate", str(henon_file), "--order", "auto", "--checks", "fast"]) == 0
    out = capsys.readouterr().out
    # Clean Henon data: the cubic default fits to rounding and is kept.
    assert "order-3 local maps" in out
    assert "order chosen from held-out one-step errors (order 1: " in out
    rows = [ln.split() for ln in out.splitlines() if ln.startswith("lambda_")]
    assert float(rows[0][1]) == pytest.approx(0.41922, rel=0.02)
    assert main(["estimate", str(henon_file), "--order", "4"]) == 2
    assert "'4' is not an order: give 1, 2, 3 or auto" in capsys.readouterr().err


def test_estimate_accepts_a_builtin_dataset_name(capsys):
    # Data near rest repeat themselves: some neighbourhoods are degenerate, and it says so
    # (as one warning line on stderr: the CLI's warning format).
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # as outside pytest, where warnings are shown
        assert main(["estimate", "pendulum-rest", "--horizon", "10", "--checks", "fast"]) == 0
    captured = capsys.readouterr()
    assert "lyapest: warning:" in captured.err and "neighbourhoods are degenerate" in captured.err
    text = captured.out
    assert text.startswith("pendulum-rest: 40200 samples in 200 episodes, dt=0.1")
    values = [float(line.split()[1]) for line in text.splitlines() if line.startswith("lambda_")]
    # A forced pendulum near rest: area-preserving dynamics, exponents of opposite sign.
    assert len(values) == 2 and abs(sum(values)) < 0.1, values
    assert "\nverdict: " in text
    assert main(["estimate", "no-such-data"]) == 1
    assert "nor a built-in dataset (pendulum-rest, " in capsys.readouterr().err


def test_estimate_evolution_steps_auto(tmp_path, capsys):
    """Lorenz at dt = 0.01 (z's mean period 77 samples): auto picks 2-step maps."""
    lorenz = systems.get("lorenz")
    path = str(tmp_path / "lorenz.npz")
    record(lorenz, lorenz.typical_state, 3000, transient=1000).save(path)
    assert main(["estimate", path, "--evolution-steps", "auto", "--checks", "fast"]) == 0
    assert "evolution steps: 2" in capsys.readouterr().out
    assert main(["estimate", path, "--evolution-steps", "3"]) == 2
    assert "must be a multiple of --evolution-steps 3" in capsys.readouterr().err


def test_estimate_thin_condition(tmp_path, capsys):
    from tests.systems.test_zoo_verdict import REFERENCES, zoo_series

    path = tmp_path / "rossler_hyperchaos.npz"
    zoo_series("rossler_hyperchaos").save(path)
    args = ["estimate", str(path), "--checks", "fast", "--thin-condition", "100"]
    assert main(args) == 0
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines() if ln.startswith("lambda_")]
    reference = REFERENCES["rossler_hyperchaos"]["exponents"][0]
    assert float(rows[0][1]) == pytest.approx(reference, rel=0.10)  # default: +2035 %
    assert main(["estimate", str(path), "--thin-condition", "1"]) == 2
    assert "must be a number above 1, got 1" in capsys.readouterr().err
