"""The comparison itself: split, fit, held-out states, landscapes and curves.

See :mod:`lyapest.compare` for the definitions; :func:`compare` returns a
:class:`Comparison` that :func:`lyapest.compare.write_report` renders.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.base import clone

from lyapest.compare.coverage import (
    Coverage,
    coverage_summary,
    distance_to_upright,
    energy_ratio,
    is_robot,
)
from lyapest.compare.metrics import (
    _analyse_plane,
    _argmax_summary,
    _curve_row,
    _spearman,
    _targets,
    error_metrics,
    path_separation,
)
from lyapest.conventions import seconds_to_steps
from lyapest.dataset import TrajectoryDataset
from lyapest.estimator import ModelEstimator, SpectrumDiagnostics, SpectrumEstimator
from lyapest.grid import _as_system, data_grid, data_reference_state, default_horizon
from lyapest.landscape import Landscape, compute_landscape, pairwise_landscapes
from lyapest.landscape_result import jsonable
from lyapest.local_maps import default_n_neighbors, n_coefficients
from lyapest.map_choices import auto_order
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from lyapest.systems.base import System

__all__ = ["HELD_OUT_HORIZON_SECONDS", "PlaneComparison", "Comparison", "compare"]

#: Horizon of the held-out comparison, in s.
HELD_OUT_HORIZON_SECONDS = 1.0
_TEST_FRACTION = 0.1


# -- results --------------------------------------------------------------------------
@dataclass
class PlaneComparison:
    """One landscape plane, model and sample, with coverage and reliability.

    Attributes
    ----------
    model, sample : Landscape
        Same grid; ``sample.spectra`` from the data.
    covered : ndarray of bool, shape of the grid
    coverage_ratio, relative_residual : ndarray, shape of the grid
        Largest along each cell's predicted horizon.
    unreliable : ndarray of bool, shape of the grid
    analysis : dict
        Argmax comparison (see :func:`compare`'s metrics).
    """

    model: Landscape
    sample: Landscape
    covered: np.ndarray
    start_ratio: np.ndarray
    coverage_ratio: np.ndarray
    relative_residual: np.ndarray
    unreliable: np.ndarray
    analysis: dict = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, str]:
        """Names of the two varied coordinates."""
        return self.model.names


@dataclass
class Comparison:
    """Everything :func:`write_report` needs: metrics and the arrays behind the figures.

    Attributes
    ----------
    system : System
    metrics : dict
        JSON-ready; written as ``metrics.json``.
    held_out_states : ndarray of shape (n_test, n)
    held_out_model, held_out_sample : ndarray of shape (n_test, n)
    held_out_covered : ndarray of bool of shape (n_test,)
    held_out_diagnostics : dict of str to ndarray of shape (n_test,)
    held_out_energy_ratio : ndarray of shape (n_test,) or None
        ``E / E(upright)`` at the held-out states; ``None`` for a system that
        is not a robot (:func:`~lyapest.compare.is_robot`).
    planes : list of PlaneComparison
    train_states : ndarray of shape (N_train, n)
        For the coverage figure (a seeded subsample of at most 50000).
    train_energy_ratio, train_distance : ndarray of shape (N_train,) or None
        Energy ratio and distance to upright of those states (robots only).
    estimator : SpectrumEstimator
        The estimator fitted to the training episodes.
    """

    system: System
    metrics: dict
    held_out_states: np.ndarray
    held_out_model: np.ndarray
    held_out_sample: np.ndarray
    held_out_covered: np.ndarray
    held_out_diagnostics: dict
    held_out_energy_ratio: np.ndarray | None
    planes: list[PlaneComparison]
    train_states: np.ndarray
    train_energy_ratio: np.ndarray | None
    train_distance: np.ndarray | None
    estimator: Any = None


# -- the comparison -------------------------------------------------------------------
def _split(ds: TrajectoryDataset, fraction: float, rng: np.random.Generator):
    """(train, test) by whole episodes, or in time inside each episode if there are few."""
    n_ep = ds.n_episodes
    if n_ep >= 5:
        order = rng.permutation(n_ep)
        n_test = max(1, int(round(fraction * n_ep)))
        return ds.subset(np.sort(order[n_test:])), ds.subset(np.sort(order[:n_test]))
    train_s, train_a, test_s, test_a = [], [], [], []
    for sl in ds.episodes():
        s, a = ds.states[sl], ds.actions[sl]
        cut = int(round((1.0 - fraction) * s.shape[0]))
        if cut < 2 or s.shape[0] - cut < 2:
            raise ValueError(
                "the dataset is too short to hold out data: give more episodes (at least 5) "
                "or longer ones"
            )
        train_s.append(s[:cut])
        train_a.append(a[:cut])
        test_s.append(s[cut:])
        test_a.append(a[cut:])

    def build(states, actions):
        return TrajectoryDataset.from_episodes(
            states,
            actions if ds.action_dim else None,
            dt=ds.dt,
            state_names=ds.state_names,
            action_names=ds.action_names if ds.action_dim else None,
            periods=ds.periods,
        )

    return build(train_s, train_a), build(test_s, test_a)


def _subsample(ds: TrajectoryDataset, fraction: float, order: np.ndarray) -> TrajectoryDataset:
    """The first ``fraction`` of the episodes in ``order`` (or of every episode in time)."""
    if fraction >= 1.0:
        return ds
    if ds.n_episodes >= 8:
        count = max(1, int(round(fraction * ds.n_episodes)))
        return ds.subset(np.sort(order[:count]))
    states, actions = [], []
    for sl in ds.episodes():
        cut = max(2, int(round(fraction * (sl.stop - sl.start))))
        states.append(ds.states[sl][:cut])
        actions.append(ds.actions[sl][:cut])
    return TrajectoryDataset.from_episodes(
        states,
        actions if ds.action_dim else None,
        dt=ds.dt,
        state_names=ds.state_names,
        action_names=ds.action_names if ds.action_dim else None,
        periods=ds.periods,
    )


def _log(progress: Callable[[str], None] | None, message: str) -> None:
    if progress is not None:
        progress(message)


def compare(
    system: System | str,
    dataset: TrajectoryDataset,
    *,
    horizon: int | None = None,
    landscape_horizon: int | None = None,
    grid: int | None = None,
    n_test: int = 2000,
    test_fraction: float = _TEST_FRACTION,
    learning_fractions: Sequence[float] = (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0),
    neighbor_factors: Sequence[float] = (1.25, 1.5, 2.0, 3.0, 4.0),
    coverage_quantile: float = 0.95,
    estimator: SpectrumEstimator | None = None,
    estimator_params: Mapping[str, Any] | None = None,
    dataset_kind: str | None = None,
    dataset_info: Mapping[str, Any] | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> Comparison:
    """Spectra from an estimator (default: from data) against the model's, on any system.

    Parameters
    ----------
    system : System or str
        Any system (an object, or a registered name), with the dataset's
        ``dt``. For a robot (:func:`~lyapest.compare.is_robot`) the report
        adds the physical coverage (energy, distance to upright); facts the
        system does not give come from the data: landscape ranges from the
        recorded extent, the base state from the data's middle
        (:func:`lyapest.grid.data_grid`, :func:`lyapest.grid.data_reference_state`).
    dataset : TrajectoryDataset
        Its dimensions, ``dt`` and periodic coordinates must match the system.
    horizon : int, optional
        Steps of the held-out comparison; default
        :data:`HELD_OUT_HORIZON_SECONDS` (1 s) in steps.
    landscape_horizon : int, optional
        Steps of the landscapes; default
        :func:`lyapest.landscape.default_horizon` (0.4 s for the pendulum and
        the cart-pole, 2 s for the double pendulum: the RL rewards' horizon),
        or ``horizon`` for a system without ``facts.horizon_seconds``.
    grid : int, optional
        Points per landscape axis; default the system's ``facts.report_grid``
        (61 for the one plane of the pendulum and the cart-pole, 41 for the
        double pendulum's six, 41 for a system that does not say).
    n_test : int, default=2000
        Held-out states compared (drawn from the held-out episodes).
    test_fraction : float, default=0.1
        Episodes held out.
    learning_fractions : sequence of float
        Fractions of the training episodes for the learning curve.
    neighbor_factors : sequence of float
        Neighbourhood sizes of the neighbour curve, as multiples of the fit
        dimension (2 is the default neighbourhood).
    coverage_quantile : float, default=0.95
        See :class:`Coverage`.
    estimator : SpectrumEstimator, optional
        An *unfitted* estimator (:mod:`lyapest.estimator`) to put against the
        model; each fit works on a copy (:func:`sklearn.base.clone`): the
        training episodes, then the learning curve's subsets and, if the
        estimator has an ``n_neighbors`` parameter, the neighbour curve's
        sizes. Default ``SampleLyapunov(horizon=horizon, on_degenerate=
        "ignore", n_neighbors=None, **estimator_params)`` (degenerate fits are
        counted in the diagnostics instead of warned about; the rule's
        neighbour count, as for every spectrum at arbitrary states). Fitted attributes an estimator
        may have and the report then uses: ``maps_`` (local maps: the
        neighbourhood size of the coverage test, the path separation at the
        model's maximum), ``order_`` and ``fit_diagnostics_``.
    estimator_params : mapping, optional
        Parameters of the default :class:`SampleLyapunov`; only without
        ``estimator``.
    dataset_kind : {"rest", "random"}, optional
        For the targets: the upright-maximum target applies to random-start
        data only.
    dataset_info : mapping, optional
        Name, path and checksum of the dataset, copied into the metrics.
    seed : int, default=0
        Seeds the split and the draw of held-out states.
    progress : callable, optional
        Called with a line of text at each stage.

    Returns
    -------
    Comparison

    Raises
    ------
    ValueError
        If the dataset does not match the system, the system has a single
        coordinate (no landscape planes), or ``estimator`` is not an estimator.
    """
    t_start = time.perf_counter()
    timing: dict[str, float] = {}
    system = _as_system(system)
    if system.state_dim < 2:
        raise ValueError(
            f"{system.name} has {system.state_dim} state coordinate; compare draws landscape "
            "planes and needs at least two"
        )
    truth = ModelEstimator(system, chunk_size=4096).fit(dataset)  # checks the dataset
    horizon = (
        seconds_to_steps(HELD_OUT_HORIZON_SECONDS, system.dt) if horizon is None else int(horizon)
    )
    # default_horizon converts the system's default seconds with its dt.
    if landscape_horizon is None:
        has_default = system.facts.horizon_seconds is not None
        landscape_horizon = default_horizon(system) if has_default else horizon
    landscape_horizon = int(landscape_horizon)
    if horizon < 1 or landscape_horizon < 1:
        raise ValueError(
            f"horizon={horizon} and landscape_horizon={landscape_horizon} must be positive "
            "numbers of steps"
        )
    grid = system.facts.report_grid if grid is None else int(grid)
    if grid < 3:
        raise ValueError(f"grid={grid} must be at least 3 points per axis")
    prototype = _prototype(estimator, estimator_params, horizon)
    rng = np.random.default_rng(seed)

    # -- split, fit, coverage --------------------------------------------------------
    train, test = _split(dataset, test_fraction, rng)
    n_features = dataset.state_dim + dataset.action_dim
    _log(progress, f"fitting {train.n_transitions:,} transitions ({train.n_episodes} episodes)")
    t0 = time.perf_counter()
    est = clone(prototype).fit(train)
    timing["fit"] = time.perf_counter() - t0
    maps = getattr(est, "maps_", None)
    order = getattr(est, "order_", None)
    # Coverage counts neighbours as the estimator does, and the fit's dimension is
    # the fitted maps' own (discrete actions are matched, not regressed on); an
    # estimator without a neighbourhood gets the default one of the data's dimension.
    if maps is not None:
        k_fit, p = maps.n_neighbors_, maps.n_coefficients_
    else:
        k_fit = default_n_neighbors(n_features, auto_order(n_features))
        p = None if order is None else n_coefficients(n_features, order)
    coverage = Coverage(train, k_fit, coverage_quantile)

    # -- held-out states ---------------------------------------------------------------
    t0 = time.perf_counter()
    pick = rng.choice(test.n_samples, size=min(n_test, test.n_samples), replace=False)
    states = test.states[np.sort(pick)]
    _log(progress, f"spectra at {states.shape[0]:,} held-out states, horizon {horizon} steps")
    model = truth.spectrum(states, horizon=horizon)
    sample, fits = est.spectrum(states, horizon=horizon, return_diagnostics=True)
    diag = _reliability(fits, coverage, states)
    covered = coverage.covered(states)
    timing["held_out"] = time.perf_counter() - t0
    held_out = {
        "horizon_steps": horizon,
        "horizon_seconds": horizon * system.dt,
        "n_states": int(states.shape[0]),
        "n_covered": int(covered.sum()),
        "covered": error_metrics(sample[covered], model[covered]),
        "all": error_metrics(sample, model),
    }
    held_out["suple_spearman"] = held_out["covered"]["suple_spearman"]
    held_out["maxle_spearman"] = held_out["covered"]["maxle_spearman"]
    abs_err = np.abs(suple(sample) - suple(model))
    fit_diagnostics = getattr(est, "fit_diagnostics_", None)
    reliability = {
        "unreliable_fraction_held_out": float(diag["unreliable"].mean()),
        "degenerate_fraction_held_out": float(diag["degenerate"].mean()),
        "spearman_error_vs_coverage_ratio": _spearman(abs_err, diag["coverage_ratio"]),
        "spearman_error_vs_relative_residual": _spearman(abs_err, diag["relative_residual"]),
        "suple_mae_reliable": float(abs_err[~diag["unreliable"]].mean())
        if (~diag["unreliable"]).any()
        else None,
        "suple_mae_unreliable": float(abs_err[diag["unreliable"]].mean())
        if diag["unreliable"].any()
        else None,
        "fit_degenerate_fraction": None
        if fit_diagnostics is None
        else float(fit_diagnostics.degenerate.mean()),
    }

    # -- landscapes ----------------------------------------------------------------------
    t0 = time.perf_counter()
    base_state = data_reference_state(system, dataset.states)
    axes = data_grid(system, dataset.states, grid, base_state=base_state)
    planes = _landscapes(system, est, coverage, axes, base_state, landscape_horizon, progress)
    for pc in planes:
        pc.analysis = _analyse_plane(pc, system)
        for region in ("covered", "grid"):
            if pc.analysis[region] is not None:
                pc.analysis[region]["path_separation_at_model_argmax"] = (
                    None
                    if maps is None
                    else path_separation(
                        system, maps, pc.analysis[region]["model_argmax"], landscape_horizon
                    )
                )
    reliability["unreliable_fraction_grid"] = float(
        np.mean(np.concatenate([pc.unreliable.ravel() for pc in planes]))
    )
    timing["landscapes"] = time.perf_counter() - t0

    # -- learning and neighbour curves -------------------------------------------------
    # Every point is a fresh copy of the estimator fitted to its data (SampleLyapunov
    # with on_degenerate="ignore" fits only its local maps: the along-data fits wait
    # for a use the curves never make).
    t0 = time.perf_counter()
    eval_states, eval_model = states[covered], model[covered]

    def refit_spectra(data: TrajectoryDataset, **change) -> np.ndarray:
        fitted = clone(prototype).set_params(**change).fit(data)
        return fitted.spectrum(eval_states, horizon=horizon)

    learning = []
    ep_order = np.random.default_rng(seed + 1).permutation(train.n_episodes)
    for fraction in sorted({float(f) for f in learning_fractions}):
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"learning fraction {fraction!r} must be in (0, 1]")
        sub = _subsample(train, fraction, ep_order)
        if sub.n_transitions <= 2 * k_fit:
            continue
        _log(progress, f"learning curve: {sub.n_transitions:,} transitions")
        s = sample[covered] if fraction >= 1.0 else refit_spectra(sub)
        learning.append(
            {"fraction": fraction, "n_transitions": sub.n_transitions, **_curve_row(s, eval_model)}
        )
    neighbours = []
    if p is not None and "n_neighbors" in prototype.get_params():
        ks = {max(p + 1, int(round(float(f) * p))) for f in neighbor_factors}
        for k in sorted(ks | {k_fit}):
            if k > train.n_transitions:
                continue
            _log(progress, f"neighbour curve: k = {k}")
            s = sample[covered] if k == k_fit else refit_spectra(train, n_neighbors=k)
            neighbours.append({"n_neighbors": k, "factor": k / p, **_curve_row(s, eval_model)})
    timing["curves"] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_start

    summary = coverage_summary(system, train)
    summary.update(
        {
            "definition": (
                f"a state is covered when its k-th nearest training state (k = {coverage.k}) "
                f"is no farther than for {coverage_quantile:.0%} of the training states "
                "themselves, in coordinates scaled by their standard deviations (angles "
                "periodic)"
            ),
            "n_neighbors": coverage.k,
            "quantile": coverage_quantile,
            "radius_scaled": coverage.radius,
            "scale": dict(zip(dataset.state_names, coverage.scale.tolist(), strict=True)),
            "held_out_covered_fraction": float(covered.mean()),
            "landscape_covered_fraction": {
                "-".join(pc.names): float(pc.covered.mean()) for pc in planes
            },
        }
    )
    metrics = {
        "system": system.name,
        "dataset": {
            **dict(dataset_info or {}),
            "kind": dataset_kind,
            "n_samples": dataset.n_samples,
            "n_episodes": dataset.n_episodes,
            "n_transitions": dataset.n_transitions,
            "n_train_transitions": train.n_transitions,
            "n_train_episodes": train.n_episodes,
            "n_test_episodes": test.n_episodes,
            "dt": dataset.dt,
        },
        "parameters": {
            "horizon_steps": horizon,
            "horizon_seconds": horizon * system.dt,
            "landscape_horizon_steps": landscape_horizon,
            "landscape_horizon_seconds": landscape_horizon * system.dt,
            "grid_points": grid,
            "n_test": int(states.shape[0]),
            "test_fraction": test_fraction,
            "seed": seed,
            "estimator": _describe(est),
            "order": order,
            "n_neighbors": None if maps is None else maps.n_neighbors_,
            "fit_dimension": p,
            "system_parameters": jsonable(system.parameters),
        },
        "coverage": summary,
        "held_out": held_out,
        "suple_spearman": held_out["suple_spearman"],
        "maxle_spearman": held_out["maxle_spearman"],
        "landscapes": [pc.analysis for pc in planes],
        "landscape_argmax": _argmax_summary(planes),
        "learning_curve": learning,
        "neighbor_curve": neighbours,
        "reliability": reliability,
        "timing_seconds": timing,
    }
    metrics["targets"] = _targets(system, metrics, dataset_kind)
    sub_train = train.states
    if sub_train.shape[0] > 50_000:
        sub_train = sub_train[
            np.random.default_rng(seed + 2).choice(sub_train.shape[0], 50_000, replace=False)
        ]
    robot = is_robot(system)
    return Comparison(
        system=system,
        metrics=jsonable(metrics),
        held_out_states=states,
        held_out_model=model,
        held_out_sample=sample,
        held_out_covered=covered,
        held_out_diagnostics=diag,
        held_out_energy_ratio=energy_ratio(system, states) if robot else None,
        planes=planes,
        train_states=sub_train,
        train_energy_ratio=energy_ratio(system, sub_train) if robot else None,
        train_distance=distance_to_upright(system, sub_train) if robot else None,
        estimator=est,
    )


def _prototype(
    estimator: SpectrumEstimator | None, params: Mapping[str, Any] | None, horizon: int
) -> SpectrumEstimator:
    """The unfitted estimator that every fit of the comparison clones."""
    if estimator is None:
        # The rule's neighbour count (not "auto", which tunes the global lambda_1):
        # the state spectra compared here were measured at it.
        defaults = {"on_degenerate": "ignore", "n_neighbors": None}
        return SampleLyapunov(horizon=horizon, **{**defaults, **dict(params or {})})
    if params:
        raise ValueError(
            f"estimator_params={dict(params)!r} apply to the default SampleLyapunov only; "
            f"set them on estimator={type(estimator).__name__}(...) instead"
        )
    if not isinstance(estimator, SpectrumEstimator) or not hasattr(estimator, "get_params"):
        raise ValueError(
            f"estimator={type(estimator).__name__} is not an estimator: give an unfitted "
            "scikit-learn style object with get_params, fit(dataset) and spectrum(states, "
            "action, horizon), such as lyapest.SampleLyapunov(n_neighbors=60)"
        )
    return estimator


def _describe(est) -> dict[str, Any]:
    """The estimator's parameters for the metrics; a system by its name, other objects by repr."""

    def plain(value):
        if isinstance(value, System):
            return value.name
        if value is None or isinstance(value, (str, int, float, bool, list, tuple, np.ndarray)):
            return value
        return repr(value)

    return jsonable({k: plain(v) for k, v in est.get_params().items()})


def _reliability(
    fits: SpectrumDiagnostics, coverage: Coverage, states: np.ndarray
) -> dict[str, np.ndarray]:
    """The report's per-state diagnostics from the estimator's and the coverage test.

    ``coverage_ratio`` (largest along the predicted path, or at the start state
    for an estimator that reports no path), ``relative_residual`` and
    ``radius`` (largest), ``degenerate`` (any), ``unreliable`` (the path leaves
    coverage or a fit is degenerate); every array has the batch shape.
    """
    if fits.path is None:
        ratio = coverage.ratio(states.reshape(-1, states.shape[-1])).reshape(states.shape[:-1])
    else:
        ratio = coverage.largest_ratio(fits.path)
    return {
        "coverage_ratio": ratio,
        "relative_residual": fits.relative_residual,
        "radius": fits.radius,
        "degenerate": fits.degenerate,
        "unreliable": fits.degenerate | (ratio > 1.0),
    }


def _landscapes(system, est, coverage, axes, at, horizon, progress) -> list[PlaneComparison]:
    """Model and sample landscapes on the system's report planes, with reliability."""
    pairs = system.facts.planes
    grid = next(iter(axes.values())).size
    if pairs is None:
        _log(progress, f"landscapes: every plane of {grid}x{grid}, horizon {horizon} steps")
        models = pairwise_landscapes(system, axes, horizon, at=at)
        samples = pairwise_landscapes(
            system, axes, horizon, at=at, spectra=est, return_diagnostics=True
        )
    else:
        _log(progress, f"landscapes: {len(pairs)} plane(s) of {grid}x{grid}, horizon {horizon}")
        models = [compute_landscape(system, axes, horizon, vary=pair, at=at) for pair in pairs]
        samples = [
            compute_landscape(
                system, axes, horizon, vary=pair, at=at, spectra=est, return_diagnostics=True
            )
            for pair in pairs
        ]
    out = []
    for land, (sample, fits) in zip(models, samples, strict=True):
        diag = _reliability(fits, coverage, land.states())
        start_ratio = coverage.ratio(land.states().reshape(-1, system.state_dim))
        start_ratio = start_ratio.reshape(land.shape)
        out.append(
            PlaneComparison(
                model=land,
                sample=sample,
                covered=start_ratio <= 1.0,
                start_ratio=start_ratio,
                coverage_ratio=diag["coverage_ratio"],
                relative_residual=diag["relative_residual"],
                unreliable=diag["unreliable"],
            )
        )
    return out
