"""The evolution step of the local maps, chosen from how finely a recording samples its flow.

:class:`lyapest.SampleLyapunov` fits maps over ``evolution_steps`` samples.
On a finely sampled flow the one-step map is close to the identity: its
displacement is small next to the neighbourhood the map is fitted over, and
the fitted Jacobian's departure from the identity, the part that carries
the exponents, is poorly determined. On a coarsely sampled flow a longer
step folds the neighbourhood (Thomas at 20 points per mean period: λ1 79 %
high with 2-step maps, 6 % with one-step maps).
:func:`choose_evolution_steps` takes about a fortieth of the shortest mean
period of the state coordinates: 1 at 20 points per period, 1-2 at 100 and
2-5 at 200. On the benchmark zoo's 27 flows (N = 10^4, full state,
``benchmarks/bench_evolution_steps.py``) it leaves 20 points per period as
it is (26 of 27 within 25 %), takes 100 from 25 to 26 and 200 from 19 to 22
(Chen −43 % → −3 %, the piecewise-linear jerk +65 % → −15 %, Sprott F −43 %
→ −18 %), and fails once: Lorenz-96 at 200 points per period, −4.5 % with
one-step maps, is +261 % with the 5 chosen.

The verdict's ``evolution`` check (λ1 refitted with maps over twice the
steps, :mod:`lyapest.reliability`) reports a step whose choice moves λ1.
"""

from __future__ import annotations

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.embedding import mean_period

__all__ = ["choose_evolution_steps", "shortest_mean_period", "PERIOD_FRACTION"]

#: The evolution time as a fraction of the recording's mean period.
PERIOD_FRACTION = 1.0 / 40.0


def choose_evolution_steps(dataset: TrajectoryDataset, horizon: int | None = None) -> int:
    """Samples per local map: about a fortieth of the recording's mean period.

    The mean period (:func:`lyapest.embedding.mean_period`, the power-weighted
    mean frequency) is taken per state coordinate on the longest episode
    (periodic coordinates unwrapped first), and the shortest is used: the
    fastest coordinate sets how far a step may reach. A map, or a flow
    sampled at fewer than about 60 points per period, gets 1.

    Parameters
    ----------
    dataset : TrajectoryDataset
    horizon : int, optional
        The truncated spectra's horizon in steps, which must be a multiple of
        the evolution step: when given, the largest divisor of ``horizon`` not
        above the chosen step is returned.

    Returns
    -------
    int
        ``evolution_steps >= 1``, to pass to :class:`lyapest.SampleLyapunov`.

    Examples
    --------
    >>> from lyapest import SampleLyapunov, TrajectoryDataset, systems
    >>> lorenz = systems.get("lorenz")      # dt = 0.01: z's mean period is 77 samples
    >>> x = lorenz.rollout(lorenz.typical_state, n_steps=5000)
    >>> choose_evolution_steps(TrajectoryDataset(x, dt=lorenz.dt))
    2
    """
    steps = max(1, int(round(PERIOD_FRACTION * shortest_mean_period(dataset))))
    if horizon is not None:
        steps = max(d for d in range(1, steps + 1) if horizon % d == 0)
    return steps


def shortest_mean_period(dataset: TrajectoryDataset) -> float:
    """The shortest mean period of the state coordinates, in samples.

    :func:`lyapest.embedding.mean_period` (the power-weighted mean frequency)
    of every non-constant state coordinate on the longest episode, periodic
    coordinates unwrapped first; the fastest coordinate's.

    Parameters
    ----------
    dataset : TrajectoryDataset

    Returns
    -------
    float
        Samples (``>= 2``; about 2 for a map, whose iterates decorrelate
        within a step).
    """
    if not isinstance(dataset, TrajectoryDataset):
        raise ValueError(f"expected a TrajectoryDataset, got {type(dataset).__name__}")
    longest = max(dataset.episodes(), key=lambda s: s.stop - s.start)
    states = np.array(dataset.states[longest], dtype=float)
    if states.shape[0] < 4:
        raise ValueError(
            f"the longest episode has {states.shape[0]} samples: too few to measure a mean period"
        )
    for i, period in enumerate(dataset.periods):
        if period is not None:
            states[:, i] = np.unwrap(states[:, i], period=period)
    periods = [mean_period(col) for col in states.T if np.ptp(col) > 0]
    if not periods:
        raise ValueError("every state coordinate is constant: no mean period")
    return float(min(periods))
