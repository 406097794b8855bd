"""Classic maximum-exponent estimators for scalar series: Rosenstein (1993) and Wolf (1985).

Both reconstruct the state by a delay embedding (:mod:`lyapest.embedding`) and
follow pairs of nearby states found by the same batched KD-tree search with a
Theiler window (:func:`lyapest.embedding.nearest_neighbors`), so time and
memory grow linearly with the series length.

:func:`max_lyapunov` is lyapest's default maximum-exponent path for a scalar
series: with only ``dt`` given it picks the delay (average mutual
information), the dimension (false nearest neighbours), the Theiler window
(mean period), the length of the divergence curve (until it saturates) and the
fit range (the longest stretch of constant slope), then runs
:func:`rosenstein`. The full spectrum of an embedded series, with spurious
exponents flagged, is :func:`lyapest.embedded_spectra.embedded_spectrum`.

References
----------
.. [1] M. T. Rosenstein, J. J. Collins and C. J. De Luca, "A practical method
   for calculating largest Lyapunov exponents from small data sets",
   Physica D 65, 117 (1993).
.. [2] A. Wolf, J. B. Swift, H. L. Swinney and J. A. Vastano, "Determining
   Lyapunov exponents from a time series", Physica D 16, 285 (1985).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from lyapest.embedding import (
    _check_embedding_fits,
    as_series,
    choose_embedding,
    delay_embed,
    mean_period,
    nearest_neighbors,
)
from lyapest.validation import nonnegative_int, positive_float, positive_int

__all__ = ["rosenstein", "wolf", "max_lyapunov", "RosensteinResult", "WolfResult"]


# ---------------------------------------------------------------------------
# result types
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RosensteinResult:
    """Largest Lyapunov exponent from the mean log-divergence of nearest neighbours.

    Attributes
    ----------
    exponent : float
        Slope of ``divergence`` over the fit range, per unit time (natural log).
    divergence : ndarray of shape (n_steps + 1,)
        ``<ln d_j(k)>``: mean over pairs of the log distance after ``k`` steps.
    time : ndarray of shape (n_steps + 1,)
        ``k * dt``.
    fit_range : tuple of int
        ``(start, stop)``: the slope is fitted to ``divergence[start:stop]``.
    intercept : float
        Intercept of the fitted line (at ``time = 0``).
    n_pairs : ndarray of shape (n_steps + 1,)
        Pairs that contribute at each step (pairs end where the series does).
    dim, lag, theiler : int
        Embedding dimension, delay and Theiler window (samples).
    dt : float
        Time per sample.
    subsample : bool
        Whether neighbours were refined between samples (see :func:`rosenstein`).
    verdict : str
        ``"estimated"`` when a slope was fitted, ``"no chaos detected"`` when
        the curve shows no exponential divergence (``exponent`` is then 0 and
        means "no positive exponent found", not a measured value).
    reason : str
        Why the verdict is ``"no chaos detected"``; empty otherwise.
    """

    exponent: float
    divergence: np.ndarray
    time: np.ndarray
    fit_range: tuple[int, int]
    intercept: float
    n_pairs: np.ndarray
    dim: int
    lag: int
    theiler: int
    dt: float
    subsample: bool
    verdict: str = "estimated"
    reason: str = ""


NO_CHAOS = "no chaos detected"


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


# ---------------------------------------------------------------------------
# Rosenstein
# ---------------------------------------------------------------------------
def _is_smooth(y: np.ndarray) -> bool:
    """Whether consecutive delay vectors lie close together along the orbit.

    True for a finely sampled flow (median step below a tenth of the RMS
    radius of the reconstructed attractor), false for a map.
    """
    step = np.median(np.linalg.norm(np.diff(y, axis=0), axis=1))
    radius = np.sqrt(np.mean(np.sum((y - y.mean(0)) ** 2, axis=1)))
    return bool(step < 0.1 * radius)


def _refine_between_samples(y: np.ndarray, i: np.ndarray, j: np.ndarray):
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


def _divergence(x, dim, lag, i, base, frac, k_from, k_to):
    """Mean log distance of the pairs at steps ``k_from .. k_to - 1``.

    Works on the scalar series: with ``D_t = x_{i+t} - x_{j+t}`` (interpolated
    between samples when ``frac`` is given), the squared distance of the
    delay vectors after ``k`` steps is ``sum_c D_{k + c lag}^2``, so each
    difference is computed once and reused by the ``dim`` coordinates. Pairs
    go in chunks of about 10^6 differences, so memory does not grow with ``N``.
    """
    n = x.shape[0]
    span = (dim - 1) * lag
    steps = np.arange(k_from, k_to)
    t = np.arange(k_from, k_to + span)
    log_sum = np.zeros(steps.size)
    count = np.zeros(steps.size, dtype=np.intp)
    last = np.maximum(i, base + 1 if frac is not None else base)
    chunk = max(64, 2**18 // t.size)  # about 2 MB per temporary array
    for lo in range(0, i.size, chunk):
        sl = slice(lo, lo + chunk)
        # Clip indices so the gather stays in range; the mask drops those steps.
        ii = np.minimum(i[sl, None] + t, n - 1)
        bb = np.minimum(base[sl, None] + t, n - 1)
        other = x[bb]
        if frac is not None:
            other = other + frac[sl, None] * (x[np.minimum(bb + 1, n - 1)] - other)
        sq = (x[ii] - other) ** 2
        dist2 = sq[:, : steps.size].copy()
        for c in range(1, dim):
            dist2 += sq[:, c * lag : c * lag + steps.size]
        # A pair is usable at step k while both its vectors exist and differ.
        ok = (last[sl, None] + steps + span < n) & (dist2 > 0)
        log_sum += np.where(ok, 0.5 * np.log(np.where(ok, dist2, 1.0)), 0.0).sum(axis=0)
        count += ok.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, log_sum / np.maximum(count, 1), np.nan)
    return mean, count


def linear_region(
    y: np.ndarray, *, window: int | None = None, tol: float = 0.1, max_start: int | None = None
):
    """Longest stretch of a curve with a nearly constant positive slope.

    Local slopes are taken over ``window`` samples; the region is the longest
    run of consecutive local slopes that all lie within ``±tol`` (relative)
    of the run's midrange, among runs with a positive slope. A region must
    span at least two windows, so that a single rising flank of an
    oscillating curve (a periodic signal) does not count as growth.

    Parameters
    ----------
    y : ndarray of shape (L,)
        The curve, sampled at unit spacing.
    window : int, optional
        Samples per local slope; default ``max(1, L // 30)``.
    tol : float, default=0.1
        Relative half-width allowed for the spread of local slopes.
    max_start : int, optional
        Latest sample at which the region may start.

    Returns
    -------
    (start, stop) : tuple of int or None
        Fit ``y[start:stop]``; ``None`` if no long enough positive-slope run exists.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.r_[np.linspace(0, 5, 50), np.full(30, 5.0)]   # rise, then saturation
    >>> linear_region(y, window=2)
    (0, 50)
    """
    length = y.shape[0]
    window = max(1, length // 30) if window is None else window
    if length <= window:
        return None
    slopes = (y[window:] - y[:-window]) / window
    n = slopes.shape[0]
    last_start = n - 1 if max_start is None else min(n - 1, max_start)
    best, best_len = None, 0
    for a in range(last_start + 1):
        hi = np.maximum.accumulate(slopes[a:])
        lo = np.minimum.accumulate(slopes[a:])
        mid = 0.5 * (hi + lo)
        ok = (hi - lo <= 2.0 * tol * mid) & (mid > 0)
        # The run from a ends at the first window that breaks the band.
        run = int(np.argmin(ok)) if not ok.all() else ok.size
        if run > best_len:
            best, best_len = a, run
        if n - a <= best_len:
            break
    if best is None or best_len < window + 1:
        return None
    return best, best + best_len + window


def rosenstein(
    x,
    dt: float = 1.0,
    *,
    dim: int | None = None,
    lag: int | None = None,
    theiler: int | None = None,
    n_steps: int | None = None,
    fit_range: tuple[int, int] | None = None,
    subsample: bool | None = None,
    n_neighbors: int = 1,
) -> RosensteinResult:
    """Largest Lyapunov exponent of a scalar series by Rosenstein's method.

    Every delay vector ``y_i`` is paired with its nearest neighbour ``y_j``
    outside the Theiler window; ``d_i(k) = ||y_{i+k} - y_{j+k}||`` grows like
    ``d_i(0) e^{lambda k dt}`` until it saturates at the size of the
    attractor, so the slope of ``<ln d_i(k)>`` over its linear part is
    ``lambda``.

    Parameters
    ----------
    x : array_like of shape (N,)
        The series, sampled every ``dt``.
    dt : float, default=1.0
        Time per sample; the exponent is per unit of this time (1 for a map).
    dim, lag : int, optional
        Embedding dimension and delay (samples); default chosen by
        :func:`lyapest.embedding.choose_embedding`.
    theiler : int, optional
        Theiler window (samples); default the mean period of ``x``.
    n_steps : int, optional
        Length of the divergence curve in samples. Default: ``4 * theiler``,
        doubled until the last quarter of the curve rises by less than a tenth
        of the total rise (the curve has saturated), at most ``N // 4``.
    fit_range : (int, int), optional
        ``(start, stop)`` steps to fit the slope over; default the longest
        stretch of nearly constant slope (:func:`linear_region`, local slopes
        over half a mean period, within ±10 %) that starts after step 0 and
        in the lower half of the curve's rise.
    subsample : bool, optional
        Refine each neighbour to the closest point between two samples of its
        orbit (removes a separation along the flow that never grows). Default:
        on for finely sampled flows, off for maps (see ``_is_smooth``).
    n_neighbors : int, default=1
        Pairs per point: its ``n_neighbors`` nearest neighbours outside the
        window (Rosenstein's method uses 1). More pairs smooth the curve: on
        Lorenz x at N = 20000, 5 neighbours bring the RMS error over ten
        trajectories from 2.9 % to 2.1 % for 1.5 times the time.

    Returns
    -------
    RosensteinResult

    Raises
    ------
    ValueError
        For NaN or infinite values, bad parameters, or a series too short for
        the embedding and the curve.

    Warns
    -----
    RuntimeWarning
        When the curve has no stretch of positive slope, or no pair separates
        at all (exactly periodic data): the result then has exponent 0 and
        ``verdict == "no chaos detected"``.

    Examples
    --------
    >>> from lyapest import systems
    >>> henon = systems.get("henon")
    >>> x = henon.rollout(henon.typical_state, n_steps=5000)[100:, 0]
    >>> res = rosenstein(x)               # dt = 1: per iteration
    >>> round(res.exponent, 2), res.dim, res.lag   # reference 0.419
    (0.41, 2, 1)
    """
    arr = as_series(x, allow_2d=False)
    dt = positive_float(dt, "dt")
    theiler = _theiler_or_default(arr, theiler)
    dim, lag = _embedding_or_default(arr, dim, lag, theiler)
    n = arr.shape[0]
    if n_steps is not None:
        n_steps = positive_int(n_steps, "n_steps")
        _check_embedding_fits(n, dim, lag, extra=n_steps, what="x")
    y = delay_embed(arr, dim, lag)
    m = y.shape[0]
    n_neighbors = positive_int(n_neighbors, "n_neighbors")
    i = np.repeat(np.arange(m), n_neighbors)
    j = nearest_neighbors(y, theiler, k=n_neighbors)[1].ravel()
    subsample = _is_smooth(y) if subsample is None else bool(subsample)
    base, frac = _refine_between_samples(y, i, j) if subsample else (j, None)

    if n_steps is not None:
        div, count = _divergence(arr, dim, lag, i, base, frac, 0, n_steps + 1)
    else:
        cap = max(8, m // 4)
        k = min(cap, max(8, 4 * theiler))
        div, count = _divergence(arr, dim, lag, i, base, frac, 0, k + 1)
        while k < cap and not _saturated(div):
            k_new = min(cap, 2 * k)
            more, more_count = _divergence(arr, dim, lag, i, base, frac, k + 1, k_new + 1)
            div, count = np.concatenate([div, more]), np.concatenate([count, more_count])
            k = k_new
    valid = np.isfinite(div)
    if not valid.all():
        div = div[: np.argmin(valid)]  # the curve ends where the pairs do
        count = count[: div.size]
    if div.size < 2:
        # Every delay vector has an exact copy outside the Theiler window
        # (a periodic orbit sampled at a multiple of its period): no pair
        # separates, so there is no curve to fit.
        return _no_chaos(
            "every delay vector repeats exactly outside the Theiler window: the "
            "series is periodic",
            div,
            count,
            dim,
            lag,
            theiler,
            dt,
            subsample,
        )
    if fit_range is None:
        # Local slopes over half a mean period average out the orbit's own
        # oscillation (a flow), and are 1-2 steps for a map. Step 0 is left
        # out: a fresh pair's separation is not yet along the unstable
        # direction. The exponential stage starts in the lower half of the
        # curve's rise; a stretch that starts higher up is the slow approach
        # to saturation, however straight (short series show long ones).
        half = div[0] + 0.5 * (np.max(div) - div[0])
        region = linear_region(
            div[1:],
            window=max(1, round(0.5 * mean_period(arr))),
            max_start=int(np.argmax(div[1:] > half)),
        )
        fit_range = None if region is None else (region[0] + 1, region[1] + 1)
    else:
        start, stop = (int(v) for v in fit_range)
        if not 0 <= start < stop - 1 < div.size:
            raise ValueError(
                f"fit_range={tuple(fit_range)} must satisfy 0 <= start < stop - 1 < "
                f"{div.size} (the curve length)"
            )
        fit_range = (start, stop)
    time = np.arange(div.size) * dt
    if fit_range is None:
        return _no_chaos(
            "the divergence curve has no stretch of positive slope (or the series is "
            "too short or too noisy)",
            div,
            count,
            dim,
            lag,
            theiler,
            dt,
            subsample,
        )
    slope, intercept = np.polyfit(
        time[fit_range[0] : fit_range[1]], div[fit_range[0] : fit_range[1]], 1
    )
    exponent, intercept = float(slope), float(intercept)
    return RosensteinResult(
        exponent=exponent,
        divergence=div,
        time=time,
        fit_range=fit_range,
        intercept=intercept,
        n_pairs=count,
        dim=dim,
        lag=lag,
        theiler=theiler,
        dt=dt,
        subsample=subsample,
    )


def _no_chaos(reason, div, count, dim, lag, theiler, dt, subsample) -> RosensteinResult:
    """The result for a curve that shows no exponential divergence, with a warning."""
    warnings.warn(
        f"{NO_CHAOS}: {reason}; reporting exponent 0 with verdict {NO_CHAOS!r}",
        RuntimeWarning,
        stacklevel=3,
    )
    return RosensteinResult(
        exponent=0.0,
        divergence=div,
        time=np.arange(div.size) * dt,
        fit_range=(0, 0),
        intercept=float(div[0]) if div.size else np.nan,
        n_pairs=count,
        dim=dim,
        lag=lag,
        theiler=theiler,
        dt=dt,
        subsample=subsample,
        verdict=NO_CHAOS,
        reason=reason,
    )


def _saturated(div: np.ndarray) -> bool:
    # Saturated: the last quarter of the curve adds under a tenth of its rise.
    div = div[np.isfinite(div)]
    if div.size < 8:
        return True
    rise = div.max() - div[0]
    q = div.size * 3 // 4
    return bool(rise <= 0 or div[-1] - div[q] < 0.1 * rise)


def max_lyapunov(x, dt: float = 1.0, **kwargs) -> RosensteinResult:
    """Largest Lyapunov exponent of a scalar series, every parameter chosen from the data.

    lyapest's default maximum-exponent path for scalar series: Rosenstein's
    method (:func:`rosenstein`) with the delay from the average mutual
    information, the dimension from false nearest neighbours, the Theiler
    window from the mean period, and the curve length and fit range from the
    curve itself. Only ``dt`` needs to be given.

    Parameters
    ----------
    x : array_like of shape (N,)
    dt : float, default=1.0
        Time per sample.
    **kwargs
        Passed to :func:`rosenstein` to override a choice.

    Returns
    -------
    RosensteinResult
        ``verdict`` is ``"no chaos detected"`` (with ``exponent`` 0 and a
        ``reason``) when the series shows no exponential divergence, periodic
        data included.
    """
    return rosenstein(x, dt, **kwargs)


# ---------------------------------------------------------------------------
# Wolf
# ---------------------------------------------------------------------------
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
        Refine neighbours between samples (see :func:`rosenstein`); default on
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
    reports how well the replacements were aligned; :func:`rosenstein`, which
    has no replacements, is the default path (:func:`max_lyapunov`).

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
    theiler = _theiler_or_default(arr, theiler)
    dim, lag = _embedding_or_default(arr, dim, lag, theiler)
    y = delay_embed(arr, dim, lag)
    m = y.shape[0]
    smooth = _is_smooth(y)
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
            d0 = np.linalg.norm(_at(y, p) - y[fid[s]])
            sep = _at(y, p + evolve) - y[fid[s] + evolve]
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
        base, frac = _refine_between_samples(y, np.repeat(fid, k_query), cand_j.ravel())
        cand_p = (base + frac).reshape(fid.size, -1)
    else:
        cand_p = cand_j.astype(float)
    cand_d = np.linalg.norm(_at(y, cand_p) - y[fid][:, None, :], axis=-1)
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


def _theiler_or_default(arr: np.ndarray, theiler) -> int:
    if theiler is None:
        return int(np.ceil(mean_period(arr)))
    return nonnegative_int(theiler, "theiler")


def _embedding_or_default(arr: np.ndarray, dim, lag, theiler) -> tuple[int, int]:
    if dim is None or lag is None:
        choice = choose_embedding(arr, lag=lag, dim=dim, theiler=theiler)
        dim, lag = choice.dim, choice.lag
    return positive_int(dim, "dim"), positive_int(lag, "lag")


def _at(y: np.ndarray, p) -> np.ndarray:
    """Delay vector at a fractional sample position (linear interpolation)."""
    p = np.asarray(p, dtype=float)
    b = np.minimum(np.floor(p).astype(np.intp), y.shape[0] - 1)
    f = (p - b)[..., None]
    return y[b] + f * (y[np.minimum(b + 1, y.shape[0] - 1)] - y[b])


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
    sep = _at(y, pos[ok]) - y[i0]
    # A separation and its opposite grow alike: compare lines, not arrows.
    cos = np.abs(sep @ direction) / (np.linalg.norm(sep, axis=1) * np.linalg.norm(direction))
    angle = np.arccos(np.clip(cos, 0.0, 1.0))
    # The smallest angle wins over the smallest distance: a separation off
    # the unstable direction first grows transiently fast (the Jacobians are
    # far from normal), which biases the exponent upwards at every replacement.
    best = int(np.argmin(angle))
    return float(pos[ok][best]), float(angle[best])
