"""The lattice predictor: local maps fitted at the nodes of a lattice, interpolated at a query.

:class:`~lyapest.predictors.blend.BlendedMaps` blends the polynomials fitted at the
``n_blend`` recorded samples nearest a query, which costs a k-nearest query
per state and step: on the double pendulum's recording about two thirds of a
spectrum's time. :class:`LatticeMaps` needs no search at a query. It fits
the same local polynomial (:meth:`LocalLinearMaps.local_fit`, centred on the
node) at the nodes of a regular lattice in the scaled search coordinates,
each node when a query first needs it, and interpolates the ``d + 1``
nodes of the simplex of the lattice cell (Kuhn's triangulation) that holds
the query: with barycentric weights ``w_j``, continuous across cells,

``s'(q) = sum_j w_j P_j(q)``,  ``J(q) = sum_j w_j ∂P_j/∂s (q)``.

The Jacobian is the interpolated local Jacobian, as the local fit's own is
its fitted slope: the weights' derivative is left out. The weights are
piecewise linear, so their derivative jumps from simplex to simplex and
multiplies the differences between neighbouring nodes' fits by
``1 / spacing``; on the double pendulum's held-out states it lowers the SuPLE
Spearman against the model from 0.983 to 0.936 (``docs/performance.md``,
"The lattice predictor").

Finding a query's simplex is arithmetic: ``floor`` and a sort of the
fractional coordinates. A query at zero action lies on the lattice plane
``u = 0``, so its simplex has one node of weight zero, which is never
fitted. A node is fitted only within :attr:`LatticeMaps.FAR_RADIUS` median
neighbourhood radii of a sample (one nearest-sample query when the node is
first seen): a query whose simplex reaches farther gets the local fit at the
query, as the blend's far queries do, one fit per step rather than ``d + 1``;
so does a query beyond the lattice's reach (a cell index beyond ±2^11 per
coordinate for up to five coordinates, fewer bits for more).
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from lyapest.dataset import TrajectoryDataset
from lyapest.local_maps import LocalLinearMaps
from lyapest.neighbours import nearest_image
from lyapest.predictors.local import with_local_fits
from lyapest.predictors.polynomials import (
    evaluate_polynomials,
    slope_map,
    stored_polynomials,
    weighted_maps,
)
from lyapest.validation import check_real

__all__ = ["LatticeMaps"]

#: Bits of a node's key (an int64): cell indices, and the action group with discrete actions.
_KEY_BITS = 62


class LatticeMaps:
    """Successors and Jacobians interpolated between local maps fitted at lattice nodes.

    Parameters
    ----------
    maps : LocalLinearMaps
        Fitted.
    dataset : TrajectoryDataset
        The dataset ``maps`` was fitted to.
    spacing : float, default=0.5
        The lattice's spacing as a fraction of the median neighbourhood
        radius of the local fits at the recorded samples (in the scaled
        search coordinates; periodic coordinates get the nearest spacing
        below that divides their period). Smaller is closer to the local fit
        at the query and costs more nodes.

    Attributes
    ----------
    spacing_ : ndarray of shape (d,)
        The lattice's spacing in each scaled search coordinate.
    n_fitted_ : int
        Nodes stored so far (fitted, or marked as far from the data).
    """

    def __init__(self, maps: LocalLinearMaps, dataset: TrajectoryDataset, spacing: float = 0.5):
        check_is_fitted(maps, "tree_")
        if not maps.is_fit_dataset(dataset):
            raise ValueError("dataset must be the one the local maps were fitted to")
        self.spacing = check_real(spacing, "spacing", 0, None, low_inclusive=False)
        self.maps = maps
        self._slope_map = slope_map(maps)
        sample_index, _, self._search = maps.fitted_samples()
        # The median neighbourhood radius, from fits at up to 1000 evenly spaced samples.
        at = sample_index[
            np.linspace(0, sample_index.size - 1, min(1000, sample_index.size)).astype(int)
        ]
        radius = maps.local_fit(
            dataset.states[at], dataset.actions[at], sample_index=at, report=False
        ).radius
        self._median_radius = float(np.median(radius))
        step = self.spacing * self._median_radius
        if not step > 0:
            raise ValueError(
                "the local fits' neighbourhoods have zero radius (repeated samples); "
                "the lattice needs distinct samples"
            )
        box = maps.boxsize_
        self._box = box
        self._periodic = box > 0
        counts = np.where(self._periodic, np.ceil(box / step), 0).astype(np.int64)
        self._counts = counts
        self.spacing_ = np.where(self._periodic, box / np.maximum(counts, 1), step)
        d = self.spacing_.size
        groups = len(maps.action_values_) if maps.discrete_actions_ else 1
        self._bits = (_KEY_BITS - int(groups - 1).bit_length()) // d
        self._reach = 2 ** (self._bits - 1)
        self._n_nodes = 0
        n, p = maps.state_dim_, maps.n_coefficients_
        capacity = 1024
        # Fitted nodes, in order of fitting, and their keys sorted for lookup.
        self._keys = np.empty(0, dtype=np.int64)
        self._slot = np.empty(0, dtype=np.int64)
        # Per node: z, 1/h, relative residual, radius, degenerate (as in BlendedMaps), far.
        self._poly = np.zeros((capacity, p, n))
        self._slope_poly = np.zeros((capacity, self._slope_map.shape[0], n * n))
        self._packed = np.zeros((capacity, d + 5))

    @property
    def n_fitted_(self) -> int:
        """Nodes stored so far (fitted, or marked as far from the data)."""
        return self._n_nodes

    def _key(self, cells: np.ndarray, group: np.ndarray | None) -> np.ndarray:
        """One int64 per node: its cell indices (and action group) packed in bits."""
        key = np.zeros(cells.shape[:-1], dtype=np.int64) if group is None else group.copy()
        for c in range(cells.shape[-1]):
            key = (key << self._bits) | (cells[..., c] + self._reach)
        return key

    def _lookup(self, keys: np.ndarray) -> np.ndarray:
        """Storage slot of each key's node, -1 where not fitted."""
        pos = np.searchsorted(self._keys, keys)
        pos = np.minimum(pos, max(self._keys.size - 1, 0))
        found = self._keys.size > 0
        hit = (self._keys[pos] == keys) if found else np.zeros(keys.shape, dtype=bool)
        return np.where(hit, self._slot[pos] if found else 0, -1)

    def _add_nodes(self, cells, group, keys) -> None:
        """Store the nodes ``cells`` (unique keys ``keys``): fitted where near the data.

        A node farther than :attr:`FAR_RADIUS` median neighbourhood radii from
        every sample is stored as far, unfitted.
        """
        maps = self.maps
        n = maps.state_dim_
        z = cells * self.spacing_
        nearest = self._search.query(z, 1, group)[0][:, 0]
        far = ~(nearest <= self.FAR_RADIUS * self._median_radius)
        lo, hi = self._n_nodes, self._n_nodes + len(keys)
        if hi > len(self._poly):
            size = max(hi, 2 * len(self._poly))
            for name in ("_poly", "_slope_poly", "_packed"):
                old = getattr(self, name)
                grown = np.zeros((size, *old.shape[1:]))
                grown[:lo] = old[:lo]
                setattr(self, name, grown)
        d = z.shape[1]
        rows = np.arange(lo, hi)
        self._packed[rows, :d] = z
        self._packed[rows, d + 4] = far
        near = rows[~far]
        if near.size:
            x = z[~far, :n] * maps.scale_[:n]
            if maps.discrete_actions_:
                u = maps.action_values_[group[~far]]
            else:
                u = z[~far, n:] * maps.scale_[n:]
            fit, poly = maps.local_fit(x, u, report=False, return_polynomial=True)
            inv_h = 1.0 / np.maximum(fit.radius, np.finfo(float).tiny)
            self._poly[near], self._slope_poly[near] = stored_polynomials(
                maps, self._slope_map, poly, x, inv_h
            )
            self._packed[near, d] = inv_h
            self._packed[near, d + 1] = fit.relative_residual
            self._packed[near, d + 2] = fit.radius
            self._packed[near, d + 3] = fit.degenerate
        keys_all = np.concatenate([self._keys, keys])
        slots = np.concatenate([self._slot, rows])
        order = np.argsort(keys_all, kind="stable")
        self._keys, self._slot = keys_all[order], slots[order]
        self._n_nodes = hi

    def _simplices(self, zq):
        """Each query's simplex: its nodes' cell indices and barycentric weights.

        Kuhn's triangulation of the unit cell: with the fractional
        coordinates ``f`` sorted in decreasing order ``f_(1) >= ... >= f_(d)``,
        the nodes walk from the cell's corner one coordinate at a time in that
        order, and the weights are ``1 - f_(1), f_(1) - f_(2), ..., f_(d)``.
        """
        # Beyond the reach a query is outside anyway: clipped, its cell index stays an int64.
        t = np.clip(zq / self.spacing_, -self._reach - 2, self._reach + 2)
        base = np.floor(t)
        frac = t - base
        base = base.astype(np.int64)
        batch, d = zq.shape
        order = np.argsort(-frac, axis=1, kind="stable")
        sorted_frac = np.take_along_axis(frac, order, axis=1)
        w = np.empty((batch, d + 1))
        w[:, 0] = 1.0 - sorted_frac[:, 0]
        w[:, 1:d] = sorted_frac[:, :-1] - sorted_frac[:, 1:]
        w[:, d] = sorted_frac[:, -1]
        walk = np.zeros((batch, d + 1, d), dtype=np.int64)
        unit = np.zeros((batch, d), dtype=np.int64)
        rows = np.arange(batch)
        for i in range(d):
            unit[rows, order[:, i]] = 1
            walk[:, i + 1] = unit
        cells = base[:, None, :] + walk
        periodic = self._periodic
        cells[..., periodic] %= self._counts[periodic]
        return cells, w

    #: Nodes farther than this many median neighbourhood radii from every sample
    #: are not fitted; a query whose simplex holds one gets the local fit at the query.
    FAR_RADIUS = 2.0

    def step(self, x: np.ndarray, u: np.ndarray):
        """Interpolated successors and their Jacobians at a batch of queries.

        Near the data (every node of the query's simplex within
        :attr:`FAR_RADIUS` median neighbourhood radii of a sample) the nodes'
        fits are interpolated; farther out, and beyond the lattice's reach,
        the local fit at the query is used.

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
            ``sum_j w_j ∂P_j/∂s``.
        degenerate, relative_residual, radius : ndarray of shape (batch,)
            Any interpolated fit degenerate; the weighted mean of their
            relative residuals; the farthest a sample of their neighbourhoods
            can lie from the query, in scaled units.
        """
        maps = self.maps
        zq, group = maps.search_coordinates(x, u)
        if not np.all(np.isfinite(zq)):
            raise ValueError(
                "the lattice predictor reached a non-finite state; the states and "
                "actions given must be finite"
            )
        cells, w = self._simplices(zq)
        near = np.all(np.abs(cells) < self._reach - 1, axis=(1, 2))
        groups = None if group is None else np.repeat(group[:, None], w.shape[1], axis=1)
        keys = np.zeros(w.shape, dtype=np.int64)
        keys[near] = self._key(cells[near], None if groups is None else groups[near])
        live = w > 0  # a node of weight zero is never fitted
        slot = np.where(near[:, None], self._lookup(keys), 0)
        missing = near[:, None] & live & (slot < 0)
        if missing.any():
            new, first = np.unique(keys[missing], return_index=True)
            self._add_nodes(
                cells[missing][first], None if groups is None else groups[missing][first], new
            )
            slot = np.where(near[:, None], self._lookup(keys), 0)
        # A weight-zero node borrows the first node's slot (its value does not count).
        slot = np.where(live, slot, slot[:, :1])
        d = zq.shape[1]
        near &= ~np.any(live & (self._packed[slot, d + 4] > 0), axis=1)
        if near.all():
            return self._interpolate(zq, w, slot, live)
        return with_local_fits(
            maps, x, u, near, self._interpolate(zq[near], w[near], slot[near], live[near])
        )

    def _interpolate(self, zq, w, slot, live):
        """The interpolation of the nodes ``slot`` with weights ``w`` (see :meth:`step`)."""
        maps = self.maps
        d = zq.shape[1]
        packed = np.take(self._packed, slot, axis=0)
        delta = nearest_image(zq[:, None, :] - packed[..., :d], self._box)
        values, slopes = evaluate_polynomials(
            maps, delta * packed[..., d, None], self._poly, self._slope_poly, slot
        )
        prediction, jacobian, _ = weighted_maps(maps, w, values, slopes)
        distance = np.sqrt((delta**2).sum(axis=2))
        return (
            prediction,
            jacobian,
            (live & (packed[..., d + 3] > 0)).any(axis=1),
            np.einsum("bk,bk->b", w, packed[..., d + 1]),
            np.where(live, distance + packed[..., d + 2], 0.0).max(axis=1),
        )

    def __getstate__(self):
        # Only the fitted nodes travel (to a process pool's workers).
        state = self.__dict__.copy()
        for name in ("_poly", "_slope_poly", "_packed"):
            state[name] = state[name][: self._n_nodes].copy()
        return state
