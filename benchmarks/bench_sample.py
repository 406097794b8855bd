"""Sample-based estimator at scale, and scalar-series maximum exponents against nolds.

Three measurements, all in this run:

1. Double pendulum, 10^5 recorded transitions (100 episodes of 1000 steps,
   Ornstein–Uhlenbeck elbow torque): ``SampleLyapunov(horizon=20).fit`` and
   the truncated spectra at every recorded state (``spectra_along``), against a
   naive per-state loop (``numpy.linalg.qr`` state by state, step by step) on
   the same Jacobians; also the iterated local predictor (``spectrum``) at a
   subset of states, its cost per state and the extrapolation to 10^5.
2. Lorenz x series, N = 2·10^4, dt = 0.01: lyapest's default maximum-exponent
   path (:func:`lyapest.max_lyapunov`), Wolf, and the embedded spectrum, against
   nolds' ``lyap_r`` and ``lyap_e`` at their defaults (only ``tau = dt`` given)
   and tuned; time, error against 0.9056, peak memory, and ratios. lyapest's
   peak memory is also measured at N = 5·10^3 .. 4·10^4 (linear growth).
3. Defaults that work: only dt given, lyapest and nolds' ``lyap_r`` on the
   Lorenz x, Hénon x and logistic series.

nolds is not a dependency of lyapest. nolds 0.6.3 does not import on Python
3.11 (this project's interpreter), so it runs in a separate Python 3.12 venv
through a subprocess:

    python3.12 -m venv /tmp/nolds312     # e.g. ~/.pyenv/versions/3.12.1/bin/python3.12
    /tmp/nolds312/bin/pip install nolds==0.6.3 scikit-learn   # sklearn: lyap_r's RANSAC fit

Run:  .venv/bin/python benchmarks/bench_sample.py [--nolds-python /tmp/nolds312/bin/python]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings

import numpy as np

from lyapest import (
    SampleLyapunov,
    choose_embedding,
    embed_dataset,
    embedded_spectrum,
    max_lyapunov,
    record,
    systems,
    wolf,
)

REFERENCE = {"lorenz": 0.9056, "henon": 0.41922, "logistic": float(np.log(2.0))}

#: Runs one nolds call in the other interpreter; prints result, seconds and peak RSS.
NOLDS_RUNNER = r"""
import json, resource, sys, time, warnings
import numpy as np
import nolds
x = np.load(sys.argv[1])
kwargs = json.loads(sys.argv[3])
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    out = getattr(nolds, sys.argv[2])(x, **kwargs)
    seconds = time.perf_counter() - t0
rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"result": np.atleast_1d(out).tolist(), "seconds": seconds, "rss_mb": rss_mb}))
"""

#: nolds settings tuned by hand for Lorenz x at dt = 0.01 (embedding 5 x 11 samples,
#: Theiler window one mean period, fit past the alignment transient).
LYAP_R_TUNED = {"emb_dim": 5, "lag": 11, "min_tsep": 156, "trajectory_len": 150, "fit_offset": 60}
LYAP_E_TUNED = {"emb_dim": 17, "matrix_dim": 3, "min_tsep": 156}


def best_time(fn, repeat: int = 3):
    """Best wall time of ``repeat`` calls (least disturbed by other load) and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def peak_memory_mb(fn) -> float:
    """Peak of memory allocated by Python and numpy during ``fn()``, in MB."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def scalar_series(name: str, n: int, transient: int = 1000):
    system = systems.get(name)
    traj = system.rollout(system.typical_state, n_steps=n + transient - 1)
    return traj[transient:, 0], system.dt


def naive_truncated_spectra(jacobians: np.ndarray, starts: np.ndarray, horizon: int, dt: float):
    """Reference: one state at a time, one ``numpy.linalg.qr`` per step."""
    out = np.empty((starts.size, jacobians.shape[-1]))
    for row, s in enumerate(starts):
        q = np.eye(jacobians.shape[-1])
        total = np.zeros(jacobians.shape[-1])
        for k in range(horizon):
            q, r = np.linalg.qr(jacobians[s + k] @ q)
            total += np.log(np.abs(np.diag(r)))
        out[row] = np.sort(total / (horizon * dt))[::-1]
    return out


# -- 1. double pendulum -------------------------------------------------------------------
def bench_double_pendulum(n_episodes: int, n_steps: int, n_predictor: int, n_naive: int):
    print("== 1. Double pendulum: SampleLyapunov on recorded transitions, horizon T = 20")
    dp = systems.get("double_pendulum")
    rng = np.random.default_rng(0)
    starts = np.column_stack(
        [
            rng.uniform(-np.pi, np.pi, n_episodes),
            rng.normal(0.0, 1.0, n_episodes),
            rng.uniform(-np.pi, np.pi, n_episodes),
            rng.normal(0.0, 1.0, n_episodes),
        ]
    )
    ds = record(dp, starts, n_steps, action_scale=1.0, seed=0)
    print(f"dataset: {ds.n_transitions} transitions in {ds.n_episodes} episodes, dt = {ds.dt}")
    # The rule's neighbour count: spectra along the data, timed as before
    # n_neighbors="auto" became the default (its ladder fits global spectra).
    est = SampleLyapunov(horizon=20, random_state=0, n_neighbors=None)
    t0 = time.perf_counter()
    est.fit(ds)
    t_fit = time.perf_counter() - t0
    t0 = time.perf_counter()
    along = est.spectra_along()
    t_along = time.perf_counter() - t0
    n_valid = int(along.valid.sum())
    print(f"fit (local maps, order {est.order_}):      {t_fit:8.2f} s")
    print(f"spectra_along at {n_valid} states:   {t_along:8.2f} s")
    print(f"total fit + truncated spectra:          {t_fit + t_along:8.2f} s   (target < 60 s)")

    # Baseline: the same Jacobians, state by state.
    valid_rows = np.flatnonzero(along.valid)
    sub = valid_rows[np.linspace(0, valid_rows.size - 1, n_naive).astype(int)]
    t0 = time.perf_counter()
    naive = naive_truncated_spectra(est.jacobians_, sub, 20, ds.dt)
    t_naive = (time.perf_counter() - t0) * n_valid / n_naive
    np.testing.assert_allclose(naive, along.spectra[sub], rtol=1e-8, atol=1e-8)
    print(
        f"naive per-state QR loop, extrapolated from {n_naive} states: {t_naive:8.2f} s  "
        f"-> batched engine {t_naive / t_along:6.1f}x faster (same spectra to 1e-8)"
    )

    # The iterated local predictor (a data-driven Algorithm 2) at arbitrary states.
    query = ds.states[np.linspace(0, ds.n_samples - 1, n_predictor).astype(int)]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # degenerate-fit reports
        est.spectrum(query)
    t_pred = time.perf_counter() - t0
    print(
        f"spectrum() (iterated predictor) at {n_predictor} states: {t_pred:8.2f} s "
        f"= {1e3 * t_pred / n_predictor:.2f} ms/state; 10^5 states would take "
        f"{t_pred / n_predictor * 1e5:7.1f} s"
    )
    return {
        "fit": t_fit,
        "along": t_along,
        "naive": t_naive,
        "predictor_per_state": t_pred / n_predictor,
    }


# -- nolds in its own interpreter --------------------------------------------------------
def run_nolds(python: str, x: np.ndarray, func: str, kwargs: dict, timeout: float = 900):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "x.npy")
        script = os.path.join(tmp, "runner.py")
        np.save(data, x)
        with open(script, "w") as fh:
            fh.write(NOLDS_RUNNER)
        proc = subprocess.run(
            [python, script, data, func, json.dumps(kwargs)],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    if proc.returncode != 0:
        raise RuntimeError(f"nolds {func} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def nolds_version(python: str) -> str | None:
    try:
        proc = subprocess.run(
            [
                python,
                "-c",
                "import importlib.metadata as m, sys; import nolds; "
                "print(m.version('nolds'), sys.version.split()[0])",
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def forward_embedded_lambda1(x, dt):
    """lambda_1 of SampleLyapunov on the automatically chosen delay embedding."""
    choice = choose_embedding(x)
    ds = embed_dataset(x, dt, dim=choice.dim, lag=choice.lag)
    est = SampleLyapunov(  # the rule's neighbour count, as lyapest.embedded_spectrum
        theiler_window=choice.lag, n_bootstrap=1, random_state=0, n_neighbors=None
    )
    return est.fit(ds).global_spectrum().exponents[0]


def fmt_row(name, seconds, value, reference, mem=None):
    err = 100.0 * (value / reference - 1.0)
    mem_s = f"{mem:9.0f}" if mem is not None else "        -"
    return f"{name:<44s} {seconds:9.2f} {value:9.4f} {err:+8.1f}% {mem_s}"


# -- 2. Lorenz x: lyapest against nolds ---------------------------------------------------
def bench_lorenz(nolds_python: str | None, n: int):
    print(f"\n== 2. Lorenz x series, N = {n}, dt = 0.01; reference lambda_1 = 0.9056")
    x, dt = scalar_series("lorenz", n, transient=2000)
    ref = REFERENCE["lorenz"]
    header = f"{'method':<44s} {'time [s]':>9s} {'lambda_1':>9s} {'error':>9s} {'peak MB':>9s}"
    print(header)
    rows = {}
    t, res = best_time(lambda: max_lyapunov(x, dt))
    mem = peak_memory_mb(lambda: max_lyapunov(x, dt))
    rows["lyapest"] = (t, res.exponent)
    print(fmt_row("lyapest max_lyapunov (Rosenstein, defaults)", t, res.exponent, ref, mem))
    t, w = best_time(lambda: wolf(x, dt))
    print(
        fmt_row("lyapest wolf (defaults)", t, w.exponent, ref, peak_memory_mb(lambda: wolf(x, dt)))
    )
    t, spec = best_time(lambda: embedded_spectrum(x, dt), repeat=1)
    print(fmt_row("lyapest embedded_spectrum (fwd + reversed)", t, spec.max_exponent, ref))
    # The maximum exponent alone needs no time-reversal test (that test only
    # sorts out spurious exponents below it): one forward fit on the embedding.
    t, lam1 = best_time(lambda: forward_embedded_lambda1(x, dt))
    rows["lyapest embedded"] = (t, lam1)
    print(fmt_row("lyapest local maps on embedding (forward)", t, lam1, ref))
    if nolds_python:
        for label, func, kwargs in [
            ("nolds lyap_r defaults (tau = dt)", "lyap_r", {}),
            ("nolds lyap_r tuned", "lyap_r", LYAP_R_TUNED),
            ("nolds lyap_e defaults (tau = dt)", "lyap_e", {}),
            ("nolds lyap_e tuned", "lyap_e", LYAP_E_TUNED),
        ]:
            out = run_nolds(nolds_python, x, func, {"tau": dt, **kwargs})
            rows[label] = (out["seconds"], out["result"][0])
            print(fmt_row(label, out["seconds"], out["result"][0], ref, out["rss_mb"]))
        print(f"  (nolds tuned lyap_r: {LYAP_R_TUNED}; tuned lyap_e: {LYAP_E_TUNED};")
        print("   nolds memory is the subprocess's peak RSS, lyapest's the traced numpy peak)")
        for ours in ("lyapest", "lyapest embedded"):
            t_ly = rows[ours][0]
            for label in rows:
                if label.startswith("nolds"):
                    ratio = rows[label][0] / t_ly
                    print(f"  speed-up of {ours} over {label}: {ratio:6.1f}x")

    print("\nlyapest max_lyapunov peak memory against N:")
    sizes, peaks = (5000, 10000, 20000, 40000), []
    for size in sizes:
        xs, _ = scalar_series("lorenz", size, transient=2000)
        peaks.append(peak_memory_mb(lambda xs=xs: max_lyapunov(xs, dt)))
        t, r = best_time(lambda xs=xs: max_lyapunov(xs, dt), repeat=1)
        print(
            f"  N = {size:6d}: {peaks[-1]:7.1f} MB, {t:6.2f} s, "
            f"lambda_1 = {r.exponent:.4f} ({100 * (r.exponent / ref - 1):+.1f}%)"
        )
    slope, fixed = np.polyfit(sizes, peaks, 1)
    print(f"  fit: {fixed:.1f} MB fixed (chunked work arrays) + {slope * 2**20:.0f} bytes/sample")


# -- 3. defaults that work -----------------------------------------------------------------
def bench_defaults(nolds_python: str | None):
    print("\n== 3. Only dt given: lyapest max_lyapunov and nolds lyap_r at their defaults")
    cases = [("lorenz", 20000), ("henon", 5000), ("logistic", 5000)]
    cols = ("reference", "lyapest", "error", "nolds", "error")
    print(f"{'series':<22s} " + " ".join(f"{c:>9s}" for c in cols))
    for name, n in cases:
        x, dt = scalar_series(name, n, transient=2000 if name == "lorenz" else 1000)
        ref = REFERENCE[name]
        ours = max_lyapunov(x, dt).exponent
        line = f"{name + f' (N={n})':<22s} {ref:9.4f} {ours:9.4f} {100 * (ours / ref - 1):+7.1f}%"
        if nolds_python:
            theirs = run_nolds(nolds_python, x, "lyap_r", {"tau": dt})["result"][0]
            line += f" {theirs:9.4f} {100 * (theirs / ref - 1):+7.1f}%"
        print(line)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--nolds-python",
        default=os.environ.get("LYAPEST_NOLDS_PYTHON", "/tmp/nolds312/bin/python"),
        help="interpreter with nolds installed (Python >= 3.12 for nolds 0.6.3)",
    )
    parser.add_argument("--skip-nolds", action="store_true")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--steps", type=int, default=1000, help="transitions per episode")
    parser.add_argument("--predictor-states", type=int, default=5000)
    parser.add_argument("--naive-states", type=int, default=2000)
    parser.add_argument("--lorenz-n", type=int, default=20000)
    args = parser.parse_args(argv)

    nolds_python = None
    if not args.skip_nolds:
        version = nolds_version(args.nolds_python)
        if version is None:
            print(
                f"nolds not found at {args.nolds_python}: skipping it (see this file's docstring)"
            )
        else:
            nolds_python = args.nolds_python
            print(f"nolds {version.split()[0]} on Python {version.split()[1]} ({nolds_python})")
    print(
        f"lyapest on Python {sys.version.split()[0]}, numpy {np.__version__}, "
        f"{os.cpu_count()} CPUs\n"
    )
    bench_double_pendulum(args.episodes, args.steps, args.predictor_states, args.naive_states)
    bench_lorenz(nolds_python, args.lorenz_n)
    bench_defaults(nolds_python)


if __name__ == "__main__":
    main()
