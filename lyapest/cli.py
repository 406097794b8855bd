"""The ``lyapest`` command line.

Usage::

    lyapest spectrum --system lorenz --steps 100000 [--transient 1000] [--base 2]
    lyapest landscape --system pendulum --grid 101 --horizon 40 --out DIR [--workers 2]

Errors in the input (an unknown system, a horizon that is not positive, a
grid spec that does not parse, ...) print one line, ``lyapest: error: ...``,
on stderr and exit with status 2 for a bad command line or 1 for anything
else the library refuses; no traceback. Output files appear whole or not at
all (each is written to a temporary file, then renamed into place).

Adding a subcommand
-------------------
Write a pair of functions, ``_add_<name>(subparsers)``, which builds the
subcommand's parser and sets ``run=_run_<name>`` as its default, and
``_run_<name>(args) -> int``; then append ``_add_<name>`` to
:data:`SUBCOMMANDS`. Raise :class:`UsageError` for a bad argument found after
parsing, ``ValueError`` for anything the library refuses.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import math
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from lyapest import systems
from lyapest._cli_support import OneLineParser, UsageError, run_command
from lyapest.landscape import (
    Landscape,
    _rate_unit,
    compute_landscape,
    default_horizon,
    pairwise_landscapes,
    parse_grid,
    parse_number,
    reference_state,
)
from lyapest.model import global_spectrum
from lyapest.systems.base import System

__all__ = ["main", "build_parser", "UsageError", "SUBCOMMANDS", "LITERATURE_SPECTRA"]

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

# Parameters that change how a spectrum is computed, not which system it is.
_NUMERICAL_PARAMS = {"dt", "substeps"}


# -- argument types ---------------------------------------------------------------
def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive whole number, got {value}")
    return value


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be zero or a positive whole number, got {value}")
    return value


def _log_base(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0 and value != 1):
        raise argparse.ArgumentTypeError(f"must be a positive number other than 1, got {text}")
    return value


def _system_name(text: str) -> str:
    key = text.strip().lower().replace("-", "_")
    if key not in systems.available():
        raise argparse.ArgumentTypeError(
            f"unknown system {text!r}; available: {', '.join(systems.available())}"
        )
    return key


def _assignments(text: str | None, what: str) -> dict[str, float]:
    """``"a=1,b=-pi/2"`` to ``{"a": 1.0, "b": -1.5708}``."""
    out: dict[str, float] = {}
    if not text:
        return out
    for item in text.split(","):
        name, sep, value = (s.strip() for s in item.partition("="))
        if not sep or not name:
            raise UsageError(f"{what} part {item.strip()!r} is not NAME=VALUE")
        try:
            out[name] = parse_number(value)
        except ValueError as exc:
            raise UsageError(f"{what} part {item.strip()!r}: {exc}") from None
    return out


def _add_system_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--system",
        required=True,
        type=_system_name,
        metavar="NAME",
        help=f"one of: {', '.join(systems.available())}",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the system, such as rho=28 or dt=0.005 (repeatable)",
    )


def _make_system(args: argparse.Namespace) -> System:
    params: dict[str, float | int] = {}
    for text in args.param:
        for name, value in _assignments(text, "--param").items():
            params[name] = int(value) if name == "substeps" and value.is_integer() else value
    try:
        return systems.get(args.system, **params)
    except ValueError as exc:
        raise UsageError(f"--param: {exc}") from None


def _with_defaults(system: System) -> bool:
    """Whether the system's physical parameters are the registered defaults."""
    default = type(system)()
    for f in dataclasses.fields(system):
        if f.name in _NUMERICAL_PARAMS:
            continue
        if not np.array_equal(
            np.asarray(getattr(system, f.name)), np.asarray(getattr(default, f.name))
        ):
            return False
    return True


def _format_state(names: Sequence[str], state: np.ndarray) -> str:
    return ", ".join(f"{n}={v:.4g}" for n, v in zip(names, state, strict=True))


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
    parser.set_defaults(run=_run_spectrum)


def _run_spectrum(args: argparse.Namespace) -> int:
    system = _make_system(args)
    x0 = None
    if args.x0 is not None:
        try:
            x0 = [parse_number(v) for v in args.x0.split(",")]
        except ValueError as exc:
            raise UsageError(f"--x0: {exc}") from None
    start = time.perf_counter()
    result = global_spectrum(system, x0, args.steps, args.transient, base=args.base)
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
            "Model-based truncated spectra over a grid: the full grid for a system with up "
            "to two coordinates, the pairwise planes through the base state (upright) for "
            "larger ones. Saves the landscapes (.npz) and their figures (.png) in DIR."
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
    base_state = reference_state(system)
    at = _assignments(args.at, "--at")
    for name, value in at.items():
        if name not in system.state_names:
            raise UsageError(
                f"--at names {name!r}, not a coordinate of {system.name} "
                f"(coordinates: {', '.join(system.state_names)})"
            )
        base_state[system.state_names.index(name)] = value
    try:
        grid = parse_grid(args.grid, system, base_state=base_state)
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
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    options = dict(at=base_state, base=args.base, chunk_size=chunk_size, progress=progress)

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
    print(
        f"{system.name}: {n_states:,} states, horizon {horizon} steps "
        f"({horizon * system.dt:g} s), in {elapsed:.1f} s"
    )
    # Files first: the summary below must not be able to stop them (a closed pipe).
    written = _write_landscapes(lands, args.out, full)
    _report_peaks(lands)
    for path in written:
        print(f"wrote {path}")
    return 0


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


def _pairs(names: Sequence[str]) -> list[tuple[str, str]]:
    return [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]


# -- entry point --------------------------------------------------------------------
#: Functions that add one subcommand each, in the order ``lyapest --help`` lists them.
# -- lyapest estimate -----------------------------------------------------------------
def _add_estimate(subparsers) -> None:
    parser = subparsers.add_parser(
        "estimate",
        help="Lyapunov spectrum of recorded data (no equations)",
        description=(
            "Fit local maps to a recorded dataset (.npz or .csv, see "
            "lyapest.TrajectoryDataset.save), print the global spectrum with its "
            "bootstrap interval and write the truncated spectrum at every recorded state."
        ),
    )
    parser.add_argument("data", type=Path, help="dataset file (.npz or .csv)")
    parser.add_argument(
        "--horizon", type=_positive_int, default=20, help="steps per truncated spectrum (20)"
    )
    parser.add_argument(
        "--neighbors", type=_positive_int, default=None, help="neighbours per local fit"
    )
    parser.add_argument(
        "--order",
        type=int,
        choices=(1, 2, 3),
        default=None,
        help="polynomial order of the local maps (default: from the dimension)",
    )
    parser.add_argument("--base", type=_log_base, default=None, help="logarithm base (2: bits)")
    parser.add_argument("--seed", type=int, default=0, help="bootstrap seed (0)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="SPECTRA.npz",
        help="write the per-state truncated spectra here",
    )
    parser.set_defaults(run=_run_estimate)


def _run_estimate(args: argparse.Namespace) -> int:
    from lyapest._atomic import atomic_path
    from lyapest.dataset import TrajectoryDataset
    from lyapest.sample import SampleLyapunov

    dataset = TrajectoryDataset.load(args.data)
    estimator = SampleLyapunov(
        n_neighbors=args.neighbors,
        horizon=args.horizon,
        order=args.order,
        base=args.base,
        random_state=args.seed,
    )
    start = time.perf_counter()
    estimator.fit(dataset)
    result = estimator.global_spectrum()
    elapsed = time.perf_counter() - start
    unit = "bits" if args.base == 2 else "nats" if args.base is None else f"log{args.base:g}"
    print(
        f"{args.data}: {dataset.n_samples} samples in {dataset.n_episodes} episodes, "
        f"dt={dataset.dt:g}; order-{estimator.order_} local maps ({elapsed:.1f} s)"
    )
    print(f"global spectrum ({unit} per unit time), {result.confidence:.0%} bootstrap interval:")
    for k, (value, lo, hi) in enumerate(
        zip(result.exponents, result.ci_low, result.ci_high, strict=True)
    ):
        print(f"lambda_{k + 1:<3}{value:12.5f}   [{lo:.5f}, {hi:.5f}]")
    if result.degenerate_fraction > 0:
        print(f"warning: {result.degenerate_fraction:.1%} of the local fits were degenerate")
    if args.out is not None:
        along = estimator.spectra_along(dataset)
        with atomic_path(args.out) as tmp:
            np.savez(
                tmp,
                spectra=along.spectra,
                valid=along.valid,
                degenerate=along.degenerate,
                states=dataset.states,
                horizon=along.horizon,
                dt=along.dt,
                global_exponents=result.exponents,
                ci_low=result.ci_low,
                ci_high=result.ci_high,
            )
        print(f"wrote {args.out} ({int(along.valid.sum())} states with a full horizon)")
    return 0


# -- lyapest compare ------------------------------------------------------------------
def _add_compare(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="spectra from data against the model's, with a report",
        description=(
            "Fit SampleLyapunov on a recorded dataset of a robot (pendulum, cartpole, "
            "double_pendulum) and compare its truncated spectra with the exact, model-based "
            "ones at held-out recorded states and over landscape grids. Writes metrics.json, "
            "report.md, a self-contained report.html and PNG figures into DIR."
        ),
    )
    _add_system_arguments(parser)
    parser.add_argument(
        "--dataset",
        default=None,
        metavar="PATH|NAME",
        help="a .npz/.csv dataset, or a built-in one such as pendulum-random "
        "(datasets/README.md; default: SYSTEM-rest)",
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
    from lyapest.dataset import TrajectoryDataset

    robots = robot_names()
    if args.system not in robots:
        raise UsageError(f"--system: compare supports {', '.join(robots)}, not {args.system!r}")
    sizes = _fractions(args.sizes, "--sizes")
    factors = _fractions(args.neighbor_factors, "--neighbor-factors")
    if sizes is not None and any(v > 1 for v in sizes):
        raise UsageError(f"--sizes: fractions must be at most 1, got {args.sizes!r}")
    spec = args.dataset or f"{args.system}-rest"
    info: dict = {}
    kind = None
    path = Path(spec)
    if path.is_file():
        ds = TrajectoryDataset.load(path)
        info = {"name": path.stem, "path": str(path), "sha256": builtin.file_digest(path)}
        kind = _recorded_kind(path)
    elif spec.strip().lower().replace("double-pendulum", "double_pendulum") in builtin.BUILTIN:
        entry = builtin.BUILTIN[spec.strip().lower().replace("double-pendulum", "double_pendulum")]
        ds = builtin.load_builtin(entry.name)
        if entry.recipe.system != args.system:
            raise UsageError(
                f"--dataset {entry.name} is a recording of {entry.recipe.system}, not "
                f"{args.system}"
            )
        path = builtin.builtin_path(entry.name)
        info = {
            "name": entry.name,
            "path": f"datasets/{entry.filename}",
            "sha256": entry.sha256,
            "recipe": entry.recipe.describe(),
        }
        kind = entry.recipe.start
    else:
        raise ValueError(
            f"--dataset {spec!r}: no such file, and not a built-in dataset (built-in: "
            f"{', '.join(builtin.builtin_names())})"
        )
    info["content_sha256"] = builtin.content_digest(ds)
    params: dict[str, float | int] = {"dt": ds.dt, "substeps": max(1, round(ds.dt / 0.01))}
    for text in args.param:
        for name, value in _assignments(text, "--param").items():
            params[name] = int(value) if name == "substeps" and value.is_integer() else value
    try:
        system = systems.get(args.system, **params)
    except ValueError as exc:
        raise UsageError(f"--param: {exc}") from None
    if args.out is None:
        args.out = Path(f"compare-{info['name']}")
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
    )
    written = write_report(result, args.out, command=_compare_command(args, args.dataset or spec))
    m = result.metrics
    print(
        f"{system.name} / {info['name']}: {m['dataset']['n_train_transitions']:,} training "
        f"transitions, SuPLE Spearman {m['suple_spearman']:.4f} (covered held-out states, "
        f"{m['held_out']['horizon_seconds']:g} s), in {time.perf_counter() - start:.0f} s"
    )
    for target in m["targets"]:
        status = "n/a" if target["passed"] is None else "met" if target["passed"] else "MISSED"
        print(f"  {status:6} {target['description']}")
    for path_written in written:
        print(f"wrote {path_written}")
    return 0


def _recorded_kind(path: Path) -> str | None:
    """``"rest"``/``"random"`` from a built-in-style file's provenance, else None."""
    import json

    if path.suffix.lower() != ".npz":
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if "meta" not in data.files:
                return None
            return json.loads(str(data["meta"])).get("recipe", {}).get("start")
    except (OSError, ValueError, KeyError, AttributeError):
        return None


SUBCOMMANDS: list[Callable] = [_add_spectrum, _add_landscape, _add_estimate]
SUBCOMMANDS.append(_add_compare)


def build_parser() -> argparse.ArgumentParser:
    """The ``lyapest`` parser with every subcommand in :data:`SUBCOMMANDS`."""
    parser = OneLineParser(
        prog="lyapest",
        description="Lyapunov spectra from models and data; SuPLE landscapes.",
    )
    from lyapest import __version__

    parser.add_argument("--version", action="version", version=f"lyapest {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``lyapest`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 on success, 2 for a bad command line, 1 when the
        library refuses the input, 130 when interrupted.
    """
    return run_command(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
