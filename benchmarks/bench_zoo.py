"""The benchmark zoo: lambda_1 from data against the model's, over many chaotic systems.

For every system of :mod:`lyapest.systems.zoo` and every cell of
(points per mean period) x (series length N) x (noise level):

1. the reference: ``lyapest.global_spectrum`` on the exact equations
   (16 independent orbits, 500 time units each for flows, 10^5 iterations for maps),
   cached in ``benchmarks/zoo_references.json`` (``--references`` recomputes);
2. a series: the system's own RK4 at ``dt = mean period / rate`` (the mean
   period is the power-weighted mean frequency of the first coordinate,
   :func:`lyapest.embedding.mean_period`, measured on the model's orbit; maps
   are sampled every iteration, so their rate is 1), after a transient,
   with Gaussian measurement noise of ``noise`` times each coordinate's
   standard deviation;
3. the estimates, all at their defaults:

   - ``full``: ``SampleLyapunov(random_state=0)`` on the full state;
   - ``scalar``: :func:`lyapest.max_lyapunov` on the first coordinate
     (and :func:`lyapest.embedded_spectrum` with ``--embedded``; it costs
     about 25 s per series);
   - ``nolds``: nolds' ``lyap_r`` (only ``tau = dt`` given) on the first
     coordinate, when a nolds interpreter is found. nolds 0.6.3 does not
     import on this project's Python 3.11 (``nolds.datasets`` is not a
     package there), so it runs in a Python 3.12 venv through a subprocess
     (see ``benchmarks/bench_sample.py``). Its ``lyap_r`` costs O(N^2): 143 s
     and 7.5 GB at N = 2·10^4, so by default it gets the first 5000 samples
     (``--nolds-n``).

Prints a per-system table and the aggregates (median |relative error| of
lambda_1, how many within 10 % and 25 %, how many reported as 0 / no chaos),
and writes them to ``--out`` as JSON and Markdown. Beside the reference,
every row has the recorded orbit's own lambda_1 (``orbit``: the model's exact
Jacobians at the series' clean states, :func:`orbit_exponent`), the best an
estimator from this record can do; the aggregates count the estimates within
10 % of it too, separating the estimator's error from the record's
finite-time fluctuation.

Run (default cell: 100 points per period, N = 2·10^4, no noise, full + scalar + nolds):

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_zoo.py
    ... --rates 20 50 100 200 --lengths 5000 20000 100000 --noise 0 0.005 0.02
    ... --summarize benchmarks/results/zoo   # aggregates and zoo.md again, from zoo.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from lyapest import (
    SampleLyapunov,
    TrajectoryDataset,
    embedded_spectrum,
    global_spectrum,
    max_lyapunov,
    systems,
)
from lyapest.embedding import mean_period
from lyapest.spectrum import accumulate_log_stretch, to_rate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_sample import nolds_version, run_nolds  # noqa: E402  (sibling script)

zoo = systems.zoo
HERE = Path(__file__).resolve().parent
REFERENCES = HERE / "zoo_references.json"
#: Reference runs: time units per orbit for flows, iterations for maps.
REFERENCE_TIME, REFERENCE_ITERATIONS, REFERENCE_ORBITS = 500.0, 100_000, 16
# Orbits longer than REFERENCE_TIME where 500 time units hold too few Lyapunov
# times for a standard error of a few percent: Hindmarsh-Rose (lambda_1 about
# 0.011, bursts switched by a slow variable of time scale 200) gets 5.5 in 500.
REFERENCE_TIME_OF = {"hindmarsh_rose": 4000.0}
ESTIMATORS = ("full", "scalar", "embedded", "nolds")


# -- references ---------------------------------------------------------------------------
def attractor_orbit(system, n_steps: int) -> np.ndarray:
    """``n_steps + 1`` states of the model's orbit after a transient from ``typical_state``."""
    transient = int(100.0 / system.dt) if system.is_flow else 1000
    with np.errstate(all="ignore"):
        traj = system.rollout(system.typical_state, n_steps=transient + n_steps)
    return system.wrap(traj[transient:])


def reference(name: str) -> dict:
    """Model spectrum (independent orbits) and mean period of one zoo system."""
    s = zoo.get(name)
    orbit = attractor_orbit(s, 20_000)
    period = mean_period(orbit[:, 0]) * s.dt if s.is_flow else 1.0
    rng = np.random.default_rng(0)
    x0 = orbit[:: orbit.shape[0] // REFERENCE_ORBITS][:REFERENCE_ORBITS]
    x0 = x0 + 1e-6 * rng.standard_normal(x0.shape)  # independent orbits, not shifted copies
    if s.is_flow:
        steps = int(REFERENCE_TIME_OF.get(name, REFERENCE_TIME) / s.dt)
    else:
        steps = REFERENCE_ITERATIONS
    transient = int(20.0 / s.dt) if s.is_flow else 100
    res = global_spectrum(s, x0, n_steps=steps, transient=transient, n_checkpoints=4)
    return {
        "exponents": res.exponents.tolist(),
        "stderr": res.stderr.tolist(),
        "mean_period": period,
        "literature": s.facts.exponents,
    }


def load_references(names, recompute: bool, workers: int) -> dict:
    refs = json.loads(REFERENCES.read_text()) if REFERENCES.exists() else {}
    todo = [n for n in names if recompute or n not in refs]
    if todo:
        for name, ref in _map(reference, todo, workers, "references"):
            refs[name] = ref
        REFERENCES.write_text(json.dumps(dict(sorted(refs.items())), indent=1) + "\n")
    return refs


# -- one cell -----------------------------------------------------------------------------
def series_system(name: str, ref: dict, rate: float):
    """The zoo system as sampled: ``dt = mean period / rate`` for a flow (RK4 substeps
    of at most the system's own step), every iteration for a map."""
    base = zoo.get(name)
    if not base.is_flow:
        return base
    dt = ref["mean_period"] / rate
    return zoo.get(name, dt=dt, substeps=max(1, math.ceil(dt / base.dt - 1e-9)))


def clean_series(name: str, ref: dict, rate: float, n: int) -> np.ndarray:
    """``n + 1`` states of the sampled system's orbit, after a transient."""
    s = series_system(name, ref, rate)
    start = attractor_orbit(zoo.get(name), 1)[-1]
    transient = max(1, int(round(20 * rate))) if s.is_flow else 1000
    with np.errstate(all="ignore"):
        return s.wrap(s.rollout(start, n_steps=transient + n)[transient:])


def make_series(
    name: str, ref: dict, rate: float, n: int, noise: float, seed: int = 0, clean=None
):
    """Series of ``n + 1`` states (a dataset of ``n`` transitions) and its time step.

    ``clean``: the clean series when already made (:func:`clean_series`).
    """
    s = series_system(name, ref, rate)
    x = clean_series(name, ref, rate, n) if clean is None else clean
    if noise:
        x = x + noise * x.std(0) * np.random.default_rng(seed).standard_normal(x.shape)
        x = s.wrap(x)
    return x, s.dt, s.periods


def orbit_exponent(system, x: np.ndarray) -> float:
    """lambda_1 of a recorded orbit itself: the model's exact Jacobians at its states.

    What an estimator from this record can reach at best, accumulated as
    :meth:`lyapest.SampleLyapunov.global_spectrum` accumulates its local maps
    (from the identity, over every transition). Over 2·10^4 samples (200 mean
    periods at rate 100) it differs from the long-run reference by the
    orbit's finite-time fluctuation: Sprott C +11.1 %, four other stretches
    of the same length -1.1 to +3.3 %.

    Parameters
    ----------
    system : System
        As sampled (:func:`series_system`).
    x : ndarray of shape (N + 1, n)
        The clean series (:func:`clean_series`).
    """
    with np.errstate(all="ignore"):
        jac = system.step_with_tangent(x[:-1])[1]
    acc = accumulate_log_stretch(jac[j][None] for j in range(len(jac)))
    return float(to_rate(acc.total, acc.n_steps, system.dt)[0, 0])


def run_cell(task: dict) -> dict:
    """All estimators on one series; an estimator that raises is recorded with its error."""
    try:
        return _run_cell(task)
    except Exception as exc:  # one failing system must not lose the whole run
        out = {k: task[k] for k in ("name", "rate", "n", "noise")}
        return {**out, "error": f"{type(exc).__name__}: {exc}"[:300]}


def _run_cell(task: dict) -> dict:
    from threadpoolctl import threadpool_limits

    name, ref = task["name"], task["ref"]
    clean = clean_series(name, ref, task["rate"], task["n"])
    x, dt, periods = make_series(name, ref, task["rate"], task["n"], task["noise"], clean=clean)
    out = {k: task[k] for k in ("name", "rate", "n", "noise")}
    out["dt"] = dt
    with threadpool_limits(1), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = series_system(name, ref, task["rate"])
        out["orbit"] = {"lambda1": orbit_exponent(system, clean)}
        if "full" in task["estimators"]:
            t0 = time.perf_counter()
            ds = TrajectoryDataset(x, dt=dt, periods=periods)
            est = SampleLyapunov(random_state=0, **task.get("full_params", {})).fit(ds)
            g = est.global_spectrum()
            out["full"] = {
                "lambda1": float(g.exponents[0]),
                "ci": [float(g.ci_low[0]), float(g.ci_high[0])],
                "degenerate_fraction": float(g.degenerate_fraction),
                "verdict": g.verdict.status,
                "n_neighbors": int(est.maps_.n_neighbors_),
                "order": int(est.order_),
                "seconds": time.perf_counter() - t0,
            }
        if "scalar" in task["estimators"]:
            t0 = time.perf_counter()
            r = max_lyapunov(x[:, 0], dt)
            out["scalar"] = {
                "lambda1": r.exponent,
                "verdict": r.verdict.status,
                "dim": r.dim,
                "lag": r.lag,
                "theiler": r.theiler,
                "seconds": time.perf_counter() - t0,
            }
        if "embedded" in task["estimators"]:
            t0 = time.perf_counter()
            e = embedded_spectrum(x[:, 0], dt)
            lam = float(e.exponents[0]) if e.exponents.size else 0.0
            out["embedded"] = {"lambda1": lam, "seconds": time.perf_counter() - t0}
    out["warnings"] = sorted({f"{w.category.__name__}: {str(w.message)[:80]}" for w in caught})
    if task.get("nolds_python"):
        m = task["nolds_n"] or x.shape[0]
        r = run_nolds(task["nolds_python"], x[:m, 0], "lyap_r", {"tau": dt})
        out["nolds"] = {"lambda1": r["result"][0], "seconds": r["seconds"], "n": m}
    return out


# -- driver -------------------------------------------------------------------------------
def _init_worker():
    warnings.simplefilter("ignore")


def _map(fn, items, workers, desc):
    """``(item, fn(item))`` in completion order, over a process pool, with a tqdm bar."""
    from tqdm.auto import tqdm

    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker) as pool:
        futures = {pool.submit(fn, it): it for it in items}
        for fut in tqdm(as_completed(futures), total=len(futures), desc=desc):
            yield futures[fut], fut.result()


def relative_error(value, ref):
    return (value - ref) / abs(ref)


#: An estimate more than this far off the model's lambda_1 is bad.
BAD = 0.25


def verdict_counts(abs_error, no_chaos, trusted) -> dict:
    """The verdict against the truth: bad estimates caught, good ones flagged.

    Bad: more than :data:`BAD` off (NaN counts as off) or "no chaos" on a
    chaotic series; caught or flagged: not ``"reliable"``.

    Parameters
    ----------
    abs_error : ndarray of shape (n,)
        ``|lambda_1 - reference| / |reference|``.
    no_chaos, trusted : ndarray of bool of shape (n,)
        The verdict said "no chaos detected" / "reliable".
    """
    bad = ~(np.asarray(abs_error) <= BAD) | np.asarray(no_chaos, dtype=bool)
    flagged = ~np.asarray(trusted, dtype=bool)
    return {
        "bad": int(bad.sum()),
        "bad_caught": int((bad & flagged).sum()),
        "good": int((~bad).sum()),
        "good_flagged": int((~bad & flagged).sum()),
    }


def summarize(rows: list[dict], refs: dict) -> dict:
    """Aggregates per (cell, kind, estimator)."""
    groups: dict[tuple, list[float]] = {}
    zeros: dict[tuple, int] = {}
    trusted: dict[tuple, list[bool]] = {}  # the verdict said "reliable"
    no_chaos: dict[tuple, list[bool]] = {}
    of_orbit: dict[tuple, list[float]] = {}  # errors against the orbit's own lambda_1
    for row in rows:
        kind = "flow" if zoo.get(row["name"]).is_flow else "map"
        lam_ref = refs[row["name"]]["exponents"][0]
        if "error" in row:
            print(f"{row['name']}: {row['error']}")
        for est in ("orbit", *ESTIMATORS):
            if est not in row:
                continue
            key = (row["rate"], row["n"], row["noise"], kind, est)
            groups.setdefault(key, []).append(relative_error(row[est]["lambda1"], lam_ref))
            if est != "orbit" and "orbit" in row:
                lam_orbit = row["orbit"]["lambda1"]
                of_orbit.setdefault(key, []).append(relative_error(row[est]["lambda1"], lam_orbit))
            zeros[key] = zeros.get(key, 0) + int(row[est]["lambda1"] == 0.0)
            verdict = row[est].get("verdict", "")
            trusted.setdefault(key, []).append(verdict == "reliable")
            no_chaos.setdefault(key, []).append(verdict.startswith("no chaos"))
    out = []
    for key, errs in sorted(groups.items()):
        a = np.abs(np.array(errs))
        a = np.where(np.isnan(a), np.inf, a)  # unmeasured (NaN): as far off as can be
        rate, n, noise, kind, est = key
        # nolds gives no verdict, nor does the orbit (the model along the record).
        verdict = (
            {} if est in ("nolds", "orbit") else verdict_counts(a, no_chaos[key], trusted[key])
        )
        if key in of_orbit and len(of_orbit[key]) == a.size:
            b = np.abs(np.array(of_orbit[key]))
            verdict["within_10_of_orbit"] = int((b <= 0.10).sum())
        out.append(
            {
                "rate": rate,
                "n": n,
                "noise": noise,
                "kind": kind,
                "estimator": est,
                "systems": int(a.size),
                "median_abs_error": float(np.median(a)),
                "within_10": int((a <= 0.10).sum()),
                "within_25": int((a <= 0.25).sum()),
                "reported_zero": zeros[key],
                **verdict,
            }
        )
    return {"aggregates": out}


def markdown(rows: list[dict], refs: dict, aggregates: list[dict]) -> str:
    lines = []
    cells = sorted({(r["rate"], r["n"], r["noise"]) for r in rows})
    for rate, n, noise in cells:
        lines += [
            f"### rate {rate} points per mean period, N = {n}, noise {100 * noise:g} %",
            "",
            "| system | kind | λ1 model | λ1·T | orbit | err | full | err | scalar | err "
            "| nolds | err |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in sorted(
            (r for r in rows if (r["rate"], r["n"], r["noise"]) == (rate, n, noise)),
            key=lambda r: (not zoo.get(r["name"]).is_flow, r["name"]),
        ):
            ref = refs[r["name"]]
            lam = ref["exponents"][0]
            kind = "flow" if zoo.get(r["name"]).is_flow else "map"
            cols = [r["name"], kind, f"{lam:.4f}", f"{lam * ref['mean_period']:.3f}"]
            for est in ("orbit", "full", "scalar", "nolds"):
                if est in r:
                    v = r[est]["lambda1"]
                    mark = (
                        " (no chaos)" if r[est].get("verdict", "").startswith("no chaos") else ""
                    )
                    cols += [f"{v:.4f}{mark}", f"{100 * relative_error(v, lam):+.1f}%"]
                else:
                    cols += ["-", "-"]
            lines.append("| " + " | ".join(cols) + " |")
        lines.append("")
    lines += [
        "| cell | kind | estimator | systems | median abs error | within 10 % | within 25 % "
        "| reported 0 | bad caught | good flagged | within 10 % of its orbit |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for a in aggregates:
        caught = f"{a['bad_caught']} of {a['bad']}" if "bad" in a else "-"
        flagged = f"{a['good_flagged']} of {a['good']}" if "good" in a else "-"
        lines.append(
            f"| {a['rate']}/T, N={a['n']}, noise {100 * a['noise']:g}% | {a['kind']} | "
            f"{a['estimator']} | {a['systems']} | {100 * a['median_abs_error']:.1f}% | "
            f"{a['within_10']} | {a['within_25']} | {a['reported_zero']} | {caught} | {flagged} "
            f"| {a.get('within_10_of_orbit', '-')} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rates", type=float, nargs="+", default=[100.0])
    p.add_argument("--lengths", type=int, nargs="+", default=[20_000])
    p.add_argument("--noise", type=float, nargs="+", default=[0.0])
    p.add_argument("--systems", nargs="+", default=None, help="zoo names (default: all)")
    p.add_argument("--embedded", action="store_true", help="also embedded_spectrum (slow)")
    p.add_argument("--no-scalar", action="store_true")
    p.add_argument("--no-full", action="store_true", help="skip the full-state estimator")
    p.add_argument(
        "--full-params",
        type=json.loads,
        default={},
        metavar="JSON",
        help="SampleLyapunov parameters of the full-state column (JSON), "
        'e.g. \'{"n_neighbors": "auto"}\'',
    )
    p.add_argument("--references", action="store_true", help="recompute the model references")
    p.add_argument(
        "--nolds-python",
        default=os.environ.get("LYAPEST_NOLDS_PYTHON", "/tmp/nolds312/bin/python"),
    )
    p.add_argument("--skip-nolds", action="store_true")
    p.add_argument("--nolds-n", type=int, default=5000, help="samples given to nolds (0: all)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=str(HERE / "results" / "zoo"))
    p.add_argument(
        "--summarize",
        metavar="DIR",
        default=None,
        help="recompute the aggregates and zoo.md of DIR/zoo.json without rerunning",
    )
    p.add_argument(
        "--merge",
        action="store_true",
        help="update OUT/zoo.json (same cells) with this run: its estimators replace "
        "the stored ones of its systems, new systems are added; then re-aggregate",
    )
    args = p.parse_args(argv)
    if args.summarize:
        return resummarize(Path(args.summarize))

    names = args.systems or zoo.available()
    t_start = time.perf_counter()
    refs = load_references(names, args.references, args.workers)
    nolds_python = None
    if not args.skip_nolds:
        version = nolds_version(args.nolds_python)
        if version is None:
            print(f"nolds not found at {args.nolds_python}: skipping it (see the docstring)")
        else:
            nolds_python = args.nolds_python
            print(f"nolds {version.split()[0]} on Python {version.split()[1]}")
    estimators = ([] if args.no_full else ["full"]) + ([] if args.no_scalar else ["scalar"])
    estimators += ["embedded"] if args.embedded else []
    tasks = []
    for name in names:
        is_flow = zoo.get(name).is_flow
        for rate in args.rates if is_flow else [1.0]:
            for n in args.lengths:
                for noise in args.noise:
                    tasks.append(
                        {
                            "name": name,
                            "ref": refs[name],
                            "rate": rate,
                            "n": n,
                            "noise": noise,
                            "estimators": estimators,
                            "nolds_python": nolds_python,
                            "nolds_n": args.nolds_n,
                            "full_params": args.full_params,
                        }
                    )
    # Big cells first, so that the pool does not end waiting on one slow task.
    tasks.sort(key=lambda t: -t["n"] * zoo.get(t["name"]).state_dim)
    rows = [row for _, row in _map(run_cell, tasks, args.workers, "cells")]
    out = Path(args.out)
    seconds = time.perf_counter() - t_start
    meta = {"argv": sys.argv[1:], "seconds": seconds, "workers": args.workers}
    if args.merge:
        meta, rows = merged(out, meta, rows)
    write_results(out, meta, rows, refs)
    print(
        f"wrote {out / 'zoo.json'} and {out / 'zoo.md'} ({seconds:.0f} s, {args.workers} workers)"
    )
    return 0


def write_results(out: Path, meta: dict, rows: list[dict], refs: dict) -> None:
    """Aggregate ``rows``, print the tables, write ``out/zoo.json`` and ``out/zoo.md``."""
    summary = summarize(rows, refs)
    text = markdown(rows, refs, summary["aggregates"])
    print(text)
    out.mkdir(parents=True, exist_ok=True)
    (out / "zoo.json").write_text(
        json.dumps({"meta": meta, "rows": rows, **summary}, indent=1) + "\n"
    )
    (out / "zoo.md").write_text(text)


def cells_of(rows: list[dict]) -> set[tuple]:
    """The (rate, N, noise) cells that ``rows`` cover."""
    return {(r["rate"], r["n"], r["noise"]) for r in rows}


def merged(out: Path, meta: dict, rows: list[dict]) -> tuple[dict, list[dict]]:
    """``out/zoo.json``'s rows updated with ``rows``.

    A new row replaces the estimators it carries in the stored row of the
    same system and cell and keeps the others (``--no-scalar --skip-nolds``
    reruns the full-state column alone); a system the stored run lacks is
    added. The new rows must lie in the stored run's cells, so that every
    system of a cell is measured the same way; the stored meta keeps its
    command and records this one under "merged".
    """
    data = json.loads((out / "zoo.json").read_text())
    stored = cells_of(data["rows"])
    new = cells_of(rows) - stored
    if new:
        raise SystemExit(
            f"bench_zoo: --merge: cells {sorted(new)} are not in {out / 'zoo.json'} "
            f"(it has {sorted(stored)}); give the same --rates, --lengths and --noise"
        )
    index = {(r["name"], r["rate"], r["n"], r["noise"]): r for r in data["rows"]}
    for row in rows:
        key = (row["name"], row["rate"], row["n"], row["noise"])
        old = index.get(key)
        if old is None:
            index[key] = row
            continue
        for est in ESTIMATORS:
            if est in row:
                old[est] = row[est]
        old.pop("error", None)
        if "error" in row:
            old["error"] = row["error"]
        old["warnings"] = sorted(set(old.get("warnings", [])) | set(row.get("warnings", [])))
    meta = data["meta"] | {"merged": [*data["meta"].get("merged", []), meta]}
    return meta, list(index.values())


def resummarize(out: Path) -> int:
    """Rewrite ``out/zoo.json``'s aggregates and ``out/zoo.md`` from its stored rows."""
    data = json.loads((out / "zoo.json").read_text())
    write_results(out, data["meta"], data["rows"], json.loads(REFERENCES.read_text()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
