"""How well the verdict separates good estimates from bad ones, on the benchmark zoo.

For every zoo system (one cell: ``--rate`` points per mean period, ``N``
samples, no noise; the series and references of ``benchmarks/bench_zoo.py``)
this runs the full-state global spectrum (:class:`lyapest.SampleLyapunov`) and
the scalar maximum exponent of the first coordinate (:func:`lyapest.max_lyapunov`),
each with its :class:`lyapest.reliability.Verdict`, and tabulates the confusion:

* *bad* estimates are more than 25 % off the model's ``lambda_1`` (a chaotic
  series reported as "no chaos detected" is bad); the verdict *catches* a bad
  one when its status is not ``"reliable"``;
* *good* estimates are within 25 %; the verdict *flags* a good one when its
  status is not ``"reliable"``.

The raw check values are stored, so ``--rejudge results.json`` recomputes the
confusion with the library's current limits without rerunning the estimators
(this is how the limits in :mod:`lyapest.reliability` were chosen).

Run (all 43 systems at 100 points per period, N = 2·10^4: about 25 CPU-minutes):

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_verdict.py --workers 2
    ... --systems lorenz96 chua standard --n 5000
    ... --rejudge benchmarks/results/verdict/verdict.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from lyapest import SampleLyapunov, TrajectoryDataset, max_lyapunov, systems
from lyapest.reliability import GLOBAL_LIMITS, RELIABLE, SCALAR_LIMITS, judge

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_zoo import (  # noqa: E402  (sibling script)
    BAD,
    _map,
    load_references,
    make_series,
    verdict_counts,
)

zoo = systems.zoo
HERE = Path(__file__).resolve().parent
LIMITS = {"full": GLOBAL_LIMITS, "scalar": SCALAR_LIMITS}


def run_system(task: dict) -> dict:
    from threadpoolctl import threadpool_limits

    name, ref = task["name"], task["ref"]
    x, dt, periods = make_series(name, ref, task["rate"], task["n"], 0.0)
    out = {"name": name, "flow": zoo.get(name).is_flow, "ref": ref["exponents"][0]}
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for est in task["estimators"]:
            t0 = time.perf_counter()
            try:
                if est == "full":
                    ds = TrajectoryDataset(x, dt=dt, periods=periods)
                    g = SampleLyapunov(random_state=0).fit(ds).global_spectrum()
                    lam, v = float(g.exponents[0]), g.verdict
                else:
                    r = max_lyapunov(x[:, 0], dt)
                    lam, v = float(r.exponent), r.verdict
                out[est] = {
                    "lambda1": lam,
                    "status": v.status,
                    "reasons": list(v.reasons),
                    "checks": v.checks,
                    "seconds": time.perf_counter() - t0,
                }
            except Exception as exc:  # one failing system must not lose the run
                out[est] = {"error": f"{type(exc).__name__}: {exc}"[:300]}
    return out


def rejudge(row: dict, est: str) -> str:
    """The status under the library's current limits, from the stored checks."""
    r = row[est]
    if r["status"] not in (RELIABLE, "unreliable") or not np.isfinite(r["lambda1"]):
        return r["status"]  # no chaos, or chaos without a measurement: not a matter of limits
    return judge(r["checks"], LIMITS[est]).status


def confusion(rows: list[dict]) -> list[dict]:
    out = []
    for est in ("full", "scalar"):
        for kind in ("flow", "map"):
            sel = [
                r
                for r in rows
                if est in r and "error" not in r[est] and r["flow"] == (kind == "flow")
            ]
            if not sel:
                continue
            err = np.array([abs(r[est]["lambda1"] - r["ref"]) / abs(r["ref"]) for r in sel])
            nochaos = np.array([r[est]["status"] == "no chaos detected" for r in sel])
            bad = ~(err <= BAD) | nochaos  # NaN (chaos, but no measurement) is bad
            flagged = np.array([rejudge(r, est) for r in sel]) != RELIABLE
            counts = verdict_counts(err, nochaos, ~flagged)
            out.append(
                {
                    "estimator": est,
                    "kind": kind,
                    "systems": len(sel),
                    "within_10": int((err <= 0.10).sum()),
                    "within_25": counts["good"],
                    "no_chaos": int(nochaos.sum()),
                    **counts,
                    "missed": [
                        r["name"] for r, b, f in zip(sel, bad, flagged, strict=True) if b and not f
                    ],
                    "false_alarms": [
                        r["name"] for r, b, f in zip(sel, bad, flagged, strict=True) if f and not b
                    ],
                }
            )
    return out


def markdown(rows: list[dict], conf: list[dict]) -> str:
    lines = [
        "| system | kind | λ1 model | full | err | verdict | scalar | err | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (not r["flow"], r["name"])):
        cols = [r["name"], "flow" if r["flow"] else "map", f"{r['ref']:.4f}"]
        for est in ("full", "scalar"):
            e = r.get(est)
            if e is None or "error" in e:
                cols += ["-", "-", (e or {}).get("error", "-")[:40]]
                continue
            status = rejudge(r, est)
            reason = ""
            if status != RELIABLE:
                lim = LIMITS[est]
                failed = [
                    k
                    for k, (v, _) in lim.items()
                    if np.isfinite(e["checks"].get(k, np.nan)) and e["checks"][k] > v
                ]
                reason = (
                    " (" + ", ".join(failed) + ")" if failed and status == "unreliable" else ""
                )
            cols += [
                f"{e['lambda1']:.4f}",
                f"{100 * (e['lambda1'] - r['ref']) / abs(r['ref']):+.1f}%",
                status + reason,
            ]
        lines.append("| " + " | ".join(cols) + " |")
    lines += [
        "",
        "| estimator | kind | systems | within 10 % | within 25 % | no chaos | bad caught "
        "| good flagged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in conf:
        lines.append(
            f"| {c['estimator']} | {c['kind']} | {c['systems']} | {c['within_10']} | "
            f"{c['within_25']} | {c['no_chaos']} | {c['bad_caught']} of {c['bad']} | "
            f"{c['good_flagged']} of {c['good']} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rate", type=float, default=100.0)
    p.add_argument("--n", type=int, default=20_000)
    p.add_argument("--systems", nargs="+", default=None)
    p.add_argument("--estimators", nargs="+", default=["full", "scalar"])
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=str(HERE / "results" / "verdict" / "verdict.json"))
    p.add_argument("--rejudge", default=None, help="recompute the confusion of a results file")
    args = p.parse_args(argv)
    if args.rejudge:
        data = json.loads(Path(args.rejudge).read_text())
        rows, meta = data["rows"], data["meta"]
    else:
        names = args.systems or zoo.available()
        refs = load_references(names, False, args.workers)
        t0 = time.perf_counter()
        tasks = [
            {
                "name": n,
                "ref": refs[n],
                "rate": args.rate,
                "n": args.n,
                "estimators": args.estimators,
            }
            for n in names
        ]
        tasks.sort(key=lambda t: -zoo.get(t["name"]).state_dim)
        rows = [row for _, row in _map(run_system, tasks, args.workers, "systems")]
        meta = {"argv": sys.argv[1:], "seconds": time.perf_counter() - t0, "workers": args.workers}
    conf = confusion(rows)
    text = markdown(rows, conf)
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": meta, "rows": rows, "confusion": conf}, indent=1) + "\n")
    out.with_suffix(".md").write_text(text)
    print(f"wrote {out} and {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
