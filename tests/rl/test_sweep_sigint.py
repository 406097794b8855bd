"""Ctrl-C stops a sweep within seconds, whatever the process pool holds (issue 15).

Real training runs in a real ``suple sweep`` process, no stand-in: the
smallest runs that still train long enough to be interrupted (one worker,
two runs; a few tens of seconds in all).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

SWEEP = """\
results_dir: {results}
systems: [pendulum]
rewards: [quadratic, sparse]
seeds: 1
total_steps: 1500
workers: 1
train:
  learning_starts: 100
  eval_every: 500
  checkpoint_every: 500
  eval_trajectories: 2
  net_arch: [16, 16]
"""


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    results = tmp_path / "results"
    config = tmp_path / "sweep.yaml"
    config.write_text(SWEEP.format(results=results))
    env = {**os.environ, "LYAPEST_CACHE_DIR": str(tmp_path / "cache")}
    root = Path(__file__).resolve().parents[2]
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
    sweep = subprocess.Popen(
        [sys.executable, "-m", "rl.cli", "sweep", str(config), "--no-progress"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell gives a job
        # A terminal's job gets SIGINT's default action; a job started in the
        # background by a non-interactive shell (as CI may run pytest) inherits
        # SIGINT ignored, and Python then rightly never raises KeyboardInterrupt.
        preexec_fn=_default_sigint,
    )
    return sweep, results


def _wait_for(sweep: subprocess.Popen, results: Path, pattern: str, but=()) -> Path:
    """The first file matching ``pattern`` (not in ``but``) once one appears."""
    deadline = time.monotonic() + 300
    while not (found := sorted(set(results.glob(pattern)) - set(but))):
        assert sweep.poll() is None, sweep.communicate()
        assert time.monotonic() < deadline, f"no {pattern} appeared"
        time.sleep(0.05)
    return found[0]


def _interrupt(sweep: subprocess.Popen, whole_group: bool) -> tuple[float, str]:
    try:
        if whole_group:
            os.killpg(sweep.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        else:
            os.kill(sweep.pid, signal.SIGINT)  # `kill -INT` of the sweep alone
        start = time.monotonic()
        _, err = sweep.communicate(timeout=120)
        return time.monotonic() - start, err
    finally:
        if sweep.poll() is None:
            os.killpg(sweep.pid, signal.SIGKILL)
            sweep.wait()


def _leftovers(results: Path) -> list[Path]:
    return [p for p in results.rglob("*") if ".tmp" in p.name or ".probe" in p.name]


pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(sys.platform != "linux", reason="POSIX process groups and signals"),
]


def test_sigint_to_the_sweep_stops_the_run_in_flight_and_keeps_the_finished_one(tmp_path):
    # Before the fix the sweep waited for the worker to finish the second run.
    sweep, results = _start_sweep(tmp_path)
    finished = _wait_for(sweep, results, "*/*/seed0/result.json")
    # The second run is training once it has evaluated (past its set-up: on a
    # fresh install the first imports and model construction take seconds).
    _wait_for(sweep, results, "*/*/seed0/eval.csv", but=[finished.parent / "eval.csv"])
    elapsed, err = _interrupt(sweep, whole_group=False)
    assert elapsed < 5.0, f"the sweep took {elapsed:.1f} s to stop; stderr: {err}"
    assert sweep.returncode == 130, f"exit status {sweep.returncode}; stderr: {err}"
    assert "interrupted" in err and "Traceback" not in err
    assert json.loads(finished.read_text())["final"]["step"] == 1500
    assert sorted(results.glob("*/*/seed0/result.json")) == [finished]
    assert not _leftovers(results)


def test_ctrl_c_starts_no_queued_run(tmp_path):
    # The pool hands the worker the second run while the first trains; before
    # the fix, Ctrl-C stopped the first and the worker then trained the second.
    sweep, results = _start_sweep(tmp_path)
    first = _wait_for(sweep, results, "*/*/seed0/eval.csv").parent  # training (see above)
    elapsed, err = _interrupt(sweep, whole_group=True)
    assert elapsed < 5.0, f"the sweep took {elapsed:.1f} s to stop; stderr: {err}"
    assert sweep.returncode == 130, f"exit status {sweep.returncode}; stderr: {err}"
    assert "interrupted" in err and "Traceback" not in err
    assert not list(results.glob("*/*/seed0/result.json"))
    assert [p.parent for p in results.glob("*/*/seed0/config.json")] == [first]
    assert not _leftovers(results)
