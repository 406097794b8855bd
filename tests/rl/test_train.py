import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from rl.controllers import reference_controller  # noqa: E402
from rl.evaluate import SUCCESS_THRESHOLD, evaluate_policy  # noqa: E402
from rl.tasks import get as get_task  # noqa: E402
from rl.train import RESULT_FILE, TrainConfig, checkpoint_paths, train  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def landscape_cache(tmp_path_factory, monkeypatch):
    # One cache for the module's runs, never the user's.
    monkeypatch.setenv("LYAPEST_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "landscapes"))


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def tiny(run_dir, **overrides):
    """A run of a few hundred steps: two evaluations, two checkpoints."""
    values = dict(
        system="pendulum",
        reward="quadratic",
        total_steps=300,
        learning_starts=100,
        eval_every=150,
        checkpoint_every=150,
        eval_trajectories=2,
        progress=False,
        run_dir=str(run_dir),
    )
    return TrainConfig(**{**values, **overrides})


# -- TrainConfig ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"system": "acrobot"}, r"system='acrobot' is unknown; valid systems: pendulum"),
        ({"reward": "dense"}, r"reward='dense' is unknown; valid rewards: quadratic"),
        ({"reward": "suple", "source": "oracle"}, r"source='oracle' is unknown; valid sources"),
        ({"source": "model"}, r"source='model' applies only to suple and maxle"),
        ({"dataset": "x.npz"}, r"dataset='x.npz' applies only to source='dataset'"),
        ({"gamma": 1.0}, r"gamma=1.0 must be in \(0, 1\)"),
        ({"learning_rate": -1e-3}, r"learning_rate=-0.001 must be > 0"),
        ({"total_steps": 0}, r"total_steps=0 must be a whole number >= 1"),
        ({"total_steps": "1e5"}, r"total_steps='1e5' must be a whole number"),
        ({"batch_size": 2.5}, r"batch_size=2.5 must be a whole number"),
        ({"net_arch": []}, r"net_arch=\[\] must be a non-empty list"),
        ({"net_arch": [64, 0]}, r"net_arch=0 must be a whole number >= 1"),
        ({"random_reset": "yes"}, r"random_reset='yes' must be true or false"),
        ({"checkpoint_every": 1000, "eval_every": 300}, r"checkpoint_every=1000 must be a mul"),
        ({"reward": "suple", "source": "online", "learning_starts": 50}, r"learning_starts=50"),
        ({"horizon_seconds": 0}, r"horizon_seconds=0 must be > 0"),
        ({"algorithm": "td3"}, r"algorithm='td3' is unknown; valid algorithms: sac, sbx-sac"),
        ({"n_envs": 0}, r"n_envs=0 must be a whole number >= 1"),
        (
            {"n_envs": 8, "eval_every": 1250, "checkpoint_every": 2500},
            r"eval_every=1250 must be a multiple of n_envs=8",
        ),
    ],
)
def test_bad_config_values_name_the_field(overrides, match):
    with pytest.raises(ValueError, match=match):
        TrainConfig(**overrides)


def test_config_round_trips_and_names_unknown_keys():
    config = TrainConfig(reward="suple", net_arch=[32, 32], total_steps=1e5)
    assert config.source == "model" and config.net_arch == (32, 32)
    assert config.total_steps == 100_000 and isinstance(config.total_steps, int)
    assert TrainConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    assert config.path == Path("runs/pendulum/suple-model/seed0")
    with pytest.raises(ValueError, match=r"unknown option\(s\) 'lr'; valid: .*learning_rate"):
        TrainConfig.from_dict({"lr": 1e-3})


def test_the_data_rewards_predictor_is_an_option_of_the_config():
    from rl.train import _make_lyapunov_reward

    config = TrainConfig(reward="suple", source="online", predictor="lattice")
    assert config.label == "suple-online@lattice"
    assert config.path == Path("runs/pendulum/suple-online@lattice/seed0")
    system = get_task("pendulum").make_system()
    assert _make_lyapunov_reward(config, system).estimator_params == {"predictor": "lattice"}
    default = TrainConfig(reward="suple", source="online")
    assert default.predictor is None and default.label == "suple-online"
    assert _make_lyapunov_reward(default, system).estimator_params == {}
    # A run recorded before the option existed is the same configuration.
    written = {k: v for k, v in default.to_dict().items() if k != "predictor"}
    assert TrainConfig.from_dict(written).differences(default) == []
    with pytest.raises(ValueError, match="predictor='lattice' applies only to source='dataset'"):
        TrainConfig(reward="suple", predictor="lattice")
    with pytest.raises(ValueError, match=r"predictor='nearest' must be one of \['local_fit'"):
        TrainConfig(reward="suple", source="online", predictor="nearest")


# -- evaluation against known controllers ---------------------------------------------
class Idle:
    def predict(self, obs, deterministic=True):
        return np.zeros((len(obs), 1)), None


def reference(name):
    """The scripted swing-up and LQR catch of a robot (rl.controllers)."""
    return reference_controller(gym.make(get_task(name).env_id))


def test_a_hanging_pendulum_has_test_error_pi_and_fails():
    result = evaluate_policy(Idle(), "pendulum")
    # Rest noise is at most 0.05 rad and 0.05 rad/s: it stays within ~0.06 of hanging down.
    assert result.errors.shape == (5,) and result.distances.shape == (5, 200)
    assert np.all((result.errors > np.pi - 0.07) & (result.errors <= np.pi))
    assert result.success_rate == 0.0 and result.threshold == SUCCESS_THRESHOLD


def test_a_swing_up_controller_succeeds_and_the_test_set_is_fixed():
    result = evaluate_policy(reference("pendulum"), "pendulum")
    assert result.success.all() and np.all(result.last_quarter < 0.01)
    # Swinging up takes half the episode, so even this controller scores about 1 rad.
    assert 0.9 < result.test_error < 1.3
    again = evaluate_policy(reference("pendulum"), "pendulum")
    np.testing.assert_array_equal(again.distances, result.distances)


def test_a_cartpole_swing_up_controller_succeeds():
    result = evaluate_policy(reference("cartpole"), "cartpole")
    assert result.success.all() and np.all(result.last_quarter < 0.01)
    assert 0.5 < result.test_error < 0.8


def test_evaluation_refuses_an_unknown_system():
    with pytest.raises(ValueError, match="unknown system 'pendula'"):
        evaluate_policy(Idle(), "pendula")


# -- train: files, resume, interruption ---------------------------------------------------
def test_train_writes_a_complete_run_and_skips_it_when_finished(tmp_path):
    config = tiny(tmp_path / "run")
    out = train(config)
    run = tmp_path / "run"
    assert not out.skipped and (run / RESULT_FILE).is_file()
    assert sorted(checkpoint_paths(run)) == [150, 300]
    rows = read_csv(run / "eval.csv")
    assert [int(r["step"]) for r in rows] == [150, 300]
    result = json.loads((run / RESULT_FILE).read_text())
    assert result["evaluated_model"] == "final" and result["final"]["step"] == 300
    assert result["final"]["test_error"] == pytest.approx(float(rows[-1]["test_error"]))
    assert result["best_by_train_reward"]["step"] == 300  # the only one after an episode
    assert len(result["final"]["errors"]) == 2 and result["steps_per_second"] > 0
    model = SAC.load(run / "checkpoints" / "step_0000300.zip", device="cpu")
    again = evaluate_policy(model, "pendulum", n_trajectories=2)
    assert again.test_error == pytest.approx(result["final"]["test_error"])

    stamp = (run / RESULT_FILE).stat().st_mtime_ns
    skipped = train(config)
    assert skipped.skipped and skipped.result == result
    assert (run / RESULT_FILE).stat().st_mtime_ns == stamp

    with pytest.raises(ValueError, match=r"finished run of another configuration \(seed: 1 vs 0"):
        train(tiny(run, seed=1))


def test_sbx_trains_evaluates_and_reloads_like_sb3(tmp_path):
    pytest.importorskip("sbx")
    from rl.runs import evaluate_run

    options = dict(
        algorithm="sbx-sac", reward="suple", source="online", learning_starts=200, refit_every=50
    )
    run = tmp_path / "sbx"
    result = train(tiny(run, **options)).result
    assert result["versions"]["sbx"] and result["versions"]["jax"]
    assert [r["step"] for r in result["refits"]] == [200, 250, 300]
    # The saved final model is the evaluated one: reloading it gives the same test errors.
    report = evaluate_run(run, n_trajectories=2, plot=False)
    assert report["models"]["final"]["errors"] == pytest.approx(result["final"]["errors"])
    again = train(tiny(tmp_path / "again", **options)).result
    assert again["final"]["errors"] == result["final"]["errors"]  # seeded: the same run


def test_batched_environments_train_with_one_update_per_transition(tmp_path):
    options = dict(
        n_envs=4,
        gradient_steps=4,
        reward="suple",
        source="online",
        learning_starts=200,
        refit_every=200,
        total_steps=800,  # 200 steps, one episode, of each environment
        eval_every=400,
        checkpoint_every=400,
    )
    run = tmp_path / "batched"
    result = train(tiny(run, **options)).result
    assert [r["step"] for r in result["evaluations"]] == [400, 800]
    assert [r["step"] for r in result["refits"]] == [200, 400, 600, 800]
    assert result["refits"][-1]["relabelled"] == 800  # all four environments' transitions
    model = SAC.load(run / "checkpoints" / "step_0000800.zip", device="cpu")
    assert model.num_timesteps == 800 and model.n_envs == 4
    # 4 updates per step of the 4 environments, once past learning_starts (SB3 trains
    # after the rollouts that end at steps 208, ..., 800: 149 of them).
    assert model._n_updates == 4 * 149
    lines = (run / "monitor.csv").read_text().splitlines()[1:]  # under the JSON header
    episodes = list(csv.DictReader(lines))
    assert len(episodes) == 4 and {row["l"] for row in episodes} == {"200"}


def test_the_same_seed_gives_the_same_run_and_the_final_model_is_kept(tmp_path):
    first = train(tiny(tmp_path / "a", total_steps=250))
    second = train(tiny(tmp_path / "b", total_steps=250))
    assert first.result["final"]["errors"] == second.result["final"]["errors"]
    # 250 is no multiple of eval_every=150: the final model is evaluated and saved once more.
    assert [r["step"] for r in read_csv(tmp_path / "a" / "eval.csv")] == ["150", "250"]
    assert sorted(checkpoint_paths(tmp_path / "a")) == [150, 250]


class Crash(BaseCallback):
    def __init__(self, at):
        super().__init__()
        self.at = at

    def _on_step(self):
        if self.num_timesteps == self.at:
            raise RuntimeError("simulated crash")
        return True


def test_an_interrupted_run_leaves_no_result_and_restarts_cleanly(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(RuntimeError, match="simulated crash"):
        train(tiny(run), callbacks=[Crash(at=200)])
    assert not (run / RESULT_FILE).exists()
    # What is there is complete: the step-150 evaluation and its checkpoint.
    assert [r["step"] for r in read_csv(run / "eval.csv")] == ["150"]
    SAC.load(checkpoint_paths(run)[150], device="cpu")
    assert not list(run.rglob(".*tmp*"))

    out = train(tiny(run))  # unfinished: cleared and trained from step 0
    assert not out.skipped and sorted(checkpoint_paths(run)) == [150, 300]
    assert [r["step"] for r in read_csv(run / "eval.csv")] == ["150", "300"]


def test_train_refuses_a_folder_that_is_not_a_run(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="holds no run \\(no config.json\\)"):
        train(tiny(tmp_path))
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_a_missing_dataset_is_a_clear_error_and_writes_nothing(tmp_path):
    config = tiny(tmp_path / "run", reward="suple", source="dataset", dataset="nope/none.npz")
    with pytest.raises(ValueError, match=r"dataset='nope/none.npz': no such file"):
        train(config)
    assert not (tmp_path / "run").exists()
    with pytest.raises(ValueError, match=r"neither a .npz/.csv file nor a built-in dataset"):
        train(tiny(tmp_path / "run2", reward="suple", source="dataset", dataset="pendulum-x"))


# -- the real command, end to end ---------------------------------------------------------
def _suple(*args, cwd, env):
    return subprocess.run(
        [sys.executable, "-m", "rl.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )


def test_smoke_train_evaluate_table_in_a_subprocess(tmp_path):
    env = {
        **os.environ,
        "LYAPEST_CACHE_DIR": str(tmp_path / "cache"),
        "PYTHONPATH": str(REPO),
        "PYTHONWARNINGS": "error",  # as the test suite: no warning goes unnoticed
    }
    results = tmp_path / "results"
    run = results / "pendulum" / "suple-model" / "seed0"
    short = ["--set", "learning_starts=100", "--set", "eval_every=150"]
    short += ["--set", "checkpoint_every=150", "--set", "grid=41"]
    train_cmd = ["train", "--system", "pendulum", "--reward", "suple", "--seed", "0"]
    train_cmd += ["--steps", "300", "--run-dir", str(run), "--no-progress", *short]
    done = _suple(*train_cmd, cwd=tmp_path, env=env)
    assert done.returncode == 0, done.stderr
    assert "final model (step 300): test error" in done.stdout
    assert (run / RESULT_FILE).is_file()

    evaluated = _suple("evaluate", str(run), "--checkpoints", "best", cwd=tmp_path, env=env)
    assert evaluated.returncode == 0, evaluated.stderr
    report = json.loads((run / "evaluation.json").read_text())
    final = json.loads((run / RESULT_FILE).read_text())["final"]
    assert report["models"]["final"]["test_error"] == pytest.approx(final["test_error"])
    assert (run / "evaluation.png").read_bytes()[:4] == b"\x89PNG"

    drawn = _suple("rollout", str(run), "--frames", "4", cwd=tmp_path, env=env)
    assert drawn.returncode == 0, drawn.stderr
    assert (run / "rollout.png").read_bytes()[:4] == b"\x89PNG"

    out = str(tmp_path / "out")
    table = _suple("table", str(results), "--out", out, "--rollouts", cwd=tmp_path, env=env)
    assert table.returncode == 0, table.stderr
    drawn = tmp_path / "out" / "rollout_pendulum_suple-model.png"
    assert drawn.read_bytes()[:4] == b"\x89PNG"
    assert "| pendulum | suple-model | 1 | 300 |" in table.stdout
    assert (tmp_path / "out" / "learning_curves_pendulum.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "out" / "table.md").read_text().startswith("| system | reward |")


@pytest.mark.parametrize(
    "args, status, message",
    [
        (["train", "--system", "pendulm", "--reward", "suple"], 1, "system='pendulm' is unknown"),
        (["train", "--system", "pendulum", "--reward", "dense"], 1, "reward='dense' is unknown"),
        (
            ["train", "--system", "pendulum", "--reward", "suple", "--source", "oracle"],
            1,
            "source='oracle' is unknown",
        ),
        (
            [
                "train",
                "--system",
                "pendulum",
                "--reward",
                "suple",
                "--source",
                "dataset",
                "--dataset",
                "missing.npz",
            ],  # fmt: skip
            1,
            "dataset='missing.npz': no such file",
        ),
        (
            ["train", "--system", "pendulum", "--reward", "sparse", "--set", "gamma"],
            2,
            "KEY=VALUE",
        ),
        (["train", "--system", "pendulum"], 2, "required: --reward"),
        (["evaluate", "nowhere"], 1, "nowhere is not a training run"),
        (["table", "nowhere"], 1, "results folder nowhere: no such folder"),
        (["sweep", "nowhere.yaml"], 1, "sweep config nowhere.yaml: no such file"),
    ],
)
def test_bad_input_is_one_error_line_without_traceback(
    args, status, message, capsys, tmp_path, monkeypatch
):
    from rl.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(args) == status
    err = capsys.readouterr().err
    assert err.startswith("suple: error: ") and message in err
    assert "Traceback" not in err
