"""``lyapest estimate`` and ``lyapest compare``: spectra from recorded data."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from lyapest.cli.arguments import (
    _add_fit_check_arguments,
    _add_progress_argument,
    _add_system_arguments,
    _existing_files,
    _fit_check_params,
    _load_dataset,
    _log_base,
    _make_system,
    _nonnegative_int,
    _positive_int,
    _progress,
)
from lyapest.cli_support import UsageError
from lyapest.grid import parse_number

# -- lyapest estimate -----------------------------------------------------------------


def _positive_int_or_auto(text: str) -> int | str:
    """``--evolution-steps``, ``--neighbors``: a positive whole number, or ``auto``."""
    if text == "auto":
        return text
    try:
        int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is neither a whole number nor auto") from None
    return _positive_int(text)


def _order(text: str) -> int | str:
    """``--order``: 1, 2, 3 or ``auto``."""
    if text not in ("1", "2", "3", "auto"):
        raise argparse.ArgumentTypeError(f"{text!r} is not an order: give 1, 2, 3 or auto")
    return text if text == "auto" else int(text)


def _thin_condition(text: str) -> float:
    """``--thin-condition``: a finite number above 1."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (np.isfinite(value) and value > 1):
        raise argparse.ArgumentTypeError(f"must be a number above 1, got {text}")
    return value


def _add_estimate(subparsers) -> None:
    parser = subparsers.add_parser(
        "estimate",
        help="Lyapunov spectrum of recorded data (no equations)",
        description=(
            "Fit local maps to a recorded dataset (a .npz or .csv file, see "
            "lyapest.TrajectoryDataset.save, or a built-in one), print the global spectrum "
            "with its bootstrap interval and write the truncated spectrum at every recorded "
            "state. A verdict follows the spectrum: reliable, unreliable (with the "
            "reasons) or no chaos detected, from the estimator's consistency checks "
            "(--checks fast skips the two refits)."
        ),
    )
    parser.add_argument(
        "data",
        metavar="PATH|NAME",
        help="dataset file (.npz or .csv), or a built-in dataset such as pendulum-rest",
    )
    parser.add_argument(
        "--horizon", type=_positive_int, default=20, help="steps per truncated spectrum (20)"
    )
    parser.add_argument(
        "--neighbors",
        type=_positive_int_or_auto,
        default="auto",
        metavar="K|auto",
        help="neighbours per local fit; auto (the default): the count from the fit "
        "dimension, doubled until lambda_1 settles (SampleLyapunov(n_neighbors='auto'))",
    )
    parser.add_argument(
        "--order",
        type=_order,
        default=None,
        metavar="1|2|3|auto",
        help="polynomial order of the local maps (default: from the dimension); auto: "
        "the order whose maps best predict held-out successors (SampleLyapunov("
        "order='auto'), for noisy data)",
    )
    parser.add_argument(
        "--thin-condition",
        type=_thin_condition,
        default=None,
        metavar="KAPPA",
        help="directions a neighbourhood spans less than 1/KAPPA of its widest extent "
        "enter its fit linearly only (SampleLyapunov(thin_condition=KAPPA); 100 for "
        "attractors with thin sheets; default: off)",
    )
    parser.add_argument(
        "--evolution-steps",
        type=_positive_int_or_auto,
        default=1,
        metavar="N|auto",
        help="samples per local map; auto: about a fortieth of the data's mean period "
        "(lyapest.choose_evolution_steps), for finely sampled flows (1)",
    )
    _add_fit_check_arguments(parser)
    parser.add_argument("--base", type=_log_base, default=None, help="logarithm base (2: bits)")
    parser.add_argument("--seed", type=_nonnegative_int, default=0, help="bootstrap seed (0)")
    parser.add_argument(
        "--checks",
        choices=("full", "fast"),
        default="full",
        help="consistency checks behind the verdict: full refits with 2x neighbours and "
        "2x evolution steps (about 3x the time), fast uses this fit only (full)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="SPECTRA.npz",
        help="write the per-state truncated spectra here",
    )
    _add_progress_argument(parser)
    parser.set_defaults(run=_run_estimate)


def _run_estimate(args: argparse.Namespace) -> int:
    from tqdm.auto import tqdm

    from lyapest.atomic import atomic_path, check_writable
    from lyapest.evolution_steps import choose_evolution_steps
    from lyapest.sample import SampleLyapunov

    if args.out is not None:
        check_writable(args.out)  # before the fit, which can take minutes
    dataset, _, _ = _load_dataset(args.data, "data", None)
    longest = int(dataset.steps_left().max())
    if args.horizon > longest:
        raise UsageError(
            f"--horizon {args.horizon} is longer than every episode of {args.data} (the "
            f"longest has {longest} steps); give --horizon {longest} or less"
        )
    steps = args.evolution_steps
    if steps == "auto":
        steps = choose_evolution_steps(dataset, horizon=args.horizon)
        print(f"evolution steps: {steps} (chosen from the data's mean period)")
    elif args.horizon % steps:
        raise UsageError(
            f"--horizon {args.horizon} must be a multiple of --evolution-steps {steps}"
        )
    estimator = SampleLyapunov(
        n_neighbors=args.neighbors,
        horizon=args.horizon,
        evolution_steps=steps,
        order=args.order,
        thin_condition=args.thin_condition,
        base=args.base,
        random_state=args.seed,
        **_fit_check_params(args),
        checks=args.checks,
    )
    # Stages, not finer: the fit's chunks are internal to SampleLyapunov.
    stages = tqdm(total=3 if args.out else 2, unit="stage", disable=not _progress(args))
    stages.set_description(f"fitting local maps to {dataset.n_transitions} transitions")
    start = time.perf_counter()
    estimator.fit(dataset)
    stages.update(1)
    stages.set_description("global spectrum and bootstrap")
    result = estimator.global_spectrum()
    stages.update(1)
    elapsed = time.perf_counter() - start
    if args.out is not None:
        stages.set_description("truncated spectra at every state")
        along = estimator.spectra_along(dataset)
        stages.update(1)
    stages.close()  # before the results, which it would otherwise break up
    unit = "bits" if args.base == 2 else "nats" if args.base is None else f"log{args.base:g}"
    print(
        f"{args.data}: {dataset.n_samples} samples in {dataset.n_episodes} episodes, "
        f"dt={dataset.dt:g}; order-{estimator.order_} local maps of "
        f"{estimator.maps_.n_neighbors_} neighbours ({elapsed:.1f} s)"
    )
    if estimator.n_neighbors_path_:
        tried = ", ".join(f"{k}: {lam:.4g}" for k, lam in estimator.n_neighbors_path_)
        print(f"neighbour count chosen where lambda_1 settles (lambda_1 at {tried})")
    if estimator.order_path_ is not None:
        errors = ", ".join(f"order {o}: {err:.3g}" for o, err in estimator.order_path_)
        print(f"order chosen from held-out one-step errors ({errors})")
    print(f"global spectrum ({unit} per unit time), {result.confidence:.0%} bootstrap interval:")
    for k, (value, lo, hi) in enumerate(
        zip(result.exponents, result.ci_low, result.ci_high, strict=True)
    ):
        print(f"lambda_{k + 1:<3}{value:12.5f}   [{lo:.5f}, {hi:.5f}]")
    # The verdict, never a bare number: "no chaos detected" is not lambda_1 = 0.
    print(f"verdict: {result.verdict}")
    if args.out is not None:
        # Through a file object: given a name, np.savez would append ".npz" to it.
        with atomic_path(args.out) as tmp, open(tmp, "wb") as fh:
            np.savez(
                fh,
                spectra=along.spectra,
                valid=along.valid,
                degenerate=along.degenerate,
                states=dataset.states,
                horizon=along.horizon,
                dt=along.dt,
                global_exponents=result.exponents,
                ci_low=result.ci_low,
                ci_high=result.ci_high,
                verdict=result.verdict.status,
                verdict_reasons=np.array(result.verdict.reasons, dtype=str),
            )
        print(f"wrote {args.out} ({int(along.valid.sum())} states with a full horizon)")
    return 0


# -- lyapest compare ------------------------------------------------------------------
def _add_compare(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="spectra from data against the model's, with a report",
        description=(
            "Fit SampleLyapunov on a recorded dataset of a system (a built-in one, or your "
            "own by import path package.module:name) and compare its truncated spectra with "
            "the exact, model-based ones at held-out recorded states and over landscape "
            "grids. Writes metrics.json, report.md, a self-contained report.html and PNG "
            "figures into DIR. Ranges, planes and horizons the system's facts do not give "
            "come from the data (its extent) and the held-out horizon."
        ),
    )
    _add_system_arguments(parser)
    parser.add_argument(
        "--dataset",
        default=None,
        metavar="PATH|NAME",
        help="a .npz/.csv dataset, or a built-in one such as pendulum-random "
        "(datasets/README.md; default for the robots: SYSTEM-rest)",
    )
    parser.add_argument(
        "--horizon",
        type=_positive_int,
        default=None,
        metavar="STEPS",
        help="steps of the held-out comparison (default: 1 s)",
    )
    parser.add_argument(
        "--landscape-horizon",
        type=_positive_int,
        default=None,
        metavar="STEPS",
        help="steps of the landscapes (default: 0.4 s for the pendulum and cart-pole, 2 s for "
        "the double pendulum, as the RL rewards)",
    )
    parser.add_argument(
        "--grid",
        type=_positive_int,
        default=None,
        metavar="N",
        help="points per landscape axis (default 61; 41 for the double pendulum's six planes)",
    )
    parser.add_argument(
        "--n-test", type=_positive_int, default=2000, metavar="N", help="held-out states (2000)"
    )
    parser.add_argument(
        "--sizes",
        default=None,
        metavar="F,F,...",
        help="learning-curve fractions of the training episodes (default 1/16,1/8,1/4,1/2,1)",
    )
    parser.add_argument(
        "--neighbor-factors",
        default=None,
        metavar="F,F,...",
        help="neighbour counts as multiples of the fit dimension (default 1.25,1.5,2,3,4)",
    )
    parser.add_argument("--seed", type=_nonnegative_int, default=0, help="split seed (0)")
    _add_fit_check_arguments(parser)
    parser.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.set_defaults(run=_run_compare)


def _fractions(text: str | None, what: str) -> tuple[float, ...] | None:
    if text is None:
        return None

    def number(token: str) -> float:
        head, slash, tail = token.partition("/")
        if slash and "pi" not in token:  # a plain fraction such as 1/16
            return parse_number(head) / parse_number(tail)
        return parse_number(token)

    try:
        values = tuple(number(v) for v in text.split(","))
    except (ValueError, ZeroDivisionError) as exc:
        raise UsageError(f"{what}: {exc}") from None
    if not values or any(v <= 0 for v in values):
        raise UsageError(f"{what}: give positive numbers separated by commas, got {text!r}")
    return values


def _compare_command(args: argparse.Namespace, dataset: str) -> str:
    """The canonical command line that regenerates a report."""
    import shlex

    parts = ["lyapest", "compare", "--system", args.system, "--dataset", dataset]
    for option, value in (
        ("--horizon", args.horizon),
        ("--landscape-horizon", args.landscape_horizon),
        ("--grid", args.grid),
        ("--n-test", None if args.n_test == 2000 else args.n_test),
        ("--sizes", args.sizes),
        ("--neighbor-factors", args.neighbor_factors),
        ("--seed", args.seed or None),
        (
            "--check-coordinates",
            None if args.check_coordinates == "raise" else args.check_coordinates,
        ),
        ("--actions", None if args.actions == "auto" else args.actions),
    ):
        if value is not None:
            parts += [option, str(value)]
    for text in args.param:
        parts += ["--param", text]
    parts += ["--out", str(args.out)]
    return shlex.join(parts)


def _run_compare(args: argparse.Namespace) -> int:
    from lyapest import datasets as builtin
    from lyapest.compare import compare, robot_names, write_report

    sizes = _fractions(args.sizes, "--sizes")
    factors = _fractions(args.neighbor_factors, "--neighbor-factors")
    if sizes is not None and any(v > 1 for v in sizes):
        raise UsageError(f"--sizes: fractions must be at most 1, got {args.sizes!r}")
    imported = ":" in args.system
    if imported and args.dataset is None:
        raise UsageError(
            f"--dataset: give the recording to compare with {args.system} (a .npz or .csv "
            "file); only the built-in robots have a default dataset"
        )
    if args.dataset is None and args.system not in robot_names():
        raise UsageError(
            f"--dataset: {args.system} has no built-in recording; give a .npz or .csv file"
        )
    spec = args.dataset or f"{args.system}-rest"
    ds, info, kind = _load_dataset(spec, "--dataset", None if imported else args.system)
    info["content_sha256"] = builtin.content_digest(ds)
    system = _make_system(args, {"dt": ds.dt, "substeps": max(1, round(ds.dt / 0.01))})
    if args.out is None:
        args.out = Path(f"compare-{info['name']}")
    from lyapest.atomic import check_writable

    check_writable(args.out, folder=True)  # before the comparison, which takes minutes
    progress = None if args.quiet else (lambda line: print(f"  {line}", file=sys.stderr))
    start = time.perf_counter()
    result = compare(
        system,
        ds,
        horizon=args.horizon,
        landscape_horizon=args.landscape_horizon,
        grid=args.grid,
        n_test=args.n_test,
        **({} if sizes is None else {"learning_fractions": sizes}),
        **({} if factors is None else {"neighbor_factors": factors}),
        dataset_kind=kind,
        dataset_info=info,
        seed=args.seed,
        progress=progress,
        **({"estimator_params": params} if (params := _fit_check_params(args)) else {}),
    )
    earlier = _existing_files(args.out)
    written = write_report(result, args.out, command=_compare_command(args, args.dataset or spec))
    m = result.metrics
    rho = m["suple_spearman"]  # None (JSON null) where no held-out state is covered
    rho_text = "n/a" if rho is None or not np.isfinite(rho) else f"{rho:.4f}"
    print(
        f"{system.name} / {info['name']}: {m['dataset']['n_train_transitions']:,} training "
        f"transitions, SuPLE Spearman {rho_text} (covered held-out states, "
        f"{m['held_out']['horizon_seconds']:g} s), in {time.perf_counter() - start:.0f} s"
    )
    for target in m["targets"]:
        status = "n/a" if target["passed"] is None else "met" if target["passed"] else "MISSED"
        print(f"  {status:6} {target['description']}")
    for path_written in written:
        replaced = " (replaced an earlier one)" if Path(path_written) in earlier else ""
        print(f"wrote {path_written}{replaced}")
    return 0
