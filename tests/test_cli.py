import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import spearmanr

from lyapest import suple
from lyapest.cli import SUBCOMMANDS, main
from lyapest.landscape import Landscape


def run_cli(*args, timeout=120):
    """The real command, in a subprocess, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "lyapest.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def assert_one_line_error(stderr, match):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("lyapest: error: ")
    assert "Traceback" not in stderr
    assert re.search(match, lines[0]), lines[0]


def exponents(stdout):
    return [float(v) for v in re.findall(r"^lambda_\d+\s+(-?\d+\.\d+)", stdout, re.M)]


# -- errors ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "code", "match"),
    [
        (["spectrum", "--system", "nosuch"], 2, r"unknown system 'nosuch'; available: .*lorenz"),
        (["landscape", "--system", "pendulum", "--horizon", "0", "--out", "D"], 2,
         r"--horizon: must be a positive whole number, got 0"),
        (["landscape", "--system", "pendulum", "--horizon", "-4", "--out", "D"], 2, r"got -4"),
        (["landscape", "--system", "pendulum", "--grid", "theta=0:1:many", "--out", "D"], 2,
         r"--grid: grid spec part 'theta=0:1:many'.*'many' is not a whole number"),
        (["landscape", "--system", "pendulum", "--grid", "omega=1:2:3", "--out", "D"], 2,
         r"'omega' is not a coordinate of pendulum"),
        (["landscape", "--system", "lorenz", "--out", "D"], 2, r"lorenz has no default horizon"),
        (["spectrum", "--system", "lorenz", "--param", "rho=abc"], 2, r"cannot read 'abc'"),
        (["spectrum", "--system", "lorenz", "--param", "nosuch=1"], 2, r"bad parameters"),
        (["spectrum", "--system", "lorenz", "--steps", "ten"], 2, r"'ten' is not a whole number"),
        (["spectrum", "--system", "lorenz", "--x0", "1,2"], 1, r"x0 must have shape"),
        ([], 2, r"required: COMMAND"),
        (["frobnicate"], 2, r"invalid choice: 'frobnicate'"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_without_traceback(args, code, match, capsys, tmp_path):
    args = [str(tmp_path / "D") if a == "D" else a for a in args]
    assert main(args) == code
    captured = capsys.readouterr()
    assert_one_line_error(captured.err, match)
    assert not (tmp_path / "D").exists()  # nothing written on error


def test_errors_in_a_real_subprocess(tmp_path):
    out = tmp_path / "never"
    for args, match in [
        (["spectrum", "--system", "nosuch"], "unknown system"),
        (["landscape", "--system", "pendulum", "--horizon", "0", "--out", str(out)], "horizon"),
        (["landscape", "--system", "pendulum", "--grid", "theta=x", "--out", str(out)], "grid"),
    ]:
        proc = run_cli(*args)
        assert proc.returncode != 0
        assert_one_line_error(proc.stderr, match)
    assert not out.exists()


def test_output_that_cannot_be_written_is_an_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    args = ["landscape", "--system", "pendulum", "--grid", "5", "--horizon", "3"]
    assert main([*args, "--out", str(blocker)]) == 1
    assert_one_line_error(capsys.readouterr().err, "")


def test_help_exits_zero(capsys):
    assert main(["--help"]) == 0
    assert "landscape" in capsys.readouterr().out
    assert [f.__name__ for f in SUBCOMMANDS[:2]] == ["_add_spectrum", "_add_landscape"]


# -- spectrum --------------------------------------------------------------------
def test_spectrum_henon_against_literature():
    proc = run_cli("spectrum", "--system", "henon", "--steps", "20000")
    assert proc.returncode == 0, proc.stderr
    estimate = exponents(proc.stdout)[:2]
    assert estimate == pytest.approx([0.419, -1.623], abs=0.005)
    assert "literature" in proc.stdout and "0.41922" in proc.stdout


def test_spectrum_in_bits_with_plot(tmp_path, capsys):
    plot = tmp_path / "conv.png"
    code = main(["spectrum", "--system", "logistic", "--steps", "20000", "--base", "2",
                 "--plot", str(plot)])  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    assert "bit/step" in out
    assert exponents(out)[0] == pytest.approx(1.0, abs=0.01)  # ln 2 nats = 1 bit
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_spectrum_shows_literature_only_at_default_parameters(capsys):
    assert main(["spectrum", "--system", "henon", "--steps", "100", "--param", "a=1.2"]) == 0
    assert "literature" not in capsys.readouterr().out


# -- landscape -------------------------------------------------------------------
def test_landscape_pendulum(tmp_path, capsys):
    out = tmp_path / "land"
    args = ["landscape", "--system", "pendulum", "--grid", "21", "--horizon", "40"]
    assert main([*args, "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "SuPLE peak 4.206 nat/s at theta=3.142, theta_dot=0" in stdout
    names = sorted(p.name for p in out.iterdir())
    assert names == ["pendulum.npz", "pendulum_max_le.png", "pendulum_suple.png"]
    land = Landscape.load(out / "pendulum.npz")
    assert land.shape == (21, 21) and land.horizon == 40
    state, _ = land.peak()
    assert state == pytest.approx([np.pi, 0.0])


def test_landscape_double_pendulum_planes_with_workers(tmp_path):
    out = tmp_path / "dp"
    proc = run_cli("landscape", "--system", "double_pendulum", "--grid", "5", "--horizon", "20",
                   "--out", str(out), "--workers", "2")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.name for p in out.iterdir())
    assert len([f for f in files if f.endswith(".npz")]) == 6
    assert "double_pendulum_suple_planes.png" in files
    assert "double_pendulum_max_le_planes.png" in files
    assert not [f for f in files if f.startswith(".")]  # no temporary files left
    plane = Landscape.load(out / "double_pendulum_theta1-theta2.npz")
    assert plane.names == ("theta1", "theta2")
    assert plane.base_state == pytest.approx([np.pi, 0, 0, 0])


def test_landscape_full_grid_and_at(tmp_path, capsys):
    out = tmp_path / "full"
    code = main(["landscape", "--system", "cartpole", "--grid", "3", "--horizon", "5",
                 "--full", "--at", "x=1", "--out", str(out)])  # fmt: skip
    assert code == 0
    land = Landscape.load(out / "cartpole_full.npz")
    assert land.shape == (3, 3, 3, 3)
    assert land.base_state == pytest.approx([1.0, 0.0, np.pi, 0.0])
    assert (out / "cartpole_suple_planes.png").exists()


def test_landscape_from_a_builtin_dataset_peaks_at_upright(tmp_path, capsys):
    # pendulum-random is recorded at the control step (0.1 s, 10 RK4 substeps).
    params = ["--param", "dt=0.1", "--param", "substeps=10"]
    args = ["landscape", "--system", "pendulum", *params, "--grid", "21", "--out", str(tmp_path)]
    assert main([*args, "--dataset", "pendulum-random", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "pendulum from pendulum-random: 441 states, horizon 4 steps" in out
    land = Landscape.load(tmp_path / "pendulum.npz")
    np.testing.assert_allclose(land.peak()[0], [np.pi, 0.0], atol=0.35)  # one cell of 0.31 rad
    assert main([*args, "--dataset", "cartpole-rest"]) == 2
    assert "recording of cartpole, not pendulum" in capsys.readouterr().err


def test_landscape_from_a_dataset_with_the_lattice_predictor(tmp_path, capsys):
    params = ["--param", "dt=0.1", "--param", "substeps=10"]
    args = ["landscape", "--system", "pendulum", *params, "--grid", "21", "--no-progress"]
    for predictor in ("blend", "lattice"):
        out = tmp_path / predictor
        code = main([*args, "--dataset", "pendulum-random", "--predictor", predictor,
                     "--out", str(out)])  # fmt: skip
        assert code == 0
    blend = Landscape.load(tmp_path / "blend" / "pendulum.npz")
    lattice = Landscape.load(tmp_path / "lattice" / "pendulum.npz")
    np.testing.assert_allclose(lattice.peak()[0], [np.pi, 0.0], atol=0.35)
    # The two predictors rank the grid alike (measured: Spearman 0.99998).
    rho = spearmanr(suple(lattice.spectra).ravel(), suple(blend.spectra).ravel()).statistic
    assert rho > 0.99
    capsys.readouterr()
    assert main([*args, "--dataset", "pendulum-random", "--predictor", "nearest"]) == 2
    assert "invalid choice: 'nearest'" in capsys.readouterr().err
