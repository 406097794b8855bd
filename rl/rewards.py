r"""Rewards for the swing-up tasks, computed for a batch of states at once.

Every reward is a callable object ``reward(states, actions=None)`` that takes
the states reached after a step, shape (batch, n) (or one state, shape (n,)),
and the normalised actions that led there, shape (batch, m) in [-1, 1], and
returns one reward per state, shape (batch,) (a scalar for one state). The
environments give ``r_t = R(s_{t+1}, a_t)``: the reward of the state an
action leads to, so the very first action of an episode is rewarded too.

=============  ===============================================================
name           reward
=============  ===============================================================
``quadratic``  ``-(d² + 0.1 Σ v² + 0.001 Σ a²)``: ``d`` the wrapped distance of
               the angles to upright (:func:`upright_error`, rad), ``v`` the
               velocities (the ``*_dot`` coordinates, rad/s or m/s), ``a`` the
               normalised actions. Maximal (0) upright at rest. The weights
               are gymnasium Pendulum's; the cart position is not penalised
               (the track bounds it).
``sparse``     ``1`` where ``d < 0.2`` rad (about 11°), else ``0``.
``suple``      Sum of the positive truncated Lyapunov exponents at the state
               (nat/s), :func:`lyapest.suple`, over a horizon of 0.4 s
               (pendulum, cart-pole) or 2 s (double pendulum) at zero action,
               as in the paper [1]_.
``maxle``      The largest truncated exponent clipped at zero,
               :func:`lyapest.max_le`, same horizon.
=============  ===============================================================

Where the Lyapunov rewards come from (``source``):

``"model"``
    :func:`lyapest.model_spectrum` with the system's exact tangent map, on a
    grid cached on disk and interpolated (:mod:`rl.landscape_cache`).
``"dataset"``
    :class:`lyapest.SampleLyapunov` fitted on a recorded dataset (a
    :class:`lyapest.TrajectoryDataset` or its ``.npz``/``.csv`` file, recorded
    with the control step), its spectra on the same kind of cached grid: no
    equations are used.
``"online"``
    :class:`OnlineLandscapeReward`: the same estimator refitted on the
    agent's own transitions as training goes (the paper's Algorithm 1 from
    data). The reward object holds the latest ``"dataset"`` landscape and
    :meth:`~OnlineLandscapeReward.refit` replaces it; the training loop
    (:class:`rl.online.OnlineRefit`) calls it every K steps on the replay
    buffer and relabels the stored rewards. Zero until the first fit.

References
----------
.. [1] P. Nguyen, D. Polani, S. Tiomkin, "SuPLE: Robot Learning with Lyapunov
   Rewards", ICRA 2025, arXiv:2411.13613.

Examples
--------
>>> import numpy as np
>>> from lyapest import systems
>>> pend = systems.get("pendulum", dt=0.1, substeps=10)
>>> reward = make_reward("quadratic", pend)
>>> reward(np.array([[np.pi, 1.0], [0.0, 0.0]])).round(3)   # upright spinning, rest
array([-0.1 , -9.87])
"""

from __future__ import annotations

import inspect
import math
import os
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.conventions import seconds_to_steps
from lyapest.dataset import TrajectoryDataset
from lyapest.datasets import resolve_dataset
from lyapest.model import model_spectrum
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import max_le, suple
from lyapest.systems.base import System
from lyapest.validation import as_actions, as_states, check_real
from rl import tasks
from rl.landscape_cache import (
    PeriodicGridInterpolator,
    cached_dataset_landscape,
    cached_model_landscape,
    grid_box,
    sample_estimator_params,
)

__all__ = [
    "REWARDS",
    "SOURCES",
    "Reward",
    "QuadraticReward",
    "SparseReward",
    "LandscapeReward",
    "OnlineLandscapeReward",
    "InterpolationCheck",
    "upright_error",
    "make_reward",
]

#: Names accepted by :func:`make_reward`.
REWARDS: tuple[str, ...] = ("quadratic", "sparse", "suple", "maxle")

#: Sources of the Lyapunov rewards.
SOURCES: tuple[str, ...] = ("model", "dataset", "online")


def upright_error(system: System, states) -> np.ndarray:
    """Wrapped Euclidean distance of the angles to upright, in rad.

    Only the periodic coordinates count: the target is the links' orientation
    (for the cart-pole, the pole's; the cart may stand anywhere on its track).

    Parameters
    ----------
    system : System
        Must have an ``upright`` state.
    states : array_like of shape (n,) or (batch, n)

    Returns
    -------
    ndarray of shape () or (batch,)
        In ``[0, pi * sqrt(n_angles)]``.
    """
    upright = system.upright
    if upright is None:
        raise ValueError(f"{system.name} has no upright state to measure a distance to")
    x, single = as_states(states, system.state_dim)
    mask = system.periodic_mask
    diff = system.wrap(x - upright)[:, mask]
    dist = np.sqrt(np.einsum("bi,bi->b", diff, diff))
    return dist[0] if single else dist


class Reward(ABC):
    """A reward ``R(s', a)`` evaluated for a batch of states.

    Parameters
    ----------
    system : System
        The system whose states are rewarded.
    """

    #: Registered name (:data:`REWARDS`).
    name: ClassVar[str] = "reward"

    def __init__(self, system: System) -> None:
        self.system = system

    def __call__(self, states, actions=None) -> np.ndarray:
        """Rewards at a batch of states.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
            States reached after the step.
        actions : array_like of shape (m,) or (batch, m), optional
            Normalised actions in [-1, 1] that led there; default zero.

        Returns
        -------
        ndarray of shape () or (batch,)
        """
        x, single = as_states(states, self.system.state_dim)
        a = as_actions(actions, x.shape[0], self.system.action_dim, "actions")
        r = self._evaluate(x, a)
        return r[0] if single else r

    @abstractmethod
    def _evaluate(self, x: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Rewards for validated states (batch, n) and actions (batch, m)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(system={self.system.name!r})"


class QuadraticReward(Reward):
    """Negative quadratic cost to upright: ``-(d² + w_v Σ v² + w_a Σ a²)``.

    Parameters
    ----------
    system : System
    velocity_weight : float, default=0.1
        Weight of the squared velocities (coordinates named ``*_dot``).
    action_weight : float, default=0.001
        Weight of the squared normalised actions.
    """

    name = "quadratic"

    def __init__(
        self, system: System, velocity_weight: float = 0.1, action_weight: float = 0.001
    ) -> None:
        super().__init__(system)
        self.velocity_weight = check_real(velocity_weight, "velocity_weight", 0)
        self.action_weight = check_real(action_weight, "action_weight", 0)
        upright_error(system, np.zeros(system.state_dim))  # fails early without an upright
        self._velocity = np.array([n.endswith("_dot") for n in system.state_names])

    def _evaluate(self, x, a):
        d = upright_error(self.system, x)
        v = x[:, self._velocity]
        return -(
            d * d
            + self.velocity_weight * np.einsum("bi,bi->b", v, v)
            + self.action_weight * np.einsum("bi,bi->b", a, a)
        )


class SparseReward(Reward):
    """``1`` within ``tolerance`` of upright (:func:`upright_error`), else ``0``.

    Parameters
    ----------
    system : System
    tolerance : float, default=0.2
        Radius in rad of the rewarded region around upright.
    """

    name = "sparse"

    def __init__(self, system: System, tolerance: float = 0.2) -> None:
        super().__init__(system)
        tol = float(tolerance)
        if not (math.isfinite(tol) and 0 < tol < np.pi):
            raise ValueError(f"tolerance={tolerance!r} must be in (0, pi) rad")
        self.tolerance = tol
        upright_error(system, np.zeros(system.state_dim))

    def _evaluate(self, x, a):
        return (upright_error(self.system, x) < self.tolerance).astype(float)


@dataclass(frozen=True)
class InterpolationCheck:
    """Error of an interpolated landscape against direct spectra at random states.

    Attributes
    ----------
    n_states : int
        States drawn uniformly from the grid's box (all coordinates, the
        invariant ones too).
    mean_abs, p95_abs, max_abs : float
        Mean, 95th percentile and maximum of ``|interpolated - direct|``, in
        the reward's unit (nat/s).
    value_range : float
        ``max - min`` of the direct values at those states, to read the errors
        against.
    direct, interpolated : ndarray of shape (n_states,)
    states : ndarray of shape (n_states, n)
    """

    n_states: int
    mean_abs: float
    p95_abs: float
    max_abs: float
    value_range: float
    direct: np.ndarray
    interpolated: np.ndarray
    states: np.ndarray

    def __str__(self) -> str:
        return (
            f"|error| over {self.n_states} random states: mean {self.mean_abs:.3g}, "
            f"95% {self.p95_abs:.3g}, max {self.max_abs:.3g} nat/s "
            f"(values span {self.value_range:.3g} nat/s)"
        )


class LandscapeReward(Reward):
    """SuPLE or MaxLE read from a landscape on a grid, interpolated.

    Build one with :meth:`from_model` or :meth:`from_dataset` (or
    :func:`make_reward`).

    Parameters
    ----------
    system : System
    kind : {"suple", "maxle"}
    interpolator : PeriodicGridInterpolator
        Over the landscape's values of ``kind``.
    horizon : int
        Steps of ``system.dt`` the landscape's spectra were computed over.
    grid : str, int or mapping
        The grid it was computed on (for :meth:`check_interpolation`).
    source : {"model", "dataset"}, default="model"
        Where the landscape's spectra came from.
    direct_spectra : callable, optional
        ``direct_spectra(states) -> spectra`` of shape (batch, n), the same
        spectra without the grid (for :meth:`direct`); default
        :func:`lyapest.model_spectrum` over ``horizon``.
    """

    def __init__(
        self,
        system: System,
        kind: str,
        interpolator: PeriodicGridInterpolator,
        horizon: int,
        grid,
        source: str = "model",
        direct_spectra: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        super().__init__(system)
        self.kind = _check_kind(kind)
        self.interpolator = interpolator
        self.horizon = horizon
        self.grid = grid
        self.source = source
        self._direct_spectra = direct_spectra or _ModelSpectra(system, horizon)

    @property
    def name(self) -> str:  # type: ignore[override]
        """``"suple"`` or ``"maxle"``."""
        return self.kind

    @classmethod
    def from_model(
        cls,
        system: System,
        kind: str = "suple",
        *,
        horizon_seconds: float | None = None,
        grid: str | int | Mapping | None = None,
        method: str = "linear",
        cache_dir: str | os.PathLike | None = None,
        executor=None,
        progress: bool = False,
    ) -> LandscapeReward:
        """The model-based reward through a cached landscape.

        Parameters
        ----------
        system : System
        kind : {"suple", "maxle"}, default="suple"
        horizon_seconds : float, optional
            Horizon of the truncated spectra in s, a whole number of control
            steps; default 0.4 s (pendulum, cart-pole) or 2 s (double
            pendulum), the system's ``facts.horizon_seconds``.
        grid : str, int or mapping, optional
            The grid (:func:`lyapest.landscape.resolve_grid`); default
            the task's ``reward_grid`` points per varied coordinate
            (:mod:`rl.tasks`; 41 for a system without a task).
        method : str, default="linear"
            Interpolation method (:class:`PeriodicGridInterpolator`).
        cache_dir : str or PathLike, optional
            Landscape cache; default :func:`rl.landscape_cache.default_cache_dir`.
        executor : concurrent.futures.Executor, optional
            Computes a missing landscape in parallel.
        progress : bool, default=False
            A progress bar while computing a missing landscape.

        Returns
        -------
        LandscapeReward
        """
        _check_kind(kind)
        horizon = _horizon_steps(system, horizon_seconds)
        grid = tasks.grids(system)[0] if grid is None else grid
        land = cached_model_landscape(
            system, horizon, grid, cache_dir=cache_dir, executor=executor, progress=progress
        )
        return cls._from_landscape(system, kind, land, grid, method, "model", None)

    @classmethod
    def from_dataset(
        cls,
        system: System,
        dataset: TrajectoryDataset | str | os.PathLike,
        kind: str = "suple",
        *,
        horizon_seconds: float | None = None,
        grid: str | int | Mapping | None = None,
        estimator_params: Mapping | None = None,
        method: str = "linear",
        cache_dir: str | os.PathLike | None = None,
        progress: bool = False,
    ) -> LandscapeReward:
        """The reward estimated from recorded data only, through a cached landscape.

        Parameters
        ----------
        system : System
            Names the coordinates and fixes ``dt``; its equations are not used.
        dataset : TrajectoryDataset, str or PathLike
            The recorded transitions, a ``.npz``/``.csv`` file of them or a
            built-in dataset's name (:func:`lyapest.datasets.resolve_dataset`),
            recorded every ``system.dt``.
        kind, horizon_seconds, grid, method, cache_dir, progress
            As for :meth:`from_model`.
        estimator_params : mapping, optional
            Parameters of :class:`lyapest.SampleLyapunov`
            (:func:`rl.landscape_cache.cached_dataset_landscape`).

        Returns
        -------
        LandscapeReward

        Raises
        ------
        ValueError
            If the file is missing or not a dataset, or the data do not match
            the system's layout or control step.
        """
        _check_kind(kind)
        dataset = resolve_dataset(dataset)
        horizon = _horizon_steps(system, horizon_seconds)
        grid = tasks.grids(system)[0] if grid is None else grid
        land = cached_dataset_landscape(
            system,
            dataset,
            horizon,
            grid,
            estimator_params=estimator_params,
            cache_dir=cache_dir,
            progress=progress,
        )
        direct = _DatasetSpectra(dataset, estimator_params, horizon)
        return cls._from_landscape(system, kind, land, grid, method, "dataset", direct)

    @classmethod
    def _from_landscape(
        cls, system, kind, land, grid, method, source, direct_spectra
    ) -> LandscapeReward:
        values = land.values("suple" if kind == "suple" else "max_le")
        interp = PeriodicGridInterpolator(land.axes, values, land.dims, system.periods, method)
        return cls(system, kind, interp, land.horizon, grid, source, direct_spectra)

    @property
    def horizon_seconds(self) -> float:
        """Horizon of the spectra in s."""
        return self.horizon * self.system.dt

    def _evaluate(self, x, a):
        return self.interpolator(x)

    def direct(self, states) -> np.ndarray:
        """The same reward without the grid: spectra computed at the states themselves.

        From :func:`lyapest.model_spectrum` for ``source="model"``, from the
        fitted :class:`lyapest.SampleLyapunov` for ``source="dataset"``.

        Parameters
        ----------
        states : array_like of shape (batch, n)

        Returns
        -------
        ndarray of shape (batch,)
        """
        x, _ = as_states(states, self.system.state_dim)
        spectra = self._direct_spectra(x)
        return suple(spectra) if self.kind == "suple" else max_le(spectra)

    def check_interpolation(self, n_states: int = 1000, seed: int = 0) -> InterpolationCheck:
        """Compare the interpolated reward with :meth:`direct` at random states.

        Parameters
        ----------
        n_states : int, default=1000
            States drawn uniformly from the grid's box.
        seed : int, default=0

        Returns
        -------
        InterpolationCheck
        """
        lo, hi = grid_box(self.system, self.grid)
        states = np.random.default_rng(seed).uniform(lo, hi, size=(n_states, lo.size))
        direct = self.direct(states)
        interpolated = self(states)
        err = np.abs(interpolated - direct)
        return InterpolationCheck(
            n_states=n_states,
            mean_abs=float(err.mean()),
            p95_abs=float(np.quantile(err, 0.95)),
            max_abs=float(err.max()),
            value_range=float(direct.max() - direct.min()),
            direct=direct,
            interpolated=interpolated,
            states=states,
        )

    def __repr__(self) -> str:
        return (
            f"LandscapeReward(system={self.system.name!r}, kind={self.kind!r}, "
            f"source={self.source!r}, horizon_seconds={self.horizon_seconds:g}, "
            f"grid={self.grid!r})"
        )


class OnlineLandscapeReward(Reward):
    """SuPLE or MaxLE estimated from the agent's own transitions, refitted as it learns.

    The data-only form of the paper's Algorithm 1: :meth:`refit` fits
    :class:`lyapest.SampleLyapunov` to the transitions seen so far and
    rebuilds the reward's landscape from it (exactly as
    :meth:`LandscapeReward.from_dataset` does for a recorded dataset); calls
    in between read that landscape. Before the first fit no data exist and
    the reward is ``0`` everywhere; the training loop fits before its first
    gradient update and relabels what it stored
    (:class:`rl.online.OnlineRefit`), so no update sees that placeholder.

    Parameters
    ----------
    system : System
        Names the coordinates and fixes ``dt``; its equations are not used.
    kind : {"suple", "maxle"}, default="suple"
    horizon_seconds : float, optional
        As for :meth:`LandscapeReward.from_model`.
    grid : str, int or mapping, optional
        Default the task's ``online_grid`` points per varied coordinate
        (:mod:`rl.tasks`; 21 for a system without a task).
    estimator_params : mapping, optional
        Parameters of :class:`lyapest.SampleLyapunov`.
    method : str, default="linear"
        Interpolation method.

    Attributes
    ----------
    current : LandscapeReward or None
        The landscape of the latest fit.
    n_fits : int
        Refits so far.
    n_transitions : int
        Transitions in the latest fit.

    Examples
    --------
    >>> import numpy as np
    >>> from lyapest import record, systems
    >>> pend = systems.get("pendulum", dt=0.1, substeps=10)
    >>> reward = OnlineLandscapeReward(pend, grid=21)
    >>> float(reward([0.0, 0.0]))                       # no data yet
    0.0
    >>> data = record(pend, np.zeros((5, 2)), 200, action_scale=1.25, seed=0)
    >>> reward.refit(data)
    >>> bool(reward([0.0, 0.0]) > 2)                    # rest is sensitive at 0.4 s
    True
    """

    #: Where the reward's spectra come from (as :attr:`LandscapeReward.source`).
    source: ClassVar[str] = "online"

    def __init__(
        self,
        system: System,
        kind: str = "suple",
        *,
        horizon_seconds: float | None = None,
        grid: str | int | Mapping | None = None,
        estimator_params: Mapping | None = None,
        method: str = "linear",
    ) -> None:
        super().__init__(system)
        self.kind = _check_kind(kind)
        self.horizon = _horizon_steps(system, horizon_seconds)
        self.grid = tasks.grids(system)[1] if grid is None else grid
        grid_box(system, self.grid)  # a bad grid fails here, not at the first refit
        self.estimator_params = dict(estimator_params or {})
        self.method = method
        self.current: LandscapeReward | None = None
        self.n_fits = 0
        self.n_transitions = 0

    @property
    def name(self) -> str:  # type: ignore[override]
        """``"suple"`` or ``"maxle"``."""
        return self.kind

    @property
    def horizon_seconds(self) -> float:
        """Horizon of the spectra in s."""
        return self.horizon * self.system.dt

    def refit(self, dataset: TrajectoryDataset) -> None:
        """Replace the landscape by one estimated from ``dataset``.

        Parameters
        ----------
        dataset : TrajectoryDataset
            The transitions so far, recorded every ``system.dt``
            (:func:`rl.online.replay_dataset` builds it from a replay buffer).

        Raises
        ------
        ValueError
            If the dataset does not match the system's layout or control step.
        """
        # Every refit sees new data, so its landscape would never be read again:
        # build it in a throw-away cache rather than leaving one file per refit.
        with tempfile.TemporaryDirectory(prefix="lyapest-online-") as tmp:
            self.current = LandscapeReward.from_dataset(
                self.system,
                dataset,
                self.kind,
                horizon_seconds=self.horizon_seconds,
                grid=self.grid,
                estimator_params=self.estimator_params,
                method=self.method,
                cache_dir=tmp,
            )
        self.n_fits += 1
        self.n_transitions = dataset.n_transitions

    def _evaluate(self, x, a):
        if self.current is None:
            return np.zeros(x.shape[0])
        return self.current._evaluate(x, a)

    def __repr__(self) -> str:
        return (
            f"OnlineLandscapeReward(system={self.system.name!r}, kind={self.kind!r}, "
            f"horizon_seconds={self.horizon_seconds:g}, grid={self.grid!r}, "
            f"n_fits={self.n_fits})"
        )


class _ModelSpectra:
    """``model_spectrum`` over a fixed horizon (a class, so that rewards pickle)."""

    def __init__(self, system: System, horizon: int) -> None:
        self.system, self.horizon = system, horizon

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return model_spectrum(self.system, x, self.horizon)


class _DatasetSpectra:
    """``SampleLyapunov.spectrum`` fitted on first use: a cached landscape needs no fit."""

    def __init__(self, dataset: TrajectoryDataset, params: Mapping | None, horizon: int) -> None:
        self.dataset, self.horizon = dataset, horizon
        self.params = sample_estimator_params(params, horizon)  # as the landscape's
        self._estimator: SampleLyapunov | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self._estimator is None:
            self._estimator = SampleLyapunov(**self.params).fit(self.dataset)
        return self._estimator.spectrum(x, horizon=self.horizon)


def _check_kind(kind: str) -> str:
    if kind not in ("suple", "maxle"):
        raise ValueError(f"kind={kind!r} must be 'suple' or 'maxle'")
    return kind


def _horizon_steps(system: System, horizon_seconds: float | None) -> int:
    """The horizon in whole control steps, from seconds (default the system's facts)."""
    if horizon_seconds is None:
        horizon_seconds = system.facts.horizon_seconds
        if horizon_seconds is None:
            raise ValueError(f"no default horizon for {system.name!r}: give horizon_seconds")
    return seconds_to_steps(horizon_seconds, system.dt, exact=True, name="horizon_seconds")


def make_reward(name: str, system: System, *, source: str | None = None, **options) -> Reward:
    """Build a reward by name.

    Parameters
    ----------
    name : {"quadratic", "sparse", "suple", "maxle"}
    system : System
    source : {"model", "dataset", "online"}, optional
        Only for ``"suple"`` and ``"maxle"``; default ``"model"``.
    **options
        Passed to the reward's class: ``velocity_weight``, ``action_weight``
        (quadratic), ``tolerance`` (sparse), or the keywords of
        :meth:`LandscapeReward.from_model` / :meth:`LandscapeReward.from_dataset`
        (which needs ``dataset``) / :class:`OnlineLandscapeReward`.

    Returns
    -------
    Reward

    Raises
    ------
    ValueError
        For an unknown name or source (the message lists the valid ones), a
        source given to a reward that has none, or a bad option.
    """
    key = str(name).strip().lower()
    if key not in REWARDS:
        raise ValueError(f"unknown reward {name!r}; valid rewards: {', '.join(REWARDS)}")
    if key in ("quadratic", "sparse"):
        if source is not None:
            raise ValueError(
                f"source={source!r} applies only to the Lyapunov rewards (suple, maxle), "
                f"not to {key!r}"
            )
        cls = QuadraticReward if key == "quadratic" else SparseReward
        return _build(cls, key, system, **options)
    source = "model" if source is None else str(source).strip().lower()
    if source not in SOURCES:
        raise ValueError(f"unknown source {source!r}; valid sources: {', '.join(SOURCES)}")
    if source == "online":
        return _build(OnlineLandscapeReward, key, system, key, **options)
    if source == "dataset":
        if options.get("dataset") is None:
            raise ValueError(
                "source='dataset' needs dataset=PATH (a .npz or .csv TrajectoryDataset "
                "recorded with the control step) or a TrajectoryDataset"
            )
        return _build(LandscapeReward.from_dataset, key, system, kind=key, **options)
    return _build(LandscapeReward.from_model, key, system, key, **options)


def _build(factory, key: str, *args, **options):
    """Call ``factory`` after checking that it takes ``options``, naming a bad one."""
    try:
        inspect.signature(factory).bind(*args, **options)
    except TypeError as exc:
        raise ValueError(f"bad option for reward {key!r}: {exc}") from None
    return factory(*args, **options)
