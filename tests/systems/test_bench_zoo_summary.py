"""The zoo benchmark's aggregates: errors and the verdict's confusion per cell."""

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_zoo.py"


@pytest.fixture(scope="module")
def bench_zoo():
    spec = importlib.util.spec_from_file_location("bench_zoo", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(name, full, verdict):
    return {
        "name": name,
        "rate": 100.0,
        "n": 20000,
        "noise": 0.0,
        "full": {"lambda1": full, "verdict": verdict},
    }


def test_confusion_counts_bad_caught_and_good_flagged(bench_zoo):
    refs = {n: {"exponents": [1.0]} for n in ("lorenz84", "chen", "chua", "ueda", "thomas")}
    rows = [
        _row("lorenz84", 1.05, "reliable"),  # good, trusted
        _row("chen", 1.08, "unreliable"),  # good, flagged
        _row("chua", 1.60, "unreliable"),  # bad, caught
        _row("ueda", 0.50, "reliable"),  # bad, missed
        _row("thomas", 0.0, "no chaos detected"),  # a chaotic series read as no chaos: bad, caught
    ]
    (agg,) = bench_zoo.summarize(rows, refs)["aggregates"]
    assert (agg["systems"], agg["within_10"], agg["within_25"], agg["reported_zero"]) == (
        5,
        2,
        2,
        1,
    )
    assert (agg["bad"], agg["bad_caught"], agg["good"], agg["good_flagged"]) == (3, 2, 2, 1)
    table = bench_zoo.markdown(
        rows, {n: {**r, "mean_period": 1.0} for n, r in refs.items()}, [agg]
    )
    assert "| 2 of 3 | 1 of 2 |" in table
