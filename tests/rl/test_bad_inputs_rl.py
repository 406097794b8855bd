"""The ``suple`` rows of issue 15's bad-input table (``lyapest`` rows: tests/test_bad_inputs.py).

Run in-process through ``rl.cli.main``: one line on stderr, a non-zero exit,
the phrase that says what is wrong, no traceback.
"""

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from lyapest import TrajectoryDataset  # noqa: E402
from rl.cli import main  # noqa: E402
from rl.train import TrainConfig  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_inputs_rl")
    TrajectoryDataset(
        np.zeros((400, 2)), np.zeros((400, 1)), dt=0.1, periods=[2 * np.pi, None]
    ).save(root / "const.npz")
    (root / "folder.npz").mkdir()
    (root / "sweeps").mkdir()
    # Run folders whose records are damaged: the checks come before any model loads.
    config = TrainConfig(
        system="pendulum", reward="quadratic", total_steps=300, learning_starts=100
    ).to_dict()
    for name, config_text, result_text in (
        ("bad-result", None, '{"final": {"step": 3'),
        ("bad-config", "{not json", None),
    ):
        run = root / name
        (run / "checkpoints").mkdir(parents=True)
        (run / "checkpoints" / "step_0000300.zip").write_bytes(b"")
        (run / "config.json").write_text(config_text or json.dumps(config))
        if result_text is not None:
            (run / "result.json").write_text(result_text)
    return root


TRAIN = ["train", "--system", "pendulum", "--no-progress"]
ROWS = {
    "train on constant data": (
        [*TRAIN, "--reward", "suple", "--source", "dataset", "--dataset", "{d}/const.npz"]
        + ["--run-dir", "{d}/run-const"],
        1,
        "only 1 distinct state(s) among its 400 samples",
    ),
    "train on a folder as dataset": (
        [*TRAIN, "--reward", "suple", "--source", "dataset", "--dataset", "{d}/folder.npz"]
        + ["--run-dir", "{d}/run-folder"],
        1,
        "is a folder, not a dataset file",
    ),
    "steps <= learning_starts": (
        [*TRAIN, "--reward", "quadratic", "--steps", "500", "--run-dir", "{d}/run-short"],
        1,
        "total_steps=500 would train nothing",
    ),
    "evaluate, corrupt result.json": (
        ["evaluate", "{d}/bad-result", "--no-plot"],
        1,
        "bad-result/result.json is corrupt",
    ),
    "evaluate, corrupt config.json": (
        ["evaluate", "{d}/bad-config", "--no-plot"],
        1,
        "bad-config/config.json is corrupt",
    ),
    "folder as sweep file": (["sweep", "{d}/sweeps"], 1, "is a folder; give its YAML file"),
    "unknown profile": (
        [*TRAIN, "--reward", "quadratic", "--profile", "authors", "--run-dir", "{d}/run-p"],
        1,
        "unknown profile 'authors' for pendulum; valid profiles: physical, paper",
    ),
}


@pytest.mark.parametrize("row", ROWS, ids=list(ROWS))
def test_suple_bad_input_is_one_clear_line(row, files, capsys):
    argv, status, phrase = ROWS[row]
    assert main([a.format(d=files) for a in argv]) == status
    err = capsys.readouterr().err.strip()
    assert phrase in err, err
    assert len(err.splitlines()) == 1 and err.startswith("suple: error: ")
    assert "Traceback" not in err and ".tmp" not in err
    # Refused before a run folder was made.
    assert not (files / "run-const").exists() and not (files / "run-short").exists()


COMMITTED = (
    Path(__file__).resolve().parents[2] / "docs" / "results" / "sweep_pendulum_cartpole.yaml"
)


def test_a_sweep_reruns_into_a_fresh_folder_with_results_dir(tmp_path, capsys):
    fresh = tmp_path / "fresh"
    assert main(["sweep", str(COMMITTED), "--dry-run", "--results-dir", str(fresh)]) == 0
    out = capsys.readouterr().out
    assert f"todo  {fresh / 'pendulum'}" in out and "36 runs, 0 finished, 36 to train" in out


@pytest.mark.skipif(
    not (COMMITTED.parent / "runs" / "pendulum_cartpole").is_dir(), reason="committed runs absent"
)
def test_a_sweep_with_nothing_to_train_says_how_to_train_again(capsys, monkeypatch):
    monkeypatch.chdir(COMMITTED.parents[2])  # results_dir is relative to the current folder
    assert main(["sweep", str(COMMITTED), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "0 trained, 36 already finished" in out and "give --results-dir" in out
