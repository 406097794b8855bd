"""Wolf's maximum-exponent estimator for scalar series (renormalised neighbour tracking).

Kept for comparison with the literature; lyapest's default path is
:func:`lyapest.rosenstein.max_lyapunov`.

References
----------
.. [1] A. Wolf, J. B. Swift, H. L. Swinney and J. A. Vastano, "Determining
   Lyapunov exponents from a time series", Physica D 16, 285 (1985).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from lyapest.embedding import as_series, delay_embed
from lyapest.orbit_pairs import (
    default_embedding,
    default_theiler,
    is_smooth,
    point_at,
    refine_between_samples,
)
from lyapest.validation import positive_float, positive_int

__all__ = ["wolf", "WolfResult"]


@dataclass(frozen=True)
class WolfResult:
    """Largest Lyapunov exponent from Wolf's renormalised neighbour tracking.

    Attributes
    ----------
    exponent : float
        ``sum ln(d_end / d_start) / total time``, per unit time (natural log).
    log_stretch : ndarray of shape (n_segments,)
        ``ln(d_end / d_start)`` of every evolution segment.
    n_replacements : int
        Segments after which the neighbour was replaced.
    median_angle : float
        Median angle (rad) between old and new separations at replacements:
        well below 0.3 means the replacements kept the unstable direction.
    evolve : int
        Steps per segment.
    max_distance, min_distance : float
        Replacement thresholds, in the units of the series.
    dim, lag, theiler : int
        Embedding dimension, delay and Theiler window (samples).
    dt : float
        Time per sample.
    """

    exponent: float
    log_stretch: np.ndarray
    n_replacements: int
    median_angle: float
    evolve: int
    max_distance: float
    min_distance: float
    dim: int
    lag: int
    theiler: int
    dt: float


def wolf(
    x,
    dt: float = 1.0,
    *,
    dim: int | None = None,
    lag: int | None = None,
    theiler: int | None = None,
    evolve: int | None = None,
    max_distance: float | None = None,
    min_distance: float = 0.0,
    n_candidates: int = 64,
    subsample: bool | None = None,
) -> WolfResult:
    """Largest Lyapunov exponent of a scalar series by Wolf's fixed-evolution method.

    A fiducial trajectory and a neighbour are followed for ``evolve`` steps,
    and the log of the growth of their distance is accumulated. When the
    distance has grown beyond ``max_distance``, the neighbour is replaced by
    another point near the fiducial one (closer than ``max_distance``,
    farther than ``min_distance``) whose separation is best aligned with the
    old one, so that the separation stays along the most unstable direction.

    Parameters
    ----------
    x : array_like of shape (N,)
    dt : float, default=1.0
        Time per sample.
    dim, lag : int, optional
        Embedding; default :func:`lyapest.embedding.choose_embedding`.
    theiler : int, optional
        Theiler window (samples); default the mean period.
    evolve : int, optional
        Steps per segment; default the delay for a flow, 1 for a map.
    max_distance : float, optional
        Replacement threshold, in the units of ``x``; default a tenth of the
        standard deviation of ``x`` times ``sqrt(dim)`` (a tenth of the
        reconstructed attractor's RMS radius).
    min_distance : float, default=0.0
        Smallest accepted separation of a new neighbour (set it above the noise).
    n_candidates : int, default=64
        Neighbours outside the Theiler window considered per replacement; more
        candidates align better.
    subsample : bool, optional
        Refine neighbours between samples (see :func:`lyapest.rosenstein.rosenstein`); default on
        for finely sampled flows.

    Returns
    -------
    WolfResult

    Notes
    -----
    The fiducial trajectory only visits the samples ``0, evolve, 2 evolve, ...``,
    so the candidates of all of them come from one batched KD-tree query; only
    the choice among them runs segment by segment (``N / evolve`` cheap steps).
    Wolf's method is sensitive to the alignment of replacements: a separation
    off the unstable direction first grows faster than ``lambda_1`` (the
    Jacobians of flows such as Lorenz are far from normal), and each such
    replacement biases the estimate upwards. :attr:`WolfResult.median_angle`
    reports how well the replacements were aligned; :func:`lyapest.rosenstein.rosenstein`, which
    has no replacements, is the default path (:func:`lyapest.max_lyapunov`).

    Examples
    --------
    >>> from lyapest import systems
    >>> henon = systems.get("henon")
    >>> x = henon.rollout(henon.typical_state, n_steps=5000)[100:, 0]
    >>> round(wolf(x).exponent, 1)   # reference 0.419
    0.4
    """
    arr = as_series(x, allow_2d=False)
    dt = positive_float(dt, "dt")
    theiler = default_theiler(arr, theiler)
    dim, lag = default_embedding(arr, dim, lag, theiler)
    y = delay_embed(arr, dim, lag)
    m = y.shape[0]
    smooth = is_smooth(y)
    subsample = smooth if subsample is None else bool(subsample)
    evolve = (lag if smooth else 1) if evolve is None else positive_int(evolve, "evolve")
    if max_distance is None:
        max_distance = 0.1 * arr.std() * np.sqrt(dim)
    max_distance = positive_float(max_distance, "max_distance")
    min_distance = float(min_distance)
    if not 0.0 <= min_distance < max_distance:
        raise ValueError(
            f"min_distance={min_distance!r} must be non-negative and below "
            f"max_distance={max_distance!r}"
        )
    n_candidates = positive_int(n_candidates, "n_candidates")
    n_seg = (m - 1) // evolve
    if n_seg < 2 or m - (2 * theiler + 1) < 1:
        raise ValueError(
            f"x gives {m} delay vectors, too few for two segments of evolve={evolve} "
            f"steps with neighbours outside a Theiler window of {theiler}; use a longer series"
        )

    fid = np.arange(n_seg) * evolve
    cand_p, cand_d, usable = _wolf_candidates(
        y, fid, theiler, evolve, min_distance, n_candidates, subsample
    )
    logs = np.full(n_seg, np.nan)
    angles = []
    p, _ = _pick(cand_d[0], cand_p[0], usable[0], None, y, fid[0], max_distance)
    for s in range(n_seg):
        sep, d1 = None, 0.0
        if p is not None:
            d0 = np.linalg.norm(point_at(y, p) - y[fid[s]])
            sep = point_at(y, p + evolve) - y[fid[s] + evolve]
            d1 = np.linalg.norm(sep)
            if d1 > 0:
                logs[s] = np.log(d1 / d0)
            p = p + evolve
        if s + 1 == n_seg:
            break
        if p is None or not min_distance < d1 <= max_distance or p + evolve > m - 1:
            # Replace the neighbour, keeping the direction of the separation.
            nxt = s + 1
            p, angle = _pick(cand_d[nxt], cand_p[nxt], usable[nxt], sep, y, fid[nxt], max_distance)
            angles.append(angle)
    ok = np.isfinite(logs)
    if not ok.any():
        raise ValueError("no neighbour pair could be followed: the series is too short or flat")
    angles = np.array(angles)
    return WolfResult(
        exponent=float(logs[ok].sum() / (ok.sum() * evolve * dt)),
        log_stretch=logs[ok],
        n_replacements=int(angles.size),
        median_angle=float(np.nanmedian(angles)) if np.isfinite(angles).any() else np.nan,
        evolve=evolve,
        max_distance=max_distance,
        min_distance=min_distance,
        dim=dim,
        lag=lag,
        theiler=theiler,
        dt=dt,
    )


def _wolf_candidates(y, fid, theiler, evolve, min_distance, n_candidates, subsample):
    """Candidate neighbours of the fiducial points, sorted by distance.

    Returns positions (fractional when ``subsample``), distances and a mask of
    the usable ones (outside the Theiler window, beyond ``min_distance``,
    with ``evolve`` steps of future), each of shape (n_fiducial, k).
    """
    m = y.shape[0]
    k_query = min(m, n_candidates + 2 * theiler + 1)
    cand_j = cKDTree(y).query(y[fid], k=k_query)[1].reshape(fid.size, -1)
    if subsample:
        base, frac = refine_between_samples(y, np.repeat(fid, k_query), cand_j.ravel())
        cand_p = (base + frac).reshape(fid.size, -1)
    else:
        cand_p = cand_j.astype(float)
    cand_d = np.linalg.norm(point_at(y, cand_p) - y[fid][:, None, :], axis=-1)
    usable = (
        (np.abs(cand_p - fid[:, None]) > theiler)
        & (cand_d > min_distance)
        & (cand_p + evolve <= m - 1)
    )
    order = np.argsort(np.where(usable, cand_d, np.inf), axis=1, kind="stable")
    return (
        np.take_along_axis(cand_p, order, axis=1),
        np.take_along_axis(cand_d, order, axis=1),
        np.take_along_axis(usable, order, axis=1),
    )


def _pick(dist, pos, usable, direction, y, i0, max_distance):
    """Replacement neighbour of ``y[i0]``: in range and best aligned with ``direction``.

    The candidates come sorted by distance, unusable ones last. Returns the
    neighbour's (fractional) position and the angle (rad) between the new and
    the old separation (NaN when there is no old one), or ``(None, nan)`` when
    no candidate is usable.
    """
    if not usable.any():
        return None, np.nan
    ok = usable & (dist < max_distance)
    if not ok.any():
        return float(pos[0]), np.nan  # nothing close enough: the nearest usable one
    if direction is None or not np.any(direction):
        return float(pos[np.flatnonzero(ok)[0]]), np.nan
    sep = point_at(y, pos[ok]) - y[i0]
    # A separation and its opposite grow alike: compare lines, not arrows.
    cos = np.abs(sep @ direction) / (np.linalg.norm(sep, axis=1) * np.linalg.norm(direction))
    angle = np.arccos(np.clip(cos, 0.0, 1.0))
    # The smallest angle wins over the smallest distance: a separation off
    # the unstable direction first grows transiently fast (the Jacobians are
    # far from normal), which biases the exponent upwards at every replacement.
    best = int(np.argmin(angle))
    return float(pos[ok][best]), float(angle[best])
