"""The Lyapunov rewards: SuPLE and MaxLE read from cached, interpolated landscapes.

:class:`LandscapeReward` reads a landscape of the model
(:meth:`~LandscapeReward.from_model`) or of a recorded dataset
(:meth:`~LandscapeReward.from_dataset`), built and cached by
:mod:`rl.landscape_cache`; :class:`OnlineLandscapeReward` refits it on the
agent's own transitions. :func:`rl.rewards.make_reward` builds them by name;
the reward table and the sources are described in :mod:`rl.rewards`.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from collections.abc import Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.conventions import seconds_to_steps
from lyapest.dataset import TrajectoryDataset, check_matches
from lyapest.datasets import resolve_dataset
from lyapest.estimator import ModelEstimator, SpectrumEstimator
from lyapest.landscape import data_estimator_params
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import max_le, suple
from lyapest.systems.base import System
from lyapest.validation import as_states
from rl import tasks
from rl.landscape_cache import (
    PeriodicGridInterpolator,
    cached_dataset_landscape,
    cached_model_landscape,
    grid_box,
    grid_request,
)
from rl.lazy_landscape import LazyGridInterpolator
from rl.rewards import LYAPUNOV_REWARDS, Reward
from rl.trust_rewards import check_trust, goal_node, grid_coverage_ratio, trust_transform

__all__ = ["LandscapeReward", "OnlineLandscapeReward", "InterpolationCheck"]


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
    estimator : SpectrumEstimator, optional
        A fitted estimator (:class:`lyapest.SpectrumEstimator`) of the same
        spectra without the grid, for :meth:`direct`; default the model,
        :class:`lyapest.ModelEstimator` over ``horizon``.
    base : float, optional
        Log base of the reward's exponents (2: bits/s); ``None``: nat/s. The
        interpolator's values are in this unit.
    """

    def __init__(
        self,
        system: System,
        kind: str,
        interpolator: PeriodicGridInterpolator,
        horizon: int,
        grid,
        source: str = "model",
        estimator: SpectrumEstimator | None = None,
        base: float | None = None,
    ) -> None:
        super().__init__(system)
        self.kind = _check_kind(kind)
        self.interpolator = interpolator
        self.horizon = horizon
        self.grid = grid
        self.source = source
        self.base = base
        self.estimator = estimator or ModelEstimator(system, horizon).fit()
        #: The trust option its landscape was built with (:mod:`rl.trust_rewards`).
        self.trust = "none"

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
        base: float | None = None,
        landscape_params: Mapping | None = None,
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
        base : float, optional
            Log base of the exponents (2: bits/s, the authors'); default nat/s.
        landscape_params : mapping, optional
            Parameters of ``system`` that differ for the landscape (e.g.
            ``{"substeps": 100}``: finer integration steps than the
            environment's; the control step ``dt`` must stay).

        Returns
        -------
        LandscapeReward
        """
        _check_kind(kind)
        horizon = _horizon_steps(system, horizon_seconds)
        grid = tasks.grids(system)[0] if grid is None else grid
        model = _landscape_system(system, landscape_params)
        land = cached_model_landscape(
            model, horizon, grid, cache_dir=cache_dir, executor=executor, progress=progress
        )
        estimator = ModelEstimator(model, horizon).fit()
        return cls._from_landscape(system, kind, land, grid, method, "model", estimator, base)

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
        base: float | None = None,
        trust: str = "none",
        lazy: bool = False,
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
        kind, horizon_seconds, grid, method, cache_dir, progress, base
            As for :meth:`from_model`.
        estimator_params : mapping, optional
            Parameters of :class:`lyapest.SampleLyapunov`, completed by
            :func:`lyapest.landscape.data_estimator_params` (by default the
            blended predictor, ``predictor="blend"``; ``{"predictor":
            "local_fit"}`` gives the per-state local fit that the dataset
            cells of the tables before issue 13 used).
        trust : {"none", "cap", "shrink", "zero_outside", "optimistic"}, default="none"
            What the reward pays outside the data's coverage
            (:mod:`rl.trust_rewards`); inside, every option pays the landscape.
            Outside, nothing pays more than the covered maximum, nor, where
            the data cover ``system.upright``, than the landscape there.
            Applied at the grid nodes: linear interpolation between them keeps
            every bound. :meth:`direct` and :meth:`check_interpolation` still
            read the untransformed estimator.
        lazy : bool, default=False
            Compute the landscape's grid nodes when a lookup first reads them
            (:class:`rl.lazy_landscape.LazyGridInterpolator`) instead of the
            whole grid now, and cache nothing on disk: the same reward to
            rounding, at the cost of the nodes read. What the online reward
            builds at every refit. Only with ``method="linear"`` and
            ``trust="none"`` (a trust option needs the whole grid's covered
            maximum).

        Returns
        -------
        LandscapeReward

        Raises
        ------
        ValueError
            If the file is missing or not a dataset, the data do not match
            the system's layout or control step, ``trust`` is unknown, or
            ``lazy`` is asked with another method or a trust option.
        """
        _check_kind(kind)
        check_trust(trust)
        if lazy and (method != "linear" or trust != "none"):
            raise ValueError(
                f"lazy=True interpolates linearly without a trust option: got "
                f"method={method!r}, trust={trust!r}"
            )
        dataset = resolve_dataset(dataset)
        check_matches(system, dataset, purpose="the reward")
        horizon = _horizon_steps(system, horizon_seconds)
        grid = tasks.grids(system)[0] if grid is None else grid
        # The fit is cheap: with on_degenerate="ignore" the local maps at the
        # recorded samples wait for their first use (a cached landscape needs none).
        direct = SampleLyapunov(**data_estimator_params(estimator_params, horizon))
        direct.fit(dataset)
        if lazy:
            request = grid_request(system, grid)
            nodes = _SpectrumField(direct, kind, horizon, _unit(base))
            interp = LazyGridInterpolator(
                request.axes, request.dims, system.periods, request.base_state, nodes
            )
            return cls(system, kind, interp, horizon, grid, "dataset", direct, base)
        land = cached_dataset_landscape(
            system,
            dataset,
            horizon,
            grid,
            estimator_params=estimator_params,
            cache_dir=cache_dir,
            progress=progress,
        )
        ratio = goal = None
        if trust != "none":
            ratio = grid_coverage_ratio(
                land, dataset, direct.maps_.n_neighbors_, cache_dir=cache_dir
            )
            if system.upright is not None:
                goal = goal_node(land, system.upright, system.periods)
        reward = cls._from_landscape(
            system, kind, land, grid, method, "dataset", direct, base, (ratio, trust, goal)
        )
        reward.trust = trust
        return reward

    @classmethod
    def _from_landscape(
        cls,
        system,
        kind,
        land,
        grid,
        method,
        source,
        estimator,
        base=None,
        trust=(None, "none", None),
    ) -> LandscapeReward:
        values = land.values("suple" if kind == "suple" else "max_le") * _unit(base)
        ratio, option, goal = trust
        if ratio is not None:
            # Once per landscape: the lookups read the transformed grid.
            values = trust_transform(values, ratio, option, goal=goal)
        interp = PeriodicGridInterpolator(land.axes, values, land.dims, system.periods, method)
        return cls(system, kind, interp, land.horizon, grid, source, estimator, base)

    @property
    def horizon_seconds(self) -> float:
        """Horizon of the spectra in s."""
        return self.horizon * self.system.dt

    def _evaluate(self, x, a):
        return self.interpolator(x)

    def direct(self, states) -> np.ndarray:
        """The same reward without the grid: spectra computed at the states themselves.

        From the reward's :attr:`estimator`: the model for ``source="model"``, the
        fitted :class:`lyapest.SampleLyapunov` for ``source="dataset"``.

        Parameters
        ----------
        states : array_like of shape (batch, n)

        Returns
        -------
        ndarray of shape (batch,)
        """
        x, _ = as_states(states, self.system.state_dim)
        return _SpectrumField(self.estimator, self.kind, self.horizon, _unit(self.base))(x)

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
            f"grid={self.grid!r}, trust={self.trust!r})"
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
        Parameters of :class:`lyapest.SampleLyapunov`, completed as for the
        dataset source (:func:`lyapest.landscape.data_estimator_params`:
        ``predictor="blend"`` unless given).
    method : str, default="linear"
        Interpolation method.
    base : float, optional
        Log base of the exponents (2: bits/s); default nat/s.
    trust : {"none", "cap", "shrink", "zero_outside", "optimistic"}, default="none"
        What each refit's landscape pays outside the coverage of the
        transitions so far (:mod:`rl.trust_rewards`).
    lazy : bool, default=True
        Compute a refit's grid nodes when a lookup first reads them
        (:meth:`LandscapeReward.from_dataset` with ``lazy=True``: the same
        rewards, at the cost of the nodes read) rather than the whole grid at the refit. Only
        with linear interpolation and ``trust="none"``; a trust option needs
        the whole grid (its covered maximum), so it always builds it.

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
        base: float | None = None,
        trust: str = "none",
        lazy: bool = True,
    ) -> None:
        super().__init__(system)
        self.trust = check_trust(trust)
        self.lazy = bool(lazy)
        self.kind = _check_kind(kind)
        self.base = base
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
        lazy = self.lazy and self.trust == "none" and self.method == "linear"
        # Every refit sees new data, so its landscape would never be read again: a
        # whole grid is built in a throw-away cache rather than one file per refit.
        cache = nullcontext() if lazy else tempfile.TemporaryDirectory(prefix="lyapest-online-")
        with cache as tmp:
            self.current = LandscapeReward.from_dataset(
                self.system,
                dataset,
                self.kind,
                horizon_seconds=self.horizon_seconds,
                grid=self.grid,
                estimator_params=self.estimator_params,
                method=self.method,
                cache_dir=tmp,
                base=self.base,
                trust=self.trust,
                lazy=lazy,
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
            f"trust={self.trust!r}, lazy={self.lazy!r}, n_fits={self.n_fits})"
        )


class _SpectrumField:
    """SuPLE or MaxLE of a fitted estimator's spectra at a batch of states: a lazy grid's nodes.

    A class rather than a closure, so that a lazy reward pickles.
    """

    def __init__(self, estimator: SpectrumEstimator, kind: str, horizon: int, unit: float):
        self.estimator, self.kind, self.horizon, self.unit = estimator, kind, horizon, unit

    def __call__(self, states: np.ndarray) -> np.ndarray:
        spectra = self.estimator.spectrum(states, None, self.horizon)
        return (suple(spectra) if self.kind == "suple" else max_le(spectra)) * self.unit


def _check_kind(kind: str) -> str:
    if kind not in LYAPUNOV_REWARDS:
        raise ValueError(f"kind={kind!r} must be 'suple' or 'maxle'")
    return kind


def _unit(base: float | None) -> float:
    """Factor from nat to the unit of ``base`` (1 for the natural log)."""
    if base is None:
        return 1.0
    if not (np.isfinite(base) and base > 1):
        raise ValueError(f"base={base!r} must be a number > 1 (2 for bits) or None")
    return 1.0 / np.log(base)


def _landscape_system(system: System, params: Mapping | None) -> System:
    """``system`` with ``params`` replaced, the same control step."""
    if not params:
        return system
    params = dict(params)
    if "dt" in params and params["dt"] != system.dt:
        raise ValueError(
            f"landscape_params dt={params['dt']!r} must be the system's control step "
            f"{system.dt!r}: the horizon counts control steps"
        )
    try:
        return dataclasses.replace(system, **params)
    except TypeError as exc:
        raise ValueError(f"bad landscape_params for {system.name}: {exc}") from None


def _horizon_steps(system: System, horizon_seconds: float | None) -> int:
    """The horizon in whole control steps, from seconds (default the system's facts)."""
    if horizon_seconds is None:
        horizon_seconds = system.facts.horizon_seconds
        if horizon_seconds is None:
            raise ValueError(f"no default horizon for {system.name!r}: give horizon_seconds")
    return seconds_to_steps(horizon_seconds, system.dt, exact=True, name="horizon_seconds")
