"""Kalman / Rauch–Tung–Striebel smoothing of noisy recorded trajectories.

Measurement noise is the main enemy of sample-based exponents: local maps are
fitted over neighbourhoods a few percent of the attractor wide, and noise of a
percent of the signal already dominates the differences they regress on. On
Lorenz (``dt = 0.01``, ``N = 20000``, noise 1 % of each coordinate's standard
deviation) the default :class:`~lyapest.sample.SampleLyapunov` gives
``lambda_1 ≈ 21`` instead of 0.91.

:func:`smooth` models every coordinate as an integrated random walk, the
position being the ``order - 1``-fold integral of white noise (``order=2``:
constant velocity; ``order=3``, the default: constant acceleration, white
jerk), observed with white noise. A Kalman filter and the RTS smoother of
:mod:`filterpy` give the posterior mean of every coordinate given the whole
episode. The noise level comes from the data when it is not given (robust
high-order differences); the process noise by maximum likelihood of the
innovations of the steady-state filter.

When it helps
-------------
* Flows sampled finely (many samples per time scale of the motion, e.g.
  Lorenz at ``dt = 0.01``) and white measurement noise (measured at 1 % of
  each coordinate's spread). The constant-acceleration smoother halves
  the RMS noise of 1 % noise on Lorenz (0.085 to 0.039 on average over the
  coordinates) and, together with a larger neighbourhood
  (``SampleLyapunov(n_neighbors=100)``), gives ``lambda_1`` within 5 % and
  ``lambda_2`` near zero (``lambda_3`` comes out 18 % short).
  Neither step is enough alone: on the raw noisy data ``n_neighbors=100``
  gives ``(1.26, -2.1, -131)``, and the smoothed data with the default
  neighbourhood ``(4.4, -1.2, -21.5)``; see docs/performance.md.

When it does not
----------------
* Maps and coarsely sampled flows: consecutive samples are not close, the
  model's smoothness prior is wrong, and smoothing destroys the dynamics.
  :func:`estimate_smoothing` warns when the series does not look smooth at
  the sampling scale.
* Dynamical noise (noise that enters the dynamics) is part of the system;
  smoothing it away changes the exponents being estimated.
* Slow drifts and coloured noise are not separated from the signal.

References
----------
.. [1] H. E. Rauch, F. Tung and C. T. Striebel, "Maximum likelihood estimates
   of linear dynamic systems", AIAA J. 3, 1445 (1965).
.. [2] Y. Bar-Shalom, X. R. Li and T. Kirubarajan, "Estimation with
   Applications to Tracking and Navigation", Wiley (2001), ch. 6 (kinematic
   models).
.. [3] E. J. Kostelich and T. Schreiber, "Noise reduction in chaotic
   time-series data: a survey of common methods", Phys. Rev. E 48, 1752 (1993).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from math import comb, factorial

import numpy as np
from scipy.linalg import block_diag, solve_discrete_are
from scipy.optimize import minimize_scalar
from scipy.signal import lfilter, ss2tf

from lyapest.validation import positive_int

__all__ = ["smooth", "estimate_smoothing", "SmoothingParameters", "estimate_noise_std"]

#: Orders by name: state dimension of the per-coordinate kinematic model.
_MODELS = {"velocity": 2, "acceleration": 3, "jerk": 4}

#: Smallest episode (samples) that enters the parameter estimates.
_MIN_ESTIMATION_LENGTH = 16


@dataclass(frozen=True)
class SmoothingParameters:
    """Parameters of the per-coordinate kinematic smoother.

    Attributes
    ----------
    noise_std : ndarray of shape (n,)
        Measurement noise standard deviation of each coordinate, in its units.
    process_noise : ndarray of shape (n,)
        Spectral density ``q`` of the white noise driving the highest
        derivative, in ``units^2 / time^(2 order - 1)``.
    order : int
        State dimension per coordinate (2: constant velocity, 3: constant
        acceleration, 4: constant jerk).
    dt : float
        Sampling step.
    """

    noise_std: np.ndarray
    process_noise: np.ndarray
    order: int
    dt: float


def kinematic_model(order: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Transition matrix and unit process-noise covariance of an integrated random walk.

    The state is ``(p, p', ..., p^(order-1))``; ``p^(order)`` is white noise
    of unit spectral density.

    Parameters
    ----------
    order : int
        State dimension ``d``.
    dt : float
        Step.

    Returns
    -------
    F : ndarray of shape (d, d)
        ``F_ij = dt^(j-i) / (j-i)!`` for ``j >= i``.
    Q : ndarray of shape (d, d)
        ``Q_ij = dt^(2d-1-i-j) / ((2d-1-i-j) (d-1-i)! (d-1-j)!)``.
    """
    idx = np.arange(order)
    gap = idx[None, :] - idx[:, None]
    fact = np.array([factorial(k) for k in range(2 * order)], dtype=float)
    F = np.where(gap >= 0, dt ** np.maximum(gap, 0) / fact[np.maximum(gap, 0)], 0.0)
    p = 2 * order - 1 - idx[:, None] - idx[None, :]
    Q = dt**p / (p * fact[order - 1 - idx][:, None] * fact[order - 1 - idx][None, :])
    return F, Q


def estimate_noise_std(x, max_difference: int = 6) -> np.ndarray:
    """Standard deviation of white measurement noise on a smooth signal.

    The ``k``-th difference of white noise of variance ``s^2`` has variance
    ``C(2k, k) s^2``, while that of a signal smooth at the sampling scale is
    ``O(dt^(2k))``. The robust (median absolute deviation) scale of the
    ``k``-th differences, normalised by ``sqrt(C(2k, k))``, is computed for
    ``k = 2 .. max_difference`` and the smallest is returned (the signal only
    adds to it).

    Parameters
    ----------
    x : array_like of shape (N,) or (N, n)
        One episode, samples in time order.
    max_difference : int, default=6

    Returns
    -------
    ndarray of shape (n,)
        Noise standard deviation per coordinate, in the units of ``x``.
    """
    arr = np.asarray(x, dtype=float)
    arr = arr[:, None] if arr.ndim == 1 else arr
    max_difference = positive_int(max_difference, "max_difference")
    if arr.shape[0] < max_difference + 2:
        raise ValueError(
            f"x has {arr.shape[0]} samples: at least {max_difference + 2} are needed to "
            f"estimate the noise from differences up to order {max_difference}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError("x contains NaN or infinite values")
    return np.min(
        [
            _robust_scale(np.diff(arr, k, axis=0)) / np.sqrt(comb(2 * k, k))
            for k in range(2, max_difference + 1)
        ],
        axis=0,
    )


def _robust_scale(d: np.ndarray) -> np.ndarray:
    # MAD / 0.6745: the standard deviation for Gaussian data, insensitive to
    # the occasional large difference where the signal turns sharply.
    return np.median(np.abs(d - np.median(d, axis=0)), axis=0) / 0.6745


def _innovation_nll(log_q, episodes, r, F, Q1):
    """Negative log-likelihood of the steady-state filter's innovations.

    The steady-state Kalman filter is a linear time-invariant system from the
    observations to the innovations, so they come from one ``lfilter`` call
    per episode (a C loop) rather than a Python loop over samples.
    """
    q = np.exp(log_q)
    H = np.zeros((1, F.shape[0]))
    H[0, 0] = 1.0
    try:
        P = solve_discrete_are(F.T, H.T, q * Q1, np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError):
        return np.inf
    S = float(P[0, 0]) + r
    K = P @ H.T / S
    num, den = ss2tf(F - F @ K @ H, F @ K, -H, np.array([[1.0]]))
    total, count = 0.0, 0
    burn = 4 * F.shape[0]  # the filter's start-up, where it is not yet steady
    for y in episodes:
        e = lfilter(num[0], den, y - y[0])[burn:]
        total += float(e @ e)
        count += e.size
    return 0.5 * (total / S + count * np.log(S))


def _episode_arrays(dataset) -> list[np.ndarray]:
    """States of each episode with periodic coordinates unwrapped."""
    out = []
    for sl in dataset.episodes():
        x = dataset.states[sl].copy()
        for i, p in enumerate(dataset.periods):
            if p is not None:
                x[:, i] = np.unwrap(x[:, i], period=p)
        out.append(x)
    return out


def _order_of(model) -> int:
    if isinstance(model, str):
        if model not in _MODELS:
            raise ValueError(f"model={model!r} must be one of {sorted(_MODELS)} or an int 2..4")
        return _MODELS[model]
    if isinstance(model, (int, np.integer)) and not isinstance(model, bool) and 2 <= model <= 4:
        return int(model)
    raise ValueError(f"model={model!r} must be one of {sorted(_MODELS)} or an int 2..4")


def _per_coordinate(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape not in ((), (n,)):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    arr = np.broadcast_to(arr, (n,))
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name}={value!r} must be finite and non-negative")
    return np.array(arr)


def estimate_smoothing(dataset, model="acceleration", *, noise_std=None) -> SmoothingParameters:
    """Estimate the noise level and process noise of every coordinate.

    Parameters
    ----------
    dataset : TrajectoryDataset
    model : {"velocity", "acceleration", "jerk"} or int, default="acceleration"
        Kinematic model per coordinate (state dimension 2, 3 or 4).
    noise_std : float or array_like of shape (n,), optional
        Known measurement noise; default :func:`estimate_noise_std`, pooled
        over the episodes of at least 16 samples (median of their estimates).

    Returns
    -------
    SmoothingParameters

    Warns
    -----
    RuntimeWarning
        When the estimated noise exceeds a fifth of a coordinate's spread: the
        series is then not smooth at the sampling scale (a map or a coarsely
        sampled flow), and smoothing would distort its dynamics.
    """
    order = _order_of(model)
    episodes = _episode_arrays(dataset)
    usable = [e for e in episodes if e.shape[0] >= _MIN_ESTIMATION_LENGTH]
    n = dataset.state_dim
    if noise_std is None:
        if not usable:
            raise ValueError(
                f"no episode has {_MIN_ESTIMATION_LENGTH} samples or more: the noise level "
                "cannot be estimated; give noise_std"
            )
        noise = np.median([estimate_noise_std(e) for e in usable], axis=0)
        spread = np.concatenate(usable).std(axis=0)
        rough = noise > 0.2 * np.maximum(spread, np.finfo(float).tiny)
        if rough.any():
            names = [dataset.state_names[i] for i in np.flatnonzero(rough)]
            warnings.warn(
                f"coordinates {names} do not look smooth at the sampling scale (estimated "
                "noise above 20% of their spread): smoothing is meant for finely sampled "
                "flows and would distort a map or a coarsely sampled series",
                RuntimeWarning,
                stacklevel=2,
            )
    else:
        noise = _per_coordinate(noise_std, n, "noise_std")
    F, Q1 = kinematic_model(order, dataset.dt)
    q = np.zeros(n)
    for i in range(n):
        if noise[i] == 0 or not usable:
            continue  # nothing to remove, or nothing to estimate from
        series = [e[:, i] for e in usable]
        # Bracket q around the roughness of the data: var(diff^order) ~ q dt^(2 order - 1).
        rough = np.var(np.diff(np.concatenate(series), order)) / dataset.dt ** (2 * order - 1)
        centre = np.log(max(rough, np.finfo(float).tiny))
        res = minimize_scalar(
            _innovation_nll,
            bounds=(centre - 30.0, centre + 5.0),
            args=(series, noise[i] ** 2, F, Q1),
            method="bounded",
            options={"xatol": 1e-2},
        )
        q[i] = float(np.exp(res.x))
    return SmoothingParameters(noise_std=noise, process_noise=q, order=order, dt=dataset.dt)


def smooth(
    dataset,
    model="acceleration",
    *,
    noise_std=None,
    process_noise=None,
):
    """Smoothed copy of a dataset: Kalman filter and RTS smoother per episode.

    Every state coordinate follows its own kinematic model (see the module
    docstring); all coordinates of an episode go through one block-diagonal
    :class:`filterpy.kalman.KalmanFilter` and
    :meth:`~filterpy.kalman.KalmanFilter.rts_smoother`, and the smoothed
    positions replace the states. Periodic coordinates are unwrapped before
    and wrapped after. Actions, ``dt``, episodes, names and periods are kept.

    Parameters
    ----------
    dataset : TrajectoryDataset
    model : {"velocity", "acceleration", "jerk"} or int, default="acceleration"
        Kinematic model per coordinate: constant velocity (white
        acceleration), constant acceleration (white jerk) or constant jerk.
    noise_std : float or array_like of shape (n,), optional
        Measurement noise standard deviation per coordinate (state units);
        default estimated (:func:`estimate_smoothing`). A zero leaves that
        coordinate untouched.
    process_noise : float or array_like of shape (n,), optional
        Spectral density of the driving white noise per coordinate; default
        the maximum-likelihood estimate.

    Returns
    -------
    TrajectoryDataset
        A new dataset; the input is not modified.

    Examples
    --------
    >>> import numpy as np
    >>> from lyapest import TrajectoryDataset
    >>> t = np.arange(2000) * 0.01
    >>> clean = np.sin(t)[:, None]
    >>> noisy = clean + 0.01 * np.random.default_rng(0).standard_normal(clean.shape)
    >>> out = smooth(TrajectoryDataset.from_arrays(noisy, dt=0.01))
    >>> bool(np.std(out.states - clean) < 0.3 * np.std(noisy - clean))
    True
    """
    from lyapest.dataset import TrajectoryDataset

    if not isinstance(dataset, TrajectoryDataset):
        raise ValueError(
            f"smooth expects a TrajectoryDataset, got {type(dataset).__name__}; build one "
            "with TrajectoryDataset.from_arrays(states, dt=...)"
        )
    order = _order_of(model)
    n = dataset.state_dim
    if process_noise is None:
        params = estimate_smoothing(dataset, order, noise_std=noise_std)
    else:
        q = _per_coordinate(process_noise, n, "process_noise")
        if noise_std is None:
            noise = estimate_smoothing(dataset, order).noise_std
        else:
            noise = _per_coordinate(noise_std, n, "noise_std")
        params = SmoothingParameters(noise, q, order, dataset.dt)
    active = np.flatnonzero((params.noise_std > 0) & (params.process_noise > 0))
    out = dataset.states.copy()
    if active.size:
        for sl, x in zip(dataset.episodes(), _episode_arrays(dataset), strict=True):
            out[sl, active] = _rts(x[:, active], params, active)
    return TrajectoryDataset(
        out,
        dataset.actions if dataset.action_dim else None,
        dt=dataset.dt,
        episode_ids=dataset.episode_ids,
        state_names=dataset.state_names,
        action_names=dataset.action_names if dataset.action_dim else None,
        periods=dataset.periods,
    )


def _rts(x: np.ndarray, params: SmoothingParameters, cols: np.ndarray) -> np.ndarray:
    """RTS-smoothed positions of one episode, shape like ``x`` (samples, coordinates)."""
    from filterpy.kalman import KalmanFilter

    d, n = params.order, x.shape[1]
    F1, Q1 = kinematic_model(d, params.dt)
    kf = KalmanFilter(dim_x=d * n, dim_z=n)
    kf.F = block_diag(*[F1] * n)
    kf.Q = block_diag(*[q * Q1 for q in params.process_noise[cols]])
    H = np.zeros((n, d * n))
    H[np.arange(n), d * np.arange(n)] = 1.0
    kf.H = H
    kf.R = np.diag(params.noise_std[cols] ** 2)
    # Start at the first sample; a wide prior on the derivatives, scaled by
    # the data, lets the first few samples determine them.
    x0 = np.zeros(d * n)
    x0[::d] = x[0]
    prior = [params.noise_std[cols] ** 2]
    for k in range(1, d):
        rough = np.diff(x, k, axis=0).std(axis=0) / params.dt**k if x.shape[0] > k else 0.0
        prior.append((10.0 * rough + params.noise_std[cols] / params.dt**k) ** 2)
    kf.x = x0
    kf.P = np.diag(np.stack(prior, axis=1).ravel())
    means, covs, _, _ = kf.batch_filter(x)
    smoothed, _, _, _ = kf.rts_smoother(means, covs)
    return smoothed[:, ::d]
