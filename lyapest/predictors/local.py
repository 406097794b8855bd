"""The local fit at the query, as a predictor's step: its own, and the others' fallback."""

from __future__ import annotations

import numpy as np

from lyapest.local_maps import LocalLinearMaps

__all__ = ["local_step", "with_local_fits"]


def local_step(maps: LocalLinearMaps, x: np.ndarray, u: np.ndarray):
    """One step of the local-fit predictor at a batch of queries.

    Parameters
    ----------
    maps : LocalLinearMaps
        Fitted.
    x : ndarray of shape (batch, n)
    u : ndarray of shape (batch, m)
        Checked actions (:meth:`LocalLinearMaps.query_actions`).

    Returns
    -------
    prediction, jacobian, degenerate, relative_residual, radius : ndarray
        The successor, the state Jacobian and the fit's diagnostics
        (:class:`~lyapest.local_maps.LocalFit`), in the order every
        predictor's ``step`` returns them.
    """
    fit = maps.local_fit(x, u, report=False)
    return fit.prediction, fit.A, fit.degenerate, fit.relative_residual, fit.radius


def with_local_fits(maps, x, u, near, interpolated):
    """A predictor's outputs at the queries ``near``, the local fit at the query elsewhere.

    Parameters
    ----------
    maps : LocalLinearMaps
    x, u : ndarray of shape (batch, n), (batch, m)
    near : ndarray of bool of shape (batch,)
    interpolated : tuple of ndarray
        Prediction, Jacobian, degenerate, relative residual and radius at
        ``x[near]`` (a predictor's ``step`` outputs, :func:`local_step`).

    Returns
    -------
    tuple of ndarray
        The same five, for the whole batch.
    """
    local = local_step(maps, x[~near], u[~near])
    merged = []
    for near_part, far_part in zip(interpolated, local, strict=True):
        whole = np.empty((len(x), *far_part.shape[1:]), dtype=far_part.dtype)
        whole[near], whole[~near] = near_part, far_part
        merged.append(whole)
    return tuple(merged)
