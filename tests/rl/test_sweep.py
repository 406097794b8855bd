import concurrent.futures
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from rl.cli import main  # noqa: E402
from rl.sweep import SweepConfig, parse_label, run_sweep  # noqa: E402
from rl.table import (  # noqa: E402
    RunRow,
    _curves_title,
    compute_note,
    load_results,
    markdown_table,
    write_table,
)
from rl.train import RESULT_FILE  # noqa: E402

TINY = {
    "learning_starts": 100,
    "eval_every": 150,
    "checkpoint_every": 150,
    "eval_trajectories": 2,
    "net_arch": [16, 16],
}


@pytest.fixture(autouse=True)
def landscape_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LYAPEST_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "landscapes"))


def sweep_of(tmp_path, **overrides):
    values = {
        "results_dir": str(tmp_path / "results"),
        "systems": ["pendulum"],
        "rewards": ["quadratic", "sparse"],
        "seeds": 1,
        "total_steps": 300,
        "train": TINY,
    }
    return SweepConfig.from_mapping({**values, **overrides})


# -- the YAML file ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, match",
    [
        ("systems: [pendulum", "is not valid YAML"),
        ("- pendulum\n", "must be a YAML mapping"),
        ("results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\n", "missing key\\(s\\) seeds"),
        ("results_dir: r\nsystem: [pendulum]\n", "unknown key\\(s\\) system; valid keys"),
        ("results_dir: r\nsystems: [pendula]\nrewards: [sparse]\nseeds: 1\n", "systems: unknown"),
        ("results_dir: r\nsystems: [pendulum]\nrewards: [dense]\nseeds: 1\n", "rewards\\[0\\]"),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [suple-oracle]\nseeds: 1\n",
            "rewards\\[0\\]: 'suple-oracle': unknown source 'oracle'",
        ),
        ("results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 0\n", "seeds: 0 must"),
        ("results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: [1, 1]\n", "repeats"),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\nworkers: two\n",
            "workers: 'two' must be a whole number",
        ),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\n"
            "train: {gamma: 2}\n",
            "train: gamma=2 must be in \\(0, 1\\)",
        ),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\ntrain: {seed: 3}\n",
            "train: seed set by the sweep itself",
        ),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\n"
            "train: {learning_rat: 0.1}\n",
            "unknown option\\(s\\) 'learning_rat'",
        ),
        (
            "results_dir: r\nsystems: [pendulum, cartpole]\nrewards: [suple]\nseeds: 1\n"
            "train: {horizon_seconds: {pendulum: 1.0}}\n",
            "train: horizon_seconds has no entry for system 'cartpole'",
        ),
        (
            "results_dir: r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\n"
            "train: {algorithm: ppo}\n",
            "train: algorithm='ppo' is unknown; valid algorithms: sac, sbx-sac",
        ),
    ],
)
def test_bad_yaml_names_the_key(tmp_path, text, match):
    path = tmp_path / "sweep.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as info:
        SweepConfig.from_yaml(path)
    assert str(path) in str(info.value)


def test_labels_expand_over_sources_and_runs_form_the_product(tmp_path):
    assert parse_label("maxle-dataset") == [("maxle", "dataset")]
    sweep = sweep_of(
        tmp_path,
        systems=["pendulum", "cartpole"],
        rewards=["suple", "sparse"],
        sources=["model", "online"],
        seeds=[3, 4],
        train={**TINY, "learning_starts": 200},
    )
    runs = sweep.runs()
    assert len(runs) == 2 * 3 * 2
    assert {r.label for r in runs} == {"suple-model", "suple-online", "sparse"}
    assert runs[0].path == tmp_path / "results" / "pendulum" / "suple-model" / "seed3"
    assert all(r.total_steps == 300 and r.net_arch == (16, 16) and not r.progress for r in runs)


def test_horizon_and_dataset_may_be_given_per_system(tmp_path):
    sweep = sweep_of(
        tmp_path,
        systems=["pendulum", "cartpole"],
        rewards=["suple-dataset", "quadratic"],
        seeds=1,
        train={
            **TINY,
            "horizon_seconds": {"pendulum": 1.0, "cartpole": 2.0},
            "dataset": {"pendulum": "p.npz", "cartpole": "c.npz"},
        },
    )
    got = {(r.system, r.label): (r.horizon_seconds, r.dataset) for r in sweep.runs()}
    assert got == {
        ("pendulum", "suple-dataset"): (1.0, "p.npz"),
        ("pendulum", "quadratic"): (1.0, None),
        ("cartpole", "suple-dataset"): (2.0, "c.npz"),
        ("cartpole", "quadratic"): (2.0, None),
    }


def test_the_committed_experiment_file_is_valid():
    path = (
        Path(__file__).resolve().parents[2] / "docs" / "results" / "sweep_pendulum_cartpole.yaml"
    )
    sweep = SweepConfig.from_yaml(path)
    runs = sweep.runs()
    assert len(runs) == 2 * 6 * 3 and {r.total_steps for r in runs} == {100_000}
    assert {r.algorithm for r in runs} == {"sbx-sac"}
    assert {(r.system, r.horizon_seconds) for r in runs} == {("pendulum", 1.0), ("cartpole", 2.0)}
    labels = {r.label for r in runs}
    assert labels == {
        "suple-model",
        "suple-dataset",
        "suple-online",
        "maxle-dataset",
        "quadratic",
        "sparse",
    }


# -- running, stopping, resuming ---------------------------------------------------------
def test_a_stopped_sweep_resumes_and_skips_finished_runs(tmp_path):
    sweep = sweep_of(tmp_path)
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        first = run_sweep(sweep, executor=pool, progress=False)
    assert first.ok and len(first.finished) == 2 and not first.skipped
    quadratic, sparse = (Path(p) for p in sorted(first.finished))
    # A sweep killed while sparse ran: its folder has a config but no result.
    (sparse / RESULT_FILE).unlink()
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        second = run_sweep(sweep, executor=pool, progress=False)
    assert second.finished == [str(sparse)] and second.skipped == [str(quadratic)]
    assert (sparse / RESULT_FILE).is_file()

    changed = sweep_of(tmp_path, total_steps=150, train={**TINY, "checkpoint_every": 150})
    third = run_sweep(changed, executor=concurrent.futures.ThreadPoolExecutor(1), progress=False)
    assert not third.ok and "another configuration (total_steps: 150 vs 300" in str(third.failed)


def test_a_failing_run_is_reported_and_the_others_go_on(tmp_path):
    sweep = sweep_of(
        tmp_path, rewards=["sparse", "suple-dataset"], train={**TINY, "dataset": "none.npz"}
    )
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        report = run_sweep(sweep, executor=pool, progress=False)
    assert len(report.finished) == 1 and "sparse" in report.finished[0]
    [(path, message)] = report.failed.items()
    assert "suple-dataset" in path and "dataset='none.npz': no such file" in message


def test_the_default_process_pool_runs_the_sweep(tmp_path):
    sweep = sweep_of(tmp_path, rewards=["sparse"], workers=1)
    report = run_sweep(sweep, progress=False)
    assert report.ok and len(report.finished) == 1
    result = json.loads((Path(report.finished[0]) / RESULT_FILE).read_text())
    assert result["config"]["reward"] == "sparse"


def test_a_dask_cluster_runs_the_sweep(tmp_path):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    )
    with cluster:
        sweep = sweep_of(tmp_path, rewards=["sparse"])
        report = run_sweep(sweep, dask_address=cluster.scheduler_address, progress=False)
    assert report.ok and len(report.finished) == 1


def test_an_unreachable_dask_scheduler_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("rl.sweep.DASK_CONNECT_TIMEOUT", "1s")
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"results_dir: {tmp_path}/r\nsystems: [pendulum]\nrewards: [sparse]\nseeds: 1\n"
    )
    assert main(["sweep", str(path), "--dask", "tcp://127.0.0.1:1", "--no-progress"]) == 1
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'" in capsys.readouterr().err


def test_dry_run_lists_the_runs(tmp_path, capsys):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"results_dir: {tmp_path}/r\nsystems: [pendulum, cartpole]\n"
        "rewards: [suple-online, sparse]\nseeds: 2\n"
    )
    assert main(["sweep", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "8 runs, 0 finished, 8 to train" in out and "cartpole/suple-online/seed1" in out


def test_a_subset_keeps_the_run_folders_of_the_whole_sweep(tmp_path):
    sweep = sweep_of(
        tmp_path,
        rewards=["suple", "sparse"],
        sources=["model", "online"],
        seeds=3,
        train={**TINY, "learning_starts": 200},
    )
    part = sweep.subset(rewards=["sparse", "suple-online"], seeds=[2, 0])
    assert [(r.label, r.seed) for r in part.runs()] == [
        ("suple-online", 0),
        ("suple-online", 2),
        ("sparse", 0),
        ("sparse", 2),
    ]
    whole = {r.path for r in sweep.runs()}
    assert {r.path for r in part.runs()} <= whole
    assert sweep.subset() == sweep
    with pytest.raises(
        ValueError,
        match="reward\\(s\\) maxle-model not in this sweep; its "
        "rewards: suple-model, suple-online, sparse",
    ):
        sweep.subset(rewards=["maxle-model"])
    with pytest.raises(ValueError, match="seed\\(s\\) 3 not in this sweep; its seeds: 0, 1, 2"):
        sweep.subset(seeds=[3])


def test_a_subset_by_trust_labels(tmp_path):
    """Runs with a trust option are labelled "suple-online+cap": the label the filter takes."""
    sweep = sweep_of(
        tmp_path,
        rewards=["suple-online", "maxle-online"],
        seeds=2,
        train={**TINY, "learning_starts": 200, "trust": "cap"},
    )
    part = sweep.subset(rewards=["maxle-online+cap"], seeds=[1])
    assert [(r.label, r.seed) for r in part.runs()] == [("maxle-online+cap", 1)]
    assert {r.path for r in part.runs()} <= {r.path for r in sweep.runs()}
    with pytest.raises(ValueError, match="its rewards: suple-online\\+cap, maxle-online\\+cap"):
        sweep.subset(rewards=["suple-online"])


def test_the_cli_narrows_a_sweep_and_names_what_is_not_in_it(tmp_path, capsys):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"results_dir: {tmp_path}/r\nsystems: [pendulum]\nrewards: [suple-online, sparse]\n"
        "seeds: 2\n"
    )
    assert main(["sweep", str(path), "--dry-run", "--rewards", "sparse", "--seeds", "1"]) == 0
    out = capsys.readouterr().out
    assert "1 runs, 0 finished, 1 to train" in out and "pendulum/sparse/seed1" in out
    assert main(["sweep", str(path), "--dry-run", "--rewards", "quadratic"]) == 2
    assert "reward(s) quadratic not in this sweep" in capsys.readouterr().err


# -- the table against known numbers ----------------------------------------------------------
def row(label, errors, success, seed=0, curve=(), random_reset=False, cpu_seconds=None):
    source = label.split("-")[1].split("+")[0] if label.startswith(("suple-", "maxle-")) else ""
    errors = np.asarray(errors, dtype=float)
    return RunRow(
        path=Path("r"),
        system="pendulum",
        label=label,
        seed=seed,
        random_reset=random_reset,
        steps=1000,
        errors=errors,
        success=np.asarray(success),
        best_errors=errors / 2,
        best_step=500,
        steps_per_second=100.0,
        curve=[{"step": step, "success_rate": rate} for step, rate in curve],
        cpu_seconds=cpu_seconds,
        source=source,
    )


def test_the_table_pools_models_and_trajectories():
    rows = [
        row("quadratic", [1.0, 1.0], [True, True], seed=0, curve=[(500, 0.5), (1000, 1.0)]),
        row("quadratic", [3.0, 3.0], [False, True], seed=1, curve=[(500, 1.0), (1000, 0.5)]),
        row("quadratic", [1.0, 1.0], [True, True], seed=2, curve=[(500, 0.8), (1000, 1.0)]),
        row("sparse", [2.0, 2.0], [False, False], curve=[(500, 0.5), (1000, 0.0)]),
    ]
    table = markdown_table(rows)
    # 6 trajectories: errors 1, 1, 3, 3, 1, 1 (mean 5/3, std sqrt(8/9)); first
    # all-success evaluations at 1000, 500 (solved, then lost) and 1000 steps.
    assert (
        "| pendulum | quadratic | 3 | 1,000 | 1.667 ± 0.943 | 83% (5/6) | 2/3 "
        "| 1,000 (3/3 runs) | 0.833 ± 0.471 | n/a |" in table
    )
    assert "| pendulum | sparse | 1 | 1,000 | 2.000 ± 0.000 | 0% (0/2) | 0/1 | never |" in table


def test_the_table_accounts_for_training_compute():
    rows = [
        row("quadratic", [1.0], [True], seed=0, cpu_seconds=600.0),
        row("quadratic", [1.0], [True], seed=1, cpu_seconds=1200.0),
        row("quadratic", [1.0], [True], seed=2, cpu_seconds=300.0),
        row("suple-online", [1.0], [True], cpu_seconds=3600.0),
        row("sparse", [1.0], [True]),
    ]
    table = markdown_table(rows)
    assert table.splitlines()[2].endswith("| 10.0 |")  # median of 10, 20, 5 minutes
    assert table.splitlines()[3].endswith("| 60.0 |")
    assert compute_note(rows) == (
        "Training compute: 1.58 CPU-hours over 4 run(s) (1 without a record), 1.00 of them "
        "in the online runs; landscapes computed once before training (and cached) are not "
        "included."
    )
    assert compute_note(rows[-1:]) == "Training compute: not recorded by these runs."


def test_the_table_of_chosen_rewards_from_the_committed_runs(tmp_path):
    # The physical double pendulum's committed runs (docs/results): the trust
    # comparison's rows alone, with the numbers of its full table.
    runs = Path(__file__).resolve().parents[2] / "docs/results/runs/physical_double_pendulum"
    written = write_table(
        runs, tmp_path, plots=False, rewards=["suple-dataset+cap", "suple-dataset"]
    )
    rows = [line for line in written["table"].splitlines() if line.startswith("| double_")]
    assert [line.split(" | ")[1] for line in rows] == ["suple-dataset", "suple-dataset+cap"]
    assert "| 3.170 ± 0.331 | 0% (0/15) |" in rows[0] and "| 3.321 ± 0.091 |" in rows[1]
    assert written["runs"] == 6 and (tmp_path / "table.md").read_text() == written["table"]
    with pytest.raises(ValueError, match="no finished run of suple-model\\+cap; its rewards: "):
        write_table(runs, tmp_path, plots=False, rewards=["suple-model+cap"])


def test_the_curves_title_says_how_the_runs_were_trained():
    rest, reset = row("sparse", [1.0], [False]), row("sparse", [1.0], [False], random_reset=True)
    assert _curves_title([rest], "pendulum") == "pendulum: SAC trained from rest, tested from rest"
    assert _curves_title([reset], "pendulum").endswith("with random resets, tested from rest")
    assert "from rest and with random resets" in _curves_title([rest, reset], "pendulum")


def test_load_results_counts_unfinished_runs_and_refuses_empty_folders(tmp_path):
    with pytest.raises(ValueError, match="holds no training run"):
        load_results(tmp_path)
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "config.json").write_text("{}")
    rows, unfinished = load_results(tmp_path)
    assert rows == [] and unfinished == 1
    (tmp_path / "a" / RESULT_FILE).write_text('{"config": {}}')
    with pytest.raises(ValueError, match="is not a result of suple train"):
        load_results(tmp_path)


# -- the task profiles' sweeps -------------------------------------------------------------
@pytest.mark.parametrize(
    "name, n_runs, profile, random_reset",
    [
        ("sweep_paper_pendulum_cartpole.yaml", 2 * 6 * 3, "paper", False),
        ("sweep_paper_double_pendulum.yaml", 6 * 3, "paper", False),
        ("sweep_paper_double_pendulum_random_reset.yaml", 6 * 3, "paper", True),
        ("sweep_paper_double_pendulum_sb3.yaml", 2 * 2, "paper", False),
        ("sweep_physical_double_pendulum.yaml", 6 * 3, "physical", False),
        ("sweep_physical_double_pendulum_random_reset.yaml", 6 * 3, "physical", True),
    ],
)
def test_the_profile_sweep_files_are_valid(name, n_runs, profile, random_reset):
    path = Path(__file__).resolve().parents[2] / "docs" / "results" / name
    runs = SweepConfig.from_yaml(path).runs()
    assert len(runs) == n_runs
    assert {(r.profile, r.random_reset) for r in runs} == {(profile, random_reset)}
    if name.endswith("_sb3.yaml"):  # the authors' SAC settings
        assert {(r.algorithm, r.net_arch, r.n_envs, r.total_steps) for r in runs} == {
            ("sac", (256, 256), 1, 100_000)
        }
        assert {r.seed for r in runs} == {0, 1}
        assert {r.label for r in runs} == {"suple-model", "quadratic"}


def test_a_tiny_paper_sweep_trains_every_reward_source(tmp_path):
    # One cell per reward source on the authors' pendulum, and the authors'
    # double pendulum (Euler steps, clipped rates) with a coarse model landscape.
    sweep = sweep_of(
        tmp_path,
        systems=["pendulum", "double_pendulum"],
        rewards=["suple-model", "suple-dataset", "suple-online", "sparse"],
        train={**TINY, "learning_starts": 200, "profile": "paper", "grid": 5},
    )
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        report = run_sweep(sweep, executor=pool, progress=False)
    assert report.ok and len(report.finished) == 8, report.failed
    for run in map(Path, report.finished):
        result = json.loads((run / RESULT_FILE).read_text())
        assert result["config"]["profile"] == "paper"
        assert np.isfinite(result["final"]["test_error"])
