"""Local polynomials stored for evaluation: the shared core of the blend and the lattice.

A local fit (:meth:`lyapest.local_maps.LocalLinearMaps.local_fit`,
``return_polynomial=True``) predicts ``s' - centre`` from the offset
``v = (z - z_centre) / radius`` in the scaled search coordinates. The
predictors that reuse fits away from their centres
(:class:`~lyapest.predictors.blend.BlendedMaps` at the recorded samples,
:class:`~lyapest.predictors.lattice.LatticeMaps` at a lattice's nodes) store
each as two polynomials in ``v``, the successor's and its Jacobian's (one
degree less, :func:`monomial_derivatives`), evaluate many at once by two
batched products, and take their weighted mean on the torus.
"""

from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np

from lyapest.conventions import wrap_periodic
from lyapest.local_maps import LocalLinearMaps
from lyapest.lstsq import polynomial_features

__all__ = [
    "evaluate_polynomials",
    "monomial_derivatives",
    "slope_map",
    "stored_polynomials",
    "weighted_maps",
]


def monomial_derivatives(n_features: int, order: int, n_state: int):
    """Where the derivatives of ``psi = [1, monomials(v)]`` come from, as index arrays.

    The derivative of a monomial in one coordinate is a multiple of a lower
    monomial: ``∂psi_f/∂v_c = multiplicity[c, f] * psi[source[c, f]]``.

    Parameters
    ----------
    n_features : int
        Coordinates ``d`` of ``v``.
    order : int
        Degree of the monomials (:func:`~lyapest.lstsq.polynomial_features`,
        whose order ``psi`` follows after its leading 1).
    n_state : int
        Derivatives are taken in the first ``n_state`` coordinates.

    Returns
    -------
    source : ndarray of int of shape (n_state, p)
    multiplicity : ndarray of shape (n_state, p)
        Zero (and ``source`` 0) where the monomial does not contain ``v_c``.
    """
    monomials = [()]
    for degree in range(1, order + 1):
        monomials += list(combinations_with_replacement(range(n_features), degree))
    position = {m: i for i, m in enumerate(monomials)}
    source = np.zeros((n_state, len(monomials)), dtype=np.intp)
    multiplicity = np.zeros((n_state, len(monomials)))
    for c in range(n_state):
        for f, mono in enumerate(monomials):
            if c in mono:
                rest = list(mono)
                rest.remove(c)
                source[c, f] = position[tuple(rest)]
                multiplicity[c, f] = mono.count(c)
    return source, multiplicity


def slope_map(maps: LocalLinearMaps) -> np.ndarray:
    """How a local polynomial's coefficients give its slopes, as a linear map.

    Parameters
    ----------
    maps : LocalLinearMaps
        Fitted.

    Returns
    -------
    ndarray of shape (n_lower, n, p)
        ``[g, c, f]``: the share of coefficient ``f`` in monomial ``g`` of
        ``∂P/∂v_c``, a polynomial of one degree less (the first ``n_lower``
        monomials: ``psi`` is ordered by degree).
    """
    n, p = maps.state_dim_, maps.n_coefficients_
    source, multiplicity = monomial_derivatives(maps.n_features_, maps.order, n)
    n_lower = int(source.max()) + 1 if maps.order > 1 else 1
    out = np.zeros((n_lower, n, p))
    for c in range(n):
        np.add.at(out[:, c, :], (source[c], np.arange(p)), multiplicity[c])
    return out


def stored_polynomials(maps, slopes_of, poly, centres, inv_h):
    """Local polynomials as the successor's and its Jacobian's, ready to evaluate.

    Parameters
    ----------
    maps : LocalLinearMaps
    slopes_of : ndarray of shape (n_lower, n, p)
        :func:`slope_map` of ``maps``.
    poly : ndarray of shape (batch, p, n)
        Fitted at ``centres`` (:meth:`LocalLinearMaps.local_fit`,
        ``return_polynomial=True``): they predict ``s' - centre`` from
        ``v = (z - z_centre) / radius``.
    centres : ndarray of shape (batch, n)
    inv_h : ndarray of shape (batch,)
        ``1 / radius`` of each fit.

    Returns
    -------
    successor : ndarray of shape (batch, p, n)
        ``[1, monomials(v)] @ successor`` is ``s'`` (the centre in the constant).
    slopes : ndarray of shape (batch, n_lower, n * n)
        ``∂s'_i/∂s_c = (∂P_i/∂v_c) / (radius scale_c)`` as a polynomial in ``v``.
    """
    n = maps.state_dim_
    successor = poly.copy()
    successor[:, 0, :] += centres
    slopes = np.einsum("gcf,bfi->bgic", slopes_of, poly)
    slopes *= inv_h[:, None, None, None] / maps.scale_[:n]
    return successor, slopes.reshape(len(poly), slopes_of.shape[0], n * n)


def evaluate_polynomials(maps, v, successor, slopes, rows):
    """Successors and Jacobians of the stored polynomials ``rows`` at offsets ``v``.

    Parameters
    ----------
    maps : LocalLinearMaps
    v : ndarray of shape (batch, k, d)
        Each query's offset from each polynomial's centre, in its radii.
    successor, slopes : ndarray
        Stored polynomials (:func:`stored_polynomials`), one row per centre.
    rows : ndarray of int of shape (batch, k)

    Returns
    -------
    values : ndarray of shape (batch, k, n)
    jacobians : ndarray of shape (batch, k, n * n)
    """
    n_lower = slopes.shape[1]
    psi = np.empty((*rows.shape, 1, successor.shape[1]))
    psi[..., 0, 0] = 1.0
    psi[..., 0, 1:] = polynomial_features(v, maps.order)
    # np.take: gathers rows about 1.5 times faster than fancy indexing.
    values = (psi @ np.take(successor, rows, axis=0))[:, :, 0, :]
    jacobians = psi[..., :n_lower] @ np.take(slopes, rows, axis=0)
    return values, jacobians.reshape(*rows.shape, slopes.shape[2])


def weighted_maps(maps, w, values, jacobians):
    """The weighted mean of several maps' successors (on the torus) and Jacobians.

    Parameters
    ----------
    maps : LocalLinearMaps
    w : ndarray of shape (batch, k)
        Weights summing to one.
    values : ndarray of shape (batch, k, n)
    jacobians : ndarray of shape (batch, k, n * n)

    Returns
    -------
    prediction : ndarray of shape (batch, n)
        Periodic coordinates wrapped.
    jacobian : ndarray of shape (batch, n, n)
        ``sum_j w_j J_j``.
    relative : ndarray of shape (batch, k, n)
        ``values - values[:, :1]``, wrapped: each successor relative to the first.
    """
    n = values.shape[2]
    periodic = np.any(maps.periods_ > 0)
    rel = values - values[:, :1]
    if periodic:
        rel = wrap_periodic(rel, maps.periods_)
    prediction = values[:, 0] + np.einsum("bk,bki->bi", w, rel)
    if periodic:
        prediction = wrap_periodic(prediction, maps.periods_)
    return prediction, (w[:, None, :] @ jacobians).reshape(-1, n, n), rel
