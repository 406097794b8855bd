"""The local maps' order and neighbour count, chosen from the data.

:class:`lyapest.SampleLyapunov` takes its defaults from here (:func:`auto_order`
by dimension) and, when asked, its choices from the data:

- ``order="auto"`` (:func:`order_by_holdout`): every order up to the default
  fits the same neighbourhoods, and the one whose maps best predict each
  sample's held-out successor is kept (:func:`choose_order`);
- ``n_neighbors="auto"`` (:func:`neighbor_ladder`): the count is doubled until
  ``lambda_1`` at it and at twice it agree.

The evidence for both, on the zoo with and without measurement noise, is in
docs/validation.md ("A neighbour count from the data", "A local-map order
from the data").
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.local_maps import LocalFit, LocalLinearMaps, n_coefficients
from lyapest.reliability import relative_change

__all__ = [
    "AUTO_NEIGHBORS_MAX",
    "ORDER_MARGIN",
    "ORDER_ERROR_FLOOR",
    "auto_order",
    "choose_order",
    "order_by_holdout",
    "neighbor_ladder",
]

#: ``n_neighbors="auto"``: the largest count it tries, and the fraction of the
#: usable transitions it may take.
AUTO_NEIGHBORS_MAX = 1024
AUTO_NEIGHBORS_FRACTION = 0.1

#: ``order=None`` picks the highest order up to 3 with at most this many coefficients.
_AUTO_ORDER_MAX_COEFFICIENTS = 30

#: ``order="auto"``: a lower order replaces a higher one only where its median
#: held-out error is below the higher's by more than this fraction, and errors
#: below the floor (clean data fitted to rounding) count as equal.
ORDER_MARGIN = 0.1
ORDER_ERROR_FLOOR = 1e-6


def auto_order(n_features: int) -> int:
    """Default polynomial order of the local maps for ``n_features = n + m`` regressors.

    The highest order up to 3 whose fit dimension ``C(d + order, order)`` is at
    most 30: cubic up to 3 coordinates, quadratic up to 6, linear beyond.
    Higher orders remove the curvature bias of the Jacobian (the cubic terms
    of a flow's one-step map are ``O(dt^2)``, so a cubic fit leaves ``O(dt^3)``);
    the cap keeps the neighbourhoods, which need about twice the fit dimension
    of points, small.

    Parameters
    ----------
    n_features : int

    Returns
    -------
    int
    """
    for order in (3, 2):
        if n_coefficients(n_features, order) <= _AUTO_ORDER_MAX_COEFFICIENTS:
            return order
    return 1


def choose_order(path) -> int:
    """The local-map order ``order="auto"`` takes from held-out prediction errors.

    The highest order whose median held-out error (:meth:`LocalLinearMaps.
    holdout_errors`) is within :data:`ORDER_MARGIN` of the smallest; errors
    below :data:`ORDER_ERROR_FLOOR` count as the floor. On clean data every
    order fits to rounding or the highest fits best, and the highest is kept
    (its Jacobian is the derivative at the sample, not a secant); with
    measurement noise the extra coefficients of a higher order fit the noise,
    its held-out error rises above the linear fit's, and a lower order wins.

    Parameters
    ----------
    path : sequence of (int, float)
        ``(order, median held-out error)``, in increasing order.

    Returns
    -------
    int
    """
    errors = np.array([max(err, ORDER_ERROR_FLOOR) for _, err in path])
    if not np.isfinite(errors).any():
        return path[-1][0]
    within = errors <= (1.0 + ORDER_MARGIN) * np.nanmin(errors)
    return path[int(np.flatnonzero(within)[-1])][0]


def order_by_holdout(
    dataset: TrajectoryDataset, map_params: dict, n_neighbors: int
) -> tuple[int, list[tuple[int, float]] | None, tuple[LocalLinearMaps, LocalFit] | None]:
    """``order="auto"``: the order whose local maps best predict held-out successors.

    Every order up to :func:`auto_order` fits the same ``n_neighbors``
    neighbourhoods, so the orders differ only in the polynomial.

    Parameters
    ----------
    dataset : TrajectoryDataset
    map_params : dict
        :class:`LocalLinearMaps` parameters; ``order`` and ``n_neighbors`` are
        set here, and ``theiler_window`` must not be None (each sample is then
        its own neighbour and predicts its successor in sample).
    n_neighbors : int

    Returns
    -------
    order : int
    path : list of (int, float) or None
        ``(order, median held-out error)`` of every order that fitted; None
        when none did (the default order is returned, and its own fit raises).
    chosen : (LocalLinearMaps, LocalFit) or None
        The chosen order's fitted maps (``on_degenerate="ignore"``) and their
        fits along the data.
    """
    if map_params.get("theiler_window") is None:
        raise ValueError(
            "order='auto' compares orders by how well each sample's successor is "
            "predicted without it, which needs theiler_window >= 0 (got None)"
        )
    n_features = dataset.state_dim + dataset.action_dim
    path, fitted = [], {}
    for order in range(1, auto_order(n_features) + 1):
        params = {**map_params, "order": order, "n_neighbors": n_neighbors}
        params["on_degenerate"] = "ignore"  # reported once, for the chosen order
        try:
            maps = LocalLinearMaps(**params).fit(dataset)
        except ValueError:  # e.g. n_neighbors too few for this order's coefficients
            continue
        along = maps.along(dataset)
        path.append((order, float(np.nanmedian(maps.holdout_errors(along)))))
        fitted[order] = (maps, along)
    if not path:
        return auto_order(n_features), None, None
    order = choose_order(path)
    return order, path, fitted[order]


def neighbor_ladder(
    lambda1: Callable[[int], float], start: int, n_transitions: int, limit: float
) -> tuple[int, list[tuple[int, float]]]:
    """``n_neighbors="auto"``: the first count whose ``lambda_1`` twice the count confirms.

    Parameters
    ----------
    lambda1 : callable
        ``lambda_1`` of the estimate at a neighbour count.
    start : int
        The first count (the default order's default).
    n_transitions : int
        Usable transitions: the counts stay within :data:`AUTO_NEIGHBORS_FRACTION`
        of them, and within :data:`AUTO_NEIGHBORS_MAX`.
    limit : float
        Largest relative change of ``lambda_1`` from a count to twice it that
        counts as agreement (the verdict's neighbours limit).

    Returns
    -------
    count : int
        The first count confirmed; if none is, the count ``lambda_1`` moved
        least from (the verdict then flags the estimate). ``start`` when twice
        it exceeds the limits: nothing to compare with.
    path : list of (int, float)
        Every count tried and its ``lambda_1``; empty when none could be
        compared (``lambda1`` is then not called).
    """
    k_max = min(AUTO_NEIGHBORS_MAX, int(AUTO_NEIGHBORS_FRACTION * n_transitions))
    if 2 * start > k_max:
        return start, []
    path = [(start, lambda1(start))]
    changes = []
    while 2 * path[-1][0] <= k_max:
        path.append((2 * path[-1][0], lambda1(2 * path[-1][0])))
        changes.append(relative_change(path[-2][1], path[-1][1]))
        if changes[-1] <= limit:
            return path[-2][0], path
    return (path[int(np.argmin(changes))][0] if changes else start), path
