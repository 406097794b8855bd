"""The blended predictor: local maps fitted once at the recorded samples, blended at a query.

:class:`LocalLinearMaps` fits a local polynomial at every query, a
neighbour search over ``k`` (about 40) samples and a least-squares solve per
state and step. :class:`BlendedMaps` fits that polynomial once per
recorded sample, when a query first needs it (the same fit as along the
data, Theiler window included), and predicts at a query from the
``n_blend`` nearest recorded samples: each
one's polynomial evaluated at the query, blended with inverse-square
distance weights (Shepard interpolation)

``s'(q) = sum_j w_j(q) P_j(q)``, ``w_j ∝ 1 / |z_q - z_j|²``,

and the Jacobian of that blend, exactly, weights' derivative included:

``∂s'/∂s = sum_j w_j ∂P_j/∂s + sum_j (P_j - P_0) ⊗ ∂w_j/∂s``

(``sum_j ∂w_j = 0``, so any reference ``P_0`` gives the same sum). Per state and
step this costs a neighbour query for 8 rather than about 40 samples and
one batched matrix product instead of a least-squares fit; on every
committed recording it is at least as accurate as the local fit
(``docs/performance.md``, "The blended predictor").
"""

from __future__ import annotations

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.local_maps import LocalFit, LocalLinearMaps
from lyapest.neighbours import nearest_image
from lyapest.predictors.local import with_local_fits
from lyapest.predictors.polynomials import (
    evaluate_polynomials,
    slope_map,
    stored_polynomials,
    weighted_maps,
)

__all__ = ["BlendedMaps"]


class BlendedMaps:
    """Successors and Jacobians from the local polynomials fitted at the recorded samples.

    A sample's polynomial is fitted when a query first blends it, and kept:
    the paths from a grid of states visit a fraction of the samples (on the
    double pendulum's recording, 15 % for a 15⁴ grid over 1 s), so the cost
    is that of the fits at the samples used, each fitted once.

    Parameters
    ----------
    maps : LocalLinearMaps
        Fitted.
    dataset : TrajectoryDataset
        The dataset ``maps`` was fitted to.
    n_blend : int, default=8
        Fitted samples blended at each query.

    Attributes
    ----------
    sample_index_ : ndarray of int of shape (N,)
        Samples whose polynomials can be blended (those with a successor).
    n_fitted_ : int
        Polynomials fitted so far.
    """

    def __init__(self, maps: LocalLinearMaps, dataset: TrajectoryDataset, n_blend: int = 8):
        if not maps.is_fit_dataset(dataset):
            raise ValueError("dataset must be the one the local maps were fitted to")
        self.check_n_blend(maps, n_blend)
        self.maps = maps
        self.n_blend = int(n_blend)
        self._dataset = dataset
        self.sample_index_, z, self._search = maps.fitted_samples()
        rows = self.sample_index_
        n, p = maps.state_dim_, maps.n_coefficients_
        self._slope_map = slope_map(maps)
        self._n_lower = self._slope_map.shape[0]
        self._actions = dataset.actions[rows]
        self._states = dataset.states[rows]
        self._fitted = np.zeros(rows.size, dtype=bool)
        # Per fitted sample: the polynomial giving the successor itself (the
        # sample's state in its constant), the Jacobian's polynomial in the query's
        # offset (scaled to state units), and what the blend gathers besides, packed
        # so that one gather per step reads them: z, 1/h, residual, radius, degenerate.
        self._poly = np.empty((rows.size, p, n))
        self._slope_poly = np.empty((rows.size, self._n_lower, n * n))
        self._z_dim = z.shape[1]
        self._packed = np.empty((rows.size, self._z_dim + 4))
        self._packed[:, : self._z_dim] = z
        self._along = None

    @property
    def n_fitted_(self) -> int:
        """Polynomials fitted so far."""
        return int(self._fitted.sum())

    @property
    def along_(self) -> LocalFit:
        """The local fits at every sample of the dataset (:meth:`LocalLinearMaps.along`).

        Computed on first use, with every polynomial: one pass gives both.
        """
        if self._along is None:
            self._along, poly = self.maps.along(self._dataset, return_polynomial=True)
            self._store(np.arange(self.sample_index_.size), self._along, poly, self.sample_index_)
        return self._along

    def _store(self, rows, fit, poly, at) -> None:
        """Keep the fits ``fit`` (rows ``at`` of it) and polynomials as those of ``rows``."""
        pick = (lambda a: a[at]) if at is not None else (lambda a: a)
        poly = pick(poly)
        inv_h = 1.0 / np.maximum(pick(fit.radius), np.finfo(float).tiny)
        self._poly[rows], self._slope_poly[rows] = stored_polynomials(
            self.maps, self._slope_map, poly, self._states[rows], inv_h
        )
        d = self._z_dim
        self._packed[rows, d] = inv_h
        self._packed[rows, d + 1] = pick(fit.relative_residual)
        self._packed[rows, d + 2] = pick(fit.radius)
        self._packed[rows, d + 3] = pick(fit.degenerate)
        self._fitted[rows] = True

    def _fit_missing(self, rows: np.ndarray) -> None:
        """Fit the polynomials of the samples in ``rows`` not fitted yet (Theiler window kept)."""
        unfitted = ~self._fitted[rows]
        if unfitted.any():
            missing = np.unique(rows[unfitted])
            fit, poly = self.maps.local_fit(
                self._states[missing],
                self._actions[missing],
                sample_index=self.sample_index_[missing],
                report=False,
                return_polynomial=True,
            )
            self._store(missing, fit, poly, None)

    _PER_FIT = ("_poly", "_slope_poly")  # rows set only once fitted

    def __getstate__(self):
        # Only the fitted polynomials travel (to a process pool's workers).
        state = self.__dict__.copy()
        kept = np.flatnonzero(self._fitted)
        for name in self._PER_FIT:
            state[name] = (state[name][kept], state[name].shape)
        return state

    def __setstate__(self, state):
        kept = np.flatnonzero(state["_fitted"])
        for name in BlendedMaps._PER_FIT:
            values, shape = state[name]
            full = np.empty(shape, dtype=values.dtype)
            full[kept] = values
            state[name] = full
        self.__dict__.update(state)

    @staticmethod
    def check_n_blend(maps: LocalLinearMaps, n_blend: int) -> None:
        """Refuse more blended maps than the smallest group of fitted samples holds.

        Parameters
        ----------
        maps : LocalLinearMaps
            Fitted.
        n_blend : int

        Raises
        ------
        ValueError
            Naming the count and the fix.
        """
        smallest = maps.fitted_samples()[2].min_group_size
        if n_blend > smallest:
            raise ValueError(
                f"n_blend={n_blend} exceeds the {smallest} fitted samples (of the smallest "
                "action group); decrease n_blend"
            )

    #: Queries whose nearest fitted sample lies farther than this many of its
    #: neighbourhood radii get the local fit at the query instead of the blend.
    FAR_RADIUS = 2.0

    def step(self, x: np.ndarray, u: np.ndarray):
        """Blended successors and their Jacobians at a batch of queries.

        Where the data are (the nearest fitted sample within :attr:`FAR_RADIUS`
        of its neighbourhood radii) the ``n_blend`` nearest polynomials are
        blended; farther out, the local fit at the query is used.

        Parameters
        ----------
        x : ndarray of shape (batch, n)
        u : ndarray of shape (batch, m)
            Checked actions (:meth:`LocalLinearMaps.query_actions`).

        Returns
        -------
        prediction : ndarray of shape (batch, n)
            Periodic coordinates wrapped.
        jacobian : ndarray of shape (batch, n, n)
            ``∂ prediction / ∂ x``.
        degenerate, relative_residual, radius : ndarray of shape (batch,)
            Any blended fit degenerate; the weighted mean of their relative
            residuals; the farthest a sample of their neighbourhoods can lie
            from the query (distance to the fitted sample plus its
            neighbourhood radius), in scaled units.
        """
        maps = self.maps
        k = self.n_blend
        zq, group = maps.search_coordinates(x, u)
        if not np.all(np.isfinite(zq)):
            raise ValueError(
                "the blended predictor reached a non-finite state; the states and "
                "actions given must be finite"
            )
        dist, rows = self._search.query(zq, k, group)
        # Outside the data (the nearest fitted sample farther than FAR_RADIUS of
        # its neighbourhood radii) a polynomial evaluated far from where it was
        # fitted grows without bound and the iterated path overflows: there the
        # local fit at the query itself, which stays bounded, takes over.
        self._fit_missing(rows[:, :1])  # the nearest sample's radius decides
        far = dist[:, 0] * self._packed[rows[:, 0], self._z_dim] > self.FAR_RADIUS
        if np.any(far):
            near = ~far
            return with_local_fits(
                maps, x, u, near, self._blend(x[near], zq[near], dist[near], rows[near])
            )
        return self._blend(x, zq, dist, rows)

    def _blend(self, x, zq, dist, rows):
        """The blend at queries near the data (see :meth:`step`)."""
        maps = self.maps
        n = maps.state_dim_
        if not len(x):
            return (
                np.empty((0, n)),
                np.empty((0, n, n)),
                np.empty(0, dtype=bool),
                np.empty(0),
                np.empty(0),
            )
        self._fit_missing(rows)
        d = self._z_dim
        # np.take: gathers rows about 1.5 times faster than fancy indexing.
        packed = np.take(self._packed, rows, axis=0)  # (b, k, d + 4)
        # Offsets from each fitted sample to the query, wrapped on the torus.
        delta = nearest_image(zq[:, None, :] - packed[..., :d], maps.boxsize_)
        values, slopes = evaluate_polynomials(
            maps, delta * packed[..., d, None], self._poly, self._slope_poly, rows
        )

        # Inverse-square weights, relative to the nearest (no overflow at a sample).
        sq = np.maximum(dist**2, np.finfo(float).tiny)
        w = sq[:, :1] / sq
        w /= w.sum(axis=1, keepdims=True)
        # d w_j / d s = -w_j (g_j - sum_l w_l g_l) / scale, g_j = 2 delta_j / |delta_j|^2.
        g = 2.0 * delta[..., :n] / sq[..., None]
        dw = -w[..., None] * (g - np.einsum("bk,bkc->bc", w, g)[:, None, :]) / maps.scale_[:n]
        prediction, jacobian, rel = weighted_maps(maps, w, values, slopes)
        # sum_j w_j dP_j/ds + sum_j (P_j - P_0) dw_j/ds.
        jacobian += rel.swapaxes(1, 2) @ dw
        return (
            prediction,
            jacobian,
            packed[..., d + 3].any(axis=1),
            np.einsum("bk,bk->b", w, packed[..., d + 1]),
            (dist + packed[..., d + 2]).max(axis=1),
        )
