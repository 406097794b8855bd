"""Nearest neighbours on a torus: a plain KD-tree over ghost-padded samples.

Used by :class:`lyapest.local_maps.LocalLinearMaps` for the neighbour search
on periodic coordinates; :class:`GroupedSearch` searches within groups of
samples (one per discrete action value). The plain trees are pykdtree's
(:class:`PlainTree`), whose k-nearest queries are about 1.5 times faster
than cKDTree's with the same neighbours; cKDTree's periodic tree answers
what the plain one cannot (:class:`GhostTree`).
"""

from __future__ import annotations

import functools
from itertools import product

import numpy as np
from pykdtree.kdtree import KDTree
from scipy.spatial import cKDTree
from threadpoolctl import ThreadpoolController

from lyapest.validation import check_real

__all__ = [
    "GhostTree",
    "GroupedSearch",
    "PlainTree",
    "kd_tree",
    "nearest_image",
    "to_box",
    "z_order",
]


def kd_tree(points: np.ndarray, boxsize: np.ndarray | None = None) -> cKDTree:
    """A cKDTree split at the sliding midpoint rather than the median.

    The median split (cKDTree's default, ``balanced_tree=True``) cuts
    clustered recordings into long thin cells, which prune badly for queries
    far from the data, as most of a rest-start recording's landscape is; the
    sliding midpoint keeps cells fat. With the bounded ghost search below,
    the blend's paths cost 1.4-5 times less on the rest-start recordings
    and 0.92-1.39 times on random-start ones, whose data fill the grid and
    where the median split is up to 10 % the better tree
    (``benchmarks/bench_data_spectrum.py`` section 5). The tree also builds
    faster. The neighbours found are the same (the search is exact either
    way).

    Parameters
    ----------
    points : ndarray of shape (N, d)
    boxsize : ndarray of shape (d,), optional
        Periods for a periodic tree, 0 where not periodic.
    """
    return cKDTree(points, boxsize=boxsize, balanced_tree=False)


@functools.cache
def _openmp():
    """The OpenMP runtimes loaded (pykdtree's among them), for :attr:`PlainTree.THREADS`."""
    return ThreadpoolController().select(user_api="openmp")


class PlainTree:
    """k nearest neighbours in a plain (non-periodic) KD-tree: pykdtree's.

    On the double pendulum's ghost-padded samples (658 000 points in 5
    coordinates) its 8-nearest queries take 6 µs each against cKDTree's 9-10
    (``benchmarks/bench_data_spectrum.py``), the same neighbours at the same
    distances.

    Parameters
    ----------
    points : ndarray of shape (N, d)
    """

    #: Points per leaf; 8-32 time the same on the double pendulum's samples.
    LEAF_SIZE = 16
    #: OpenMP threads per query batch. One: lyapest scales out by processes
    #: (landscape chunks through an executor, a worker per core), and a second
    #: thread's spinning costs more CPU than it saves (1.7x the CPU seconds
    #: for 0.7x the wall time on 2 cores). None: pykdtree's default, every core.
    THREADS: int | None = 1

    def __init__(self, points: np.ndarray) -> None:
        self.data = np.ascontiguousarray(points, dtype=float)
        self.n = len(self.data)
        self._tree = KDTree(self.data, leafsize=self.LEAF_SIZE)

    def query(self, zq, k: int, distance_upper_bound: float | None = None):
        """Distances and indices of the k nearest points, shape (batch, k).

        Beyond ``distance_upper_bound`` a neighbour is missing: distance
        ``inf``, index :attr:`n` (as with cKDTree).
        """
        zq = np.ascontiguousarray(zq, dtype=float)
        with _openmp().limit(limits=self.THREADS):
            dist, idx = self._tree.query(zq, k=k, distance_upper_bound=distance_upper_bound)
        return dist.reshape(len(zq), k), idx.astype(np.intp).reshape(len(zq), k)

    def __getstate__(self):
        # pykdtree's tree does not pickle; it is rebuilt from the points (0.1 s
        # for 658 000), e.g. in a process pool's workers.
        return {"data": self.data}

    def __setstate__(self, state):
        self.__init__(state["data"])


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
    margin : float, default=0.45
        Padding, as a fraction of each period (below one half). Wide, because
        a query beyond reach costs a second search: in a sparse recording (an
        online run's first few thousand transitions) most 8-nearest
        neighbourhoods are wider than a quarter period, and a margin of 0.45
        makes the double pendulum's blended paths 1.2-1.9 times cheaper at
        1000-20 000 transitions than 0.25 did, and costs nothing at 180 000
        (3.6 times the samples in its tree instead of 2.7).
    """

    def __init__(self, z, box, periodic_tree, margin: float = 0.45) -> None:
        # At half a period or more, two copies of one sample would both lie within
        # reach of a query.
        margin = check_real(margin, "margin", 0, 0.5, low_inclusive=False, high_inclusive=False)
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
        self.tree = PlainTree(np.vstack(points))
        self.rows = np.concatenate(rows)
        self.reach = margin * box[periodic].min()
        self.periodic_tree = periodic_tree

    def query(self, zq, k: int):
        """Distances and indices into ``z`` of the k nearest points, shape (batch, k)."""
        # The bound prunes the padded tree's search for a query far from the data
        # (whose k-th neighbour is beyond reach): without it such a query visits
        # most of the tree, only to be asked again of the periodic one.
        dist, idx = self.tree.query(zq, k=k, distance_upper_bound=self.reach)
        dist, idx = dist.reshape(len(zq), k), idx.reshape(len(zq), k)
        far = np.flatnonzero(~(dist[:, -1] <= self.reach))
        idx[far] = 0  # missing neighbours have index N; these rows are replaced below
        idx = self.rows[idx]
        if far.size:
            far_dist, far_idx = self.periodic_tree.query(zq[far], k=k)
            dist[far], idx[far] = far_dist.reshape(-1, k), far_idx.reshape(-1, k)
        return dist, idx


class GroupedSearch:
    """k nearest neighbours of each query among the samples of its own group.

    Parameters
    ----------
    z : ndarray of shape (N, d)
        Points in ``[0, box)`` on the periodic coordinates (:func:`to_box`).
    box : ndarray of shape (d,)
        Periods, 0 where not periodic.
    group : ndarray of int of shape (N,), optional
        Group of every point (e.g. the index of its discrete action value);
        default one group. Every group must be non-empty.
    n_groups : int, optional
        Number of groups (default ``group.max() + 1``).

    Attributes
    ----------
    tree : scipy.spatial.cKDTree
        Over all of ``z`` (periodic where ``box`` is).
    min_group_size : int
        Points in the smallest group: the most neighbours a query can have.
    """

    def __init__(self, z, box, group=None, n_groups: int | None = None) -> None:
        periodic = bool(np.any(box > 0))
        self.tree = kd_tree(z, box if periodic else None)
        if group is None:
            self._groups = [(None, GhostTree(z, box, self.tree) if periodic else PlainTree(z))]
        else:
            self._groups = []
            for g in range(int(group.max()) + 1 if n_groups is None else n_groups):
                rows = np.flatnonzero(group == g)
                if periodic:
                    search = GhostTree(z[rows], box, kd_tree(z[rows], box))
                else:
                    search = PlainTree(z[rows])
                self._groups.append((rows, search))
        self.min_group_size = min(len(z) if r is None else r.size for r, _ in self._groups)

    def query(self, zq, k: int, group=None):
        """Distances and indices into ``z`` of the k nearest points of each query's group.

        Parameters
        ----------
        zq : ndarray of shape (batch, d)
        k : int
            At most :attr:`min_group_size`.
        group : ndarray of int of shape (batch,), optional
            Group of every query; default the first.

        Returns
        -------
        dist, idx : ndarray of shape (batch, k)
        """
        group = np.zeros(len(zq), dtype=np.intp) if group is None else group
        dist = np.empty((len(zq), k))
        idx = np.empty((len(zq), k), dtype=np.intp)
        for g, (rows, search) in enumerate(self._groups):
            members = np.flatnonzero(group == g)
            if not members.size:
                continue
            # Queries close in space, one after another, walk the same branches of the tree.
            members = members[np.argsort(z_order(zq[members]), kind="stable")]
            found = search.query(zq[members], k=k)
            dist[members] = found[0].reshape(members.size, k)
            local = found[1].reshape(members.size, k)
            idx[members] = local if rows is None else rows[local]
        return dist, idx


def z_order(points: np.ndarray) -> np.ndarray:
    """Each point's place on the Z-order (Morton) curve through its batch's bounding box.

    Sorting a batch of queries by it puts queries close in space next to each
    other at every scale: the double pendulum's 8-nearest queries cost 1.4
    times less than in random order, and 1.15 times less than sorted by unit
    cell.

    Parameters
    ----------
    points : ndarray of shape (batch, d)

    Returns
    -------
    ndarray of int64 of shape (batch,)
        The bits of the ``d`` cell indices interleaved, most significant first.
    """
    d = points.shape[1]
    bits = min(16, 62 // max(d, 1))
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = np.where(hi > lo, hi - lo, 1.0)
    cells = np.minimum(((points - lo) / extent * 2**bits).astype(np.int64), 2**bits - 1)
    code = np.zeros(len(points), dtype=np.int64)
    for bit in range(bits - 1, -1, -1):
        for dim in range(d):
            code = (code << 1) | ((cells[:, dim] >> bit) & 1)
    return code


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


def nearest_image(diff: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Differences on the torus: each periodic coordinate's nearest image, in place.

    Parameters
    ----------
    diff : ndarray of shape (..., d)
        Differences of points (float); modified.
    box : ndarray of shape (d,)
        Period of each coordinate (in ``diff``'s units), 0 where it is not periodic.

    Returns
    -------
    ndarray of shape (..., d)
        ``diff``, its periodic coordinates in ``[-box/2, box/2]``.
    """
    periodic = box > 0
    diff[..., periodic] -= box[periodic] * np.round(diff[..., periodic] / box[periodic])
    return diff
