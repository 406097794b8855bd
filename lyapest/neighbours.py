"""Nearest neighbours on a torus: a plain KD-tree over ghost-padded samples.

Used by :class:`lyapest.local_maps.LocalLinearMaps` for the neighbour search
on periodic coordinates.
"""

from __future__ import annotations

from itertools import product

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["GhostTree", "to_box"]


class GhostTree:
    """k nearest neighbours on a torus from a plain KD-tree over ghost-padded points.

    cKDTree's periodic ``boxsize`` makes queries about 1.3 times slower than
    in a plain tree. Here the samples within ``margin`` of a period's edge are
    copied one period over, and a plain tree indexes the padded set: for a
    query whose k-th neighbour lies within ``margin`` of it, the k nearest
    padded points are the k nearest samples on the torus (two copies of one
    sample are a period apart, farther than twice the margin), with the same
    distances. The other queries go to the periodic tree.

    Parameters
    ----------
    z : ndarray of shape (N, d)
        Points in ``[0, box)`` on the periodic coordinates.
    box : ndarray of shape (d,)
        Periods, 0 where not periodic.
    periodic_tree : cKDTree
        Over ``z`` with ``boxsize=box``: the fallback.
    margin : float, default=0.25
        Padding, as a fraction of each period (below one half).
    """

    def __init__(self, z, box, periodic_tree, margin: float = 0.25) -> None:
        periodic = np.flatnonzero(box > 0)
        points, rows = [], []
        for shift in product((0, 1, -1), repeat=periodic.size):
            keep = np.ones(len(z), dtype=bool)
            offset = np.zeros(z.shape[1])
            for dim, sign in zip(periodic, shift, strict=True):
                offset[dim] = sign * box[dim]
                if sign == 1:  # near 0: its copy one period up neighbours queries near the top
                    keep &= z[:, dim] < margin * box[dim]
                elif sign == -1:
                    keep &= z[:, dim] >= (1.0 - margin) * box[dim]
            points.append(z[keep] + offset)
            rows.append(np.flatnonzero(keep))
        self.tree = cKDTree(np.vstack(points))
        self.rows = np.concatenate(rows)
        self.reach = margin * box[periodic].min()
        self.periodic_tree = periodic_tree

    def query(self, zq, k: int):
        """Distances and indices into ``z`` of the k nearest points, shape (batch, k)."""
        dist, idx = self.tree.query(zq, k=k)
        dist, idx = dist.reshape(len(zq), k), self.rows[idx.reshape(len(zq), k)]
        far = np.flatnonzero(~(dist[:, -1] <= self.reach))
        if far.size:
            far_dist, far_idx = self.periodic_tree.query(zq[far], k=k)
            dist[far], idx[far] = far_dist.reshape(-1, k), far_idx.reshape(-1, k)
        return dist, idx


def to_box(features: np.ndarray, scale: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Scaled coordinates for :class:`scipy.spatial.cKDTree`'s periodic box.

    Parameters
    ----------
    features : ndarray of shape (batch, d)
    scale : ndarray of shape (d,)
        Divides each coordinate.
    box : ndarray of shape (d,)
        Scaled period of each coordinate, 0 where it is not periodic.

    Returns
    -------
    ndarray of shape (batch, d)
        ``features / scale`` with periodic coordinates in ``[0, box)``, as
        cKDTree's ``boxsize`` wants them.
    """
    z = features / scale
    periodic = box > 0
    z[:, periodic] = np.mod(z[:, periodic], box[periodic])
    # np.mod can round up to the box itself for tiny negative inputs.
    z[:, periodic] = np.where(z[:, periodic] >= box[periodic], 0.0, z[:, periodic])
    return z
