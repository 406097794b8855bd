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


def test_merge_updates_the_estimators_a_run_carries_and_adds_new_systems(bench_zoo, tmp_path):
    import json

    stored = [_row("chen", 1.0, "reliable"), _row("chua", 2.0, "unreliable")]
    stored[1]["scalar"] = {"lambda1": 0.5, "verdict": "reliable"}
    meta = {"argv": ["--workers", "1"], "seconds": 10.0, "workers": 1}
    (tmp_path / "zoo.json").write_text(json.dumps({"meta": meta, "rows": stored}))
    new_meta = {"argv": ["--no-scalar", "--merge"], "seconds": 1.0, "workers": 1}
    new = [_row("chua", 1.1, "reliable"), _row("ueda", 0.9, "reliable")]
    meta_out, rows = bench_zoo.merged(tmp_path, new_meta, new)
    by_name = {r["name"]: r for r in rows}
    assert {n: r["full"]["lambda1"] for n, r in by_name.items()} == {
        "chen": 1.0,
        "chua": 1.1,
        "ueda": 0.9,
    }
    assert by_name["chua"]["scalar"]["lambda1"] == 0.5  # not rerun: kept
    assert meta_out["argv"] == meta["argv"] and meta_out["merged"] == [new_meta]
    # A cell the stored run does not have would mix two benchmarks in one table.
    other = _row("chua", 1.1, "reliable") | {"n": 5000}
    with pytest.raises(SystemExit, match=r"cells \[\(100.0, 5000, 0.0\)\] are not in"):
        bench_zoo.merged(tmp_path, new_meta, [other])


def test_references_cover_the_zoo_and_its_weakly_chaotic_flow(bench_zoo):
    """Every zoo system has a model reference; Hindmarsh–Rose is the weak-chaos flow.

    The brief asks for weakly chaotic flows with lambda_1 times the period under
    0.1; the period here is the one the benchmark's sampling rates are counted
    in (the mean period of the first coordinate).
    """
    import json

    from lyapest.systems import zoo

    refs = json.loads(bench_zoo.REFERENCES.read_text())
    assert set(zoo.available()) <= set(refs)
    weak = {
        n: refs[n]["exponents"][0] * refs[n]["mean_period"]
        for n in zoo.available(kind="flow")
        if refs[n]["exponents"][0] * refs[n]["mean_period"] < 0.1
    }
    assert list(weak) == ["hindmarsh_rose"]
    lam, err = refs["hindmarsh_rose"]["exponents"][0], refs["hindmarsh_rose"]["stderr"][0]
    assert lam > 5 * err  # chaotic beyond doubt, not a slowly converging zero
