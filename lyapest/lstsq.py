"""Weighted least squares of local polynomial maps, batched over neighbourhoods.

The kernel weights of the neighbours (:data:`KERNELS`), the design of a local
fit (:func:`polynomial_features`: the monomials of the radius-normalised
offsets) and its solve (:func:`centred_lstsq`: Householder
QR where the design is provably well conditioned, the truncated SVD of
:func:`svd_lstsq` elsewhere), and the refit of thin neighbourhoods whose thin
directions enter linearly (:func:`thin_lstsq`). Used by
:class:`lyapest.local_maps.LocalLinearMaps`.
"""

from __future__ import annotations

from functools import cache
from itertools import combinations_with_replacement

import numpy as np

__all__ = ["KERNELS", "polynomial_features", "centred_lstsq", "svd_lstsq", "thin_lstsq"]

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


def thin_lstsq(unit, omega, xc_linear, yc, order: int, thin_condition: float, ridge: float):
    """Refit of thin neighbourhoods: their thin directions enter the fit linearly.

    The higher-order monomials are those of the offsets projected onto the
    directions a neighbourhood spans (singular values of its weighted,
    centred linear design ``xc_linear`` at least ``1 / thin_condition`` of
    the largest); the linear columns stay the full offsets. The projected
    monomials are linearly dependent, so the truncated SVD solves it. The
    polynomial is returned on the monomials of the unprojected offsets
    (:func:`unprojected`: the same function of them), so that it evaluates
    like any other fit's.

    Parameters
    ----------
    unit : ndarray of shape (batch, k, d)
        Radius-normalised offsets of the neighbours.
    omega : ndarray of shape (batch, k)
        Normalised kernel weights.
    xc_linear : ndarray of shape (batch, k, d)
        Weighted, centred linear design (the first ``d`` columns of the fit's).
    yc : ndarray of shape (batch, k, n)
        Weighted, centred targets.
    order : int
    thin_condition : float
    ridge : float

    Returns
    -------
    coef : ndarray of shape (batch, q, n)
        On the columns of ``polynomial_features(unit, order)``.
    rank : ndarray of int of shape (batch,)
    """
    d = unit.shape[-1]
    _, sing, vt = np.linalg.svd(xc_linear, full_matrices=False)
    spanned = sing >= sing[:, :1] / thin_condition
    projector = vt.transpose(0, 2, 1) @ (spanned[..., None] * vt)  # symmetric
    design = polynomial_features(unit @ projector, order)
    design[..., :d] = unit
    x_mean = (omega[:, None, :] @ design)[:, 0, :]
    xc = np.sqrt(omega)[..., None] * (design - x_mean[:, None, :])
    coef, rank, _ = svd_lstsq(xc, yc, d, ridge)
    return unprojected(coef, projector, order), rank


def unprojected(coef, projector, order: int) -> np.ndarray:
    """Coefficients on the monomials of ``v`` of the polynomial ``coef`` of ``projector v``.

    A monomial of ``P v`` is a polynomial of ``v`` of the same degree, so the
    function is one on the monomials of ``v``: its values at fixed generic
    points, mapped back by the points' monomial pseudo-inverse
    (:func:`_monomial_points`). The linear block is kept as is (the linear
    columns of a thin fit are the unprojected offsets).

    Parameters
    ----------
    coef : ndarray of shape (batch, q, n)
    projector : ndarray of shape (batch, d, d)
        Symmetric.
    order : int
    """
    d = projector.shape[-1]
    points, inverse = _monomial_points(d, order)
    # The degree >= 2 part of the polynomial of P v, at the points (P symmetric).
    values = polynomial_features(points @ projector, order)[..., d:] @ coef[:, d:]
    out = coef.copy()
    out[:, d:] = inverse @ values
    return out


@cache
def _monomial_points(d: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Fixed points in ``[-1, 1]^d`` and the pseudo-inverse of their high monomials.

    Twice as many points as monomials; the pseudo-inverse of their degree >= 2
    monomials takes a polynomial's values there to its coefficients.
    """
    n_high = polynomial_features(np.zeros((1, d)), order).shape[-1] - d
    points = np.random.default_rng(0).uniform(-1.0, 1.0, size=(2 * (n_high + d), d))
    points.flags.writeable = False
    inverse = np.linalg.pinv(polynomial_features(points, order)[:, d:])
    inverse.flags.writeable = False
    return points, inverse
