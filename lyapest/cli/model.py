"""``lyapest spectrum`` and ``lyapest landscape``: spectra and landscapes of a system."""

from __future__ import annotations

import argparse
import concurrent.futures
import math
import multiprocessing
import os
import time
from collections.abc import Sequence
from pathlib import Path

from lyapest.atomic import check_writable
from lyapest.cli.arguments import (
    _add_fit_check_arguments,
    _add_progress_argument,
    _add_system_arguments,
    _assignments,
    _existing_files,
    _fit_check_params,
    _format_state,
    _load_dataset,
    _log_base,
    _make_system,
    _nonnegative_int,
    _pairs,
    _positive_int,
    _progress,
    _with_defaults,
)
from lyapest.cli_support import UsageError
from lyapest.grid import (
    data_ranges,
    data_reference_state,
    default_horizon,
    parse_grid,
    parse_number,
)
from lyapest.landscape import (
    Landscape,
    _rate_unit,
    compute_landscape,
    data_estimator_params,
    pairwise_landscapes,
)
from lyapest.model import global_spectrum
from lyapest.predictors import PREDICTORS
from lyapest.sample import SampleLyapunov

#: Published spectra (natural log per unit time, per iteration for maps) of
#: the benchmark systems at their default parameters: Lorenz (10, 28, 8/3),
#: Rössler (0.2, 0.2, 5.7) and Hénon (1.4, 0.3) from Sprott, *Chaos and
#: Time-Series Analysis* (2003), the logistic map at r = 4 exactly ln 2.
LITERATURE_SPECTRA: dict[str, tuple[float, ...]] = {
    "lorenz": (0.9056, 0.0, -14.5723),
    "rossler": (0.0714, 0.0, -5.3943),
    "henon": (0.41922, -1.62319),
    "logistic": (math.log(2.0),),
}


# -- lyapest spectrum ---------------------------------------------------------------
def _add_spectrum(subparsers) -> None:
    parser = subparsers.add_parser(
        "spectrum",
        help="global Lyapunov spectrum of a system",
        description=(
            "Long-run Lyapunov spectrum along a trajectory of the system's exact tangent "
            "map, next to the literature value where one is known."
        ),
    )
    _add_system_arguments(parser)
    parser.add_argument(
        "--steps", type=_positive_int, default=100_000, help="steps accumulated (default 100000)"
    )
    parser.add_argument(
        "--transient",
        type=_nonnegative_int,
        default=1000,
        help="steps discarded first (default 1000)",
    )
    parser.add_argument(
        "--base", type=_log_base, default=None, help="logarithm base (2: bits; default e)"
    )
    parser.add_argument(
        "--x0", default=None, metavar="V1,V2,...", help="start state (default: a typical state)"
    )
    parser.add_argument(
        "--plot", type=Path, default=None, metavar="FILE.png", help="save a convergence plot"
    )
    _add_progress_argument(parser)
    parser.set_defaults(run=_run_spectrum)


def _run_spectrum(args: argparse.Namespace) -> int:
    system = _make_system(args)
    x0 = None
    if args.x0 is not None:
        try:
            x0 = [parse_number(v) for v in args.x0.split(",")]
        except ValueError as exc:
            raise UsageError(f"--x0: {exc}") from None
    if args.plot is not None:
        check_writable(args.plot)
    start = time.perf_counter()
    result = global_spectrum(
        system, x0, args.steps, args.transient, base=args.base, progress=_progress(args)
    )
    elapsed = time.perf_counter() - start

    reference = LITERATURE_SPECTRA.get(system.name) if _with_defaults(system) else None
    if reference is not None and args.base is not None:
        reference = tuple(r / math.log(args.base) for r in reference)
    unit = _rate_unit(system, args.base)
    span = f" ({args.steps * system.dt:g} s)" if system.is_flow else ""
    print(
        f"{system.name}: global Lyapunov spectrum over {args.steps} steps{span} after "
        f"{args.transient} transient steps, in {unit} ({elapsed:.1f} s)"
    )
    print(f"{'':10}{'estimate':>12}" + (f"{'literature':>14}" if reference else ""))
    for k, value in enumerate(result.exponents):
        row = f"lambda_{k + 1:<3}{value:12.5f}"
        if reference:
            row += f"{reference[k]:14.5f}"
        print(row)
    print(f"{'sum':10}{result.exponents.sum():12.5f}")
    if args.plot is not None:
        from lyapest.plotting import plot_convergence, save_figure

        fig = plot_convergence(
            result,
            reference,
            time_label="time (s)" if system.is_flow else "iterations",
            title=f"{system.name}: running estimate of the global spectrum",
        )
        save_figure(fig, args.plot)
        print(f"wrote {args.plot}")
    return 0


# -- lyapest landscape ----------------------------------------------------------------
def _add_landscape(subparsers) -> None:
    parser = subparsers.add_parser(
        "landscape",
        help="SuPLE and MaxLE landscapes over a grid of states",
        description=(
            "Truncated spectra over a grid, from the model or (--dataset) from recorded "
            "data: the full grid for a system with up to two coordinates, the pairwise "
            "planes through the base state (upright) for larger ones. Saves the "
            "landscapes (.npz) and their figures (.png) in DIR."
        ),
    )
    _add_system_arguments(parser)
    parser.add_argument(
        "--grid",
        default="41",
        metavar="SPEC",
        help=(
            "N points per coordinate over the default ranges, or "
            "'NAME=LO:HI:N,...' such as 'theta=-pi:pi:101,theta_dot=-8:8:81' (default 41)"
        ),
    )
    parser.add_argument(
        "--horizon",
        type=_positive_int,
        default=None,
        metavar="STEPS",
        help="steps per truncated spectrum (default: 0.4 s for the pendulum and "
        "cart-pole, 2 s for the double pendulum)",
    )
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="N",
        help="processes to compute chunks in (default 1: this process)",
    )
    parser.add_argument(
        "--full",
        action="store_true",
        help="compute the full grid instead of the pairwise planes (the size grows as N^n)",
    )
    parser.add_argument(
        "--at",
        default=None,
        metavar="NAME=VALUE,...",
        help="values of the fixed coordinates (default: upright)",
    )
    parser.add_argument("--base", type=_log_base, default=None, help="logarithm base (2: bits)")
    parser.add_argument(
        "--dataset",
        default=None,
        metavar="PATH|NAME",
        help="estimate the spectra from this recording (a .npz/.csv file or a built-in "
        "dataset such as pendulum-random) with SampleLyapunov instead of the model; "
        "give --param dt=... if it was not recorded at the system's dt",
    )
    _add_fit_check_arguments(parser)  # only with --dataset
    parser.add_argument(
        "--predictor",
        choices=PREDICTORS,
        default="blend",
        help="with --dataset: the local maps fitted at the recorded samples and blended at "
        "each state (blend, default: as data_landscape; 3x faster on the double pendulum, as "
        "accurate), the local fits at a lattice's nodes interpolated (lattice: faster again), "
        "or a local fit at every state and step (local_fit); docs/performance.md",
    )
    parser.add_argument(
        "--chunk-size",
        type=_positive_int,
        default=None,
        help="states per chunk (default 8192, smaller with --workers so that every "
        "worker gets several chunks)",
    )
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show a progress bar (default: when stderr is a terminal)",
    )
    parser.set_defaults(run=_run_landscape)


#: glibc malloc settings for the landscape workers. Each RK4 stage allocates
#: arrays of ~0.5 MB, above glibc's default mmap threshold, so every one is a
#: fresh mmap whose pages fault in anew; raising the threshold lets malloc reuse
#: freed memory. Measured on the double pendulum: 27% more state-steps per
#: second (docs/performance.md). Only the worker processes see these (glibc
#: reads them at start-up); a value the user set is kept.
WORKER_MALLOC_ENV = {
    "MALLOC_MMAP_THRESHOLD_": str(2**30),
    "MALLOC_TRIM_THRESHOLD_": str(2**30),
    "MALLOC_TOP_PAD_": str(2**27),
}


def _process_pool(workers: int) -> concurrent.futures.Executor | None:
    if workers == 1:
        return None
    # Workers are spawned lazily and inherit the environment at that moment.
    for key, value in WORKER_MALLOC_ENV.items():
        os.environ.setdefault(key, value)
    # "spawn" rather than fork: forking a process that already runs threads
    # (a progress bar's monitor, BLAS) can deadlock, and Python warns about it.
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn")
    )


def _default_chunk_size(n_states: int, workers: int) -> int:
    """8192 states in one process; with a pool, about four chunks per worker.

    Several chunks per worker even out their finishing times; below about a
    thousand states a chunk, the engine's per-step overhead starts to show.
    """
    if workers == 1:
        return 8192
    return int(min(8192, max(1024, math.ceil(n_states / (4 * workers)))))


def _run_landscape(args: argparse.Namespace) -> int:
    system = _make_system(args)
    check_writable(args.out, folder=True)
    dataset = None if args.dataset is None else _matching_dataset(args, system)
    # On data, ranges and the base state the system's facts do not give come from the data.
    base_state = (
        system.reference_state if dataset is None else data_reference_state(system, dataset.states)
    )
    ranges = None if dataset is None else data_ranges(system, dataset.states)
    at = _assignments(args.at, "--at")
    for name, value in at.items():
        if name not in system.state_names:
            raise UsageError(
                f"--at names {name!r}, not a coordinate of {system.name} "
                f"(coordinates: {', '.join(system.state_names)})"
            )
        base_state[system.state_names.index(name)] = value
    try:
        grid = parse_grid(args.grid, system, base_state=base_state, ranges=ranges)
    except ValueError as exc:
        raise UsageError(f"--grid: {exc}") from None
    try:
        horizon = args.horizon or default_horizon(system)
    except ValueError:
        raise UsageError(
            f"--horizon: {system.name} has no default horizon; give one in steps of "
            f"dt={system.dt:g}"
        ) from None
    full = args.full or system.state_dim <= 2
    n_states = math.prod(grid[system.state_names[d]].size for d in range(system.state_dim))
    if not full:
        n_states = sum(grid[a].size * grid[b].size for a, b in _pairs(system.state_names))
    chunk_size = args.chunk_size or _default_chunk_size(n_states, args.workers)
    options = dict(at=base_state, chunk_size=chunk_size, progress=_progress(args))
    if args.dataset is None:
        options["base"] = args.base
    else:
        # data_landscape's estimator (degenerate fits counted, not warned; the rule's
        # neighbour count), with this command's options.
        options_given = {"base": args.base, "predictor": args.predictor, **_fit_check_params(args)}
        estimator = SampleLyapunov(**data_estimator_params(options_given, horizon))
        options["spectra"] = estimator.fit(dataset)

    start = time.perf_counter()
    executor = _process_pool(args.workers)
    try:
        if full:
            lands = [compute_landscape(system, grid, horizon, executor=executor, **options)]
        else:
            lands = pairwise_landscapes(system, grid, horizon, executor=executor, **options)
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    elapsed = time.perf_counter() - start
    n_states = sum(math.prod(land.shape) for land in lands)
    source = "" if args.dataset is None else f" from {args.dataset}"
    print(
        f"{system.name}{source}: {n_states:,} states, horizon {horizon} steps "
        f"({horizon * system.dt:g} s), in {elapsed:.1f} s"
    )
    # Files first: the summary below must not be able to stop them (a closed pipe).
    earlier = _existing_files(args.out)
    written = _write_landscapes(lands, args.out, full)
    _report_peaks(lands)
    for path in written:
        print(f"wrote {path}{' (replaced an earlier one)' if path in earlier else ''}")
    return 0


def _matching_dataset(args: argparse.Namespace, system):
    """``--dataset``, checked to be a recording of the system."""
    from lyapest.dataset import check_matches

    dataset, _, _ = _load_dataset(args.dataset, "--dataset", system.name)
    try:
        check_matches(system, dataset)
    except ValueError as exc:
        raise UsageError(f"--dataset: {exc}") from None
    return dataset


def _report_peaks(lands: Sequence[Landscape]) -> None:
    for land in lands:
        where = " / ".join(land.names)
        for field, label in (("suple", "SuPLE"), ("max_le", "MaxLE")):
            state, value = land.peak(field)
            print(
                f"  {where}: {label} peak {value:.4g} {land.unit} at "
                f"{_format_state(land.state_names, state)}"
            )


def _write_landscapes(lands: Sequence[Landscape], out: Path, full: bool) -> list[Path]:
    """Save every landscape and its figures in ``out``; returns the paths written."""
    from lyapest.plotting import plot_landscape, plot_planes, save_figure

    name = lands[0].system
    written: list[Path] = []
    if full:
        (land,) = lands
        suffix = "" if len(land.dims) <= 2 else "_full"
        path = out / f"{name}{suffix}.npz"
        land.save(path)
        written.append(path)
        if len(land.dims) <= 2:
            figures = {f: plot_landscape(land, f) for f in ("suple", "max_le")}
        else:
            # Show a full grid through its planes at the grid point nearest the base state.
            planes = [land.plane(a, b) for a, b in _pairs(land.names)]
            figures = {f: plot_planes(planes, f) for f in ("suple", "max_le")}
    else:
        for land in lands:
            path = out / f"{name}_{land.names[0]}-{land.names[1]}.npz"
            land.save(path)
            written.append(path)
        figures = {f: plot_planes(lands, f) for f in ("suple", "max_le")}
    for field, fig in figures.items():
        path = out / f"{name}_{field}{'' if full and len(lands[0].dims) <= 2 else '_planes'}.png"
        save_figure(fig, path)
        written.append(path)
    return written
