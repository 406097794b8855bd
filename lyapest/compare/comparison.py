"""The comparison itself: split, fit, held-out states, landscapes and curves.

See :mod:`lyapest.compare` for the definitions; :func:`compare` returns a
:class:`Comparison` that :func:`lyapest.compare.write_report` renders.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lyapest.compare.coverage import (
    Coverage,
    _as_robot,
    coverage_summary,
    distance_to_upright,
    energy_ratio,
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
from lyapest.estimator import ModelEstimator, SpectrumDiagnostics
from lyapest.grid import default_horizon
from lyapest.landscape import Landscape, compute_landscape, pairwise_landscapes
from lyapest.landscape_result import jsonable
from lyapest.local_maps import LocalLinearMaps
from lyapest.sample import SampleLyapunov, predictor_spectra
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
    held_out_energy_ratio : ndarray of shape (n_test,)
        ``E / E(upright)`` at the held-out states.
    planes : list of PlaneComparison
    train_states : ndarray of shape (N_train, n)
        For the coverage figure (a seeded subsample of at most 50000).
    """

    system: System
    metrics: dict
    held_out_states: np.ndarray
    held_out_model: np.ndarray
    held_out_sample: np.ndarray
    held_out_covered: np.ndarray
    held_out_diagnostics: dict
    held_out_energy_ratio: np.ndarray
    planes: list[PlaneComparison]
    train_states: np.ndarray
    train_energy_ratio: np.ndarray
    train_distance: np.ndarray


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
    estimator_params: Mapping[str, Any] | None = None,
    dataset_kind: str | None = None,
    dataset_info: Mapping[str, Any] | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> Comparison:
    """Sample-based against model-based truncated spectra on one robot.

    Parameters
    ----------
    system : System or str
        A robot (:func:`~lyapest.compare.is_robot`), with the dataset's ``dt``.
    dataset : TrajectoryDataset
        Its dimensions, ``dt`` and periodic coordinates must match the system.
    horizon : int, optional
        Steps of the held-out comparison; default
        :data:`HELD_OUT_HORIZON_SECONDS` (1 s) in steps.
    landscape_horizon : int, optional
        Steps of the landscapes; default
        :func:`lyapest.landscape.default_horizon` (0.4 s for the pendulum and
        the cart-pole, 2 s for the double pendulum: the RL rewards' horizon).
    grid : int, optional
        Points per landscape axis; default the system's ``facts.report_grid``
        (61 for the one plane of the pendulum and the cart-pole, 41 for the
        double pendulum's six).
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
    estimator_params : mapping, optional
        Parameters of :class:`SampleLyapunov` (default ``on_degenerate=
        "ignore"``: degenerate fits are counted in the diagnostics instead).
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
        If the system is not a robot or the dataset does not match it.
    """
    t_start = time.perf_counter()
    timing: dict[str, float] = {}
    system = _as_robot(system)
    truth = ModelEstimator(system, chunk_size=4096).fit(dataset)  # checks the dataset
    horizon = (
        seconds_to_steps(HELD_OUT_HORIZON_SECONDS, system.dt) if horizon is None else int(horizon)
    )
    # default_horizon converts the system's default seconds with its dt.
    landscape_horizon = (
        default_horizon(system) if landscape_horizon is None else int(landscape_horizon)
    )
    if horizon < 1 or landscape_horizon < 1:
        raise ValueError(
            f"horizon={horizon} and landscape_horizon={landscape_horizon} must be positive "
            "numbers of steps"
        )
    grid = system.facts.report_grid if grid is None else int(grid)
    if grid < 3:
        raise ValueError(f"grid={grid} must be at least 3 points per axis")
    params = {"on_degenerate": "ignore", **dict(estimator_params or {})}
    rng = np.random.default_rng(seed)

    # -- split, fit, coverage --------------------------------------------------------
    train, test = _split(dataset, test_fraction, rng)
    _log(progress, f"fitting {train.n_transitions:,} transitions ({train.n_episodes} episodes)")
    t0 = time.perf_counter()
    est = SampleLyapunov(horizon=horizon, **params).fit(train)
    timing["fit"] = time.perf_counter() - t0
    # The fit's own dimension: discrete actions are matched, not regressed on.
    p, k_default = est.maps_.n_coefficients_, est.maps_.n_neighbors_
    coverage = Coverage(train, est.maps_.n_neighbors_, coverage_quantile)
    map_params = {k: v for k, v in est.maps_.get_params().items()}

    def map_maker(data: TrajectoryDataset, **change) -> LocalLinearMaps:
        return LocalLinearMaps(**{**map_params, **change}).fit(data)

    # -- held-out states ---------------------------------------------------------------
    t0 = time.perf_counter()
    pick = rng.choice(test.n_samples, size=min(n_test, test.n_samples), replace=False)
    states = test.states[np.sort(pick)]
    _log(progress, f"spectra at {states.shape[0]:,} held-out states, horizon {horizon} steps")
    model = truth.spectrum(states, horizon=horizon)
    sample, fits = est.spectrum(states, horizon=horizon, return_diagnostics=True)
    diag = _reliability(fits, coverage)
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
        "fit_degenerate_fraction": float(est.fit_diagnostics_.degenerate.mean()),
    }

    # -- landscapes ----------------------------------------------------------------------
    t0 = time.perf_counter()
    planes = _landscapes(system, est, coverage, grid, landscape_horizon, progress)
    for pc in planes:
        pc.analysis = _analyse_plane(pc, system)
        for region in ("covered", "grid"):
            if pc.analysis[region] is not None:
                pc.analysis[region]["path_separation_at_model_argmax"] = path_separation(
                    system, est.maps_, pc.analysis[region]["model_argmax"], landscape_horizon
                )
    reliability["unreliable_fraction_grid"] = float(
        np.mean(np.concatenate([pc.unreliable.ravel() for pc in planes]))
    )
    timing["landscapes"] = time.perf_counter() - t0

    # -- learning and neighbour curves -------------------------------------------------
    # Local maps alone: the same spectra as SampleLyapunov.spectrum with the same
    # parameters (a test checks it), without its local fit at every training sample,
    # which would dominate the run time of the curves.
    t0 = time.perf_counter()
    eval_states, eval_model = states[covered], model[covered]
    learning = []
    ep_order = np.random.default_rng(seed + 1).permutation(train.n_episodes)
    for fraction in sorted({float(f) for f in learning_fractions}):
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"learning fraction {fraction!r} must be in (0, 1]")
        sub = _subsample(train, fraction, ep_order)
        if sub.n_transitions <= 2 * k_default:
            continue
        _log(progress, f"learning curve: {sub.n_transitions:,} transitions")
        if fraction >= 1.0:
            s = sample[covered]
        else:
            s = predictor_spectra(map_maker(sub), eval_states, None, horizon, base=est.base)
        learning.append(
            {"fraction": fraction, "n_transitions": sub.n_transitions, **_curve_row(s, eval_model)}
        )
    neighbours = []
    ks = {max(p + 1, int(round(float(f) * p))) for f in neighbor_factors}
    for k in sorted(ks | {est.maps_.n_neighbors_}):
        if k > train.n_transitions:
            continue
        _log(progress, f"neighbour curve: k = {k}")
        if k == est.maps_.n_neighbors_:
            s = sample[covered]
        else:
            maps = map_maker(train, n_neighbors=k)
            s = predictor_spectra(maps, eval_states, None, horizon, base=est.base)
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
            "estimator": jsonable(est.get_params()),
            "order": est.order_,
            "n_neighbors": est.maps_.n_neighbors_,
            "fit_dimension": p,
            "system_parameters": jsonable(
                {f.name: getattr(system, f.name) for f in dataclasses.fields(system)}
            ),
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
    return Comparison(
        system=system,
        metrics=jsonable(metrics),
        held_out_states=states,
        held_out_model=model,
        held_out_sample=sample,
        held_out_covered=covered,
        held_out_diagnostics=diag,
        held_out_energy_ratio=energy_ratio(system, states),
        planes=planes,
        train_states=sub_train,
        train_energy_ratio=energy_ratio(system, sub_train),
        train_distance=distance_to_upright(system, sub_train),
    )


def _reliability(fits: SpectrumDiagnostics, coverage: Coverage) -> dict[str, np.ndarray]:
    """The report's per-state diagnostics from the estimator's and the coverage test.

    ``coverage_ratio`` (largest along the predicted path), ``relative_residual``
    and ``radius`` (largest), ``degenerate`` (any), ``unreliable`` (the path
    leaves coverage or a fit is degenerate); every array has the batch shape.
    """
    ratio = coverage.largest_ratio(fits.path)
    return {
        "coverage_ratio": ratio,
        "relative_residual": fits.relative_residual,
        "radius": fits.radius,
        "degenerate": fits.degenerate,
        "unreliable": fits.degenerate | (ratio > 1.0),
    }


def _landscapes(system, est, coverage, grid, horizon, progress) -> list[PlaneComparison]:
    """Model and sample landscapes on the system's report planes, with reliability."""
    pairs = system.facts.planes
    if pairs is None:
        _log(progress, f"landscapes: every plane of {grid}x{grid}, horizon {horizon} steps")
        models = pairwise_landscapes(system, grid, horizon)
        samples = pairwise_landscapes(system, grid, horizon, spectra=est, return_diagnostics=True)
    else:
        _log(progress, f"landscapes: {len(pairs)} plane(s) of {grid}x{grid}, horizon {horizon}")
        models = [compute_landscape(system, grid, horizon, vary=pair) for pair in pairs]
        samples = [
            compute_landscape(
                system, grid, horizon, vary=pair, spectra=est, return_diagnostics=True
            )
            for pair in pairs
        ]
    out = []
    for land, (sample, fits) in zip(models, samples, strict=True):
        diag = _reliability(fits, coverage)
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
