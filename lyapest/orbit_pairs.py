"""Pairs of nearby delay vectors, shared by the maximum-exponent estimators.

Rosenstein's (:mod:`lyapest.rosenstein`) and Wolf's (:mod:`lyapest.wolf`)
methods both follow pairs of nearby states of a delay embedding. This module
holds what they share: their default Theiler window and embedding, the
refinement of a neighbour to the closest point between two samples of its
orbit, and delay vectors at fractional sample positions.
"""

from __future__ import annotations

import numpy as np

from lyapest.embedding import choose_embedding, mean_period
from lyapest.reliability import looks_like_flow
from lyapest.validation import nonnegative_int, positive_int

__all__ = [
    "is_smooth",
    "refine_between_samples",
    "default_theiler",
    "default_embedding",
    "point_at",
]


def is_smooth(y: np.ndarray) -> bool:
    """Whether consecutive delay vectors lie close together along the orbit.

    True for a finely sampled flow (median step below a tenth of the RMS
    radius of the reconstructed attractor, :func:`lyapest.reliability.looks_like_flow`),
    false for a map.
    """
    return looks_like_flow(y)


def refine_between_samples(y: np.ndarray, i: np.ndarray, j: np.ndarray):
    """Place each neighbour at the closest point of its orbit between samples.

    On a finely sampled flow, the nearest *sample* of another pass of the orbit
    is off by up to half a sampling step along the flow, a separation that
    does not grow (the flow direction has exponent zero) and so flattens the
    divergence curve. Projecting ``y_i`` onto the segments ``y_{j-1} y_j``
    and ``y_j y_{j+1}`` removes that component to first order.

    Returns
    -------
    base : ndarray of int, frac : ndarray of float in [0, 1)
        The neighbour is ``(1 - frac) y_base + frac y_{base+1}``.
    """
    m = y.shape[0]
    jj = np.clip(j, 1, m - 2)
    offset = np.zeros(i.shape[0])
    best = np.linalg.norm(y[i] - y[j], axis=1)
    for sign in (1, -1):
        seg = y[jj + sign] - y[jj]
        alpha = np.einsum("ij,ij->i", y[i] - y[jj], seg) / np.maximum(
            np.einsum("ij,ij->i", seg, seg), np.finfo(float).tiny
        )
        alpha = np.clip(alpha, 0.0, 1.0)
        dist = np.linalg.norm(y[i] - y[jj] - alpha[:, None] * seg, axis=1)
        better = dist < best
        offset[better] = sign * alpha[better] + (jj[better] - j[better])
        best[better] = dist[better]
    position = j + offset
    base = np.floor(position).astype(np.intp)
    return base, position - base


def default_theiler(arr: np.ndarray, theiler) -> int:
    """``theiler`` checked, or the mean period of ``arr`` in samples (rounded up)."""
    if theiler is None:
        return int(np.ceil(mean_period(arr)))
    return nonnegative_int(theiler, "theiler")


def default_embedding(arr: np.ndarray, dim, lag, theiler) -> tuple[int, int]:
    """``(dim, lag)`` checked, the missing ones from :func:`lyapest.embedding.choose_embedding`."""
    if dim is None or lag is None:
        choice = choose_embedding(arr, lag=lag, dim=dim, theiler=theiler)
        dim, lag = choice.dim, choice.lag
    return positive_int(dim, "dim"), positive_int(lag, "lag")


def point_at(y: np.ndarray, p) -> np.ndarray:
    """Delay vector at a fractional sample position (linear interpolation)."""
    p = np.asarray(p, dtype=float)
    b = np.minimum(np.floor(p).astype(np.intp), y.shape[0] - 1)
    f = (p - b)[..., None]
    return y[b] + f * (y[np.minimum(b + 1, y.shape[0] - 1)] - y[b])
