"""Every bad input of issue 15's table: one clear line, a non-zero exit, no traceback.

One parametrised case per row (some rows have a command-line and an API
form). Commands run in-process through ``main``: an unexpected exception would
escape ``main`` and fail the test, so "no traceback" is checked by the call
returning at all; the message must be one line holding the phrase that says
what is wrong. The ``suple`` rows are in ``tests/rl/test_bad_inputs_rl.py``.
"""

import sys

import numpy as np
import pytest

from lyapest import (
    SampleLyapunov,
    TrajectoryDataset,
    global_spectrum,
    model_spectrum,
    record,
    systems,
)
from lyapest.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_inputs")
    # A constant recording with the pendulum's layout (compare needs one).
    TrajectoryDataset(
        np.zeros((300, 2)), np.zeros((300, 1)), dt=0.1, periods=[2 * np.pi, None]
    ).save(root / "const.npz")
    h = systems.get("henon")
    record(h, h.typical_state, 799, transient=100).save(root / "henon.npz")
    with np.load(root / "henon.npz") as f:
        flat = {k: f[k] for k in f.files}
    flat["states"] = flat["states"][:, 0]  # 1-D states in a file that names two coordinates
    np.savez(root / "flat.npz", **flat)
    (root / "folder.npz").mkdir()
    (root / "outdir").mkdir()
    return root


# (argv with {d} for the data folder, exit status, phrase in the message)
CLI_ROWS = {
    "constant states": (["estimate", "{d}/const.npz"], 1, "only 1 distinct state"),
    "horizon longer than every episode": (
        ["estimate", "{d}/henon.npz", "--horizon", "500000"],
        2,
        "--horizon 500000 is longer than every episode",
    ),
    "compare on constant states": (
        ["compare", "--system", "pendulum", "--dataset", "{d}/const.npz", "--quiet"]
        + ["--out", "{d}/cmp"],
        1,
        "only 1 distinct state",
    ),
    "landscape dt=0": (
        ["landscape", "--system", "pendulum", "--param", "dt=0", "--out", "{d}/l0"],
        2,
        "dt=0.0 must be a positive number",
    ),
    "landscape dt<0": (
        ["landscape", "--system", "pendulum", "--param", "dt=-0.1", "--out", "{d}/l1"],
        2,
        "dt=-0.1 must be a positive number",
    ),
    "spectrum dt<0": (
        ["spectrum", "--system", "lorenz", "--param", "dt=-0.01", "--steps", "10"],
        2,
        "dt=-0.01 must be a positive number",
    ),
    "mass=0": (
        ["spectrum", "--system", "pendulum", "--param", "mass=0", "--x0", "1,0"],
        2,
        "mass=0.0 must be a positive number",
    ),
    "escaping orbit": (
        ["spectrum", "--system", "henon", "--x0", "10,10", "--steps", "2000"],
        1,
        "escaped to infinity after 7 steps",
    ),
    "unknown parameter": (
        ["spectrum", "--system", "pendulum", "--param", "l=-1", "--x0", "1,0"],
        2,
        "no parameter 'l'; its parameters are dt, substeps, integrator, mass, length",
    ),
    "negative length": (
        ["spectrum", "--system", "pendulum", "--param", "length=-1", "--x0", "1,0"],
        2,
        "length=-1.0 must be a positive number",
    ),
    "1-D states": (["estimate", "{d}/flat.npz"], 1, "'states' is 1-D"),
    "folder as data file": (["estimate", "{d}/folder.npz"], 1, "is a folder, not a dataset"),
    "folder as compare dataset": (
        ["compare", "--system", "pendulum", "--dataset", "{d}/folder.npz", "--quiet"],
        1,
        "is a folder, not a dataset file",
    ),
    "--out is a folder": (
        ["estimate", "{d}/henon.npz", "--out", "{d}/outdir"],
        1,
        "outdir: it is a folder; give a file name",
    ),
    "--out under a file": (
        ["estimate", "{d}/henon.npz", "--out", "{d}/henon.npz/s.npz"],
        1,
        "henon.npz is a file, not a folder",
    ),
    "landscape --out is a file": (
        ["landscape", "--system", "pendulum", "--grid", "5", "--out", "{d}/henon.npz"],
        1,
        "it is a file, not a folder",
    ),
    "compare --out is a file": (
        ["compare", "--system", "pendulum", "--quiet", "--out", "{d}/henon.npz"],
        1,
        "it is a file, not a folder",
    ),
    "--seed -1": (["estimate", "{d}/henon.npz", "--seed", "-1"], 2, "argument --seed"),
}
if sys.platform == "linux":
    CLI_ROWS["unwritable output"] = (
        ["estimate", "{d}/henon.npz", "--out", "/proc/lyapest-x.npz"],
        1,
        "cannot write /proc/lyapest-x.npz",
    )


@pytest.mark.parametrize("row", CLI_ROWS, ids=list(CLI_ROWS))
def test_cli_bad_input_is_one_clear_line(row, files, capsys):
    argv, status, phrase = CLI_ROWS[row]
    argv = [a.format(d=files) for a in argv]
    assert main(argv) == status
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert phrase in err, err
    assert len(err.splitlines()) == 1 and err.startswith("lyapest: error: ")
    assert "Traceback" not in err and ".tmp" not in err
    # Checked before the work: nothing was computed (no spectrum printed).
    assert "lambda_1" not in captured.out


def _pendulum_constant():
    return TrajectoryDataset(np.ones((200, 2)), dt=0.1)


API_ROWS = {
    "systems.get dt<0": (lambda: systems.get("pendulum", dt=-0.1), "dt=-0.1 must be a positive"),
    "systems.get mass=0": (lambda: systems.get("pendulum", mass=0), "mass=0 must be a positive"),
    "DoublePendulum i1=0": (lambda: systems.DoublePendulum(i1=0.0), "i1=0.0 must be a positive"),
    "substeps=0": (lambda: systems.get("lorenz", substeps=0), "substeps=0 must be a positive"),
    "nan parameter": (
        lambda: systems.get("lorenz", rho=float("nan")),
        "rho=nan must be a finite number",
    ),
    "unknown parameter": (
        lambda: systems.get("pendulum", l=1.0),
        "no parameter 'l'; its parameters are dt, substeps, integrator, mass, length, "
        "gravity, damping",
    ),
    "global_spectrum escaping orbit": (
        lambda: global_spectrum(systems.get("henon"), x0=[10, 10], n_steps=2000),
        "escaped to infinity after 7 steps",
    ),
    "empty dataset": (lambda: TrajectoryDataset(np.zeros((0, 2))), "states is empty"),
    "SampleLyapunov on constant data": (
        lambda: SampleLyapunov().fit(_pendulum_constant()).global_spectrum(),
        "only 1 distinct state(s) among its 200 samples",
    ),
    "model_spectrum base=1": (
        lambda: model_spectrum(systems.get("pendulum"), [1.0, 0.0], 10, base=1),
        "base=1 must be a positive number other than 1",
    ),
    "global_spectrum base=1": (
        lambda: global_spectrum(systems.get("henon"), n_steps=10, base=1),
        "base=1 must be a positive number other than 1",
    ),
}


@pytest.mark.parametrize("row", API_ROWS, ids=list(API_ROWS))
def test_api_bad_input_is_a_value_error_that_says_so(row):
    call, phrase = API_ROWS[row]
    with pytest.raises(ValueError) as info:
        call()
    assert phrase in str(info.value)


def test_an_orbit_that_stays_bounded_is_not_flagged():
    # The escape check must not touch a proper chaotic orbit (Hénon, Sprott's value).
    lam = global_spectrum(systems.get("henon"), n_steps=20000).exponents
    np.testing.assert_allclose(lam, [0.41922, -1.62319], atol=0.01)


def test_estimate_out_keeps_the_users_name_and_leaves_no_temporary(files, tmp_path, capsys):
    out = tmp_path / "spectra.txt"
    assert main(["estimate", str(files / "henon.npz"), "--horizon", "5", "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    with np.load(out) as f:  # an npz under the name the user gave
        assert f["spectra"].shape == (800, 2) and f["valid"].sum() == 800 - 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spectra.txt"]


def test_the_battery_covers_every_row_of_the_issue():
    # 19 rows in issue 15's table; the suple rows (train on constant data,
    # corrupt result.json, a folder as sweep file) are in tests/rl.
    assert len(CLI_ROWS) + len(API_ROWS) >= 19


# -- progress and warnings (issue 15, "also found") ------------------------------------
def test_spectrum_shows_progress_unless_told_not_to(capsys):
    argv = ["spectrum", "--system", "henon", "--steps", "3000", "--transient", "100"]
    assert main([*argv, "--progress"]) == 0
    err = capsys.readouterr().err
    assert "henon" in err and "100%" in err and "3.10k/3.10k" in err
    assert main([*argv, "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_estimate_shows_its_stages(files, capsys):
    assert main(["estimate", str(files / "henon.npz"), "--progress"]) == 0
    err = capsys.readouterr().err
    assert "fitting local maps to 799 transitions" in err and "2/2" in err


def test_global_spectrum_reports_every_step_to_a_callback():
    done = []
    global_spectrum(systems.get("henon"), n_steps=1000, transient=50, progress=done.append)
    assert sum(done) == 1050 and len(done) == 101  # the transient, then 100 blocks


def test_cli_warnings_are_one_line_without_source_paths(tmp_path, capsys):
    import warnings

    # Every neighbourhood degenerate (a stuck stretch, then motion on a line),
    # yet the data move, so the fit goes on and warns.
    moving = 10.0 + np.arange(30)[:, None] * np.array([1.0, 2.0])
    TrajectoryDataset(np.vstack([np.ones((50, 2)), moving]), dt=1.0).save(tmp_path / "s.npz")
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # as outside pytest, where warnings are shown
        assert main(["estimate", str(tmp_path / "s.npz"), "--horizon", "5"]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert any(ln.startswith("lyapest: warning: 80 of 80 neighbourhoods") for ln in lines)
    assert all(ln.startswith("lyapest: warning: ") for ln in lines), lines
    assert ".py" not in "".join(lines)


def test_landscape_says_when_it_replaces_earlier_outputs(tmp_path, capsys):
    argv = ["landscape", "--system", "pendulum", "--grid", "5", "--horizon", "3"]
    argv += ["--out", str(tmp_path)]
    assert main(argv) == 0
    assert "replaced" not in capsys.readouterr().out
    assert main(argv) == 0
    wrote = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("wrote ")]
    assert len(wrote) == 3 and all(ln.endswith("(replaced an earlier one)") for ln in wrote)


def test_compare_help_lists_the_systems_it_accepts(capsys):
    import re

    from lyapest import systems

    assert main(["compare", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps long help lines
    # Every registered system, and a system of one's own by import path.
    match = re.search(r"--system NAME\|MODULE:NAME one of: (.*?); or your own system", text)
    assert match.group(1).split(", ") == systems.available()
    assert "import path package.module:name" in text
