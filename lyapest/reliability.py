"""The verdict that comes with every estimate: reliable, unreliable (why), or no chaos.

A Lyapunov exponent from data is only worth its consistency checks: a wrong
number that looks right is the worst output an estimator can give. Every
estimator of lyapest runs checks it can afford on its own data and condenses
them into a :class:`Verdict`:

* ``"no chaos detected"``: the largest exponent is not positive (periodic or
  quasi-periodic motion, a fixed point, a recording that repeats itself), or
  the estimator found no exponential divergence; the exponent then means
  "no positive exponent found", not a measured value;
* ``"unreliable"``: at least one check failed; :attr:`Verdict.reasons` says
  which and by how much;
* ``"reliable"``: every check passed.

The checks (:attr:`Verdict.checks`, all dimensionless) compare the estimate
with itself under changes that should not move it:

==================  =================================================================
``neighbours``      relative change of ``lambda_1`` with twice the neighbours per fit
``evolution``       relative change of ``lambda_1`` with maps over twice the steps
``halves``          relative difference of ``lambda_1`` on the two halves of the data
``zero_exponent``   flows: smallest ``|lambda_i|`` over ``lambda_1`` (a flow has one 0)
``residual``        median relative residual of the local fits (0 good, 1 nothing explained)
``degenerate``      fraction of degenerate local fits
``dimension``       scalar series: relative change of ``lambda_1`` with one more delay
``delay``           scalar series (delay above 1): relative change with twice the delay
``rise``            scalar series: e-folds the neighbour distances grow in all
``fit_tolerance``   scalar series: band of local slopes the fit range needed
``methods``         embedded series: relative difference from Rosenstein's ``lambda_1``
``separation``      scalar series: log of the pairs' final distance over the attractor's size
``start``           scalar series: log of the pairs' initial distance over the attractor's size
``transient``       scalar flows: share of min(mean period, 1/lambda_1) left where the fit starts
``after_fit``       scalar series: share of the curve's rise still to come after the fit
==================  =================================================================

The limits (:data:`GLOBAL_LIMITS`, :data:`SCALAR_LIMITS`) were chosen on the
benchmark zoo (``benchmarks/bench_verdict.py``, 27 flows and 16 maps at 100
points per mean period and ``N = 2·10^4``; the confusion they give is in
``docs/validation.md``), not on one system.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "RELIABLE",
    "UNRELIABLE",
    "NO_CHAOS",
    "Verdict",
    "GLOBAL_LIMITS",
    "SCALAR_LIMITS",
    "EMBEDDED_LIMITS",
    "judge",
    "relative_change",
    "looks_like_flow",
    "exact_repeat_fraction",
    "halves_disagreement",
    "global_verdict",
]

RELIABLE, UNRELIABLE, NO_CHAOS = "reliable", "unreliable", "no chaos detected"

#: Largest exponent below this fraction of the largest ``|lambda_i|`` counts as zero;
#: on a flow, also of the rate one e-fold per mean period gives (``1 / T``),
#: whichever is smaller. A strongly contracting direction alone would set the
#: bar above weak chaos: Hindmarsh-Rose's lambda_1 = 0.0102 is 0.12 % of its
#: -8.49, but 9 % of an e-fold per mean period (T = 8.8).
ZERO_FRACTION = 0.01

#: Check limits of the full-state global spectrum (SampleLyapunov): a check
#: fails above its limit. Chosen on the zoo at 100 points per period and
#: N = 2·10^4 (benchmarks/results/verdict/full.md): the two estimates more
#: than 25 % off (Rössler hyperchaos +5146 %: neighbours 0.28, evolution 0.30;
#: the standard map +27 %: evolution 0.070) fail, and 2 of the 41 good ones
#: (PWL jerk: neighbours 0.27; Zaslavsky: evolution 0.27). The evolution limit
#: has little margin: the dissipative standard map (+7.8 %) gives 0.055.
#: The halves of N = 2·10^4 differ by up to 44 % on good estimates of slowly
#: mixing systems (Gingerbreadman), so that limit only catches gross drift.
GLOBAL_LIMITS = {
    "neighbours": (
        0.20,
        "lambda_1 moves by {value:.0%} with twice the neighbours per fit "
        "(SampleLyapunov(n_neighbors='auto') looks for a count where it settles)",
    ),
    "evolution": (0.06, "lambda_1 moves by {value:.0%} with maps over twice the steps"),
    "halves": (0.50, "lambda_1 differs by {value:.0%} between the two halves of the data"),
    "zero_exponent": (
        0.25,
        "no exponent near 0 although the data look like a flow (smallest |lambda_i| is "
        "{value:.0%} of lambda_1)",
    ),
    "degenerate": (0.05, "{value:.0%} of the local fits are degenerate"),
}

#: Check limits of the scalar maximum exponent (:func:`lyapest.max_lyapunov`).
#: Chosen on the zoo at 100 points per period and N = 5000, first coordinate
#: (16 of the 43 estimates more than 25 % off there; the grid and the
#: reasoning are in docs/validation.md), and held out at N = 2·10^4
#: (benchmarks/results/verdict/scalar.md). At N = 5000 these catch 12 of the
#: 16 bad estimates and flag 2 of the 27 good ones; at N = 2·10^4 they
#: caught 5 of 7 and flagged 6 of 36, and catch 6 of 6 and flag 5 of 37
#: since the quarter-period delay cap and the transient's Lyapunov time
#: (session 9, made after seeing that cell's misses: it no longer holds
#: them out). One more delay coordinate moves good
#: estimates of some flows and maps by 20-40 % (Ueda, Lorenz-84, Hénon 3-D,
#: Gingerbreadman at N = 2·10^4), the halves of a series disagree by up to
#: 100 % on good estimates of slowly mixing systems: those limits only catch
#: gross disagreement. Pairs that start within e^-3 of the attractor's size
#: have too few e-folds to grow (Thomas at N = 5000: -2.7, -48 %; good
#: estimates start below -3.1).
#: Twice the delay moves the good flow estimates at N = 5000 by at most 31 %
#: (Halvorsen; Rucklidge 29 %): the delay limit sits above them, so it flags
#: none there (and catches none the other checks miss). Held out at
#: N = 2·10^4 it catches hyperchaotic Chen (+45.5 %, delay 0.51) and flags no
#: good estimate (the nearest: Thomas and hyperchaotic Lü, 0.31; Ueda, 0.44,
#: is flagged by after_fit already).
SCALAR_LIMITS = {
    "dimension": (0.50, "lambda_1 moves by {value:.0%} with one more delay coordinate"),
    "delay": (0.35, "lambda_1 moves by {value:.0%} with twice the delay"),
    "halves": (1.00, "lambda_1 differs by {value:.0%} between the two halves of the series"),
    "transient": (
        0.75,
        "the fit starts inside the first mean period ({value:.0%} of it still to run), where "
        "a flow's pairs separate fast while their separation turns to the unstable direction",
    ),
    "after_fit": (
        0.40,
        "the divergence curve rises another {value:.0%} of its rise after the fit range: the "
        "fitted stretch is not the stage that ends in saturation",
    ),
    "start": (
        -3.0,
        "the nearest neighbours start at exp({value:.1f}) of the attractor's size: too few "
        "points for this dimension",
    ),
}

#: Check limits of the spectrum of an embedded series (:func:`lyapest.embedded_spectrum`).
EMBEDDED_LIMITS = {
    "halves": GLOBAL_LIMITS["halves"],
    "degenerate": GLOBAL_LIMITS["degenerate"],
    "methods": (
        0.25,
        "lambda_1 differs by {value:.0%} from Rosenstein's estimate of the same series",
    ),
}

#: Pairs of a chaotic series separate until their mean log distance is within
#: about one e-fold of the attractor's RMS radius (on the zoo at 100 points
#: per period, N = 2·10^4: -1.6 to +0.3); a periodic one's stay close (van der
#: Pol, a sine: -11 and -12; a quasi-periodic sum of two sines: -3.9). Above
#: this log ratio, "no straight stretch to fit" is not "no chaos". A curve
#: still below it is extended before it is judged: the weakly chaotic
#: Moore-Spiegel and Sprott E flows (lambda_1 T = 0.26, 0.31) reached only
#: -2.7 and -2.4 in the four mean periods the curve used to stop at, and
#: were reported "no chaos detected"; extended, they reach -1.6 and -0.05.
MIN_SEPARATION_OF_CHAOS = -2.0


@dataclass(frozen=True)
class Verdict:
    """How far an estimate can be trusted, from the estimator's own checks.

    Attributes
    ----------
    status : {"reliable", "unreliable", "no chaos detected"}
    reasons : tuple of str
        Why the status is not ``"reliable"`` (empty when it is).
    checks : dict of str to float
        The value of every check that was run (dimensionless, see
        :mod:`lyapest.reliability`); NaN where a check could not be computed.
    """

    status: str
    reasons: tuple[str, ...] = ()
    checks: dict = field(default_factory=dict)

    @property
    def reliable(self) -> bool:
        """Whether every check passed (and there is chaos to measure)."""
        return self.status == RELIABLE

    def __str__(self) -> str:
        return self.status + (": " + "; ".join(self.reasons) if self.reasons else "")


def judge(checks: dict, limits: dict, *, no_chaos: str | None = None) -> Verdict:
    """Condense check values into a verdict.

    Parameters
    ----------
    checks : dict of str to float
        Check values; those without a limit are recorded but not judged, NaN
        values (a check that could not run) are not judged, ``inf`` fails.
    limits : dict of str to (float, str)
        Per check the largest passing value and the message (a format string
        with ``{value}``) given when it fails.
    no_chaos : str, optional
        When given, the status is ``"no chaos detected"`` with this reason,
        whatever the checks.

    Returns
    -------
    Verdict

    Examples
    --------
    >>> judge({"halves": 0.3}, {"halves": (0.15, "halves differ by {value:.0%}")})
    Verdict(status='unreliable', reasons=('halves differ by 30%',), checks={'halves': 0.3})
    """
    checks = {k: float(v) for k, v in checks.items()}
    if no_chaos is not None:
        return Verdict(NO_CHAOS, (no_chaos,), checks)
    reasons = tuple(
        message.format(value=checks[name])
        for name, (limit, message) in limits.items()
        if name in checks and not np.isnan(checks[name]) and checks[name] > limit
    )
    return Verdict(UNRELIABLE if reasons else RELIABLE, reasons, checks)


def relative_change(value: float, other: float) -> float:
    """``|other - value| / |value|`` (inf when ``value`` is 0 and ``other`` is not)."""
    value, other = float(value), float(other)
    if not (np.isfinite(value) and np.isfinite(other)):
        return np.inf
    diff = abs(other - value)
    return diff / abs(value) if value else (0.0 if diff == 0 else np.inf)


def looks_like_flow(states: np.ndarray) -> bool:
    """Whether consecutive states lie close together along the orbit (a sampled flow).

    True when the median step is below a tenth of the RMS radius of the
    states around their mean; false for a map, whose iterates jump across
    the attractor.

    Parameters
    ----------
    states : ndarray of shape (N, n)
    """
    states = np.asarray(states, dtype=float)
    step = np.median(np.linalg.norm(np.diff(states, axis=0), axis=1))
    radius = np.sqrt(np.mean(np.sum((states - states.mean(0)) ** 2, axis=1)))
    return bool(step < 0.1 * radius)


def exact_repeat_fraction(states: np.ndarray, bits: int = 30) -> float:
    """Fraction of the samples that repeat an earlier one (to rounding).

    Near 1 for a periodic orbit sampled at a rational fraction of its
    period (and for a stuck recording): such data have no neighbourhoods in
    which separations could grow.

    Parameters
    ----------
    states : ndarray of shape (N, n)
    bits : int, default=30
        Values equal in their leading ``bits`` mantissa bits (about 9 digits)
        count as equal: the samples of a periodic signal differ in the last bits.
    """
    states = np.asarray(states, dtype=float)
    mantissa, exponent = np.frexp(states)
    cells = np.concatenate([np.round(mantissa * 2.0**bits), exponent], axis=1)
    return 1.0 - np.unique(cells, axis=0).shape[0] / states.shape[0]


def halves_disagreement(per_block: np.ndarray, block_steps: np.ndarray) -> float:
    """Relative difference of ``lambda_1`` between the first and second half of the blocks.

    Parameters
    ----------
    per_block : ndarray of shape (n_blocks, n)
        Exponents of each block alone (frame order), per unit time.
    block_steps : ndarray of shape (n_blocks,)
        Steps of each block (the weights).

    Returns
    -------
    float
        NaN with fewer than two blocks.
    """
    n_blocks = per_block.shape[0]
    if n_blocks < 2:
        return np.nan
    w = np.asarray(block_steps, dtype=float)[:, None]
    half = n_blocks // 2
    first = (per_block[:half] * w[:half]).sum(0) / w[:half].sum()
    second = (per_block[half:] * w[half:]).sum(0) / w[half:].sum()
    with np.errstate(invalid="ignore"):
        return relative_change(np.nanmax(first), np.nanmax(second))


def global_verdict(
    exponents: np.ndarray,
    per_block: np.ndarray,
    block_steps: np.ndarray,
    fit,
    states: np.ndarray,
    variants: dict[str, Callable[[], float]] | None = None,
    rate_scale: float | None = None,
) -> Verdict:
    """Verdict of a global spectrum estimated from local maps along recorded data.

    Parameters
    ----------
    exponents : ndarray of shape (n,)
        The estimate, descending (NaN where undetermined).
    per_block, block_steps : ndarray
        Per-block exponents and their steps (``SampleGlobalSpectrum``).
    fit : LocalFit
        Diagnostics of the local fits along the data (``degenerate``,
        ``relative_residual``).
    states : ndarray of shape (N, n)
        The recorded states.
    variants : dict of str to callable, optional
        Per check name, a function giving ``lambda_1`` of a variant of the
        estimator on the same data (``"neighbours"``, ``"evolution"``); its
        relative change from ``exponents[0]`` is the check's value.
    rate_scale : float, optional
        For a flow, one e-fold per mean period (``1 / T``) in the exponents'
        unit: ``lambda_1`` counts as zero below :data:`ZERO_FRACTION` of the
        smaller of it and the largest ``|lambda_i|``. Ignored for maps
        (:func:`looks_like_flow` false), whose iterations are their time unit.

    Returns
    -------
    Verdict
        Judged against :data:`GLOBAL_LIMITS`.
    """
    repeats = exact_repeat_fraction(states)
    lam1 = exponents[0]
    finite = exponents[np.isfinite(exponents)]
    scale = float(np.max(np.abs(finite))) if finite.size else 0.0
    flow = looks_like_flow(states)
    scale_name = "the largest |lambda_i|"
    if flow and rate_scale is not None and 0 < rate_scale < scale:
        scale, scale_name = float(rate_scale), "an e-fold per mean period"
    checks = {
        "repeats": repeats,
        "degenerate": float(np.mean(fit.degenerate)),
        "residual": float(np.median(fit.relative_residual)),
    }
    if repeats > 0.5:
        return judge(
            checks,
            GLOBAL_LIMITS,
            no_chaos=f"{repeats:.0%} of the states repeat an earlier one exactly: the "
            "recording is periodic (or stuck), with no neighbourhoods to separate",
        )
    if not np.isfinite(lam1):
        checks["undetermined"] = float(np.isnan(exponents).sum())
        reason = (
            "lambda_1 is undetermined: the local maps are singular (the data do not span "
            "the state space)"
        )
        return Verdict(UNRELIABLE, (reason,), checks)
    if lam1 <= ZERO_FRACTION * scale:
        return judge(
            checks,
            GLOBAL_LIMITS,
            no_chaos=f"the largest exponent {lam1:.3g} is not positive (below "
            f"{ZERO_FRACTION:.0%} of {scale_name}, {scale:.3g})",
        )
    checks["halves"] = halves_disagreement(per_block, block_steps)
    if flow and exponents.size > 1:
        checks["zero_exponent"] = float(np.min(np.abs(finite)) / lam1)
    for name, variant in (variants or {}).items():
        checks[name] = relative_change(lam1, variant())
    return judge(checks, GLOBAL_LIMITS)
