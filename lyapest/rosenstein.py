"""Rosenstein's maximum-exponent estimator for scalar series, and lyapest's default path.

:func:`rosenstein` reconstructs the state by a delay embedding
(:mod:`lyapest.embedding`) and follows pairs of nearby states found by a
batched KD-tree search with a Theiler window
(:func:`lyapest.embedding.nearest_neighbors`), so time and memory grow
linearly with the series length.

:func:`max_lyapunov` is lyapest's default maximum-exponent path for a scalar
series: with only ``dt`` given it picks the delay (average mutual
information), the dimension (false nearest neighbours), the Theiler window
(mean period), the length of the divergence curve (until it saturates) and the
fit range (the longest stretch of constant slope), runs :func:`rosenstein`
and checks the result (:mod:`lyapest.reliability`).

References
----------
.. [1] M. T. Rosenstein, J. J. Collins and C. J. De Luca, "A practical method
   for calculating largest Lyapunov exponents from small data sets",
   Physica D 65, 117 (1993).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from lyapest.embedding import (
    _check_embedding_fits,
    as_series,
    delay_embed,
    mean_period,
    nearest_neighbors,
)
from lyapest.orbit_pairs import (
    default_embedding,
    default_theiler,
    is_smooth,
    refine_between_samples,
)
from lyapest.reliability import (
    MIN_SEPARATION_OF_CHAOS,
    NO_CHAOS,
    SCALAR_LIMITS,
    UNRELIABLE,
    Verdict,
    judge,
    relative_change,
)
from lyapest.validation import positive_float, positive_int

__all__ = ["rosenstein", "max_lyapunov", "linear_region", "default_fit_range", "RosensteinResult"]

#: The fit range's rules, for a flow and for a map: bands of local slopes
#: (relative half-widths) tried in turn, local slopes over this fraction of
#: a mean period (at least one sample). A map's were chosen on the benchmark
#: zoo at N = 5000 (docs/validation.md: 15 of 16 maps within 25 % against 11
#: with a flow's rules, and 15 of 16 at N = 2e4), a +-30 % band alone takes in
#: the first step of saturation (Henon at N = 5000: -5.8 % against -4.1 %). A
#: flow's are unchanged: the map's, with a start a quarter period in, gave 17
#: of 27 flows at N = 5000 against 12, but 19 at N = 2e4 against 20.
FIT_TOLERANCES = {"flow": (0.1, 0.2, 0.3), "map": (0.2, 0.3)}
SLOPE_WINDOW = {"flow": 0.5, "map": 0.25}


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
    verdict : Verdict
        ``"no chaos detected"`` when the pairs do not separate (``exponent`` is
        then 0 and means "no positive exponent found", not a measured value);
        ``"unreliable"`` with the reasons when a check fails, e.g. the pairs
        separate to the attractor's size without a straight stretch to fit
        (``exponent`` is then NaN: chaos, but no measurement); ``"reliable"``
        otherwise. :func:`rosenstein` alone runs the checks of its own curve;
        :func:`max_lyapunov` adds those that rerun it (:mod:`lyapest.reliability`).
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
    verdict: Verdict | None = None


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


def default_fit_range(
    div: np.ndarray,
    period: float,
    smooth: bool,
    *,
    tolerances: tuple[float, ...] | None = None,
    slope_window: float | None = None,
    first: int = 1,
    highest_start: float = 0.5,
) -> tuple[tuple[int, int] | None, float]:
    """The fit range :func:`rosenstein` takes by default, and the band it needed.

    Step 0 is left out (``first``): a fresh pair's separation is not yet
    along the unstable direction. The exponential stage starts in the lower
    part of the curve's rise (``highest_start``); a stretch that starts
    higher up is the slow approach to saturation, however straight (short
    series show long ones). A curve that bends more than the narrowest band
    (the double scroll's oscillating separations) gets a wider one before
    giving up.

    Parameters
    ----------
    div : ndarray of shape (L,)
        Mean log distance of the pairs per step (finite).
    period : float
        Mean period of the series in samples.
    smooth : bool
        A finely sampled flow (the flow rules of :data:`FIT_TOLERANCES` and
        :data:`SLOPE_WINDOW`) rather than a map.
    tolerances, slope_window : optional
        Override the rules (``benchmarks/scalar_fit_rules.py`` tries others).
    first : int, default=1
        Earliest step of the range.
    highest_start : float, default=0.5
        The range starts below this fraction of the curve's rise.

    Returns
    -------
    fit_range : (int, int) or None
        ``(start, stop)``; None when no band holds a long enough stretch.
    tolerance : float
        The band tried last (the one that held the range, if any).
    """
    kind = "flow" if smooth else "map"
    tolerances = FIT_TOLERANCES[kind] if tolerances is None else tolerances
    window = max(1, round((SLOPE_WINDOW[kind] if slope_window is None else slope_window) * period))
    level = div[0] + highest_start * (np.max(div) - div[0])
    region, tol = None, tolerances[-1]
    if div.size > first:
        for tol in tolerances:
            region = linear_region(
                div[first:], window=window, tol=tol, max_start=int(np.argmax(div[first:] > level))
            )
            if region is not None:
                break
    return (None if region is None else (region[0] + first, region[1] + first)), tol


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
        over half a mean period for a flow and a quarter for a map, in the
        bands of :data:`FIT_TOLERANCES`) that starts after step 0 and in the
        lower half of the curve's rise.
    subsample : bool, optional
        Refine each neighbour to the closest point between two samples of its
        orbit (removes a separation along the flow that never grows). Default:
        on for finely sampled flows, off for maps (see ``lyapest.orbit_pairs.is_smooth``).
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
        When the pairs stay close (their distance never comes within
        ``exp(MIN_SEPARATION_OF_CHAOS)`` of the attractor's size) or no pair
        separates at all (exactly periodic data): exponent 0 and
        ``verdict.status == "no chaos detected"``. When the pairs do separate
        but the curve has no straight stretch to fit (in bands of local slopes
        of ±10 %, ±20 %, ±30 %): exponent NaN and ``"unreliable"``.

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
    theiler = default_theiler(arr, theiler)
    dim, lag = default_embedding(arr, dim, lag, theiler)
    n = arr.shape[0]
    if n_steps is not None:
        n_steps = positive_int(n_steps, "n_steps")
        _check_embedding_fits(n, dim, lag, extra=n_steps, what="x")
    y = delay_embed(arr, dim, lag)
    m = y.shape[0]
    n_neighbors = positive_int(n_neighbors, "n_neighbors")
    i = np.repeat(np.arange(m), n_neighbors)
    j = nearest_neighbors(y, theiler, k=n_neighbors)[1].ravel()
    smooth = is_smooth(y)
    period = mean_period(arr)
    subsample = smooth if subsample is None else bool(subsample)
    base, frac = refine_between_samples(y, i, j) if subsample else (j, None)

    # RMS radius of the delay vectors: the distance at which pairs saturate.
    radius = np.sqrt(np.mean(np.sum((y - y.mean(0)) ** 2, axis=1)))
    log_radius = np.log(radius) if radius > 0 else np.inf
    if n_steps is not None:
        div, count = _divergence(arr, dim, lag, i, base, frac, 0, n_steps + 1)
    else:
        cap = max(8, m // 4)
        k = min(cap, max(8, 4 * theiler))
        div, count = _divergence(arr, dim, lag, i, base, frac, 0, k + 1)
        while k < cap and not _saturated(div, log_radius):
            k_new = min(cap, 2 * k)
            more, more_count = _divergence(arr, dim, lag, i, base, frac, k + 1, k_new + 1)
            div, count = np.concatenate([div, more]), np.concatenate([count, more_count])
            k = k_new
    checks = {}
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
            {},
            div,
            count,
            dim,
            lag,
            theiler,
            dt,
            subsample,
        )
    if fit_range is None:
        fit_range, checks["fit_tolerance"] = default_fit_range(div, period, smooth)
    else:
        start, stop = (int(v) for v in fit_range)
        if not 0 <= start < stop - 1 < div.size:
            raise ValueError(
                f"fit_range={tuple(fit_range)} must satisfy 0 <= start < stop - 1 < "
                f"{div.size} (the curve length)"
            )
        fit_range = (start, stop)
    time = np.arange(div.size) * dt
    # How close the pairs come to the attractor's size (log of their mean
    # distance at saturation over the RMS radius of the delay vectors): near 0
    # when they spread over the attractor, far below 0 when they stay close.
    checks["rise"] = float(np.max(div) - div[0])
    if fit_range is not None and checks["rise"] > 0:
        # Share of the curve's rise still to come after the fit: near 0 when
        # the fitted stage runs into saturation, large when the curve rises
        # again after it (a weak flow's initial jump fitted: Moore-Spiegel).
        checks["after_fit"] = float((np.max(div) - div[fit_range[1] - 1]) / checks["rise"])
    checks["separation"] = float(np.max(div) - log_radius)
    checks["start"] = float(div[0] - log_radius)
    if fit_range is None and checks["separation"] > MIN_SEPARATION_OF_CHAOS:
        return _unmeasured(checks, div, count, dim, lag, theiler, dt, subsample)
    if fit_range is None or checks["separation"] <= MIN_SEPARATION_OF_CHAOS:
        return _no_chaos(
            f"the pairs of nearest neighbours stay close (at most exp("
            f"{checks['separation']:.1f}) of the attractor's size) instead of separating "
            "exponentially (or the series is too short or too noisy)",
            checks,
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
    if smooth:
        lyapunov_time = 1.0 / (exponent * dt) if exponent > 0 else np.inf
        checks["transient"] = _transient(fit_range[0], period, lyapunov_time)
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
        verdict=judge(checks, SCALAR_LIMITS),
    )


def _transient(start: int, period: float, lyapunov_time: float) -> float:
    """Share of a flow's turning time still ahead where the fit starts (0 to 1).

    Fresh pairs of a flow separate fast while their separation turns to the
    unstable direction, and a slope fitted there is not lambda_1
    (Moore-Spiegel at N = 5000: a fit from step 1, +1042 %). The turn takes
    about a mean period, or one Lyapunov time where that is shorter: Chua's
    flow (lambda_1 T = 2.8) has its exponential stage inside the first
    period, and a fit from 0.17 of it is 3.5 % off.

    Parameters
    ----------
    start : int
        First sample of the fit range.
    period, lyapunov_time : float
        Mean period and ``1 / lambda_1`` of the fit, in samples.
    """
    return float(max(0.0, 1.0 - start / min(period, lyapunov_time)))


def _unmeasured(checks, div, count, dim, lag, theiler, dt, subsample) -> RosensteinResult:
    """The pairs separate to the attractor's size but the curve has nothing to fit."""
    reason = (
        f"the pairs separate to the attractor's size ({checks['rise']:.1f} e-folds) but "
        "the divergence curve has no straight stretch to fit: chaos, but no measurement "
        "(try another dim, lag or theiler, or a longer series)"
    )
    warnings.warn(f"exponent not measured: {reason}", RuntimeWarning, stacklevel=3)
    return RosensteinResult(
        exponent=np.nan,
        divergence=div,
        time=np.arange(div.size) * dt,
        fit_range=(0, 0),
        intercept=np.nan,
        n_pairs=count,
        dim=dim,
        lag=lag,
        theiler=theiler,
        dt=dt,
        subsample=subsample,
        verdict=Verdict(UNRELIABLE, (reason,), checks),
    )


def _no_chaos(reason, checks, div, count, dim, lag, theiler, dt, subsample) -> RosensteinResult:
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
        verdict=judge(checks, SCALAR_LIMITS, no_chaos=reason),
    )


def _saturated(div: np.ndarray, log_radius: float) -> bool:
    """Whether the divergence curve has levelled off (it is then not extended).

    Saturated: the last quarter of the curve adds under a tenth of its rise,
    or the curve has reached the attractor's size. A weakly chaotic flow's
    pairs jump fast over the first mean period (their separation turns to
    the unstable direction), then grow by only about ``lambda_1 T`` (0.26
    on Moore-Spiegel) per period: its last quarter adds little although the
    pairs are still far apart from saturation (e^-2.7 of the attractor's
    size at four periods), so a curve below ``exp(MIN_SEPARATION_OF_CHAOS)``
    of the attractor's size is extended until the cap whatever its rise.
    """
    div = div[np.isfinite(div)]
    if div.size < 8:
        return True
    if div.max() - log_radius < MIN_SEPARATION_OF_CHAOS:
        return False
    rise = div.max() - div[0]
    q = div.size * 3 // 4
    return bool(rise <= 0 or div[-1] - div[q] < 0.1 * rise)


def max_lyapunov(x, dt: float = 1.0, *, checks: bool = True, **kwargs) -> RosensteinResult:
    """Largest Lyapunov exponent of a scalar series, every parameter chosen from the data.

    lyapest's default maximum-exponent path for scalar series: Rosenstein's
    method (:func:`rosenstein`) with the delay from the average mutual
    information, the dimension from false nearest neighbours, the Theiler
    window from the mean period, and the curve length and fit range from the
    curve itself. Only ``dt`` needs to be given. The result carries a verdict
    (:mod:`lyapest.reliability`) from the curve's own checks and from
    reruns: with one more delay coordinate (a dimension too low folds the
    attractor), with twice the delay where it is above one sample (an
    exponent is a property of the flow, not of the embedding's window), and on
    each half of the series (convergence in ``N``).

    Parameters
    ----------
    x : array_like of shape (N,)
    dt : float, default=1.0
        Time per sample.
    checks : bool, default=True
        Run the reruns behind the verdict (about three times the cost of the
        estimate).
    **kwargs
        Passed to :func:`rosenstein` to override a choice.

    Returns
    -------
    RosensteinResult
        ``verdict.status`` is ``"no chaos detected"`` (with ``exponent`` 0 and
        the reason) when the series shows no exponential divergence, periodic
        data included; ``"unreliable"`` (with the reasons) when a check fails.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(20000) * 0.05
    >>> res = max_lyapunov(np.cos(t) + 0.5 * np.cos(np.sqrt(2) * t), dt=0.05)  # doctest: +SKIP
    >>> res.verdict.status                                                  # doctest: +SKIP
    'no chaos detected'
    """
    res = rosenstein(x, dt, **kwargs)
    if not checks or res.verdict.status == NO_CHAOS or not np.isfinite(res.exponent):
        return res
    arr = as_series(x, allow_2d=False)
    same = {k: v for k, v in kwargs.items() if k not in ("dim", "lag", "theiler")}
    same.update(lag=res.lag, theiler=res.theiler)
    found = dict(res.verdict.checks)
    found["dimension"] = _change(res.exponent, _rerun(arr, dt, dim=res.dim + 1, **same))
    if res.lag > 1:  # a delay chosen to unfold oversampled (flow) data; a map's is 1
        twice = {**same, "lag": 2 * res.lag}
        found["delay"] = _change(res.exponent, _rerun(arr, dt, dim=res.dim, **twice))
    half = arr.shape[0] // 2
    found["halves"] = _change(
        _rerun(arr[:half], dt, dim=res.dim, **same), _rerun(arr[half:], dt, dim=res.dim, **same)
    )
    return replace(res, verdict=judge(found, SCALAR_LIMITS))


def _change(value: float, other: float) -> float:
    """Relative change between two estimates; NaN (check not run) where a rerun measured none.

    A rerun without a straight stretch to fit (half the series, or one more
    delay coordinate on an angle cut at 2 pi), or one too short to run, says
    nothing about the estimate it should test: on the zoo (100 points per
    period, N = 2e4) four good estimates and no bad one were flagged that way.
    """
    if np.isnan(value) or np.isnan(other):
        return np.nan
    return relative_change(value, other)


def _rerun(arr, dt, **kwargs) -> float:
    """Exponent of :func:`rosenstein` with other settings.

    0 where the rerun detects no chaos (a real disagreement with a positive
    estimate); NaN where it cannot run or measures nothing.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            res = rosenstein(arr, dt, **kwargs)
        except ValueError:  # too short for the setting
            return np.nan
    return res.exponent if res.verdict.status != NO_CHAOS else 0.0
