"""Weighted least squares of local polynomial maps, batched over neighbourhoods.

The kernel weights of the neighbours (:data:`KERNELS`), the design of a local
fit (:func:`polynomial_features`: the monomials of the radius-normalised
offsets) and its solve (:func:`centred_lstsq`: Householder
QR where the design is provably well conditioned, the truncated SVD of
:func:`svd_lstsq` elsewhere). Used by :class:`lyapest.local_maps.LocalLinearMaps`.
"""

from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np

__all__ = ["KERNELS", "polynomial_features", "centred_lstsq", "svd_lstsq"]

#: Singular values below this fraction of the largest count as zero (numerical rank).
_RCOND = 1e-13
#: Designs whose condition number provably stays below this are solved by QR; the
#: others (thin or degenerate neighbourhoods) by the truncated SVD. At this bound the
#: two solutions agree to ~1e-10 relative (both are backward stable).
_QR_MAX_CONDITION = 1e6


def _uniform(r):
    return np.ones_like(r)


def _tricube(r):
    return np.clip(1.0 - r**3, 0.0, None) ** 3


def _epanechnikov(r):
    return np.clip(1.0 - r**2, 0.0, None)


def _gaussian(r):
    # Bandwidth = half the neighbourhood radius: the farthest neighbour keeps e^-2.
    return np.exp(-2.0 * r**2)


#: Kernel weights as functions of ``distance / neighbourhood radius`` in ``[0, 1]``.
KERNELS = {
    "uniform": _uniform,
    "tricube": _tricube,
    "epanechnikov": _epanechnikov,
    "gaussian": _gaussian,
}


def polynomial_features(unit: np.ndarray, order: int) -> np.ndarray:
    """Monomials of degree 1..order of the last axis (no constant), shape (..., p - 1)."""
    d = unit.shape[-1]
    cols = [unit]
    for degree in range(2, order + 1):
        combos = np.array(list(combinations_with_replacement(range(d), degree)))
        # Factor by factor: far cheaper than np.prod over a short last axis.
        monomials = np.take(unit, combos[:, 0], axis=-1)
        for factor in combos[:, 1:].T:
            monomials *= np.take(unit, factor, axis=-1)
        cols.append(monomials)
    return np.concatenate(cols, axis=-1)


def centred_lstsq(xc, yc, n_linear: int, ridge: float):
    """Weighted, centred local least squares for a batch of neighbourhoods.

    Solves ``min ||yc - xc β||² + ridge ||β||²`` per neighbourhood as a
    truncated SVD would (:func:`svd_lstsq`), but by one Householder QR of
    ``[xc | yc]`` wherever the design is provably well conditioned: about 2.5
    times cheaper than the SVD, and as accurate there.

    Parameters
    ----------
    xc : ndarray of shape (batch, k, q)
        Weighted, centred design (no intercept column); its first
        ``n_linear`` columns are the linear regressors.
    yc : ndarray of shape (batch, k, n)
        Weighted, centred targets.
    n_linear : int
    ridge : float

    Returns
    -------
    coef : ndarray of shape (batch, q, n)
    rank : ndarray of int of shape (batch,)
        Numerical rank of ``xc`` (singular values above ``_RCOND`` of the largest).
    sing_lin : ndarray of shape (batch, n_linear)
        Singular values of the linear columns ``xc[..., :n_linear]``, descending.
    """
    batch, _, q = xc.shape
    # [xc | yc] = Q [[R, Qᵀyc], [0, *]]: the solution is R⁻¹ (Qᵀ yc), Q never formed.
    r = np.linalg.qr(np.concatenate([xc, yc], axis=-1), mode="r")
    r11, qty = r[:, :q, :q], r[:, :q, q:]
    if ridge > 0:
        # ||xc β - yc||² = ||R β - Qᵀyc||² + const: the ridge problem is least squares on
        # R with sqrt(ridge) I appended as rows (solved by the same triangular step).
        pad = np.zeros((batch, q, q + yc.shape[-1]))
        pad[:, np.arange(q), np.arange(q)] = np.sqrt(ridge)
        r_ridge = np.linalg.qr(np.concatenate([r[:, :q], pad], axis=1), mode="r")
        r_solve, qty = r_ridge[:, :q, :q], r_ridge[:, :q, q:]
    else:
        r_solve = r11
    diag = np.abs(np.diagonal(r11, axis1=1, axis2=2))
    # cond(R) >= max|r_ii| / min|r_ii|: a cheap necessary test before inverting.
    fast = diag.min(axis=1) > diag.max(axis=1) / _QR_MAX_CONDITION
    coef = np.empty((batch, q, yc.shape[-1]))
    rank = np.full(batch, q)
    sing_lin = np.empty((batch, n_linear))
    if fast.any():
        rows = _Rows(fast)
        r_fast = rows.take(r11)
        # |R⁻¹| <= M(R)⁻¹ elementwise, M(R) the comparison matrix (|r_ii| on the diagonal,
        # -|r_ij| above it; Higham, Accuracy and Stability, Thm 8.12): one solve bounds
        # ||R⁻¹||_inf, and cond_2(R) <= q cond_inf(R). R is triangular, so LU does not pivot.
        comparison = -np.abs(r_fast)
        comparison[:, np.arange(q), np.arange(q)] *= -1.0
        inv_bound = np.linalg.solve(comparison, np.ones((len(r_fast), q, 1)))[..., 0].max(axis=1)
        with np.errstate(over="ignore", invalid="ignore"):
            bound = q * np.abs(r_fast).sum(axis=2).max(axis=1) * inv_bound
        fast[rows.index] = bound <= _QR_MAX_CONDITION
        rows = _Rows(fast)
        rows.put(coef, np.linalg.solve(rows.take(r_solve), rows.take(qty)))
        # R's leading block has the singular values of the leading columns (QR is orthogonal).
        rows.put(
            sing_lin, np.linalg.svd(rows.take(r11)[:, :n_linear, :n_linear], compute_uv=False)
        )
    slow = np.flatnonzero(~fast)
    if slow.size:
        coef[slow], rank[slow], sing_lin[slow] = svd_lstsq(xc[slow], yc[slow], n_linear, ridge)
    return coef, rank, sing_lin


class _Rows:
    """Rows of a batch picked by a mask, without copies when the mask keeps them all."""

    def __init__(self, mask: np.ndarray) -> None:
        self.all = bool(mask.all())
        self.index = np.flatnonzero(mask)

    def take(self, array: np.ndarray) -> np.ndarray:
        return array if self.all else array[self.index]

    def put(self, out: np.ndarray, values: np.ndarray) -> None:
        if self.all:
            out[...] = values
        else:
            out[self.index] = values


def svd_lstsq(xc, yc, n_linear: int, ridge: float):
    """Truncated-SVD solution of :func:`centred_lstsq`, robust to any rank.

    The SVD of the weighted design avoids squaring its condition number in
    normal equations; singular values below ``_RCOND`` of the largest are
    dropped (minimum-norm solution).
    """
    u_svd, sing, vt = np.linalg.svd(xc, full_matrices=False)
    keep = sing > _RCOND * sing[:, :1]
    with np.errstate(divide="ignore", invalid="ignore"):
        filt = np.where(keep, sing / (sing**2 + ridge), 0.0)
    # Degeneracy is about the linear part (do the neighbours span every direction?):
    # higher-order monomials of a thin attractor are nearly collinear by nature.
    same = xc.shape[-1] == n_linear
    sing_lin = sing if same else np.linalg.svd(xc[..., :n_linear], compute_uv=False)
    # Batched matmuls (BLAS) rather than one many-operand einsum.
    coef = vt.transpose(0, 2, 1) @ (filt[..., None] * (u_svd.transpose(0, 2, 1) @ yc))
    return coef, keep.sum(axis=1), sing_lin
