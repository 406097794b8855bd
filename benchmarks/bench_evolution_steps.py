"""The local maps' evolution step against the sampling rate, on the benchmark zoo's flows.

For every zoo flow at 20, 100 and 200 points per mean period (the series of
``benchmarks/bench_zoo.py``, ``N`` transitions, full state), lambda_1 from
:class:`lyapest.SampleLyapunov` with one-step maps and with the step of
:func:`lyapest.evolution_steps.choose_evolution_steps`, against the model's
(``benchmarks/zoo_references.json``). Prints the per-system errors and, per
rate, the median absolute error and the count within 10 % and 25 %.

Run (27 flows x 3 rates at N = 10^4: about 10 CPU-minutes):

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_evolution_steps.py
    ... --systems chen windmi --rates 200 --n 20000
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from lyapest import SampleLyapunov, TrajectoryDataset, systems
from lyapest.evolution_steps import choose_evolution_steps

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_zoo import _map, load_references, make_series  # noqa: E402  (sibling script)

HERE = Path(__file__).resolve().parent


def run(task: dict) -> dict:
    from threadpoolctl import threadpool_limits

    x, dt, periods = make_series(task["name"], task["ref"], task["rate"], task["n"], 0.0)
    ds = TrajectoryDataset(x, dt=dt, periods=periods)
    out = {"name": task["name"], "rate": task["rate"], "ref": task["ref"]["exponents"][0]}
    steps = choose_evolution_steps(ds, horizon=20)
    out["auto_steps"] = steps
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, k in (("one", 1), ("auto", steps)):
            est = SampleLyapunov(evolution_steps=k, random_state=0, checks="fast")
            out[label] = float(est.fit(ds).global_spectrum().exponents[0])
    return out


def summary(rows: list[dict]) -> str:
    lines = [
        "| rate (points per period) | steps chosen "
        "| one-step: median \\|err\\|, within 10 %, 25 % "
        "| chosen: median \\|err\\|, within 10 %, 25 % |",
        "|---|---|---|---|",
    ]
    for rate in sorted({r["rate"] for r in rows}):
        rs = [r for r in rows if r["rate"] == rate]
        cells = []
        for label in ("one", "auto"):
            err = np.array([abs(r[label] / r["ref"] - 1) for r in rs])
            cells.append(
                f"{np.median(err):.1%}, {int((err <= 0.1).sum())}, {int((err <= 0.25).sum())} "
                f"of {len(rs)}"
            )
        steps = sorted({r["auto_steps"] for r in rs})
        lines.append(f"| {rate:g} | {', '.join(map(str, steps))} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rates", type=float, nargs="+", default=[20.0, 100.0, 200.0])
    p.add_argument("--n", type=int, default=10_000)
    p.add_argument("--systems", nargs="+", default=None)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=str(HERE / "results" / "evolution_steps.json"))
    args = p.parse_args(argv)
    names = args.systems or [n for n in systems.zoo.available() if systems.zoo.get(n).is_flow]
    refs = load_references(names, False, args.workers)
    tasks = [
        {"name": n, "ref": refs[n], "rate": r, "n": args.n} for n in names for r in args.rates
    ]
    rows = [row for _, row in _map(run, tasks, args.workers, "series")]
    rows.sort(key=lambda r: (r["name"], r["rate"]))
    for r in rows:
        print(
            f"{r['name']:22s} {r['rate']:5g}  one-step {r['one'] / r['ref'] - 1:+8.1%}   "
            f"{r['auto_steps']:2d} steps {r['auto'] / r['ref'] - 1:+8.1%}"
        )
    text = summary(rows)
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"argv": sys.argv[1:], "rows": rows}, indent=1) + "\n")
    out.with_suffix(".md").write_text(text + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
