"""The spectrum engine: Jacobian products to Lyapunov exponents.

Everything in lyapest that turns Jacobians into exponents goes through
:func:`accumulate_log_stretch`, whatever the Jacobians came from (a model's
exact tangent map, local linear maps fitted to data, a delay embedding). The
kernel propagates an orthonormal frame, re-orthonormalises it every step by a
Gram–Schmidt QR vectorised over the batch (LAPACK's QR for small batches),
and sums ``log R_ii``.

Definitions (``DESIGN.md``): the truncated spectrum at ``s`` over ``T`` steps is
``(1 / (T dt)) sum_k log |R_ii^(k)|``, where ``J_k Q_{k-1} = Q_k R^(k)``; it is
returned sorted in descending order, in natural-log units per unit time unless
``base`` says otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from lyapest.validation import positive_int

__all__ = [
    "gram_schmidt",
    "thin_qr",
    "accumulate_log_stretch",
    "LogStretch",
    "truncated_spectra",
    "windowed_spectra",
    "to_rate",
    "suple",
    "max_le",
]


def gram_schmidt(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thin QR of a batch of small matrices by modified Gram–Schmidt.

    Parameters
    ----------
    m : ndarray of shape (batch, n, k)
        Columns to orthonormalise, ``k <= n``.

    Returns
    -------
    q : ndarray of shape (batch, n, k)
        Orthonormal columns spanning the same nested subspaces as ``m``.
    r_diag : ndarray of shape (batch, k)
        The diagonal of ``R`` with ``m = q R``; non-negative by construction,
        so no sign correction is needed. A zero entry (a column in the span of
        the previous ones) leaves that column of ``q`` zero.

    Notes
    -----
    For the 2–6 dimensional frames of this project, a Gram–Schmidt written over
    the batch axis is several times faster than ``numpy.linalg.qr`` on a stack,
    which calls LAPACK once per matrix.
    """
    # Work column-major with the batch last so that every operation is a
    # contiguous vector operation over the batch.
    cols = np.ascontiguousarray(np.moveaxis(m, 0, -1).transpose(1, 0, 2))  # (k, n, batch)
    k = cols.shape[0]
    r_diag = np.empty((k, cols.shape[2]))
    tiny = np.finfo(float).tiny
    for j in range(k):
        v = cols[j]
        for i in range(j):
            v -= np.einsum("nb,nb->b", cols[i], v) * cols[i]
        norm = np.sqrt(np.einsum("nb,nb->b", v, v))
        r_diag[j] = norm
        v /= np.maximum(norm, tiny)
    # Back to batch-first and contiguous: the next ``J @ q`` is 3x slower on a view.
    q = np.ascontiguousarray(cols.transpose(2, 1, 0))
    return q, r_diag.T


#: Below this batch size LAPACK's per-matrix QR beats the batched Gram–Schmidt,
#: whose cost is then numpy's per-call overhead (long single trajectories).
SMALL_BATCH = 32


def thin_qr(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thin QR with a non-negative ``R`` diagonal, by the faster method for the batch.

    Parameters
    ----------
    m : ndarray of shape (batch, n, k)

    Returns
    -------
    q : ndarray of shape (batch, n, k)
    r_diag : ndarray of shape (batch, k)
        ``|R_ii|``; the columns of ``q`` are signed so that ``m = q R`` with
        ``R_ii >= 0``, as :func:`gram_schmidt` returns them.
    """
    if m.shape[0] >= SMALL_BATCH:
        return gram_schmidt(m)
    q, r = np.linalg.qr(m)
    r_diag = np.diagonal(r, axis1=-2, axis2=-1)
    sign = np.where(r_diag < 0, -1.0, 1.0)
    return q * sign[:, None, :], np.abs(r_diag)


@dataclass(frozen=True)
class LogStretch:
    """Accumulated ``log R_ii`` of a frame propagated through Jacobians.

    Attributes
    ----------
    total : ndarray of shape (batch, k)
        Sum of ``log R_ii`` over all steps, in frame order (not sorted).
    n_steps : int
        Number of steps accumulated.
    frame : ndarray of shape (batch, n, k)
        The final orthonormal frame (to continue an accumulation).
    running : ndarray of shape (n_steps, batch, k) or None
        Cumulative sums after each step, when requested.
    """

    total: np.ndarray
    n_steps: int
    frame: np.ndarray
    running: np.ndarray | None = None


def accumulate_log_stretch(
    jacobian_steps: Iterable[np.ndarray],
    frame: np.ndarray | None = None,
    *,
    keep_running: bool = False,
) -> LogStretch:
    """Propagate an orthonormal frame through a sequence of Jacobians.

    This is the kernel shared by the model-based and sample-based paths.

    Parameters
    ----------
    jacobian_steps : iterable of ndarray of shape (batch, n, n)
        ``J_k`` for ``k = 0, 1, ...``; may be a generator that computes each
        step's Jacobians on demand (the model path never stores them).
    frame : ndarray of shape (batch, n, k), optional
        Initial orthonormal frame. Default: the identity (all ``n`` exponents).
    keep_running : bool, default=False
        Keep the cumulative sum after every step (for convergence plots).

    Returns
    -------
    LogStretch
    """
    total = None
    running = [] if keep_running else None
    n_steps = 0
    with np.errstate(divide="ignore"):
        for jac in jacobian_steps:
            if frame is None:
                frame = np.broadcast_to(np.eye(jac.shape[-1]), jac.shape)
            frame, r_diag = thin_qr(jac @ frame)
            log_r = np.log(r_diag)
            total = log_r if total is None else total + log_r
            if keep_running:
                running.append(total)
            n_steps += 1
    if n_steps == 0:
        raise ValueError("no Jacobians were given: the horizon must be at least one step")
    return LogStretch(
        total=total,
        n_steps=n_steps,
        frame=frame,
        running=np.stack(running) if keep_running else None,
    )


def to_rate(log_sum: np.ndarray, n_steps, dt: float, base: float | None = None) -> np.ndarray:
    """Turn accumulated log-stretches into exponents sorted in descending order.

    Parameters
    ----------
    log_sum : ndarray of shape (..., k)
        Sums of ``log R_ii``.
    n_steps : int or ndarray broadcastable to ``log_sum[..., :1]``
        Steps they were accumulated over.
    dt : float
        Time per step; the exponents are per unit of this time.
    base : float, optional
        Logarithm base; ``None`` for natural logs, ``2`` for bits.
    """
    rate = log_sum / (np.asarray(n_steps, dtype=float) * dt)
    if base is not None:
        rate = rate / np.log(base)
    return -np.sort(-rate, axis=-1)


def _check_stack(jacobians: np.ndarray, ndim: int, what: str) -> np.ndarray:
    jacobians = np.asarray(jacobians, dtype=float)
    if jacobians.ndim != ndim or jacobians.shape[-1] != jacobians.shape[-2]:
        raise ValueError(
            f"{what} must have shape {'(batch, T, n, n)' if ndim == 4 else '(N, n, n)'}, "
            f"got {jacobians.shape}"
        )
    if not np.all(np.isfinite(jacobians)):
        raise ValueError(f"{what} contain NaN or infinite values")
    return jacobians


def truncated_spectra(
    jacobians: np.ndarray,
    dt: float = 1.0,
    *,
    base: float | None = None,
    return_running: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Truncated Lyapunov spectra from stacks of Jacobians.

    Parameters
    ----------
    jacobians : ndarray of shape (batch, T, n, n)
        ``jacobians[b, k]`` is the Jacobian of step ``k`` along trajectory ``b``.
    dt : float, default=1.0
        Time per step.
    base : float, optional
        Logarithm base (``None``: natural log, ``2``: bits).
    return_running : bool, default=False
        Also return the running estimate after each step, shape (T, batch, n),
        each sorted in descending order.

    Returns
    -------
    spectra : ndarray of shape (batch, n)
        Sorted in descending order.

    Examples
    --------
    >>> import numpy as np
    >>> J = np.broadcast_to(np.diag([2.0, 0.5]), (1, 10, 2, 2))
    >>> truncated_spectra(J).round(6)
    array([[ 0.693147, -0.693147]])
    """
    jacobians = _check_stack(jacobians, 4, "jacobians")
    steps = (jacobians[:, k] for k in range(jacobians.shape[1]))
    acc = accumulate_log_stretch(steps, keep_running=return_running)
    spectra = to_rate(acc.total, acc.n_steps, dt, base)
    if not return_running:
        return spectra
    counts = np.arange(1, acc.n_steps + 1)[:, None, None]
    return spectra, to_rate(acc.running, counts, dt, base)


def windowed_spectra(
    jacobians: np.ndarray,
    horizon: int,
    dt: float = 1.0,
    *,
    base: float | None = None,
    chunk_size: int = 16384,
) -> np.ndarray:
    """Truncated spectrum at every start of one long trajectory.

    Parameters
    ----------
    jacobians : ndarray of shape (N, n, n)
        Step Jacobians along one trajectory.
    horizon : int
        Window length ``T`` in steps, ``1 <= T <= N``.
    dt : float, default=1.0
        Time per step.
    base : float, optional
        Logarithm base.
    chunk_size : int, default=16384
        Number of windows processed together (memory ``~ chunk_size n^2``).

    Returns
    -------
    spectra : ndarray of shape (N - T + 1, n)
        Row ``t`` is the spectrum of ``J_t, ..., J_{t+T-1}``.
    """
    jacobians = _check_stack(jacobians, 3, "jacobians")
    horizon = positive_int(horizon, "horizon")
    n_total = jacobians.shape[0]
    if horizon > n_total:
        raise ValueError(f"horizon={horizon} exceeds the trajectory length {n_total}")
    n_windows = n_total - horizon + 1
    out = np.empty((n_windows, jacobians.shape[-1]))
    for start in range(0, n_windows, chunk_size):
        stop = min(start + chunk_size, n_windows)
        # Step k of windows start..stop-1 is a contiguous slice: no copies.
        steps = (jacobians[start + k : stop + k] for k in range(horizon))
        acc = accumulate_log_stretch(steps)
        out[start:stop] = to_rate(acc.total, horizon, dt, base)
    return out


def suple(spectra: np.ndarray) -> np.ndarray:
    """Sum of the positive Lyapunov exponents, ``sum_i max(lambda_i, 0)``.

    Parameters
    ----------
    spectra : ndarray of shape (..., n)

    Returns
    -------
    ndarray of shape (...)
    """
    return np.maximum(np.asarray(spectra, dtype=float), 0.0).sum(axis=-1)


def max_le(spectra: np.ndarray) -> np.ndarray:
    """Largest Lyapunov exponent clipped at zero, ``max(lambda_1, 0)``.

    Parameters
    ----------
    spectra : ndarray of shape (..., n)

    Returns
    -------
    ndarray of shape (...)
    """
    return np.maximum(np.asarray(spectra, dtype=float).max(axis=-1), 0.0)
