"""Lyapunov spectra of delay-embedded series, spurious exponents flagged.

The local linear maps of an ``m``-dimensional embedding of a ``d``-dimensional
system have ``m`` exponents, of which only ``d`` belong to the system. The
other ``m - d`` are *spurious*: they describe directions off the attractor
that the data never probe, and they can take any value, including positive
ones. :func:`embedded_spectrum` tells them apart with the time-reversal test of
Parlitz (1992): the true exponents of the series reversed in time are the true
exponents of the forward series with their signs flipped, while spurious ones
do not flip. Exponents that fail the test are flagged in
:attr:`EmbeddedSpectrum.spurious` and left out of
:attr:`EmbeddedSpectrum.exponents`, so a spurious exponent is never reported
as a real positive one.

The embedding and the choice of its parameters are in :mod:`lyapest.embedding`.

References
----------
.. [1] U. Parlitz, "Identification of true and spurious Lyapunov exponents
   from time series", Int. J. Bifurcation Chaos 2, 155 (1992).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lyapest.embedding import as_series, embed_dataset, episode_slices, resolve_embedding
from lyapest.reliability import (
    EMBEDDED_LIMITS,
    NO_CHAOS,
    UNRELIABLE,
    Verdict,
    judge,
    relative_change,
)
from lyapest.validation import positive_float

__all__ = ["EmbeddedSpectrum", "match_reversed", "embedded_spectrum"]


@dataclass(frozen=True)
class EmbeddedSpectrum:
    """Lyapunov spectrum of a delay-embedded series, spurious exponents flagged.

    Attributes
    ----------
    exponents : ndarray of shape (n_real,)
        The exponents that pass the time-reversal test, sorted in descending
        order. Each is taken from the time direction in which it expands
        (forward for ``lambda >= 0``, reversed for ``lambda < 0``): local maps
        estimate expanding directions more reliably.
    ci_low, ci_high : ndarray of shape (n_real,)
        Bootstrap interval of each of those exponents (same direction).
    forward : ndarray of shape (dim,)
        All exponents of the forward series, descending.
    backward : ndarray of shape (dim,)
        All exponents of the time-reversed series with their signs flipped,
        descending (the true ones should equal ``forward``'s).
    spurious : ndarray of bool of shape (dim,)
        True for the entries of ``forward`` with no counterpart in ``backward``.
    dim, lag : int
        Embedding dimension and delay (samples).
    dt : float
    forward_result, backward_result : SampleGlobalSpectrum
        The two underlying estimates (``backward_result`` in reversed time).
    verdict : Verdict
        ``"no chaos detected"`` when the forward estimate finds no positive
        exponent; ``"unreliable"`` when no exponent passes the time-reversal
        test, the halves of the data disagree, or ``lambda_1`` disagrees with
        Rosenstein's estimate of the same series (:func:`lyapest.rosenstein`,
        the embedding's ``dim`` and ``lag``): the time-reversal test alone
        passes confidently wrong spectra (a double-scroll flow's x series:
        ``lambda_1`` 6.0 against 2.0).
    """

    exponents: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    forward: np.ndarray
    backward: np.ndarray
    spurious: np.ndarray
    dim: int
    lag: int
    dt: float
    forward_result: object
    backward_result: object
    verdict: Verdict | None = None

    @property
    def max_exponent(self) -> float:
        """Largest real exponent (``-inf`` if none passed the test)."""
        return float(self.exponents[0]) if self.exponents.size else -np.inf


def match_reversed(forward, backward, rtol: float = 0.15, atol: float | None = None):
    """Pair forward exponents with the sign-flipped exponents of the reversed series.

    Both lists are sorted in descending order; a pair ``(f_i, g_j)`` may match
    when ``|f_i - g_j| <= rtol * max(|f_i|, |g_j|) + atol``. Among monotone
    pairings (``i < i'`` implies ``j < j'``) the one with most matches, then
    smallest total difference, is chosen by dynamic programming.

    Parameters
    ----------
    forward, backward : array_like of shape (m,)
        Descending.
    rtol : float, default=0.15
        Relative tolerance.
    atol : float, optional
        Absolute tolerance (units of the exponents); default 5 % of the
        largest ``|forward|``, which lets exponents near zero match.

    Returns
    -------
    ndarray of int of shape (m,)
        ``partner[i]`` is the index into ``backward`` matched with
        ``forward[i]``, or -1 (a spurious exponent).
    """
    f = np.asarray(forward, dtype=float)
    g = np.asarray(backward, dtype=float)
    if atol is None:
        atol = 0.05 * float(np.max(np.abs(f))) if f.size else 0.0
    m, k = f.size, g.size
    # score[i, j]: (matches, -cost) for f[:i] and g[:j], compared lexicographically.
    matches = np.zeros((m + 1, k + 1), dtype=int)
    cost = np.zeros((m + 1, k + 1))
    move = np.zeros((m + 1, k + 1), dtype=int)  # 0: skip f, 1: skip g, 2: match
    for i in range(1, m + 1):
        for j in range(1, k + 1):
            options = [
                (matches[i - 1, j], -cost[i - 1, j], 0),
                (matches[i, j - 1], -cost[i, j - 1], 1),
            ]
            diff = abs(f[i - 1] - g[j - 1])
            if diff <= rtol * max(abs(f[i - 1]), abs(g[j - 1])) + atol:
                options.append((matches[i - 1, j - 1] + 1, -(cost[i - 1, j - 1] + diff), 2))
            best = max(options)
            matches[i, j], cost[i, j], move[i, j] = best[0], -best[1], best[2]
    partner = np.full(m, -1)
    i, j = m, k
    while i > 0 and j > 0:
        if move[i, j] == 2:
            partner[i - 1] = j - 1
            i, j = i - 1, j - 1
        elif move[i, j] == 0:
            i -= 1
        else:
            j -= 1
    return partner


def embedded_spectrum(
    x,
    dt: float = 1.0,
    *,
    dim: int | None = None,
    lag: int | None = None,
    episode_ids=None,
    estimator=None,
    rtol: float = 0.15,
    atol: float | None = None,
) -> EmbeddedSpectrum:
    """Lyapunov spectrum of a delay-embedded series, with spurious exponents removed.

    The series is embedded (:func:`embed_dataset`) forwards and reversed in
    time; the sample-based estimator (:class:`~lyapest.sample.SampleLyapunov`)
    gives the global spectrum of each. Reversing time flips the sign of every
    true exponent but not of the spurious ones (Parlitz 1992), so only the
    forward exponents matched by a sign-flipped reversed exponent
    (:func:`match_reversed`) are reported as real.

    Parameters
    ----------
    x : array_like of shape (N,) or (N, c)
        Observations every ``dt``.
    dt : float, default=1.0
    dim, lag : int, optional
        Embedding; default :func:`choose_embedding`.
    episode_ids : array_like of shape (N,), optional
        Episode labels (each embedded and reversed on its own).
    estimator : SampleLyapunov, optional
        Unfitted estimator to use (cloned for each direction). Default
        ``SampleLyapunov(theiler_window=lag, random_state=0, checks="fast",
        n_neighbors=None)``: samples within one delay share all but one
        coordinate with the query and only resolve the flow direction; the
        rule's neighbour count, at which this path was measured
        (``n_neighbors="auto"`` is not measured on embedded series).
    rtol, atol : float
        Tolerances of the time-reversal test (:func:`match_reversed`).

    Returns
    -------
    EmbeddedSpectrum

    Warns
    -----
    RuntimeWarning
        When no exponent passes the test (the embedding or the data are
        inadequate: try another ``dim`` or ``lag``, or more data).

    Examples
    --------
    >>> from lyapest import systems
    >>> henon = systems.get("henon")
    >>> x = henon.rollout(henon.typical_state, n_steps=5000)[100:, 0]
    >>> res = embedded_spectrum(x, dim=3)       # one dimension too many
    >>> res.exponents.round(2), int(res.spurious.sum())
    (array([ 0.42, -1.62]), 1)
    """
    import warnings

    from sklearn.base import clone

    from lyapest.sample import SampleLyapunov

    arr = as_series(x)
    dt = positive_float(dt, "dt")
    slices, _ = episode_slices(arr.shape[0], episode_ids)
    dim, lag = resolve_embedding(arr, slices, dim, lag)
    forward_ds = embed_dataset(arr, dt, dim=dim, lag=lag, episode_ids=episode_ids)
    reversed_ids = None if episode_ids is None else np.asarray(episode_ids)[::-1]
    backward_ds = embed_dataset(arr[::-1], dt, dim=dim, lag=lag, episode_ids=reversed_ids)
    if estimator is None:
        estimator = SampleLyapunov(
            theiler_window=lag, random_state=0, checks="fast", n_neighbors=None
        )
    fwd = clone(estimator).fit(forward_ds).global_spectrum()
    bwd = clone(estimator).fit(backward_ds).global_spectrum()
    forward = fwd.exponents
    backward = -bwd.exponents[::-1]
    partner = match_reversed(forward, backward, rtol, atol)
    real = partner >= 0
    b_low, b_high = -bwd.ci_high[::-1], -bwd.ci_low[::-1]
    use_fwd = forward[real] >= 0
    pr = partner[real]
    exponents = np.where(use_fwd, forward[real], backward[pr])
    ci_low = np.where(use_fwd, fwd.ci_low[real], b_low[pr])
    ci_high = np.where(use_fwd, fwd.ci_high[real], b_high[pr])
    order = np.argsort(-exponents, kind="stable")
    if not real.any():
        warnings.warn(
            "no exponent of the embedded series passes the time-reversal test: the "
            "embedding or the data are inadequate (try another dim or lag, or more data)",
            RuntimeWarning,
            stacklevel=2,
        )
    exponents = exponents[order]
    verdict = _verdict(arr, dt, slices, dim, lag, exponents, fwd)
    return EmbeddedSpectrum(
        exponents=exponents,
        ci_low=ci_low[order],
        ci_high=ci_high[order],
        forward=forward,
        backward=backward,
        spurious=~real,
        dim=dim,
        lag=lag,
        dt=dt,
        forward_result=fwd,
        backward_result=bwd,
        verdict=verdict,
    )


def _verdict(arr, dt, slices, dim, lag, exponents, fwd) -> Verdict:
    """The embedded spectrum's verdict: the forward fit's checks and a second method."""
    import warnings

    from lyapest.rosenstein import rosenstein

    forward = fwd.verdict
    if forward is not None and forward.status == NO_CHAOS:
        return forward
    checks = {k: forward.checks[k] for k in ("halves", "degenerate") if k in forward.checks}
    if not exponents.size:
        return Verdict(UNRELIABLE, ("no exponent passes the time-reversal test",), checks)
    if len(slices) == 1 and arr.ndim == 1:  # Rosenstein follows pairs in one scalar series
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            other = rosenstein(arr, dt, dim=dim, lag=lag)
        checks["methods"] = relative_change(exponents[0], other.exponent)
    return judge(checks, EMBEDDED_LIMITS)
