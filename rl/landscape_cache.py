r"""Cached Lyapunov landscapes and their interpolation: fast SuPLE/MaxLE lookups.

Computing a truncated spectrum costs a horizon of tangent-map steps per state
(about 0.3 ms a state for the double pendulum's 2 s horizon), too slow for
every environment step and far too slow for relabelling a replay buffer. So
the Lyapunov rewards compute the landscape once, on a regular grid, keep it on
disk, and interpolate it:

1. :func:`cached_model_landscape` evaluates :func:`lyapest.model_spectrum` on a
   grid through :func:`lyapest.landscape.compute_landscape` and saves it with
   :meth:`lyapest.landscape.Landscape.save` (an atomic write: a killed run
   leaves no half-written file). The file name holds a hash of everything the
   values depend on: system and its parameters, horizon, grid axes, the
   coordinates held fixed and their values, the action. A second call, from
   any process, loads the file instead of recomputing it.
   :func:`cached_dataset_landscape` does the same with spectra estimated
   from a recorded dataset by :class:`lyapest.SampleLyapunov`, through the
   same builder (``compute_landscape(..., spectra=estimator)``; the file name
   then also holds a hash of the data and the estimator's parameters).
2. :class:`PeriodicGridInterpolator` wraps
   :class:`scipy.interpolate.RegularGridInterpolator`: angles are wrapped into
   the grid's period before the lookup (the grid of a periodic coordinate
   spans exactly one period, both ends included), the other coordinates are
   clipped to the grid box (outside it the value at the nearest face is
   returned).

Coordinates that a spectrum provably does not depend on are left out of the
grid (the system's ``facts.invariant_coordinates``: the cart-pole's cart
position and velocity, on which its equations do not depend), which makes
the lookup exact along them and the grid smaller. For a landscape estimated from data this is a
symmetry assumed, not a fact computed: pass ``vary`` with every coordinate
to drop it.

Concurrent processes that miss the cache at the same time each compute the
landscape and each write it atomically; the last rename wins and every reader
sees a complete file.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

import lyapest
from lyapest.dataset import TrajectoryDataset, check_matches
from lyapest.estimator import SpectrumEstimator
from lyapest.grid import resolve_grid, resolve_vary
from lyapest.landscape import Landscape, compute_landscape, data_estimator_params
from lyapest.sample import SampleLyapunov
from lyapest.systems.base import System

__all__ = [
    "PeriodicGridInterpolator",
    "cached_model_landscape",
    "cached_dataset_landscape",
    "dataset_digest",
    "default_cache_dir",
    "grid_box",
    "GridRequest",
    "grid_request",
    "landscape_key",
]

# Bump when the cached file's meaning changes, so stale caches are not reused.
_CACHE_FORMAT = 1


def default_cache_dir() -> Path:
    """Where landscapes are cached unless a ``cache_dir`` is given.

    ``$LYAPEST_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/lyapest/landscapes``
    (``~/.cache/lyapest/landscapes`` when ``XDG_CACHE_HOME`` is unset).
    """
    explicit = os.environ.get("LYAPEST_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "lyapest" / "landscapes"


class PeriodicGridInterpolator:
    """Interpolate a field given on a regular grid over some state coordinates.

    Parameters
    ----------
    axes : sequence of ndarray, each of shape (n_k,)
        Strictly increasing grid values of the varied coordinates.
    values : ndarray of shape (n_1, ..., n_d)
        The field on the grid (``indexing="ij"``).
    dims : sequence of int, length d
        State index of each axis; the other state coordinates are ignored.
    periods : sequence of float or None, length n
        Period of every state coordinate (``System.periods``). A periodic
        axis must span exactly one period (its two ends are the same angle).
    method : str, default="linear"
        Any method of :class:`scipy.interpolate.RegularGridInterpolator`;
        ``"linear"`` is the fast one in 4-D (2⁴ corners a point).

    Raises
    ------
    ValueError
        If the shapes disagree, or a periodic axis does not span one period.

    Examples
    --------
    >>> import numpy as np
    >>> theta = np.linspace(0.0, 2 * np.pi, 65)
    >>> interp = PeriodicGridInterpolator([theta], np.cos(theta), [0], [2 * np.pi])
    >>> float(interp(np.array([[2 * np.pi + 0.5]]))[0].round(3))   # wrapped
    0.877
    """

    def __init__(self, axes, values, dims, periods, method: str = "linear") -> None:
        self.axes = tuple(np.asarray(a, dtype=float) for a in axes)
        self.dims = tuple(int(d) for d in dims)
        values = np.asarray(values, dtype=float)
        if len(self.axes) != len(self.dims) or values.shape != tuple(a.size for a in self.axes):
            raise ValueError(
                f"values of shape {values.shape} do not match {len(self.dims)} dims and axes "
                f"of lengths {[a.size for a in self.axes]}"
            )
        self._lo = np.array([a[0] for a in self.axes])
        self._hi = np.array([a[-1] for a in self.axes])
        self._period = np.full(len(self.dims), np.nan)
        for k, d in enumerate(self.dims):
            p = periods[d]
            if p is None:
                continue
            span = self._hi[k] - self._lo[k]
            if not np.isclose(span, p, rtol=1e-9, atol=1e-12):
                raise ValueError(
                    f"the grid of periodic coordinate {d} spans {span:.6g}, not one period "
                    f"{p:.6g}: give it the range LO:LO+{p:.6g} (both ends included)"
                )
            self._period[k] = p
        self._periodic = ~np.isnan(self._period)
        self._rgi = RegularGridInterpolator(self.axes, values, method=method)

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """Interpolated values at a batch of states.

        Parameters
        ----------
        states : ndarray of shape (batch, n)

        Returns
        -------
        ndarray of shape (batch,)
        """
        return self._rgi(self._points(states))

    def _points(self, states: np.ndarray) -> np.ndarray:
        """The varied coordinates of ``states``, wrapped into the grid and clipped to it."""
        pts = np.array(states[:, self.dims], dtype=float)
        p = self._periodic
        pts[:, p] = self._lo[p] + np.mod(pts[:, p] - self._lo[p], self._period[p])
        # The clip also absorbs the rounding of np.mod at the top of a period.
        np.clip(pts, self._lo, self._hi, out=pts)
        return pts


def _system_parameters(system: System) -> dict:
    params = {f.name: getattr(system, f.name) for f in fields(system)}
    # RK4 systems keep the keys they had before FlowSystem.integrator existed,
    # so caches built then stay valid; any other integrator is part of the key.
    if params.get("integrator") == "rk4":
        del params["integrator"]
    return params


def landscape_key(
    system: System,
    horizon: int,
    dims: Sequence[int],
    axes,
    base_state,
    action,
    source: Mapping | None = None,
) -> str:
    """A short hash of everything a cached landscape's values depend on.

    Parameters
    ----------
    system : System
    horizon : int
        Steps of ``system.dt``.
    dims : sequence of int
        Varied coordinates.
    axes : sequence of ndarray
        Their grid values.
    base_state : ndarray of shape (n,)
        Values of the coordinates held fixed.
    action : ndarray of shape (m,)
        Constant action during the horizon.
    source : mapping, optional
        What the spectra come from, JSON-serialisable; default the model.

    Returns
    -------
    str
        16 hexadecimal digits.
    """
    fixed = [float(base_state[i]) for i in range(system.state_dim) if i not in dims]
    payload = {
        "format": _CACHE_FORMAT,
        "lyapest": lyapest.__version__,
        "system": system.name,
        "parameters": {k: repr(v) for k, v in _system_parameters(system).items()},
        "horizon": int(horizon),
        "dims": [int(d) for d in dims],
        "axes": [np.asarray(a, dtype=float).tolist() for a in axes],
        "fixed": fixed,
        "action": np.asarray(action, dtype=float).tolist(),
        "source": dict(source or {"kind": "model"}),
    }
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _load_matching(path: Path, dims, axes) -> Landscape | None:
    """The cached landscape at ``path`` if it exists and has the requested grid."""
    if not path.exists():
        return None
    try:
        land = Landscape.load(path)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        warnings.warn(f"ignoring unreadable landscape cache {path} ({exc})", stacklevel=3)
        return None
    same = land.dims == tuple(dims) and all(
        a.shape == b.shape and np.array_equal(a, b) for a, b in zip(land.axes, axes, strict=True)
    )
    if not same:
        warnings.warn(f"landscape cache {path} has another grid; recomputing", stacklevel=3)
        return None
    return land


@dataclass(frozen=True)
class GridRequest:
    """A resolved reward grid (:func:`grid_request`).

    Attributes
    ----------
    dims : tuple of int
        The varied state coordinates.
    axes : tuple of ndarray
        Their grid values, one axis per entry of ``dims``.
    base_state : ndarray of shape (n,)
        Every coordinate's value at the nodes; the varied ones are overwritten.
    """

    dims: tuple[int, ...]
    axes: tuple[np.ndarray, ...]
    base_state: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """Nodes along each axis."""
        return tuple(a.size for a in self.axes)

    def landscape(self, system: System, horizon: int, **options) -> Landscape:
        """The landscape on this grid, by :func:`lyapest.landscape.compute_landscape`."""
        names = [system.state_names[d] for d in self.dims]
        return compute_landscape(
            system,
            dict(zip(names, self.axes, strict=True)),
            horizon,
            vary=names,
            at=self.base_state,
            **options,
        )


def grid_request(system: System, grid, vary: Sequence[str] | None = None) -> GridRequest:
    """The varied coordinates of a reward grid, their axes and the fixed coordinates' values.

    Parameters
    ----------
    system : System
    grid : str, int or mapping
        As for :func:`cached_model_landscape`.
    vary : sequence of str, optional
        Coordinates varied; default every coordinate but the system's
        invariant ones (``facts.invariant_coordinates``).

    Returns
    -------
    GridRequest
    """
    if vary is None:
        skip = system.facts.invariant_coordinates
        vary = tuple(name for name in system.state_names if name not in skip)
    dims = resolve_vary(system, tuple(vary))
    base_state = system.reference_state
    all_axes = resolve_grid(grid, system, base_state=base_state)
    axes = tuple(all_axes[system.state_names[d]] for d in dims)
    return GridRequest(dims, axes, base_state)


def _cached(
    system: System,
    horizon: int,
    request: GridRequest,
    cache_dir,
    source: Mapping,
    compute: Callable[[], Landscape],
) -> Landscape:
    """Load the landscape ``request`` asks for, or ``compute`` and save it."""
    action = np.zeros(system.action_dim)
    key = landscape_key(
        system, horizon, request.dims, request.axes, request.base_state, action, source
    )
    tag = source.get("kind", "model")
    path = Path(cache_dir or default_cache_dir()) / f"{system.name}-{tag}-h{horizon}-{key}.npz"
    land = _load_matching(path, request.dims, request.axes)
    if land is None:
        land = compute()
        land.save(path)  # atomic: a killed run leaves the old file or none
    return land


def cached_model_landscape(
    system: System,
    horizon: int,
    grid: str | int | Mapping = 41,
    *,
    vary: Sequence[str] | None = None,
    cache_dir: str | os.PathLike | None = None,
    executor=None,
    progress: bool = False,
) -> Landscape:
    """The model-based landscape on a grid, computed once and then read from disk.

    Parameters
    ----------
    system : System
    horizon : int
        Steps of ``system.dt`` per truncated spectrum.
    grid : str, int or mapping, default=41
        Any grid accepted by :func:`lyapest.grid.resolve_grid`; angles
        default to one full period centred on upright, the other coordinates
        to the system's ``facts.ranges``.
    vary : sequence of str, optional
        Coordinates on the grid; default all except the system's
        ``facts.invariant_coordinates``. The others are held at upright's values.
    cache_dir : str or PathLike, optional
        Default :func:`default_cache_dir`.
    executor : concurrent.futures.Executor, optional
        Computes the chunks of a missing landscape (e.g. a process pool).
    progress : bool, default=False
        A progress bar while computing.

    Returns
    -------
    Landscape
    """
    request = grid_request(system, grid, vary)

    def compute() -> Landscape:
        return request.landscape(system, horizon, executor=executor, progress=progress)

    return _cached(system, horizon, request, cache_dir, {"kind": "model"}, compute)


def dataset_digest(dataset: TrajectoryDataset) -> str:
    """A hash of a dataset's contents (arrays, ``dt``, periods), 16 hex digits."""
    h = hashlib.sha256()
    for arr in (dataset.states, dataset.actions, dataset.episode_ids):
        h.update(np.ascontiguousarray(arr).tobytes())
        h.update(repr(arr.shape).encode())
    h.update(repr((dataset.dt, dataset.periods)).encode())
    return h.hexdigest()[:16]


def cached_dataset_landscape(
    system: System,
    dataset: TrajectoryDataset,
    horizon: int,
    grid: str | int | Mapping = 41,
    *,
    estimator_params: Mapping | None = None,
    estimator: SpectrumEstimator | None = None,
    vary: Sequence[str] | None = None,
    cache_dir: str | os.PathLike | None = None,
    chunk_size: int = 4096,
    progress: bool = False,
) -> Landscape:
    """A landscape of spectra estimated from recorded data, computed once.

    An estimator (:mod:`lyapest.estimator`; by default
    :class:`lyapest.SampleLyapunov`) is fitted to ``dataset`` and its
    ``spectrum`` (for SampleLyapunov the local predictor iterated over the
    horizon at zero action) is evaluated at every grid state by
    :func:`lyapest.landscape.compute_landscape`. The system only names the
    coordinates and checks the data's layout; its equations are not used.

    Parameters
    ----------
    system : System
        Gives coordinate names, periods, ``dt`` and the upright base state.
    dataset : TrajectoryDataset
        Recorded with the system's control step.
    horizon : int
        Steps of ``dt`` per truncated spectrum.
    grid, vary, cache_dir
        As for :func:`cached_model_landscape`.
    estimator_params : mapping, optional
        Parameters of :class:`lyapest.SampleLyapunov`, completed by
        :func:`lyapest.landscape.data_estimator_params`.
    estimator : SpectrumEstimator, optional
        Another estimator, unfitted, instead of SampleLyapunov (not with
        ``estimator_params``); it is fitted to ``dataset`` here. Its class and
        ``repr`` enter the cache key.
    chunk_size : int, default=4096
        Grid states estimated together.
    progress : bool, default=False

    Returns
    -------
    Landscape

    Raises
    ------
    ValueError
        If the dataset's ``dt``, dimensions or periods do not match the system.
    """
    check_matches(system, dataset, purpose="the reward")
    request = grid_request(system, grid, vary)
    source = {"kind": "dataset", "dataset": dataset_digest(dataset)}
    if estimator is None:
        params = data_estimator_params(estimator_params, horizon)
        source["estimator"] = {k: repr(v) for k, v in sorted(params.items())}
        estimator = SampleLyapunov(**params)
    elif estimator_params is not None:
        raise ValueError(
            "give estimator_params (for SampleLyapunov) or estimator, not both: "
            f"got estimator={estimator!r}"
        )
    elif not isinstance(estimator, SpectrumEstimator):
        raise ValueError(
            f"estimator={estimator!r} is not an estimator: it needs fit(dataset), "
            "spectrum(states, action, horizon) and base (lyapest.estimator)"
        )
    else:
        source["estimator"] = f"{type(estimator).__module__}.{type(estimator).__qualname__}"
        source["estimator_repr"] = repr(estimator)

    def compute() -> Landscape:
        fitted = estimator.fit(dataset)
        return request.landscape(
            system, horizon, spectra=fitted, chunk_size=chunk_size, progress=progress
        )

    return _cached(system, horizon, request, cache_dir, source, compute)


def grid_box(system: System, grid: str | int | Mapping = 41) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of the box a grid spans, for every coordinate.

    Parameters
    ----------
    system : System
    grid : str, int or mapping

    Returns
    -------
    lo, hi : ndarray of shape (n,)
    """
    axes = resolve_grid(grid, system, base_state=system.reference_state)
    lo = np.array([axes[name].min() for name in system.state_names])
    hi = np.array([axes[name].max() for name in system.state_names])
    return lo, hi
