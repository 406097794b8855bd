"""A reward landscape whose grid nodes are computed the first time a lookup needs them.

The online reward (:class:`rl.lyapunov_rewards.OnlineLandscapeReward`)
rebuilds its landscape at every refit, and then reads it at the replay
buffer's states (relabelling) and wherever the agent goes until the next
refit. Most of the grid is never read: on the double pendulum's recording
from rest, the cells holding its first 1000 transitions have 5 % of a 15⁴
grid's nodes as corners, 16 % after 10⁴ and 47 % after 1.8·10⁵; and the
nodes never read are the costliest, far from the data, where the predictor
falls back on a local fit per state and step. :class:`LazyGridInterpolator`
computes a node when a linear interpolation first needs it, and keeps it.

Every node's value depends on its own state alone, so a lazy landscape reads
as the whole grid computed at once would, to rounding: the
estimators' batched products sum in an order that depends on the batch, and
a node computed in a smaller batch differs from the whole grid's by up to
about 1e-15 relative (2.4e-15 nat/s measured on the double pendulum), and
where the blend's polynomials are fitted in other batches too, the
ill-conditioned fits far from the data amplify that to about 1e-8 relative.
``tests/rl/test_lazy_landscape.py`` checks the lookups bit for bit with a
node function of the state alone, and the data landscapes to those bounds.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import product

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from lyapest.grid import grid_states_at
from rl.landscape_cache import PeriodicGridInterpolator

__all__ = ["LazyGridInterpolator"]


class LazyGridInterpolator(PeriodicGridInterpolator):
    """Linear interpolation on a periodic grid whose values are computed on first use.

    Parameters
    ----------
    axes : sequence of ndarray, each of shape (n_k,)
        Strictly increasing grid values of the varied coordinates.
    dims : sequence of int, length d
        State index of each axis.
    periods : sequence of float or None, length n
        Period of every state coordinate (``System.periods``).
    base_state : ndarray of shape (n,)
        Values of the coordinates not varied, at every node.
    node_values : callable
        ``node_values(states)``, states of shape (batch, n), returns the field
        at those grid states, shape (batch,).
    chunk_size : int, default=4096
        Nodes computed per call of ``node_values``.

    Attributes
    ----------
    n_computed : int
        Nodes computed so far.

    Examples
    --------
    >>> import numpy as np
    >>> theta = np.linspace(-np.pi, np.pi, 65)
    >>> omega = np.linspace(-8.0, 8.0, 33)
    >>> def field(states):
    ...     return np.cos(states[:, 0]) + 0.1 * states[:, 1]
    >>> lazy = LazyGridInterpolator(
    ...     [theta, omega], [0, 1], [2 * np.pi, None], np.zeros(2), field
    ... )
    >>> float(lazy(np.array([[0.05, 1.2]]))[0].round(3)), lazy.n_computed  # 2² corners
    (1.118, 4)
    """

    def __init__(
        self,
        axes,
        dims,
        periods,
        base_state,
        node_values: Callable[[np.ndarray], np.ndarray],
        chunk_size: int = 4096,
    ) -> None:
        shape = tuple(np.asarray(a).size for a in axes)
        self._values = np.zeros(shape)  # filled in as nodes are computed
        super().__init__(axes, self._values, dims, periods, method="linear")
        self.base_state = np.asarray(base_state, dtype=float)
        self.node_values = node_values
        self.chunk_size = int(chunk_size)
        self._known = np.zeros(shape, dtype=bool)
        # Node offsets 0, 1, 2 along every axis, and the grid's C-order strides.
        self._offsets = np.array(list(product((0, 1, 2), repeat=len(shape))), dtype=np.intp)
        self._strides = np.array([int(np.prod(shape[k + 1 :])) for k in range(len(shape))])

    @property
    def n_computed(self) -> int:
        """Nodes computed so far."""
        return int(self._known.sum())

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """Interpolated values at a batch of states (batch, n), computing the nodes read first."""
        pts = self._points(states)
        missing = self._corners(pts)
        missing = missing[~self._known.flat[missing]]
        if missing.size:
            for lo in range(0, missing.size, self.chunk_size):
                nodes = missing[lo : lo + self.chunk_size]
                states = grid_states_at(self.base_state, self.dims, self.axes, nodes)
                self._values.flat[nodes] = self.node_values(states)
            self._known.flat[missing] = True
            # Rebuilt (0.1 ms): scipy keeps no promise to hold the array rather than a copy.
            self._rgi = RegularGridInterpolator(self.axes, self._values, method="linear")
        return self._rgi(pts)

    def _corners(self, pts: np.ndarray) -> np.ndarray:
        """Flat indices of every node a linear interpolation at ``pts`` reads.

        A point's cell starts at the last node below it (the first cell at
        the lowest node); on a node itself both cells that share it are taken,
        whichever one the interpolator picks.
        """
        low, on_node = [], []
        for k, axis in enumerate(self.axes):
            left = np.clip(np.searchsorted(axis, pts[:, k], side="left") - 1, 0, axis.size - 2)
            right = np.clip(np.searchsorted(axis, pts[:, k], side="right") - 1, 0, axis.size - 2)
            low.append(left)
            on_node.append(right > left)
        d = len(self.axes)
        cell = np.column_stack(low) @ self._strides
        on_node = np.column_stack(on_node)
        if len(pts) > 64:
            # Many points share a cell (a replay buffer's): expand each distinct one
            # once, found as one integer per (cell, on-node axes).
            key = np.unique(cell * 2**d + on_node @ (1 << np.arange(d)))
            cell = key >> d
            on_node = ((key[:, None] >> np.arange(d)) & 1).astype(bool)
        # Offset 2 (the next cell's far node) only along axes the point sits on a node of.
        use = np.all((self._offsets < 2) | on_node[:, None, :], axis=2)
        flat = cell[:, None] + self._offsets @ self._strides
        return np.unique(flat[use])
