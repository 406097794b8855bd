"""The iterated local predictor: truncated spectra from data at arbitrary states.

From each state the predictor's successor and Jacobian are taken ``horizon /
evolution_steps`` times at a constant action, and the Jacobians go through
the one spectrum engine (:func:`lyapest.spectrum.accumulate_log_stretch`): a
data-driven form of the paper's Algorithm 2, the counterpart of
:func:`lyapest.model_spectrum`. The predictor is a local fit at every state
and step (:class:`~lyapest.local_maps.LocalLinearMaps`), a blend of the
local maps fitted at the recorded samples
(:class:`~lyapest.predictors.blend.BlendedMaps`), or an interpolation of
those fitted at a lattice's nodes
(:class:`~lyapest.predictors.lattice.LatticeMaps`). Used by
:meth:`lyapest.SampleLyapunov.spectrum`.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from sklearn.utils.validation import check_is_fitted

from lyapest.estimator import SpectrumDiagnostics
from lyapest.local_maps import LocalLinearMaps
from lyapest.predictors.blend import BlendedMaps
from lyapest.predictors.lattice import LatticeMaps
from lyapest.predictors.local import local_step
from lyapest.spectrum import accumulate_log_stretch, to_rate
from lyapest.validation import as_states, positive_int

__all__ = ["predictor_spectra"]


def predictor_spectra(
    maps: LocalLinearMaps | BlendedMaps | LatticeMaps,
    states,
    action=None,
    horizon: int = 20,
    *,
    base: float | None = None,
    chunk_size: int = 4096,
    return_diagnostics: bool = False,
):
    """Truncated spectra at states from fitted local maps alone (the local predictor).

    The computation behind :meth:`SampleLyapunov.spectrum`; local maps give
    the same spectra as a :class:`SampleLyapunov` with the same parameters
    without its local fit at every training sample (what the comparison's
    learning and neighbour curves need).

    Parameters
    ----------
    maps : LocalLinearMaps or BlendedMaps or LatticeMaps
        Fitted local maps (a local fit per state and step), their
        polynomials at the recorded samples blended at each state
        (:class:`~lyapest.predictors.blend.BlendedMaps`, ``predictor="blend"``), or at
        the nodes of a lattice, interpolated (:class:`~lyapest.predictors.lattice.LatticeMaps`,
        ``predictor="lattice"``).
    states : array_like of shape (n,) or (batch, n)
    action : array_like of shape (m,) or (batch, m), optional
        Held constant over the horizon; default zero (with discrete actions
        see :meth:`~lyapest.local_maps.LocalLinearMaps.query_actions`).
    horizon : int, default=20
        Steps; a multiple of ``maps.evolution_steps``.
    base : float, optional
        Logarithm base of the exponents.
    chunk_size : int, default=4096
        States predicted together.
    return_diagnostics : bool, default=False

    Returns
    -------
    spectra : ndarray of shape (n,) or (batch, n)
    diagnostics : SpectrumDiagnostics
        Only with ``return_diagnostics``.
    """
    interpolated = isinstance(maps, BlendedMaps | LatticeMaps)
    step = maps.step if interpolated else partial(local_step, maps)
    maps = maps.maps if interpolated else maps
    check_is_fitted(maps, "tree_")
    x, single = as_states(states, maps.state_dim_)
    u = maps.query_actions(action, x.shape[0])
    horizon = positive_int(horizon, "horizon")
    tau = maps.evolution_steps
    if horizon % tau:
        raise ValueError(f"horizon={horizon} must be a multiple of evolution_steps={tau}")
    n_maps = horizon // tau
    out = np.empty(x.shape)
    parts = []
    for lo in range(0, x.shape[0], chunk_size):
        sl = slice(lo, lo + chunk_size)
        fits: list = []
        acc = accumulate_log_stretch(_predictor_jacobians(step, x[sl], u[sl], n_maps, fits))
        out[sl] = to_rate(acc.total, horizon, maps.dt_, base)
        parts.append(
            SpectrumDiagnostics(
                degenerate=np.any([f[0] for f in fits], axis=0),
                relative_residual=np.max([f[1] for f in fits], axis=0),
                radius=np.max([f[2] for f in fits], axis=0),
                path=np.stack([f[3] for f in fits], axis=1) if return_diagnostics else None,
            )
        )
    diagnostics = SpectrumDiagnostics.concatenate(parts)
    # One report for the whole horizon rather than one per step.
    maps.report_degenerate(diagnostics.degenerate)
    if not return_diagnostics:
        return out[0] if single else out
    if single:
        return out[0], diagnostics
    return out, diagnostics


def _predictor_jacobians(step, x, u, n_maps, fits):
    """Yield the predictor's Jacobians along the predicted path; record each step's diagnostics."""
    for _ in range(n_maps):
        prediction, jacobian, degenerate, relative_residual, radius = step(x, u)
        fits.append((degenerate, relative_residual, radius, x))
        yield jacobian
        x = prediction
