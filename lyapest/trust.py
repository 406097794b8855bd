"""A spectrum from data that says where it can be trusted.

:func:`trusted_spectrum` returns, at each query state, the sample-based
truncated spectrum of a fitted :class:`lyapest.SampleLyapunov` together with
reliability measures taken from the estimator and its data alone (no model):

``start_ratio``
    The start state's ``k``-th-nearest-neighbour distance to the recorded
    states over the data's own ``k``-NN scale (:class:`lyapest.compare.Coverage`:
    covered where ``<= 1``).
``path_ratio``
    The largest such ratio along the path the local predictor followed over
    the horizon (:attr:`lyapest.estimator.SpectrumDiagnostics.path`).
``relative_residual``, ``radius``
    The largest relative residual and neighbourhood radius of the local fits
    along that path.
``bootstrap``
    The standard deviation of SuPLE over ``n_bootstrap`` refits on random
    halves of the recorded episodes (half-sampling: every neighbourhood is
    redrawn from other data).

Every measure grows as trust falls. Which one ranks the actual error best was
measured against the model's exact spectra on the built-in rest-start
datasets (``docs/rl.md``, "When to trust a data-driven reward";
``docs/results/trust_calibration.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.base import clone
from sklearn.utils.validation import check_is_fitted

from lyapest.compare.coverage import Coverage
from lyapest.dataset import TrajectoryDataset
from lyapest.sample import SampleLyapunov
from lyapest.spectrum import suple
from lyapest.validation import as_states, check_int

__all__ = ["TRUST_MEASURES", "TrustedSpectrum", "trusted_spectrum"]

#: The reliability measures of :class:`TrustedSpectrum`, each larger where trust is lower.
TRUST_MEASURES = ("start_ratio", "path_ratio", "relative_residual", "radius", "bootstrap")


@dataclass(frozen=True)
class TrustedSpectrum:
    """Sample-based spectra at states with the estimator's own reliability measures.

    Attributes
    ----------
    spectra : ndarray of shape (batch, n)
        Truncated spectra, sorted descending (the estimator's unit: nat/s by default).
    suple : ndarray of shape (batch,)
        Their sum of positive exponents.
    measures : dict of str to ndarray of shape (batch,)
        The measures named in :data:`TRUST_MEASURES` (``bootstrap`` only when
        ``n_bootstrap > 0``); larger is less trustworthy.
    covered : ndarray of bool of shape (batch,)
        ``start_ratio <= 1``: the start state lies in the data.
    """

    spectra: np.ndarray
    suple: np.ndarray
    measures: dict
    covered: np.ndarray


def trusted_spectrum(
    estimator: SampleLyapunov,
    dataset: TrajectoryDataset,
    states,
    action=None,
    horizon: int | None = None,
    *,
    coverage: Coverage | None = None,
    n_bootstrap: int = 0,
    seed: int = 0,
) -> TrustedSpectrum:
    """Truncated spectra from data at states, with how far each can be trusted.

    Parameters
    ----------
    estimator : SampleLyapunov
        Fitted to ``dataset``.
    dataset : TrajectoryDataset
        The data it was fitted to (the coverage test and the bootstrap redraw it).
    states : array_like of shape (batch, n)
    action : array_like of shape (m,) or (batch, m), optional
        Held constant over the horizon; default zero.
    horizon : int, optional
        Steps; default the estimator's.
    coverage : Coverage, optional
        Default ``Coverage(dataset, k)`` with the estimator's neighbour count ``k``.
    n_bootstrap : int, default=0
        Half-sample refits for the ``bootstrap`` measure (each costs one more
        evaluation of the spectra; 0 leaves the measure out).
    seed : int, default=0
        Draws the halves.

    Returns
    -------
    TrustedSpectrum

    Raises
    ------
    ValueError
        If ``n_bootstrap`` is negative, or positive for a dataset of fewer than
        four episodes (a half would hold fewer than two).
    """
    check_is_fitted(estimator, "maps_")
    x, _ = as_states(states, estimator.state_dim_)
    n_bootstrap = check_int(n_bootstrap, "n_bootstrap", 0)
    if n_bootstrap and dataset.n_episodes < 4:
        raise ValueError(
            f"n_bootstrap={n_bootstrap} needs a dataset of at least 4 episodes to halve, "
            f"got {dataset.n_episodes}; give n_bootstrap=0"
        )
    if coverage is None:
        coverage = Coverage(dataset, estimator.maps_.n_neighbors_)
    spectra, fits = estimator.spectrum(x, action, horizon, return_diagnostics=True)
    start = coverage.ratio(x)
    measures = {
        "start_ratio": start,
        "path_ratio": coverage.largest_ratio(fits.path),
        "relative_residual": fits.relative_residual,
        "radius": fits.radius,
    }
    if n_bootstrap:
        rng = np.random.default_rng(seed)
        half = dataset.n_episodes // 2
        draws = np.empty((n_bootstrap, x.shape[0]))
        for b in range(n_bootstrap):
            pick = np.sort(rng.choice(dataset.n_episodes, half, replace=False))
            refit = clone(estimator).fit(dataset.subset(pick))
            draws[b] = suple(refit.spectrum(x, action, horizon))
        measures["bootstrap"] = draws.std(axis=0)
    return TrustedSpectrum(spectra, suple(spectra), measures, start <= 1.0)
