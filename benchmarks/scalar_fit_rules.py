"""How the scalar path's embedding and fit-range rules were chosen (docs/validation.md).

Stage 1 stores, for every zoo system's first coordinate (100 points per mean
period, ``N`` samples; the series of ``benchmarks/bench_zoo.py``), the
false-neighbour fractions for the mutual-information delay and, for a map,
for delay 1, and Rosenstein's divergence curve for every dimension the
thresholds 1 %, 2 %, 5 % and 10 % would choose. Stage 2 refits the slope of
the stored curves under a grid of fit-range rules (slope window, earliest
start for a flow, band sequence, highest start in the rise) and counts the
systems within 25 % of the model's lambda_1, per flows and maps. Only the
curve, not the rerun checks, enters: this is the accuracy, not the verdict.

Run (stage 1 about 5 CPU-minutes at N = 5000, stage 2 seconds):

    PYTHONPATH=$PWD .venv/bin/python benchmarks/scalar_fit_rules.py --n 5000
    PYTHONPATH=$PWD .venv/bin/python benchmarks/scalar_fit_rules.py --n 5000 --grid
"""

from __future__ import annotations

import argparse
import itertools
import json
import pickle
import sys
import warnings
from pathlib import Path

import numpy as np

from lyapest import rosenstein
from lyapest.embedding import (
    false_nearest_neighbors,
    fnn_dimension,
    mean_period,
    mutual_information_lag,
)
from lyapest.reliability import looks_like_flow
from lyapest.rosenstein import default_fit_range

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_zoo import REFERENCES, make_series  # noqa: E402  (sibling script)

HERE = Path(__file__).resolve().parent
THRESHOLDS = (0.01, 0.02, 0.05, 0.1)


def store(n: int, path: Path) -> None:
    from tqdm.auto import tqdm

    refs = json.loads(REFERENCES.read_text())
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in tqdm(sorted(refs), desc="systems"):
            x = make_series(name, refs[name], 100.0, n, 0.0)
            a, dt = x[0][:, 0], x[1]
            period = mean_period(a)
            smooth = looks_like_flow(a[:, None])
            mi_lag = mutual_information_lag(a)
            d = {"dt": dt, "T": period, "ref": refs[name]["exponents"][0], "smooth": smooth}
            d.update(mi_lag=mi_lag, fnn={}, curves={})
            for lag in {mi_lag, 1} if not smooth else {mi_lag}:
                max_dim = max(1, min(10, (a.shape[0] - 3) // lag - 2))
                stat = false_nearest_neighbors(a, lag, max_dim, theiler=int(np.ceil(period)))
                d["fnn"][lag] = stat
                for dim in {fnn_dimension(stat, t, t) for t in THRESHOLDS}:
                    r = rosenstein(a, dt, dim=dim, lag=lag, theiler=int(np.ceil(period)))
                    d["curves"][(lag, dim)] = r.divergence
            out[name] = d
    path.write_bytes(pickle.dumps(out))
    print(f"wrote {path}")


def fit(d: dict, div: np.ndarray, window: float, start: float, tols, half: float) -> float:
    """Slope of the curve under one fit-range rule (``rosenstein``'s, with other settings)."""
    div = div[: np.argmin(np.isfinite(div))] if not np.isfinite(div).all() else div
    first = max(1, round(start * d["T"])) if d["smooth"] else 1
    found, _ = default_fit_range(
        div,
        d["T"],
        d["smooth"],
        tolerances=tols,
        slope_window=window,
        first=first,
        highest_start=half,
    )
    if found is None:
        return np.nan
    a, b = found
    return np.polyfit(np.arange(div.size)[a:b] * d["dt"], div[a:b], 1)[0]


def grid(path: Path, lag_rule: str, threshold: float, fallback: float) -> None:
    data = pickle.loads(path.read_bytes())
    rows = []
    windows, starts, halves = (0.25, 0.5), (0, 0.25, 0.5, 1.0), (0.5, 0.6, 0.7)
    bands = ((0.1, 0.2, 0.3), (0.2, 0.3), (0.3,))
    for rule in itertools.product(windows, starts, bands, halves):
        counts = [0, 0]
        for d in data.values():
            lag = 1 if lag_rule == "map1" and not d["smooth"] else d["mi_lag"]
            div = d["curves"].get((lag, fnn_dimension(d["fnn"][lag], threshold, fallback)))
            if div is None:
                continue
            lam = fit(d, div, *rule)
            counts[0 if d["smooth"] else 1] += bool(abs(lam / d["ref"] - 1) <= 0.25)
        rows.append((rule, *counts))
    n_flows = sum(d["smooth"] for d in data.values())
    print(f"{lag_rule} delay, FNN {threshold} (fallback {fallback}): within 25 %")
    print(f"window, start, bands, half | flows (of {n_flows}) | maps (of {len(data) - n_flows})")
    for rule, flows, maps in sorted(rows, key=lambda r: -(r[1] + r[2])):
        print(f"{rule} | {flows} | {maps}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=5000)
    p.add_argument("--grid", action="store_true", help="stage 2 on the stored curves")
    p.add_argument("--lag-rule", choices=("mi", "map1"), default="map1")
    p.add_argument("--fnn", type=float, default=0.01)
    p.add_argument("--fnn-fallback", type=float, default=0.05)
    args = p.parse_args(argv)
    path = HERE / "results" / f"scalar_curves_n{args.n}.pkl"
    if args.grid:
        grid(path, args.lag_rule, args.fnn, args.fnn_fallback)
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        store(args.n, path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
