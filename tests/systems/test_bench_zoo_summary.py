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


def test_orbit_exponent_of_the_cat_map_is_its_power_iteration(bench_zoo):
    # A linear torus map: every state's Jacobian is the same matrix J, so the
    # record's lambda_1, accumulated from the identity frame, is the power
    # iteration's (1/N) log ||J^N e_1||: log((3 + sqrt 5) / 2) up to an O(1/N)
    # term from the starting frame.
    import json

    import numpy as np

    refs = json.loads(bench_zoo.REFERENCES.read_text())
    system = bench_zoo.series_system("cat", refs["cat"], 1.0)
    x = bench_zoo.clean_series("cat", refs["cat"], 1.0, 500)
    assert x.shape == (501, 2)
    jac = system.step_with_tangent(x[:1])[1][0]
    v, log_growth = np.array([1.0, 0.0]), 0.0
    for _ in range(500):
        v = jac @ v
        log_growth += np.log(np.linalg.norm(v))
        v /= np.linalg.norm(v)
    lam = bench_zoo.orbit_exponent(system, x)
    assert lam == pytest.approx(log_growth / 500, rel=1e-12)
    assert lam == pytest.approx(np.log((3 + np.sqrt(5)) / 2), abs=1 / 500)


def test_summary_counts_estimates_within_ten_percent_of_their_orbit(bench_zoo):
    refs = {n: {"exponents": [1.0]} for n in ("lorenz84", "chen", "chua")}
    rows = [
        _row("lorenz84", 1.15, "reliable") | {"orbit": {"lambda1": 1.14}},  # the record's
        _row("chen", 1.05, "reliable") | {"orbit": {"lambda1": 1.30}},  # lucky: off its orbit
        _row("chua", 1.00, "reliable") | {"orbit": {"lambda1": 1.00}},
    ]
    by_estimator = {a["estimator"]: a for a in bench_zoo.summarize(rows, refs)["aggregates"]}
    assert by_estimator["full"]["within_10"] == 2  # chen, chua against the reference
    assert by_estimator["full"]["within_10_of_orbit"] == 2  # lorenz84, chua against the orbit
    assert by_estimator["orbit"]["within_10"] == 1  # only chua's record is within 10 %
    assert "bad" not in by_estimator["orbit"]  # the model along the record has no verdict
