"""Delay embedding of scalar or partial observations, and the choice of its parameters.

A series ``x_t`` observed from a ``d``-dimensional system is turned into
vectors ``y_t = (x_t, x_{t+tau}, ..., x_{t+(m-1) tau})`` (Takens 1981). This
module picks the delay ``tau`` from the first minimum of the average mutual
information (Fraser & Swinney 1986) and the dimension ``m`` by false nearest
neighbours (Kennel, Brown & Abarbanel 1992) or Cao's method (Cao 1997). All
neighbour searches use a :class:`scipy.spatial.cKDTree` queried in chunks,
with a Theiler window that excludes temporal neighbours, so time and memory
grow linearly with the series length (no distance matrix). Spectra of
embedded series, spurious exponents flagged, are in :mod:`lyapest.embedded_spectra`.

References
----------
.. [1] F. Takens, "Detecting strange attractors in turbulence", Lecture Notes
   in Mathematics 898 (1981).
.. [2] A. M. Fraser and H. L. Swinney, "Independent coordinates for strange
   attractors from mutual information", Phys. Rev. A 33, 1134 (1986).
.. [3] M. B. Kennel, R. Brown and H. D. I. Abarbanel, "Determining embedding
   dimension for phase-space reconstruction using a geometrical
   construction", Phys. Rev. A 45, 3403 (1992).
.. [4] L. Cao, "Practical method for determining the minimum embedding
   dimension of a scalar time series", Physica D 110, 43 (1997).
.. [5] J. Theiler, "Spurious dimension from correlation integrals of
   nonstationary time series", Phys. Rev. A 34, 2427 (1986).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from lyapest.reliability import looks_like_flow
from lyapest.validation import nonnegative_int, positive_float, positive_int

__all__ = [
    "delay_embed",
    "mutual_information",
    "mutual_information_lag",
    "default_lag",
    "fnn_dimension",
    "false_nearest_neighbors",
    "cao_dimension",
    "mean_period",
    "choose_embedding",
    "EmbeddingChoice",
    "embed_dataset",
]

#: Queries per chunk in neighbour searches: bounds the working memory to
#: ``chunk * k`` entries whatever the series length.
_CHUNK = 4096


# ---------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------
def as_series(x, name: str = "x", *, allow_2d: bool = True) -> np.ndarray:
    """Validate a time series as a finite float array of shape (N,) or (N, c).

    Raises
    ------
    ValueError
        If the array has the wrong number of dimensions, is empty, or holds
        NaN or infinite values (the first offending indices are named).
    """
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in ((1, 2) if allow_2d else (1,)):
        shape = "(N,) or (N, c)" if allow_2d else "(N,)"
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if arr.shape[0] == 0 or arr.size == 0:
        raise ValueError(f"{name} is empty: give a series of at least a few hundred samples")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.flatnonzero(bad.reshape(arr.shape[0], -1).any(axis=1))
        raise ValueError(
            f"{name} contains NaN or infinite values (samples {idx[:5].tolist()}"
            f"{' ...' if idx.size > 5 else ''}); remove or interpolate them first"
        )
    return arr


def _check_embedding_fits(n: int, dim: int, lag: int, extra: int = 0, what: str = "x") -> int:
    """Number of delay vectors; error when the series is too short for them."""
    n_vectors = n - (dim - 1) * lag - extra
    if n_vectors < 2:
        raise ValueError(
            f"{what} has {n} samples, too short for an embedding with dim={dim}, lag={lag}"
            f"{f' and {extra} further steps' if extra else ''}: it needs at least "
            f"{(dim - 1) * lag + extra + 2} samples; use a longer series or a smaller dim/lag"
        )
    return n_vectors


# ---------------------------------------------------------------------------
# the embedding itself
# ---------------------------------------------------------------------------
def delay_embed(x, dim: int, lag: int = 1) -> np.ndarray:
    """Delay-coordinate vectors of a scalar or multichannel series.

    Parameters
    ----------
    x : array_like of shape (N,) or (N, c)
        Observations at equal time steps; ``c`` channels are embedded side by
        side.
    dim : int
        Embedding dimension ``m`` (number of delays per channel), ``m >= 1``.
    lag : int, default=1
        Delay ``tau`` in samples, ``tau >= 1``.

    Returns
    -------
    ndarray of shape (N - (dim - 1) * lag, dim * c)
        Row ``t`` is ``(x_t, x_{t+tau}, ..., x_{t+(m-1)tau})``; for several
        channels, the ``m`` delays of channel 0 come first, then channel 1, etc.
        A new array (not a view), so it can be modified freely.

    Raises
    ------
    ValueError
        For NaN or infinite values, ``dim`` or ``lag`` not positive integers,
        or a series shorter than ``(dim - 1) * lag + 2`` samples.

    Examples
    --------
    >>> delay_embed([0.0, 1.0, 2.0, 3.0, 4.0], dim=2, lag=2)
    array([[0., 2.],
           [1., 3.],
           [2., 4.]])
    """
    arr = as_series(x)
    dim = positive_int(dim, "dim")
    lag = positive_int(lag, "lag")
    n_vec = _check_embedding_fits(arr.shape[0], dim, lag)
    chans = arr[:, None] if arr.ndim == 1 else arr
    # Channel-major columns: (x0_t, x0_{t+tau}, ..., x1_t, ...).
    cols = [chans[k * lag : k * lag + n_vec, c] for c in range(chans.shape[1]) for k in range(dim)]
    return np.stack(cols, axis=1)


# ---------------------------------------------------------------------------
# delay: average mutual information
# ---------------------------------------------------------------------------
def _default_bins(n: int) -> int:
    # Enough bins to resolve the joint density, few enough that each 2-D
    # cell still holds a handful of points on average (n / bins^2 >~ 5).
    return int(np.clip(np.sqrt(n / 5.0), 8, 64))


def mutual_information(x, max_lag: int, bins: int | None = None) -> np.ndarray:
    """Average mutual information between ``x_t`` and ``x_{t+tau}``, in nats.

    Histogram estimator: the series is cut into ``bins`` equal-width bins over
    its range; ``I(tau) = sum p_ij log(p_ij / (p_i p_j))`` over the 2-D
    histogram of the pairs ``(x_t, x_{t+tau})``. The estimator is biased
    upwards by about ``(bins - 1)^2 / (2 n)`` nats, the same for every lag, so
    the position of its minima (all the delay choice needs) is unaffected.

    Parameters
    ----------
    x : array_like of shape (N,)
    max_lag : int
        Largest delay in samples, ``1 <= max_lag < N - 1``.
    bins : int, optional
        Bins per axis; default ``clip(sqrt(N / 5), 8, 64)``.

    Returns
    -------
    ndarray of shape (max_lag + 1,)
        ``I(0), ..., I(max_lag)``; ``I(0)`` is the entropy of the binned series.
    """
    arr = as_series(x, allow_2d=False)
    max_lag = positive_int(max_lag, "max_lag")
    n = arr.shape[0]
    if max_lag >= n - 1:
        raise ValueError(f"max_lag={max_lag} must be below the series length minus one ({n - 1})")
    codes, bins = _bin_codes(arr, bins)
    return np.array(
        [_mi_of_codes(codes[: n - lag], codes[lag:], bins) for lag in range(max_lag + 1)]
    )


def _bin_codes(arr: np.ndarray, bins: int | None) -> tuple[np.ndarray, int]:
    """Equal-width bin index of every sample, and the number of bins."""
    bins = _default_bins(arr.shape[0]) if bins is None else positive_int(bins, "bins")
    if bins < 2:
        raise ValueError(f"bins={bins} must be at least 2")
    lo, hi = arr.min(), arr.max()
    if hi <= lo:
        raise ValueError("x is constant: a delay cannot be chosen for a constant series")
    return np.minimum(((arr - lo) / (hi - lo) * bins).astype(np.intp), bins - 1), bins


def _mi_of_codes(a: np.ndarray, b: np.ndarray, bins: int) -> float:
    """Mutual information (nats) of two equally long arrays of bin indices."""
    joint = np.bincount(a * bins + b, minlength=bins * bins) / a.size
    pa = np.bincount(a, minlength=bins) / a.size
    pb = np.bincount(b, minlength=bins) / b.size
    outer = np.outer(pa, pb).ravel()
    nz = joint > 0
    return float(np.sum(joint[nz] * np.log(joint[nz] / outer[nz])))


def _autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    # Through the FFT (zero-padded against wrap-around): O(N log N) for all lags.
    x = x - x.mean()
    n = x.shape[0]
    spec = np.fft.rfft(x, 2 * n)
    acov = np.fft.irfft(spec * np.conj(spec), 2 * n)[: max_lag + 1]
    return acov / acov[0]


def mutual_information_lag(x, max_lag: int | None = None, bins: int | None = None) -> int:
    """Delay at the first minimum of the average mutual information.

    Fraser & Swinney's rule: the first local minimum of ``I(tau)`` gives delay
    coordinates that are as independent as possible while still dynamically
    related. A histogram estimate of ``I`` decays to a floor set by the
    estimator's bias, where it fluctuates; minima on that floor are noise, so
    a minimum counts only if ``I(tau)`` exceeds the floor by at least 5 % of
    ``I(0)`` minus the floor. The floor is measured as the mutual information
    of the series against a shuffled copy of itself (fixed seed, so the result
    is deterministic).

    Series that lose their memory within a few samples, such as chaotic maps
    or coarsely sampled flows, have no such minimum: ``I`` falls straight to
    the floor. Their delay is then the first lag at which the
    autocorrelation falls below ``1/e`` in magnitude, which is 1 for a map.

    Parameters
    ----------
    x : array_like of shape (N,)
    max_lag : int, optional
        Largest delay searched, in samples; default ``min(N // 10, 1000)``.
    bins : int, optional
        Histogram bins per axis (see :func:`mutual_information`).

    Returns
    -------
    int
        The delay ``tau >= 1`` in samples.

    Examples
    --------
    >>> from lyapest import systems
    >>> lorenz = systems.get("lorenz")          # dt = 0.01
    >>> x = lorenz.rollout(lorenz.typical_state, n_steps=21000)[1000:, 0]
    >>> mutual_information_lag(x)               # 0.16 time units
    16
    >>> logistic = systems.get("logistic")
    >>> mutual_information_lag(logistic.rollout([0.3], n_steps=5000)[:, 0])
    1
    """
    arr = as_series(x, allow_2d=False)
    n = arr.shape[0]
    if max_lag is None:
        max_lag = max(2, min(n // 10, 1000))
    max_lag = positive_int(max_lag, "max_lag")
    if max_lag >= n - 1:
        raise ValueError(f"max_lag={max_lag} must be below the series length minus one ({n - 1})")
    codes, n_bins = _bin_codes(arr, bins)
    floor = _mi_of_codes(codes, np.random.default_rng(0).permutation(codes), n_bins)
    # Lag by lag, stopping at the first significant minimum: the cost is
    # O(N * tau) however large max_lag is.
    mi = [_mi_of_codes(codes, codes, n_bins)]
    for lag in range(1, max_lag + 1):
        mi.append(_mi_of_codes(codes[: n - lag], codes[lag:], n_bins))
        prev = lag - 1
        if (
            prev >= 1
            and mi[prev] < mi[prev - 1]
            and mi[prev] <= mi[lag]
            and mi[prev] - floor >= 0.05 * (mi[0] - floor)
        ):
            return prev
    acf = _autocorrelation(arr, max_lag)
    below = np.flatnonzero(np.abs(acf[1:]) < 1.0 / np.e)
    return int(below[0]) + 1 if below.size else max_lag


#: Largest automatic delay of a flow, as a fraction of its mean period.
MAX_LAG_PERIODS = 0.25


def default_lag(x) -> int:
    """The delay the automatic choices use: 1 for a map, the mutual information's otherwise.

    A delay unfolds oversampled data; a series whose consecutive samples jump
    across the attractor (a map, or a coarsely sampled flow:
    :func:`lyapest.reliability.looks_like_flow` false) is not oversampled.
    On the benchmark zoo's maps the mutual information's first minimum, a
    minimum of its noise there, gave delays of 5 to 77 iterations, and
    Rosenstein's method then found no chaos on five of them.

    A flow's delay is at most :data:`MAX_LAG_PERIODS` (a quarter) of its mean
    period (:func:`mean_period`): an oscillation's delay coordinates are
    closest to orthogonal at a quarter period (where the autocorrelation of
    a sine first vanishes), and longer delays fold them back together. On
    the benchmark zoo (100 points per mean period, ``N = 2·10^4``) the mutual
    information's first minimum lay beyond it on five flows, up to 0.76 of a
    period on hyperchaotic Rössler, whose Rosenstein estimate was then 31 %
    low, and 5 % low at a quarter period (docs/validation.md).

    Parameters
    ----------
    x : array_like of shape (N,)

    Returns
    -------
    int
    """
    arr = as_series(x, allow_2d=False)
    if not looks_like_flow(arr[:, None]):
        return 1
    cap = max(1, int(round(MAX_LAG_PERIODS * mean_period(arr))))
    return min(mutual_information_lag(arr), cap)


def mean_period(x) -> float:
    """Mean period of a series in samples, from its power spectrum.

    ``1 / f_mean`` with ``f_mean`` the power-weighted mean frequency (the
    Theiler-window rule of Rosenstein et al. 1993).

    Parameters
    ----------
    x : array_like of shape (N,)

    Returns
    -------
    float
        Mean period in samples (``>= 2``, the Nyquist period, for white noise
        or maps that decorrelate within a step).
    """
    arr = as_series(x, allow_2d=False)
    power = np.abs(np.fft.rfft(arr - arr.mean())) ** 2
    freq = np.fft.rfftfreq(arr.shape[0])
    if power[1:].sum() <= 0:
        raise ValueError("x is constant: its mean period is undefined")
    f_mean = np.sum(freq[1:] * power[1:]) / np.sum(power[1:])
    return float(1.0 / f_mean)


# ---------------------------------------------------------------------------
# neighbour search with a Theiler window
# ---------------------------------------------------------------------------
def nearest_neighbors(
    points: np.ndarray,
    theiler: int = 0,
    *,
    k: int = 1,
    n_candidates: int | None = None,
    p: float = 2.0,
    eps: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest neighbours of every point among the points outside its Theiler window.

    Points ``i`` and ``j`` with ``|i - j| <= theiler`` (the point itself
    included) are never neighbours, so that neighbours come from other
    passes along the orbit rather than from the same stretch of trajectory.
    The search asks a :class:`scipy.spatial.cKDTree` for a few candidates per
    point and doubles that number only for the points whose candidates all
    fall inside their window; it never needs more than ``k + 2 theiler + 1``,
    and works in chunks, so memory stays linear in the number of points.

    Parameters
    ----------
    points : ndarray of shape (M, D)
    theiler : int, default=0
        Half-width of the excluded window, in samples.
    k : int, default=1
        Neighbours per point.
    n_candidates : int, optional
        First number of candidates per point; default ``k + 8``.
    p : float, default=2.0
        Minkowski norm (``np.inf``: maximum norm).
    eps : float, default=0.0
        Approximate search tolerance passed to the tree.

    Returns
    -------
    dist : ndarray of shape (M, k)
        Distances, ascending along each row.
    index : ndarray of shape (M, k)
        Indices into ``points``.

    Raises
    ------
    ValueError
        If fewer than ``k`` points lie outside some point's window.
    """
    m = points.shape[0]
    if m - (2 * theiler + 1) < k:
        raise ValueError(
            f"{m} points leave fewer than k={k} neighbours outside a Theiler window of "
            f"{theiler} samples; use a longer series or a smaller theiler window"
        )
    tree = cKDTree(points)
    k_max = min(m, k + 2 * theiler + 1)
    dist = np.empty((m, k))
    index = np.empty((m, k), dtype=np.intp)
    for start in range(0, m, _CHUNK):
        rows = np.arange(start, min(start + _CHUNK, m))
        n_cand = min(k_max, k + 8 if n_candidates is None else max(n_candidates, k))
        while rows.size:
            d, j = tree.query(points[rows], k=n_cand, p=p, eps=eps)
            d, j = d.reshape(rows.size, n_cand), j.reshape(rows.size, n_cand)
            ok = np.abs(j - rows[:, None]) > theiler
            enough = ok.sum(axis=1) >= k
            if n_cand >= k_max:
                enough[:] = True  # k_max candidates always hold k valid ones
            done = rows[enough]
            if done.size:
                # Stable sort keeps the distance order among the valid entries.
                order = np.argsort(~ok[enough], axis=1, kind="stable")[:, :k]
                dist[done] = np.take_along_axis(d[enough], order, axis=1)
                index[done] = np.take_along_axis(j[enough], order, axis=1)
            rows = rows[~enough]
            n_cand = min(k_max, 2 * n_cand)
    return dist, index


def _default_theiler(x: np.ndarray) -> int:
    return int(np.ceil(mean_period(x)))


# ---------------------------------------------------------------------------
# dimension: false nearest neighbours and Cao's method
# ---------------------------------------------------------------------------
def false_nearest_neighbors(
    x,
    lag: int,
    max_dim: int = 10,
    *,
    rtol: float = 15.0,
    atol: float = 2.0,
    theiler: int | None = None,
    stop_below: float | None = None,
) -> np.ndarray:
    """Fraction of false nearest neighbours for dimensions ``1 .. max_dim``.

    Kennel, Brown & Abarbanel (1992): the nearest neighbour ``j`` of ``y_i`` in
    dimension ``m`` is false when adding the next delay coordinate separates
    them much more than they were, ``|x_{i+m tau} - x_{j+m tau}| / R_m > rtol``,
    or when their distance in ``m + 1`` dimensions exceeds ``atol`` times the
    attractor size (the standard deviation of ``x``).

    Parameters
    ----------
    x : array_like of shape (N,)
    lag : int
        Delay in samples.
    max_dim : int, default=10
        Largest dimension tested.
    rtol : float, default=15.0
        Threshold on the relative increase of the distance.
    atol : float, default=2.0
        Threshold on the absolute distance, in units of the series' standard
        deviation.
    theiler : int, optional
        Theiler window in samples; default the mean period (:func:`mean_period`).
    stop_below : float, optional
        Stop at the first dimension whose fraction is below this value (the
        higher dimensions, the most expensive, are then not computed).

    Returns
    -------
    ndarray of shape (max_dim,)
        Entry ``m - 1`` is the fraction of false neighbours in dimension ``m``
        (NaN for dimensions skipped by ``stop_below``).
    """
    arr = as_series(x, allow_2d=False)
    lag = positive_int(lag, "lag")
    max_dim = positive_int(max_dim, "max_dim")
    rtol = positive_float(rtol, "rtol")
    atol = positive_float(atol, "atol")
    theiler = _default_theiler(arr) if theiler is None else nonnegative_int(theiler, "theiler")
    n = arr.shape[0]
    _check_embedding_fits(n, max_dim + 1, lag, what="x")
    scale = arr.std()
    out = np.full(max_dim, np.nan)
    for dim in range(1, max_dim + 1):
        n_vec = n - dim * lag  # vectors that have a next coordinate x_{i + dim lag}
        y = delay_embed(arr[: n_vec + (dim - 1) * lag], dim, lag)
        dist, j = nearest_neighbors(y, theiler)
        dist, j = dist[:, 0], j[:, 0]
        i = np.arange(n_vec)
        extra = np.abs(arr[i + dim * lag] - arr[j + dim * lag])
        with np.errstate(divide="ignore", invalid="ignore"):
            false_r = np.where(dist > 0, extra / dist > rtol, extra > 0)
        false_a = np.sqrt(dist**2 + extra**2) > atol * scale
        out[dim - 1] = np.mean(false_r | false_a)
        if stop_below is not None and out[dim - 1] < stop_below:
            break
    return out


def cao_dimension(x, lag: int, max_dim: int = 10, *, theiler: int | None = None):
    """Cao's (1997) statistics ``E1(m)`` and ``E2(m)`` for ``m = 1 .. max_dim``.

    With ``a(i, m) = ||y_i(m+1) - y_n(m+1)|| / ||y_i(m) - y_n(m)||`` (maximum
    norm, ``n`` the nearest neighbour of ``i`` in dimension ``m``) and
    ``E(m)`` its mean, ``E1(m) = E(m+1) / E(m)`` stops changing once ``m``
    is an embedding dimension. ``E2(m)`` (the same ratio for the one-step
    predictability ``|x_{i+m tau} - x_{n+m tau}|``) stays near 1 for noise and
    departs from 1 for deterministic data.

    Parameters
    ----------
    x : array_like of shape (N,)
    lag : int
        Delay in samples.
    max_dim : int, default=10
    theiler : int, optional
        Theiler window in samples; default the mean period.

    Returns
    -------
    e1, e2 : ndarray of shape (max_dim,)
        Entry ``m - 1`` belongs to dimension ``m``.
    """
    arr = as_series(x, allow_2d=False)
    lag = positive_int(lag, "lag")
    max_dim = positive_int(max_dim, "max_dim")
    theiler = _default_theiler(arr) if theiler is None else nonnegative_int(theiler, "theiler")
    n = arr.shape[0]
    _check_embedding_fits(n, max_dim + 2, lag, what="x")
    e = np.empty(max_dim + 1)
    es = np.empty(max_dim + 1)
    # Same number of vectors for every m, so the statistics are comparable.
    n_vec = n - (max_dim + 1) * lag
    for dim in range(1, max_dim + 2):
        y = delay_embed(arr[: n_vec + (dim - 1) * lag], dim, lag)
        dist, j = nearest_neighbors(y, theiler, p=np.inf)
        dist, j = dist[:, 0], j[:, 0]
        i = np.arange(n_vec)
        extra = np.abs(arr[i + dim * lag] - arr[j + dim * lag])
        dist_next = np.maximum(dist, extra)
        # Identical neighbours carry no information about the scaling: skip them.
        ok = dist > 0
        e[dim - 1] = np.mean(dist_next[ok] / dist[ok])
        es[dim - 1] = np.mean(extra)
    return e[1:] / e[:-1], es[1:] / es[:-1]


# ---------------------------------------------------------------------------
# the combined choice
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class EmbeddingChoice:
    """Embedding parameters chosen from a series, with the evidence.

    Attributes
    ----------
    lag : int
        Delay in samples.
    dim : int
        Embedding dimension.
    theiler : int
        Theiler window in samples (the series' mean period).
    method : str
        ``"fnn"`` or ``"cao"``: how ``dim`` was chosen.
    statistic : ndarray of shape (max_dim,)
        The false-neighbour fraction or Cao's ``E1`` per dimension ``1 ..``.
    """

    lag: int
    dim: int
    theiler: int
    method: str
    statistic: np.ndarray


def choose_embedding(
    x,
    *,
    lag: int | None = None,
    dim: int | None = None,
    max_dim: int = 10,
    method: str = "fnn",
    fnn_threshold: float = 0.01,
    fnn_fallback: float = 0.05,
    cao_threshold: float = 0.95,
    theiler: int | None = None,
) -> EmbeddingChoice:
    """Pick delay and dimension for a scalar series by the rules of this module.

    Parameters
    ----------
    x : array_like of shape (N,)
    lag : int, optional
        Delay in samples; default :func:`default_lag` (the mutual
        information's for a finely sampled flow, 1 for a map).
    dim : int, optional
        Dimension; default the smallest ``m`` whose false-neighbour fraction
        is below ``fnn_threshold`` (``method="fnn"``), else the smallest below
        ``fnn_fallback``, or whose ``E1(m)`` exceeds ``cao_threshold``
        (``method="cao"``); ``max_dim`` if none does.
    max_dim : int, default=10
    method : {"fnn", "cao"}, default="fnn"
    fnn_threshold : float, default=0.01
    fnn_fallback : float, default=0.05
        A series with discontinuities (an angle cut at 2 pi, a piecewise map)
        keeps a floor of false neighbours in every dimension: on the zoo's
        torus maps 1-5 %, so ``fnn_threshold`` alone gave ``max_dim`` (10)
        where 2 is right.
    cao_threshold : float, default=0.95
    theiler : int, optional
        Theiler window in samples; default the mean period.

    Returns
    -------
    EmbeddingChoice
    """
    arr = as_series(x, allow_2d=False)
    if method not in ("fnn", "cao"):
        raise ValueError(f"method={method!r} must be 'fnn' or 'cao'")
    theiler = _default_theiler(arr) if theiler is None else nonnegative_int(theiler, "theiler")
    lag = default_lag(arr) if lag is None else positive_int(lag, "lag")
    max_dim = positive_int(max_dim, "max_dim")
    if dim is not None:
        return EmbeddingChoice(lag, positive_int(dim, "dim"), theiler, "given", np.empty(0))
    # Shrink max_dim for short series rather than fail on dimensions nobody needs.
    max_dim = max(1, min(max_dim, (arr.shape[0] - 3) // lag - 2))
    if method == "fnn":
        stat = false_nearest_neighbors(
            arr, lag, max_dim, theiler=theiler, stop_below=fnn_threshold
        )
        chosen = fnn_dimension(stat, fnn_threshold, fnn_fallback)
    else:
        stat = cao_dimension(arr, lag, max_dim, theiler=theiler)[0]
        hit = np.flatnonzero(stat > cao_threshold)
        chosen = int(hit[0]) + 1 if hit.size else max_dim
    return EmbeddingChoice(lag, chosen, theiler, method, stat)


def fnn_dimension(fractions, threshold: float = 0.01, fallback: float = 0.05) -> int:
    """First dimension with a false-neighbour fraction below ``threshold``, else ``fallback``.

    Parameters
    ----------
    fractions : array_like of shape (max_dim,)
        :func:`false_nearest_neighbors` for dimensions ``1 .. max_dim`` (NaN
        where skipped).
    threshold, fallback : float
        See :func:`choose_embedding` (``fnn_threshold``, ``fnn_fallback``).

    Returns
    -------
    int
        ``max_dim`` if no fraction is below ``fallback``.
    """
    stat = np.asarray(fractions, dtype=float)
    hit = np.flatnonzero(stat < threshold)
    if not hit.size:
        hit = np.flatnonzero(stat < fallback)
    return int(hit[0]) + 1 if hit.size else stat.size


# ---------------------------------------------------------------------------
# datasets of embedded series
# ---------------------------------------------------------------------------
def episode_slices(n: int, episode_ids) -> tuple[list[slice], np.ndarray | None]:
    """Slices of the contiguous episodes of ``n`` samples, and their labels (None: one)."""
    if episode_ids is None:
        return [slice(0, n)], None
    ids = np.asarray(episode_ids)
    if ids.shape != (n,):
        raise ValueError(f"episode_ids must have shape ({n},) like x, got {ids.shape}")
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    labels = ids[starts]
    if np.unique(labels).size != labels.size:
        raise ValueError("episode_ids must label contiguous runs of samples (sort by episode)")
    bounds = np.r_[starts, n]
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)], labels


def resolve_embedding(arr, slices, dim, lag, method="fnn", max_dim=10) -> tuple[int, int]:
    """Fill in the embedding parameters not given, from the longest episode."""
    longest = max(slices, key=lambda s: s.stop - s.start)
    if arr.ndim == 2 and arr.shape[1] > 1:
        if dim is None:
            raise ValueError(
                f"x has {arr.shape[1]} channels: give dim (delays per channel); the "
                "automatic choice is for scalar series"
            )
        if lag is None:
            lag = min(default_lag(arr[longest, c]) for c in range(arr.shape[1]))
    elif dim is None or lag is None:
        scalar = arr.reshape(arr.shape[0])[longest]
        choice = choose_embedding(scalar, lag=lag, dim=dim, method=method, max_dim=max_dim)
        dim, lag = choice.dim, choice.lag
    return positive_int(dim, "dim"), positive_int(lag, "lag")


def embed_dataset(
    x,
    dt: float = 1.0,
    *,
    dim: int | None = None,
    lag: int | None = None,
    episode_ids=None,
    method: str = "fnn",
    max_dim: int = 10,
    name: str = "x",
):
    """Delay-embed a series into a :class:`~lyapest.dataset.TrajectoryDataset`.

    Parameters
    ----------
    x : array_like of shape (N,) or (N, c)
        Observations every ``dt``; several channels are embedded side by side.
    dt : float, default=1.0
        Time between samples.
    dim, lag : int, optional
        Embedding dimension (per channel) and delay (samples). Default for a
        scalar series: :func:`choose_embedding` (mutual information for the
        delay, false nearest neighbours or Cao for the dimension), run on the
        longest episode. For several channels the default delay is the
        smallest of the channels' delays and ``dim`` must be given.
    episode_ids : array_like of shape (N,), optional
        Episode label of every sample (contiguous runs). Each episode is
        embedded on its own, so no delay vector spans two episodes.
    method : {"fnn", "cao"}, default="fnn"
        Dimension rule when ``dim`` is not given.
    max_dim : int, default=10
        Largest dimension considered.
    name : str, default="x"
        Name of the observable, used in the coordinate names ``x(t+k)``.

    Returns
    -------
    TrajectoryDataset
        States of shape ``(N - n_episodes (dim - 1) lag, dim * c)``; sample
        ``t`` of an episode is ``(x_t, x_{t+lag}, ..., x_{t+(dim-1)lag})``.

    Notes
    -----
    An ``m``-dimensional embedding of a ``d``-dimensional system has
    ``m - d`` spurious exponents; see :func:`embedded_spectrum`, which flags them.
    """
    from lyapest.dataset import TrajectoryDataset

    arr = as_series(x)
    dt = positive_float(dt, "dt")
    slices, labels = episode_slices(arr.shape[0], episode_ids)
    dim, lag = resolve_embedding(arr, slices, dim, lag, method, max_dim)
    parts, ids = [], []
    for e, sl in enumerate(slices):
        length = sl.stop - sl.start
        if length - (dim - 1) * lag < 2:
            raise ValueError(
                f"episode {labels[e] if labels is not None else 0} has {length} samples, too "
                f"short for dim={dim}, lag={lag} (needs at least {(dim - 1) * lag + 2})"
            )
        parts.append(delay_embed(arr[sl], dim, lag))
        ids.append(np.full(parts[-1].shape[0], e))
    chans = 1 if arr.ndim == 1 else arr.shape[1]
    base_names = [name] if chans == 1 else [f"{name}{c}" for c in range(chans)]
    names = [f"{b}(t)" if k == 0 else f"{b}(t+{k * lag})" for b in base_names for k in range(dim)]
    return TrajectoryDataset.from_arrays(
        np.concatenate(parts), dt=dt, episode_ids=np.concatenate(ids), state_names=names
    )
