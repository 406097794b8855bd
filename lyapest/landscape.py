r"""Landscapes: truncated spectra, SuPLE and MaxLE over grids of states, from any estimator.

A landscape is the truncated spectrum ``Λ(s)`` evaluated at every state of a
rectangular grid, with the coordinates that do not vary held at a base state
(by default the system's upright equilibrium). For the pendulum this is the
paper's θ–θ̇ picture; for a 4-D system the six pairwise planes through
upright are its Figure 3 [1]_.

The spectra come from an estimator (:mod:`lyapest.estimator`): the model by
default (:class:`~lyapest.estimator.ModelEstimator`, i.e.
:func:`lyapest.model_spectrum`), or any fitted one passed as ``spectra=``,
such as :class:`lyapest.SampleLyapunov` for a landscape from recorded data.
Grids are described as in :mod:`lyapest.grid` (``"101"``,
``"theta=-pi:pi:101,theta_dot=-8:8:81"``, or a mapping of axes).

Large grids are cut into chunks of states. Each chunk is one call of the
estimator's ``spectrum``; chunks run in this process by default, or through
any :class:`concurrent.futures.Executor` (processes, a Dask ``distributed``
client's executor), and :func:`landscape_dask` exposes the same computation
as a lazy ``dask.array``. The result type, :class:`~lyapest.landscape_result.Landscape`
(grid, spectra, planes, peaks, npz file), is in :mod:`lyapest.landscape_result`.

References
----------
.. [1] P. Nguyen, D. Polani, S. Tiomkin, "SuPLE: Robot Learning with Lyapunov
   Rewards".

Examples
--------
>>> from lyapest import systems
>>> from lyapest.landscape import compute_landscape
>>> land = compute_landscape(systems.get("pendulum"), "21", horizon=40)
>>> land.shape
(21, 21)
>>> state, value = land.peak()
>>> state.round(4).tolist()   # the upright equilibrium
[3.1416, 0.0]
"""

from __future__ import annotations

import concurrent.futures
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lyapest.dataset import TrajectoryDataset, check_matches
from lyapest.estimator import SpectrumDiagnostics, SpectrumEstimator, as_estimator
from lyapest.grid import (
    DEFAULT_POINTS,
    _as_system,
    data_ranges,
    data_reference_state,
    default_horizon,
    grid_states,
    parse_grid,
    parse_number,
    reference_state,
    resolve_at,
    resolve_grid,
    resolve_vary,
)
from lyapest.landscape_result import Landscape, jsonable
from lyapest.progress import progress_bar
from lyapest.spectrum import max_le, suple
from lyapest.systems.base import System
from lyapest.systems.recorded import RecordedSpace
from lyapest.validation import positive_int

__all__ = [
    "DEFAULT_POINTS",
    "Landscape",
    "parse_grid",
    "parse_number",
    "resolve_grid",
    "reference_state",
    "default_horizon",
    "compute_landscape",
    "pairwise_landscapes",
    "data_landscape",
    "data_estimator_params",
    "landscape_dask",
]

# Refuse grids whose spectra alone would need gigabytes, with a message that
# says how to proceed, rather than failing later with a MemoryError.
_MAX_STATES = 20_000_000


def _rate_unit(system: System, base: float | None) -> str:
    log = "nat" if base is None else "bit" if base == 2 else f"log{base:g}"
    return f"{log}/s" if system.is_flow else f"{log}/step"


# -- computation -----------------------------------------------------------------
def _spectra_chunk(estimator, base_state, dims, axes, lo, hi, horizon, action, diagnostics):
    """One chunk of a landscape; module level so that process pools can pickle it."""
    states = grid_states(base_state, dims, axes, lo, hi)
    return estimator.spectrum(states, action, horizon, return_diagnostics=diagnostics)


@dataclass(frozen=True)
class _Job:
    """A validated landscape request (shared by the eager and the Dask paths)."""

    system: System
    dims: tuple[int, ...]
    axes: tuple[np.ndarray, ...]
    base_state: np.ndarray
    horizon: int
    action: np.ndarray
    estimator: SpectrumEstimator
    # What the estimator is asked for: None where the caller gave no action, so that
    # an estimator with its own default (discrete recorded actions) applies it.
    query_action: np.ndarray | None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)

    def result(self, spectra: np.ndarray) -> Landscape:
        base = self.estimator.base
        return Landscape(
            system=self.system.name,
            parameters=jsonable(self.system.parameters),
            state_names=tuple(self.system.state_names),
            dims=self.dims,
            axes=self.axes,
            base_state=self.base_state,
            spectra=spectra,
            horizon=self.horizon,
            dt=float(self.system.dt),
            base=base,
            action=self.action,
            unit=_rate_unit(self.system, base),
        )


def _make_job(system, grid, horizon, vary, at, action, base, max_states, spectra) -> _Job:
    system = _as_system(system)
    horizon = default_horizon(system) if horizon is None else positive_int(horizon, "horizon")
    base_state = resolve_at(system, at)
    axes_all = resolve_grid(grid, system, base_state=base_state)
    dims = resolve_vary(system, vary)
    axes = tuple(axes_all[system.state_names[d]] for d in dims)
    n_states = math.prod(a.size for a in axes)
    if n_states > max_states:
        gib = n_states * system.state_dim * 8 / 2**30
        raise ValueError(
            f"the grid has {n_states:,} states ({gib:.1f} GiB of spectra), more than "
            f"max_states={max_states:,}: use fewer points, fewer varied coordinates "
            "(pairwise planes), or raise max_states"
        )
    if action is None:
        action_arr = np.zeros(system.action_dim)
    else:
        action_arr = np.atleast_1d(np.asarray(action, dtype=float))
        if action_arr.shape != (system.action_dim,) or not np.all(np.isfinite(action_arr)):
            raise ValueError(
                f"action must be a finite constant of shape ({system.action_dim},), "
                f"got shape {np.shape(action)}"
            )
    estimator = as_estimator(system, spectra, base=base)
    query = None if action is None else action_arr
    return _Job(system, dims, axes, base_state, horizon, action_arr, estimator, query)


def _run_jobs(jobs: Sequence[_Job], chunk_size, executor, update, diagnostics: bool):
    """Spectra (and diagnostics) for every job; with an executor, all chunks are queued at once.

    Queuing the chunks of every job together (rather than job by job) keeps all
    workers busy when each job, such as one plane of a 4-D system, is smaller
    than the pool.
    """
    outs = [np.empty((math.prod(job.shape), job.system.state_dim)) for job in jobs]
    diags: list[dict[int, SpectrumDiagnostics]] = [{} for _ in jobs]
    tasks = [
        (k, lo, min(lo + chunk_size, out.shape[0]))
        for k, out in enumerate(outs)
        for lo in range(0, out.shape[0], chunk_size)
    ]

    def chunk_args(k, lo, hi):
        job = jobs[k]
        grid = (job.estimator, job.base_state, job.dims, job.axes)
        return (*grid, lo, hi, job.horizon, job.query_action, diagnostics)

    def store(k, lo, hi, value):
        if diagnostics:
            value, diags[k][lo] = value
        outs[k][lo:hi] = value
        update(hi - lo)

    if executor is None:
        for k, lo, hi in tasks:
            store(k, lo, hi, _spectra_chunk(*chunk_args(k, lo, hi)))
    else:
        futures = {executor.submit(_spectra_chunk, *chunk_args(*t)): t for t in tasks}
        try:
            for future in concurrent.futures.as_completed(futures):
                store(*futures[future], future.result())
        finally:
            # After an error (or Ctrl-C) do not leave the rest of the grid queued.
            for future in futures:
                future.cancel()
    spectra = [
        out.reshape(*job.shape, job.system.state_dim) for job, out in zip(jobs, outs, strict=True)
    ]
    if not diagnostics:
        return spectra, None
    joined = [
        SpectrumDiagnostics.concatenate([d[lo] for lo in sorted(d)]).reshape(job.shape)
        for job, d in zip(jobs, diags, strict=True)
    ]
    return spectra, joined


def _evaluate(jobs, chunk_size, executor, progress, desc: str, diagnostics: bool) -> list:
    """Landscapes (or ``(Landscape, SpectrumDiagnostics)`` pairs) of jobs, with progress."""
    chunk_size = positive_int(chunk_size, "chunk_size")
    total = sum(math.prod(j.shape) for j in jobs)
    update, close = progress_bar(progress, total, desc=desc, smoothing=0.1)
    try:
        values, diags = _run_jobs(jobs, chunk_size, executor, update, diagnostics)
    finally:
        close()
    lands = [job.result(v) for job, v in zip(jobs, values, strict=True)]
    return list(zip(lands, diags, strict=True)) if diagnostics else lands


def compute_landscape(
    system: System | str,
    grid: str | int | Mapping = DEFAULT_POINTS,
    horizon: int | None = None,
    *,
    vary: Sequence[str | int] | None = None,
    at=None,
    action=None,
    base: float | None = None,
    chunk_size: int = 8192,
    executor: concurrent.futures.Executor | None = None,
    progress: bool | Callable[[int], None] = False,
    max_states: int = _MAX_STATES,
    spectra: SpectrumEstimator | None = None,
    return_diagnostics: bool = False,
):
    """Truncated spectra over a grid of states, from the model or any fitted estimator.

    Parameters
    ----------
    system : System or str
        A system, or a registered name (:func:`lyapest.systems.get`).
    grid : str, int or mapping, default=41
        Axes for every coordinate (:func:`resolve_grid`); only those in
        ``vary`` are used.
    horizon : int, optional
        Steps per truncated spectrum; default :func:`default_horizon`.
    vary : sequence of str or int, optional
        Coordinates to vary (names or indices); default all of them, the full
        grid. The others are held at ``at``.
    at : array_like of shape (n,) or mapping of str to float, optional
        The base state; default :func:`reference_state` (upright). A mapping
        changes only the coordinates it names.
    action : array_like of shape (m,), optional
        Constant action during every horizon; default zero.
    base : float, optional
        Logarithm base of the model's exponents (``2``: bits, as in the
        paper); an estimator given as ``spectra`` brings its own.
    chunk_size : int, default=8192
        States per chunk: the unit of work, of progress and of parallelism.
    executor : concurrent.futures.Executor, optional
        Runs the chunks (e.g. a ``ProcessPoolExecutor``); default: one after
        another in this process. The system (and the estimator) must pickle
        for process pools.
    progress : bool or callable, default=False
        A tqdm bar over states, or ``progress(n_done)`` after each chunk.
    max_states : int, default=20_000_000
        Refuse larger grids (about 0.6 GiB of 4-D spectra) with a ValueError.
    spectra : SpectrumEstimator, optional
        A fitted estimator (:mod:`lyapest.estimator`) whose ``spectrum``
        fills the grid, e.g. :class:`lyapest.SampleLyapunov` fitted to a
        recording of ``system``; default the model,
        :class:`~lyapest.estimator.ModelEstimator`. The system then gives
        the coordinates, ``dt``, default ranges and base state.
    return_diagnostics : bool, default=False
        Also return the estimator's :class:`~lyapest.estimator.SpectrumDiagnostics`,
        with the grid's shape for the batch axis.

    Returns
    -------
    Landscape, or (Landscape, SpectrumDiagnostics) with ``return_diagnostics``

    Raises
    ------
    ValueError
        For a bad grid, horizon, ``vary``, ``at``, action or base, a grid
        above ``max_states``, or an estimator fitted with another ``dt``.

    Examples
    --------
    >>> from lyapest import SampleLyapunov, record, systems
    >>> pend = systems.get("pendulum", dt=0.05, substeps=5)
    >>> rng = np.random.default_rng(0)
    >>> starts = np.column_stack([rng.uniform(-np.pi, np.pi, 60), rng.uniform(-6, 6, 60)])
    >>> data = record(pend, starts, 100)
    >>> est = SampleLyapunov(horizon=8).fit(data)
    >>> land = compute_landscape(pend, 9, 8, spectra=est)
    >>> model = compute_landscape(pend, 9, 8)
    >>> bool(np.corrcoef(land.suple.ravel(), model.suple.ravel())[0, 1] > 0.9)
    True
    """
    job = _make_job(system, grid, horizon, vary, at, action, base, max_states, spectra)
    (out,) = _evaluate([job], chunk_size, executor, progress, job.system.name, return_diagnostics)
    return out


def pairwise_landscapes(
    system: System | str,
    grid: str | int | Mapping = DEFAULT_POINTS,
    horizon: int | None = None,
    *,
    at=None,
    action=None,
    base: float | None = None,
    chunk_size: int = 8192,
    executor: concurrent.futures.Executor | None = None,
    progress: bool | Callable[[int], None] = False,
    spectra: SpectrumEstimator | None = None,
    return_diagnostics: bool = False,
):
    """The 2-D landscapes on every pair of coordinates through the base state.

    For a 4-D system these are the six planes of the paper's Figure 3, the
    other two coordinates at upright. Arguments as for
    :func:`compute_landscape`.

    Returns
    -------
    list of Landscape
        One per pair ``(i, j)``, ``i < j``, in the order
        ``itertools.combinations(range(n), 2)``: for ``(a, b, c, d)`` that is
        ab, ac, ad, bc, bd, cd. With ``return_diagnostics``, a list of
        ``(Landscape, SpectrumDiagnostics)`` pairs.
    """
    system = _as_system(system)
    if system.state_dim < 2:
        raise ValueError(f"{system.name} has {system.state_dim} coordinate: no planes to draw")
    jobs = [
        _make_job(system, grid, horizon, pair, at, action, base, _MAX_STATES, spectra)
        for pair in itertools.combinations(range(system.state_dim), 2)
    ]
    return _evaluate(
        jobs, chunk_size, executor, progress, f"{system.name} planes", return_diagnostics
    )


def data_estimator_params(params: Mapping | None, horizon: int) -> dict:
    """Parameters of the :class:`lyapest.SampleLyapunov` behind a dataset landscape.

    :func:`data_landscape`'s default estimator, ``lyapest landscape
    --dataset``'s, and the rewards' (``rl.landscape_cache``). ``params``
    override every default but ``horizon``.

    ``on_degenerate="ignore"`` unless given: grid states far from the data
    give degenerate local fits by design, and would otherwise warn on every
    chunk. ``predictor="blend"`` unless given: the local maps fitted once at
    the recorded samples and blended at the grid states, a landscape at a
    third to a quarter of the per-state local fit's cost with the same or
    better SuPLE accuracy (docs/performance.md, issue 13); as a resolved
    parameter it is in the cache key, so a landscape cached with the local fit
    is never read as the blend's. ``n_neighbors=None`` unless given: the
    rule's count, one fit per landscape or refit (``"auto"``, SampleLyapunov's
    default, tunes the global ``lambda_1`` at two global spectra or more per
    fit). ``horizon`` is always the landscape's.
    """
    return {
        "on_degenerate": "ignore",
        "predictor": "blend",
        "n_neighbors": None,
        **dict(params or {}),
        "horizon": horizon,
    }


def data_landscape(
    dataset: TrajectoryDataset,
    grid: str | int | Mapping = DEFAULT_POINTS,
    horizon: int | None = None,
    *,
    spectra: SpectrumEstimator | None = None,
    system: System | str | None = None,
    vary: Sequence[str | int] | None = None,
    at=None,
    action=None,
    chunk_size: int = 8192,
    executor: concurrent.futures.Executor | None = None,
    progress: bool | Callable[[int], None] = False,
    return_diagnostics: bool = False,
    label: str = "data",
):
    """A landscape of recorded data, with or without a model system.

    The grid lies over the data: periodic coordinates span one period, the
    others the system's default ranges or, where it has none (or there is no
    system), the recorded extent (:func:`lyapest.grid.data_ranges`); the base
    state is the system's upright or typical state, else the data's middle
    (:func:`lyapest.grid.data_reference_state`). The spectra come from a
    fitted estimator. Then :func:`compute_landscape` does the work, as for a
    model landscape.

    Parameters
    ----------
    dataset : TrajectoryDataset
        The recording: coordinate names, periods, ``dt`` and the extent of the grid.
    grid : str, int or mapping, default=41
        As for :func:`compute_landscape`; ranges not given default as above.
    horizon : int, optional
        Steps per truncated spectrum; default the system's default horizon, else
        the estimator's ``horizon``.
    spectra : SpectrumEstimator, optional
        A fitted estimator; default ``SampleLyapunov(**data_estimator_params(None,
        horizon)).fit(dataset)`` (:func:`data_estimator_params`: no warnings for
        degenerate fits, the rule's neighbour count, and the blend: the local
        maps fitted at the recorded samples and blended at the grid states:
        on the double pendulum 3 times faster than a local fit per state and
        step, at the same accuracy; ``docs/performance.md``).
    system : System or str, optional
        A system the data are a recording of, for its names, facts and
        reference state (its equations are not used); default the dataset's
        own coordinates (:class:`~lyapest.systems.recorded.RecordedSpace`).
    vary, at, action, chunk_size, executor, progress, return_diagnostics
        As for :func:`compute_landscape`; a mapping ``at`` changes the named
        coordinates of the default base state.
    label : str, default="data"
        The landscape's system name when there is no system.

    Returns
    -------
    Landscape, or (Landscape, SpectrumDiagnostics) with ``return_diagnostics``

    Raises
    ------
    ValueError
        If ``dataset`` is not a TrajectoryDataset, does not match ``system``,
        no horizon is known, or a coordinate without a range is constant in the data.

    Examples
    --------
    >>> from lyapest import record, systems
    >>> pend = systems.get("pendulum", dt=0.1, substeps=10)
    >>> rng = np.random.default_rng(0)
    >>> starts = np.column_stack([rng.uniform(-np.pi, np.pi, 60), rng.uniform(-6, 6, 60)])
    >>> data = record(pend, starts, 100, seed=1)
    >>> land = data_landscape(data, 9, horizon=4)   # no model involved
    >>> land.system, land.names, land.shape
    ('data', ('theta', 'theta_dot'), (9, 9))
    """
    if not isinstance(dataset, TrajectoryDataset):
        raise ValueError(
            f"dataset must be a TrajectoryDataset, got {type(dataset).__name__}; load one with "
            "lyapest.TrajectoryDataset.load(path) or lyapest.datasets.resolve_dataset(name)"
        )
    if system is None:
        space = RecordedSpace.from_dataset(dataset, label)
    else:
        space = _as_system(system)
        check_matches(space, dataset)
    if horizon is None:
        if space.facts.horizon_seconds is not None:
            horizon = default_horizon(space)
        elif spectra is not None and getattr(spectra, "horizon", None) is not None:
            horizon = spectra.horizon
        else:
            raise ValueError(
                f"no default horizon for {space.name!r}: give horizon (in steps of "
                f"dt={space.dt:g})"
            )
    horizon = positive_int(horizon, "horizon")
    if spectra is None:
        from lyapest.sample import SampleLyapunov  # the data side's default estimator

        spectra = SampleLyapunov(**data_estimator_params(None, horizon)).fit(dataset)
    base_state = resolve_at(space, at, data_reference_state(space, dataset.states))
    axes = resolve_grid(
        grid, space, base_state=base_state, ranges=data_ranges(space, dataset.states)
    )
    return compute_landscape(
        space,
        axes,
        horizon,
        vary=vary,
        at=base_state,
        action=action,
        chunk_size=chunk_size,
        executor=executor,
        progress=progress,
        spectra=spectra,
        return_diagnostics=return_diagnostics,
    )


# -- Dask ----------------------------------------------------------------------
def _import_dask_array():
    try:
        import dask.array as da
    except ImportError as exc:
        raise ImportError(
            "landscape_dask needs dask, an optional dependency of lyapest: "
            "pip install 'lyapest[dask]'"
        ) from exc
    return da


def _dask_block(template, *, job: _Job, field: str, block_info=None):
    """Spectra (or SuPLE/MaxLE) for one Dask block, located by ``block_info``."""
    location = block_info[0]["array-location"]
    axes = tuple(axis[lo:hi] for axis, (lo, hi) in zip(job.axes, location, strict=True))
    shape = tuple(a.size for a in axes)
    spectra = _spectra_chunk(
        job.estimator,
        job.base_state,
        job.dims,
        axes,
        0,
        math.prod(shape),
        job.horizon,
        job.query_action,
        False,
    ).reshape(*shape, job.system.state_dim)
    if field == "suple":
        return suple(spectra)
    if field == "max_le":
        return max_le(spectra)
    return spectra


def landscape_dask(
    system: System | str,
    grid: str | int | Mapping = DEFAULT_POINTS,
    horizon: int | None = None,
    *,
    vary: Sequence[str | int] | None = None,
    at=None,
    action=None,
    base: float | None = None,
    chunks: int | tuple[int, ...] = 32,
    field: str = "spectra",
    max_states: int = _MAX_STATES,
    spectra: SpectrumEstimator | None = None,
):
    """A landscape as a lazy ``dask.array``, one estimator ``spectrum`` call per block.

    Needs the optional dependency dask (``pip install 'lyapest[dask]'``).
    Arguments as for :func:`compute_landscape` (``spectra``: the model by
    default, or any fitted estimator); the scheduler (threads,
    processes, a ``distributed`` cluster) is the caller's choice at
    ``.compute()`` time.

    Parameters
    ----------
    chunks : int or tuple of int, default=32
        Block length along each varied coordinate (32⁴ ≈ 10⁶ states a block
        in 4-D; the engine works through a block in cache-sized pieces).
    field : {"spectra", "suple", "max_le"}, default="spectra"

    Returns
    -------
    dask.array.Array
        Shape (n_1, ..., n_d, n) for ``"spectra"`` (the last axis one chunk),
        (n_1, ..., n_d) otherwise; float64.

    Raises
    ------
    ImportError
        If dask is not installed; the message gives the install command.
    """
    if field not in ("spectra", "suple", "max_le"):
        raise ValueError(f"field={field!r} must be 'spectra', 'suple' or 'max_le'")
    job = _make_job(system, grid, horizon, vary, at, action, base, max_states, spectra)
    da = _import_dask_array()
    if isinstance(chunks, (int, np.integer)):
        chunks = (int(chunks),) * len(job.dims)
    if len(chunks) != len(job.dims):
        raise ValueError(f"chunks={chunks!r} must give one length per varied coordinate")
    template = da.zeros(job.shape, chunks=tuple(positive_int(c, "chunks") for c in chunks))
    kwargs: dict[str, Any] = {"job": job, "field": field, "dtype": float}
    if field == "spectra":
        kwargs["new_axis"] = len(job.dims)
        kwargs["chunks"] = (*template.chunks, (job.system.state_dim,))
    return da.map_blocks(_dask_block, template, **kwargs)
