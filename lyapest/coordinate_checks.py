"""Checks at ``fit`` for state coordinates that local maps would silently get wrong.

Two mistakes give spectra that look plausible and are wrong, with no other
sign in the fit diagnostics (issue 18):

* **embedded angles**: a pair of coordinates on the unit circle,
  ``x_i² + x_j² = 1`` at every sample, e.g. an observation
  ``(cos θ, sin θ, θ̇)`` used as the state. The local maps treat the pair as
  two independent coordinates of a surface they never leave: SuPLE at the
  pendulum's upright comes out 72 instead of 4.56 (gymnasium's Pendulum-v1,
  issue 18), 0.51 instead of 3.57 (``benchmarks/bench_fit_checks.py``).
* **unflagged periodic coordinates**: a coordinate without a declared period
  whose values stay within an interval of width 2π (or 360) and jump by about
  that width between consecutive samples of an episode: an angle wrapped at
  the seam, with the period forgotten. Neighbours across the seam are then a
  period apart and the successor "jumps": near ±π SuPLE comes out 34–53
  instead of 0.99 (issue 18), 83.6 instead of 3.57 (the benchmark).

Both raise by default: the spectra are off by factors of 7 to 50 with no
degenerate fit to show it, and neither rule fires on the built-in datasets,
the benchmark zoo or the robots' recordings (``tests/test_coordinate_checks.py``).

:func:`check_coordinates` finds both (:func:`find_coordinate_issues`) and
raises :class:`CoordinateError` or warns :class:`CoordinateWarning`; every
message shows the call that fixes the data. ``LocalLinearMaps`` and
``SampleLyapunov`` run it in ``fit`` (parameter ``check_coordinates``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CoordinateError",
    "CoordinateWarning",
    "CoordinateIssue",
    "CHECK_MODES",
    "find_coordinate_issues",
    "check_coordinates",
]

#: Values of the ``check_coordinates`` parameter of the estimators.
CHECK_MODES = ("raise", "warn", "ignore")

#: Largest ``|x_i² + x_j² - 1|`` over all samples of a pair called "on the unit
#: circle": float32 observations are within 1e-7, and a pair of independent
#: coordinates stays this close to the circle only by construction.
UNIT_CIRCLE_TOLERANCE = 1e-3

#: Periods looked for on undeclared coordinates: radians and degrees.
CANDIDATE_PERIODS = ((2 * np.pi, "2 * np.pi"), (360.0, "360.0"))

# A wrapped angle: the values span most of the period (at least this fraction)
# and no more than the period itself (up to rounding) ...
_MIN_SPAN = 0.8
_SPAN_SLACK = 1e-6
# ... every step longer than half a period is within a quarter period of a
# whole period (a wrap, not a long step), and the typical step is short.
_WRAP_TOLERANCE = 0.25
_MAX_MEDIAN_STEP = 0.125


class CoordinateError(ValueError):
    """State coordinates of a dataset that the local maps would get wrong.

    Raised by ``fit`` (``check_coordinates="raise"``, the default) for
    embedded angles or unflagged periodic coordinates; the message shows the
    fix. A :class:`ValueError`, so code catching bad input catches it.
    """


class CoordinateWarning(UserWarning):
    """Warning version of :class:`CoordinateError` (``check_coordinates="warn"``)."""


@dataclass(frozen=True)
class CoordinateIssue:
    """One suspicious coordinate (or pair) found by :func:`find_coordinate_issues`.

    Attributes
    ----------
    kind : {"embedded_angle", "unflagged_period"}
    coordinates : tuple of int
        The state coordinates concerned: a pair ``(i, j)`` on the unit circle,
        or one coordinate that wraps.
    period : float or None
        The period that a wrapping coordinate appears to have (``None`` for an
        embedded angle, whose angle has period 2π).
    evidence : str
        What was measured, in words.
    """

    kind: str
    coordinates: tuple[int, ...]
    period: float | None
    evidence: str


def _unit_circle_pairs(states: np.ndarray, candidates: np.ndarray) -> list[tuple[int, int, float]]:
    """Disjoint pairs of candidate coordinates with ``x_i² + x_j² ≈ 1`` at every sample."""
    sq = states[:, candidates] ** 2
    pairs, used = [], set()
    for a in range(candidates.size):
        for b in range(a + 1, candidates.size):
            i, j = int(candidates[a]), int(candidates[b])
            if i in used or j in used:
                continue
            deviation = float(np.max(np.abs(sq[:, a] + sq[:, b] - 1.0)))
            if deviation <= UNIT_CIRCLE_TOLERANCE:
                pairs.append((i, j, deviation))
                used.update((i, j))
    return pairs


def _wrap_evidence(values: np.ndarray, steps: np.ndarray, period: float) -> str | None:
    """Why ``values`` look like an angle wrapped with ``period``, or None if they do not."""
    span = float(values.max() - values.min())
    if not _MIN_SPAN * period <= span <= period * (1 + _SPAN_SLACK):
        return None
    size = np.abs(steps)
    jumps = size > 0.5 * period
    if not jumps.any() or np.median(size) > _MAX_MEDIAN_STEP * period:
        return None
    wrapped = np.abs(steps[jumps] - period * np.round(steps[jumps] / period))
    if wrapped.max() > _WRAP_TOLERANCE * period:
        return None
    return (
        f"its values span {span:.4g} and it jumps by {np.median(size[jumps]):.4g} "
        f"(median) between consecutive samples {int(jumps.sum())} time(s), while its "
        f"median step is {np.median(size):.3g}"
    )


def find_coordinate_issues(dataset) -> list[CoordinateIssue]:
    """Embedded angles and unflagged periodic coordinates of a dataset.

    Parameters
    ----------
    dataset : TrajectoryDataset

    Returns
    -------
    list of CoordinateIssue
        Empty when nothing is suspicious. Only coordinates without a declared
        period are examined.

    Notes
    -----
    The rules (constants of this module):

    * embedded angle: two undeclared, non-constant coordinates with
      ``max |x_i² + x_j² - 1| <= 1e-3`` over all samples (pairs are disjoint,
      found in coordinate order);
    * unflagged period ``P`` (2π or 360): an undeclared coordinate whose values
      span between ``0.8 P`` and ``P``, whose median step between consecutive
      samples of an episode is at most ``P / 8``, and which makes at least one
      step longer than ``P / 2``, every one of them within ``P / 4`` of a whole
      period (a wrap at the seam rather than a long step).
    """
    states = dataset.states
    undeclared = np.flatnonzero(~dataset.periodic_mask)
    issues = []
    # Candidates: within [-1, 1] and moving (a constant pair is no angle).
    bounded = undeclared[
        (np.max(np.abs(states[:, undeclared]), axis=0) <= 1.0 + UNIT_CIRCLE_TOLERANCE)
        & (np.ptp(states[:, undeclared], axis=0) > 0)
    ]
    paired = set()
    for i, j, deviation in _unit_circle_pairs(states, bounded):
        paired.update((i, j))
        issues.append(
            CoordinateIssue(
                kind="embedded_angle",
                coordinates=(i, j),
                period=None,
                evidence=f"|x{i}² + x{j}² - 1| <= {deviation:.1e} at every sample",
            )
        )
    trans = dataset.transitions(1)
    for c in undeclared:
        if int(c) in paired:
            continue
        steps = trans.next_states[:, c] - trans.states[:, c]
        for period, _ in CANDIDATE_PERIODS:
            evidence = _wrap_evidence(states[:, c], steps, period)
            if evidence is not None:
                issues.append(
                    CoordinateIssue(
                        kind="unflagged_period",
                        coordinates=(int(c),),
                        period=period,
                        evidence=evidence,
                    )
                )
                break
    return issues


def _periods_code(periods) -> str:
    names = {p: code for p, code in CANDIDATE_PERIODS}
    return "[" + ", ".join("None" if p is None else names.get(p, repr(p)) for p in periods) + "]"


def _dataset_call(dataset, periods, states: str = "states") -> str:
    actions = ", actions" if dataset.action_dim else ""
    episodes = ", episode_ids=episode_ids" if dataset.n_episodes > 1 else ""
    return (
        f"TrajectoryDataset({states}{actions}, dt={dataset.dt!r}{episodes}, "
        f"periods={_periods_code(periods)})"
    )


def _embedded_message(dataset, issues: list[CoordinateIssue]) -> str:
    names = dataset.state_names
    pairs = [iss.coordinates for iss in issues]
    described = ", ".join(f"{i} ({names[i]}) and {j} ({names[j]})" for i, j in pairs)
    lines = [
        f"theta{k} = np.arctan2(states[:, {j}], states[:, {i}])" for k, (i, j) in enumerate(pairs)
    ]
    in_pair = {c for pair in pairs for c in pair}
    columns, periods = [], []
    for c in range(dataset.state_dim):
        first = [k for k, (i, _) in enumerate(pairs) if i == c]
        if first:
            columns.append(f"theta{first[0]}")
            periods.append(2 * np.pi)
        elif c not in in_pair:
            columns.append(f"states[:, {c}]")
            periods.append(dataset.periods[c])
    lines.append(f"angles = np.column_stack([{', '.join(columns)}])")
    lines.append("dataset = " + _dataset_call(dataset, periods, "angles"))
    evidence = "; ".join(iss.evidence for iss in issues)
    return (
        f"state coordinates {described} lie on the unit circle ({evidence}): they look "
        "like the cosine and sine of an angle, e.g. an observation (cos θ, sin θ, θ̇) used "
        "as the state. Local maps treat such a pair as two independent coordinates and give "
        "wrong spectra with nothing in their fit diagnostics to show it. Convert each "
        "pair to an angle with np.arctan2(sin, cos) and declare its period 2π:\n    "
        + "\n    ".join(lines)
        + "\n(the second column of each pair is taken as the sine; swap them if it is the "
        "cosine), or pass check_coordinates='ignore' (lyapest estimate: "
        "--check-coordinates ignore) if these coordinates are not an angle."
    )


def _period_message(dataset, issues: list[CoordinateIssue]) -> str:
    names = dataset.state_names
    periods = list(dataset.periods)
    parts = []
    for iss in issues:
        (c,) = iss.coordinates
        periods[c] = iss.period
        period = dict(CANDIDATE_PERIODS)[iss.period]
        parts.append(
            f"state coordinate {c} ({names[c]}) has no declared period, but {iss.evidence}: "
            f"it looks like an angle of period {period} wrapped at the seam"
        )
    return (
        "; ".join(parts)
        + ". Without the period, neighbours across the seam are a period apart and the "
        "local maps see a jump there, which gives huge spurious exponents near the seam. "
        "Declare it with "
        "periods=:\n    dataset = "
        + _dataset_call(dataset, periods)
        + "\nor pass check_coordinates='ignore' (lyapest estimate: --check-coordinates "
        "ignore) if the coordinate is not periodic."
    )


def check_coordinates(dataset, mode: str = "raise") -> list[CoordinateIssue]:
    """Raise or warn about embedded angles and unflagged periodic coordinates.

    Parameters
    ----------
    dataset : TrajectoryDataset
    mode : {"raise", "warn", "ignore"}, default="raise"
        ``"raise"``: :class:`CoordinateError`; ``"warn"``:
        :class:`CoordinateWarning` (one per kind of issue); ``"ignore"``:
        nothing is examined.

    Returns
    -------
    list of CoordinateIssue
        The issues found (empty for ``"ignore"``).

    Raises
    ------
    CoordinateError
        With ``mode="raise"``, when :func:`find_coordinate_issues` finds any;
        the message shows the ``np.arctan2`` conversion or the ``periods=``
        argument that fixes the data.
    """
    if mode not in CHECK_MODES:
        raise ValueError(f"check_coordinates={mode!r} must be one of {CHECK_MODES}")
    if mode == "ignore":
        return []
    issues = find_coordinate_issues(dataset)
    messages = []
    embedded = [iss for iss in issues if iss.kind == "embedded_angle"]
    if embedded:
        messages.append(_embedded_message(dataset, embedded))
    wrapping = [iss for iss in issues if iss.kind == "unflagged_period"]
    if wrapping:
        messages.append(_period_message(dataset, wrapping))
    if messages and mode == "raise":
        raise CoordinateError("\n".join(messages))
    for msg in messages:
        warnings.warn(msg, CoordinateWarning, stacklevel=4)
    return issues
