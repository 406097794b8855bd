"""Local polynomial maps fitted to recorded transitions: Jacobians from data.

Around a query ``(s_q, a_q)`` the ``k`` nearest recorded samples ``(s_j, a_j)``
(a KD-tree over scaled, wrapped coordinates) and their recorded successors
``s'_j`` (``evolution_steps`` later in the same episode) give a weighted least
squares fit

``s'_j - s_q ≈ c + A (s_j - s_q) + B (a_j - a_q) [+ higher-order terms]``

with differences wrapped on periodic coordinates. ``A`` estimates the state
Jacobian of the ``evolution_steps``-step map at the query, ``B`` its action
Jacobian and ``s_q + c`` the successor. With ``order`` 2 or 3 the higher
monomials absorb the curvature of the map over the neighbourhood, so that the
linear part is the Jacobian at the query itself rather than a secant slope
over the neighbourhood (Brown, Bryant & Abarbanel 1991). Discrete actions
(:mod:`lyapest.discrete_actions`) are matched exactly instead: ``B`` is NaN.

Everything is batched over queries: neighbour arrays of shape (batch, k, d)
and one batched solve of the normal equations.

References
----------
.. [1] Eckmann, Kamphorst, Ruelle & Ciliberto, Phys. Rev. A 34, 4971 (1986).
.. [2] Sano & Sawada, Phys. Rev. Lett. 55, 1082 (1985).
.. [3] Brown, Bryant & Abarbanel, Phys. Rev. A 43, 2787 (1991).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import partial
from math import comb

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from lyapest.conventions import wrap_periodic
from lyapest.coordinate_checks import CHECK_MODES, check_coordinates
from lyapest.dataset import TrajectoryDataset
from lyapest.discrete_actions import (
    ACTION_KINDS,
    action_values,
    check_group_sizes,
    match_actions,
    query_actions,
)
from lyapest.lstsq import KERNELS, centred_lstsq, polynomial_features, thin_lstsq
from lyapest.neighbours import GroupedSearch, nearest_image, to_box
from lyapest.validation import (
    as_states,
    check_int,
    check_option,
    check_real,
    validate_params,
)

__all__ = ["LocalLinearMaps", "LocalFit", "KERNELS", "default_n_neighbors"]


def _check_scale(value, name: str) -> None:
    if isinstance(value, str) and value == "std" or value is None:
        return
    arr = None if isinstance(value, str) else np.asarray(value, dtype=float)
    if arr is None or arr.ndim != 1 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(
            f"{name}={value!r} must be 'std', None or a 1-D array of positive numbers"
        )


#: Parameter limits, declared once (:func:`lyapest.validation.validate_params`).
PARAM_CHECKS = {
    "n_neighbors": partial(check_int, low=1, allow_none=True),
    "order": partial(check_option, options=(1, 2, 3)),
    "evolution_steps": partial(check_int, low=1),
    "theiler_window": partial(check_int, low=0, allow_none=True),
    "kernel": partial(check_option, options=tuple(KERNELS)),
    "ridge": partial(check_real, low=0.0),
    "scale": _check_scale,
    "max_condition": partial(check_real, low=1.0, low_inclusive=False),
    "thin_condition": partial(check_real, low=1.0, low_inclusive=False, allow_none=True),
    "on_degenerate": partial(check_option, options=("warn", "raise", "ignore")),
    "chunk_size": partial(check_int, low=1),
    "check_coordinates": partial(check_option, options=CHECK_MODES),
    "action_kind": partial(check_option, options=ACTION_KINDS),
}


def n_coefficients(n_features: int, order: int) -> int:
    """Coefficients per output of a local polynomial fit (intercept included).

    Parameters
    ----------
    n_features : int
        Regressors ``d = n + m`` (state and action coordinates).
    order : {1, 2}

    Returns
    -------
    int
        ``1 + d`` for ``order=1``, ``1 + d + d (d + 1) / 2`` for ``order=2``.
    """
    return comb(n_features + order, order)


def default_n_neighbors(n_features: int, order: int) -> int:
    """Default neighbourhood size: twice the fit dimension, and at least 10 spare points.

    Parameters
    ----------
    n_features : int
        Regressors ``d = n + m``.
    order : {1, 2}

    Returns
    -------
    int
    """
    p = n_coefficients(n_features, order)
    return max(2 * p, p + 10)


@dataclass(frozen=True)
class LocalFit:
    """Local maps fitted at a batch of queries, with their diagnostics.

    Attributes
    ----------
    A : ndarray of shape (batch, n, n)
        State Jacobian of the ``evolution_steps``-step map.
    B : ndarray of shape (batch, n, m)
        Action Jacobian (``m = 0`` for an autonomous series). NaN with
        discrete actions (``LocalLinearMaps.discrete_actions_``): neighbours
        share the query's action, so the data cannot identify it.
    prediction : ndarray of shape (batch, n)
        Predicted successor ``evolution_steps`` steps later (periodic
        coordinates wrapped).
    residual : ndarray of shape (batch,)
        Kernel-weighted RMS of the fit residual (Euclidean norm over the state
        coordinates), in state units.
    relative_residual : ndarray of shape (batch,)
        ``residual`` divided by the weighted RMS spread of the neighbours'
        successors around their mean: near 0 for a good fit, near 1 when the
        map explains nothing.
    condition : ndarray of shape (batch,)
        Condition number of the weighted, centred linear design of the
        neighbourhood, in radius-normalised coordinates (``inf`` when the
        neighbours do not span every direction).
    rank : ndarray of int of shape (batch,)
        Numerical rank of the full polynomial design; below ``n_coefficients_
        - 1`` the minimum-norm solution is used.
    radius : ndarray of shape (batch,)
        Distance from the query to its farthest neighbour, in scaled units.
    degenerate : ndarray of bool of shape (batch,)
        True where the neighbourhood cannot determine the map: zero radius
        (all neighbours identical to the query) or ``condition`` above
        ``max_condition``. ``A`` and ``B`` there are the ridge solution: finite,
        but not to be trusted.
    """

    A: np.ndarray
    B: np.ndarray
    prediction: np.ndarray
    residual: np.ndarray
    relative_residual: np.ndarray
    condition: np.ndarray
    rank: np.ndarray
    radius: np.ndarray
    degenerate: np.ndarray


class LocalLinearMaps(BaseEstimator):
    """Jacobians of recorded dynamics from local polynomial fits over KD-tree neighbours.

    Parameters
    ----------
    n_neighbors : int, optional
        Neighbours ``k`` per fit. Default :func:`default_n_neighbors` of the fit
        dimension (twice the number of coefficients, and at least ten spare).
    order : {1, 2, 3}, default=1
        Polynomial order of the local map in ``(s_j - s_q, a_j - a_q)``: 2 and
        3 add all monomials up to that degree. The linear part is then the
        Jacobian at the query rather than a secant slope over the
        neighbourhood (the curvature goes into the higher terms).
    evolution_steps : int, default=1
        Steps ``tau`` between a sample and the successor it is regressed on:
        the fit estimates the Jacobian of the ``tau``-step map.
    theiler_window : int, optional
        When a query is itself a recorded sample, neighbours from its own
        episode at most this many steps away in time are excluded (0 excludes
        only the sample itself). ``None`` excludes nothing. It does not apply
        to :meth:`jacobians` and :meth:`predict` at arbitrary states.
    kernel : {"tricube", "uniform", "epanechnikov", "gaussian"}, default="tricube"
        Weights as a function of ``distance / radius`` (see :data:`KERNELS`).
    ridge : float, default=0.0
        Tikhonov penalty on the coefficients, relative to the total kernel
        weight (the regressors are normalised by the neighbourhood radius, so
        it is scale free). The least-squares problem is solved by a truncated
        SVD of the weighted design, so degenerate neighbourhoods stay finite
        without it; any shrinkage biases the poorly sampled directions (the
        thin, contracting direction of an attractor) towards zero slope.
    scale : "std", None or array_like of shape (n + m,), default="std"
        Per-coordinate scale of ``(state, action)`` for the neighbour search:
        the standard deviation of the data, none, or given values (the action
        entries are unused with discrete actions).
    max_condition : float, default=1e8
        Neighbourhoods whose design is worse conditioned are flagged degenerate.
    thin_condition : float, optional
        With ``order`` above 1: a direction the neighbourhood spans less than
        ``1 / thin_condition`` of its widest extent (a singular value of the
        weighted, centred offsets below that fraction of the largest) enters
        the fit linearly only, without higher-order monomials. On a thin
        attractor sheet the monomials of the thin coordinate alias the
        unmodelled curvature along the sheet, amplified by the condition
        number, into that direction's slope (hyperchaotic Rössler at
        ``thin_condition=None``: λ1 52 times the model's; see
        docs/validation.md). Neighbourhoods no thinner are fitted as without
        it, to rounding. ``None``: every direction gets every monomial.
    on_degenerate : {"warn", "raise", "ignore"}, default="warn"
        What to do when a batch of queries contains degenerate neighbourhoods
        (they are flagged in :class:`LocalFit` in every case).
    chunk_size : int, default=4096
        Queries processed together (memory ``~ chunk_size k p``).
    check_coordinates : {"raise", "warn", "ignore"}, default="raise"
        What :meth:`fit` does about state coordinates that give silently wrong
        Jacobians (:mod:`lyapest.coordinate_checks`): pairs on the unit circle
        (an angle given as its cosine and sine) and undeclared periodic
        coordinates (values within a width of 2π or 360 that jump by about it).
        ``"raise"``: :class:`~lyapest.coordinate_checks.CoordinateError`;
        ``"warn"``: :class:`~lyapest.coordinate_checks.CoordinateWarning`;
        ``"ignore"``: no check. The message shows the fix.
    action_kind : {"auto", "continuous", "discrete"}, default="auto"
        ``"discrete"``: neighbours are matched on the action exactly, the state
        map is fitted per recorded action value (regressors: the state only),
        the action Jacobian ``B`` is NaN (unidentifiable) and queries must use
        a recorded action value (:mod:`lyapest.discrete_actions`).
        ``"auto"``: discrete when the transitions' actions take at most
        :data:`~lyapest.discrete_actions.MAX_DISCRETE_VALUES` (16) distinct
        values. ``"continuous"``: actions are regressors like the state. The
        default ``n_neighbors`` is that of ``n + m`` coordinates either way.

    Attributes
    ----------
    n_neighbors_ : int
        The neighbourhood size used.
    n_coefficients_ : int
        Fit dimension: coefficients per output, intercept included.
    state_dim_, action_dim_ : int
    dt_ : float
        Time step of the data.
    periods_ : ndarray of shape (n,)
        Periods of the state coordinates, 0 where not periodic.
    scale_ : ndarray of shape (n + m,)
        Scale of each coordinate in the neighbour search.
    tree_ : scipy.spatial.cKDTree
        Over the scaled, wrapped ``(state, action)`` of the usable samples
        (the state only, with discrete actions).
    discrete_actions_ : bool
        Whether neighbours are matched on the action exactly.
    action_values_ : ndarray of shape (n_values, m) or None
        The recorded action values with discrete actions, else None.
    n_features_ : int
        Regressors of the local fits: ``n + m``, or ``n`` with discrete actions.
    n_samples_fit_ : int
        Samples with a successor ``evolution_steps`` later (tree size).

    Examples
    --------
    >>> import numpy as np
    >>> from lyapest import record, systems
    >>> sys = systems.LinearMap(A=[[0.9, 0.2], [0.0, 0.5]], B=[[0.0], [1.0]])
    >>> rng = np.random.default_rng(0)
    >>> ds = record(sys, rng.normal(size=(50, 2)), 20, seed=0)
    >>> maps = LocalLinearMaps().fit(ds)
    >>> A, B = maps.jacobians([0.1, 0.2], [0.0])
    >>> np.allclose(A[0], sys.A), np.allclose(B[0], sys.B)
    (True, True)
    """

    #: The parameter limits :meth:`fit` checks (:data:`PARAM_CHECKS`).
    param_checks = PARAM_CHECKS

    def __init__(
        self,
        n_neighbors: int | None = None,
        *,
        order: int = 1,
        evolution_steps: int = 1,
        theiler_window: int | None = 0,
        kernel: str = "tricube",
        ridge: float = 0.0,
        scale="std",
        max_condition: float = 1e8,
        thin_condition: float | None = None,
        on_degenerate: str = "warn",
        chunk_size: int = 4096,
        check_coordinates: str = "raise",
        action_kind: str = "auto",
    ) -> None:
        self.n_neighbors = n_neighbors
        self.order = order
        self.evolution_steps = evolution_steps
        self.theiler_window = theiler_window
        self.kernel = kernel
        self.ridge = ridge
        self.scale = scale
        self.max_condition = max_condition
        self.thin_condition = thin_condition
        self.on_degenerate = on_degenerate
        self.chunk_size = chunk_size
        self.check_coordinates = check_coordinates
        self.action_kind = action_kind

    # -- fitting --------------------------------------------------------------
    def fit(self, dataset: TrajectoryDataset, y=None) -> LocalLinearMaps:
        """Index the dataset's transitions for local fits.

        Parameters
        ----------
        dataset : TrajectoryDataset
        y : None
            Ignored (scikit-learn convention).

        Returns
        -------
        self

        Raises
        ------
        CoordinateError
            With ``check_coordinates="raise"``, for embedded angles or
            undeclared periodic coordinates (the message shows the fix).
        """
        if not isinstance(dataset, TrajectoryDataset):
            raise ValueError(
                f"fit expects a TrajectoryDataset, got {type(dataset).__name__}; build one "
                "with TrajectoryDataset.from_arrays(states, actions, dt=...)"
            )
        validate_params(self.get_params(), self.param_checks)
        check_coordinates(dataset, self.check_coordinates)
        values = action_values(dataset, self.action_kind)
        n, m = dataset.state_dim, dataset.action_dim
        d = n + m if values is None else n
        p = n_coefficients(d, self.order)
        # Discrete actions keep the neighbourhood of the full (n + m) fit: on Acrobot
        # data the state-only default (fewer neighbours) ranked SuPLE worse.
        k = self.n_neighbors
        if k is None:
            k = default_n_neighbors(n + m, self.order)
        if k <= p:
            raise ValueError(
                f"n_neighbors={k} must exceed the fit dimension {p} "
                f"(order-{self.order} polynomial in {d} coordinates, intercept included); "
                "increase n_neighbors."
            )
        tau = self.evolution_steps
        trans = dataset.transitions(tau) if dataset.steps_left().max() >= tau else None
        if trans is None or trans.index.size == 0:
            raise ValueError(
                f"evolution_steps={tau} is longer than every episode of the dataset; "
                "decrease evolution_steps"
            )
        if k > trans.index.size:
            raise ValueError(
                f"n_neighbors={k} exceeds the {trans.index.size} usable transitions in the "
                "dataset; decrease n_neighbors or record more data."
            )
        # Repeated states (a constant or stuck recording) make every local fit
        # singular: refuse here rather than return -inf exponents.
        n_distinct = np.unique(dataset.states, axis=0).shape[0]
        if n_distinct < k:
            raise ValueError(
                f"the dataset has only {n_distinct} distinct state(s) among its "
                f"{dataset.n_samples} samples, fewer than the n_neighbors={k} that each local "
                "fit needs; the recording is constant or stuck: record data that move"
            )
        periods = dataset.period_array
        features = trans.states if values is not None else np.hstack([trans.states, trans.actions])
        if isinstance(self.scale, str):
            scale = features.std(axis=0)
            # A periodic coordinate spread over its whole circle has std ~ p / sqrt(12).
            scale = np.where(scale > 0, scale, 1.0)
        elif self.scale is None:
            scale = np.ones(d)
        else:
            scale = np.asarray(self.scale, dtype=float)
            if scale.shape != (n + m,):
                raise ValueError(
                    f"scale must have one entry per state and action coordinate ({n + m}), "
                    f"got shape {scale.shape}"
                )
            scale = scale[:d]
        box = np.zeros(d)
        box[:n] = periods / scale[:n]
        z = to_box(features, scale, box)

        self.state_dim_, self.action_dim_ = n, m
        self.n_features_ = d
        self.n_coefficients_ = p
        self.n_neighbors_ = int(k)
        self.dt_ = dataset.dt
        self.periods_ = periods
        self.scale_ = scale
        self.boxsize_ = box
        self.discrete_actions_ = values is not None
        self.action_values_ = values
        group = None
        if values is not None:  # one neighbour search per action value
            group = match_actions(trans.actions, values, "recorded action")
            check_group_sizes(group, values, k)
        self._search = GroupedSearch(z, box, group, None if values is None else len(values))
        self.tree_ = self._search.tree
        self.n_samples_fit_ = trans.index.size
        self._z = z
        self._states = trans.states
        # Successor displacement, wrapped: robust to a coordinate crossing +-p/2.
        self._displacement = self._wrap_diff(trans.next_states - trans.states)
        self._episode = dataset.episode_ids[trans.index]
        self._time = dataset.time_index()[trans.index]
        self._row_of_sample = np.full(dataset.n_samples, -1)
        self._row_of_sample[trans.index] = np.arange(trans.index.size)
        self._fit_dataset = dataset
        return self

    def _wrap_diff(self, diff):
        if not np.any(self.periods_ > 0):
            return diff
        return nearest_image(np.array(diff, dtype=float, copy=True), self.periods_)

    def _wrap_state(self, x):
        return wrap_periodic(x, self.periods_) if np.any(self.periods_ > 0) else x

    def _check_queries(self, states, actions):
        check_is_fitted(self, "tree_")
        x, single = as_states(states, self.state_dim_)
        return x, self.query_actions(actions, x.shape[0], "actions"), single

    def search_coordinates(self, x: np.ndarray, u: np.ndarray):
        """Queries in the neighbour search's scaled, wrapped coordinates, and their groups.

        Parameters
        ----------
        x : ndarray of shape (batch, n)
        u : ndarray of shape (batch, m)
            Checked actions (:meth:`query_actions`).

        Returns
        -------
        zq : ndarray of shape (batch, d)
            ``(x, u)`` scaled (``x`` alone with discrete actions), periodic
            coordinates in ``[0, box)`` (:func:`~lyapest.neighbours.to_box`).
        group : ndarray of int of shape (batch,) or None
            With discrete actions, the index of each action among the recorded
            values (:func:`~lyapest.discrete_actions.match_actions`).
        """
        if self.discrete_actions_:
            group = match_actions(u, self.action_values_, "actions")
            return to_box(x, self.scale_, self.boxsize_), group
        return to_box(np.hstack([x, u]), self.scale_, self.boxsize_), None

    def query_actions(self, actions, batch: int, name: str = "action") -> np.ndarray:
        """The actions of a batch of queries, checked against what the data recorded.

        Parameters
        ----------
        actions : array_like of shape (m,) or (batch, m), or None
        batch : int
        name : str, default="action"
            Argument name for error messages.

        Returns
        -------
        ndarray of shape (batch, m)
            ``None`` is zero; with discrete actions zero only where it is an
            unambiguous recorded value
            (:func:`~lyapest.discrete_actions.default_action`).

        Raises
        ------
        ValueError
            With discrete actions, for an action that is not a recorded value or
            an ambiguous default.
        """
        check_is_fitted(self, "tree_")
        return query_actions(actions, batch, self.action_dim_, self.action_values_, name)

    # -- queries --------------------------------------------------------------
    def local_fit(
        self,
        states,
        actions=None,
        *,
        sample_index=None,
        report: bool = True,
        return_polynomial: bool = False,
    ):
        """Fit the local maps at a batch of queries.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        actions : array_like of shape (m,) or (batch, m), optional
            Default zero.
        sample_index : array_like of int of shape (batch,), optional
            Rows of the fitted dataset that the queries are (for the Theiler
            window); ``-1`` for a query that is not a recorded sample.
        report : bool, default=True
            Apply ``on_degenerate`` to this batch; ``False`` leaves it to the
            caller (who may aggregate several batches).
        return_polynomial : bool, default=False
            Also return each query's whole fitted polynomial.

        Returns
        -------
        LocalFit
        polynomial : ndarray of shape (batch, p, n)
            Only with ``return_polynomial``: row 0 the intercept, then one row
            per monomial of :func:`~lyapest.lstsq.polynomial_features` of
            ``v = (z - z_q) / radius_q`` (``z`` the scaled, wrapped
            coordinates of the neighbour search, ``p = n_coefficients_``);
            ``[1, monomials(v)] @ polynomial`` predicts ``s' - s_q``.
        """
        x, u, _ = self._check_queries(states, actions)
        batch = x.shape[0]
        if sample_index is None:
            episode = time = None
        else:
            sample_index = np.asarray(sample_index, dtype=np.int64)
            if sample_index.shape != (batch,):
                raise ValueError(
                    f"sample_index must have shape ({batch},), got {sample_index.shape}"
                )
            ds = self._fit_dataset
            known = sample_index >= 0
            episode = np.where(known, ds.episode_ids[np.maximum(sample_index, 0)], -1)
            time = np.where(known, ds.time_index()[np.maximum(sample_index, 0)], 0)
        parts = []
        for lo in range(0, batch, self.chunk_size):
            sl = slice(lo, lo + self.chunk_size)
            parts.append(
                self._fit_chunk(
                    x[sl],
                    u[sl],
                    None if episode is None else episode[sl],
                    None if time is None else time[sl],
                    return_polynomial,
                )
            )
        fits = [part[0] for part in parts] if return_polynomial else parts
        fit = LocalFit(*(np.concatenate([getattr(p, f) for p in fits]) for f in _FIELDS))
        if report:
            self.report_degenerate(fit.degenerate)
        if return_polynomial:
            return fit, np.concatenate([part[1] for part in parts])
        return fit

    def report_degenerate(self, degenerate: np.ndarray) -> None:
        """Warn or raise about degenerate fits, as ``on_degenerate`` says.

        Parameters
        ----------
        degenerate : ndarray of bool
            Flags of :attr:`LocalFit.degenerate`, possibly from several batches.
        """
        count = int(degenerate.sum())
        if not count or self.on_degenerate == "ignore":
            return
        msg = (
            f"{count} of {degenerate.size} neighbourhoods are degenerate (identical or "
            f"rank-deficient neighbours, condition number above {self.max_condition:g}); "
            "their Jacobians are ridge estimates. Record more varied data, increase "
            "n_neighbors, or inspect LocalFit.degenerate."
        )
        if self.on_degenerate == "raise":
            raise ValueError(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=3)

    def _neighbours(self, zq, episode, time, group=None):
        """Indices and distances of the k nearest usable neighbours, shape (batch, k).

        ``group``: index of each query's action value (discrete actions only).
        """
        k = self.n_neighbors_
        w = self.theiler_window
        use_theiler = episode is not None and w is not None
        n_query = min(k + (2 * w + 1 if use_theiler else 0), self._search.min_group_size)
        dist, idx = self._search.query(zq, n_query, group)
        if not use_theiler:
            return dist[:, :k], idx[:, :k]
        excluded = (self._episode[idx] == episode[:, None]) & (
            np.abs(self._time[idx] - time[:, None]) <= w
        )
        if n_query - excluded.sum(axis=1).max() < k:
            raise ValueError(
                f"the Theiler window theiler_window={w} leaves fewer than n_neighbors={k} "
                "neighbours; decrease theiler_window or n_neighbors"
            )
        # Stable sort puts the admissible neighbours first, nearest first.
        order = np.argsort(excluded, axis=1, kind="stable")[:, :k]
        return np.take_along_axis(dist, order, 1), np.take_along_axis(idx, order, 1)

    def _fit_chunk(self, x, u, episode, time, polynomial: bool = False):
        """Local fits at a chunk of queries; with ``polynomial``, also the whole polynomials.

        The polynomial of query ``q``, shape (p, n), maps ``[1, monomials(v)]``,
        ``v = (z - z_q) / radius_q`` in scaled coordinates, to ``s' - s_q``.
        """
        n, d = self.state_dim_, self.n_features_
        zq, group = self.search_coordinates(x, u)
        dist, idx = self._neighbours(zq, episode, time, group)
        radius = dist[:, -1]
        h = np.maximum(radius, np.finfo(float).tiny)

        dz = nearest_image(self._z[idx] - zq[:, None, :], self.boxsize_)  # (batch, k, d), scaled
        unit = dz / h[:, None, None]  # |unit| <= 1: regressors of order one
        design = polynomial_features(unit, self.order)  # (batch, k, p - 1), no intercept column

        # Target: successor relative to the query, s'_j - s_q, wrapped piecewise.
        # A map's displacement s'_j - s_j can span the circle, so its wrap jumps
        # by a period between neighbours on either side of a cut, while the
        # neighbours' displacements differ little: wrap them relative to the
        # nearest neighbour's. The offsets s_j - s_q stay wrapped about the
        # query, so a neighbourhood wider than half a period keeps its shape.
        displacement = self._displacement[idx]
        if np.any(self.periods_ > 0):
            displacement = displacement[:, :1, :] + self._wrap_diff(
                displacement - displacement[:, :1, :]
            )
        target = displacement + dz[..., :n] * self.scale_[:n]
        weights = KERNELS[self.kernel](np.minimum(dist / (h[:, None] * (1 + 1e-12)), 1.0))
        weights = np.where(radius[:, None] > 0, weights, 1.0)
        omega = weights / weights.sum(axis=1, keepdims=True)

        # Centring on the weighted means absorbs the (unpenalised) intercept.
        x_mean = (omega[:, None, :] @ design)[:, 0, :]
        y_mean = (omega[:, None, :] @ target)[:, 0, :]
        root = np.sqrt(omega)[..., None]
        xc = root * (design - x_mean[:, None, :])
        yc = root * (target - y_mean[:, None, :])
        coef, rank, sing_lin = centred_lstsq(xc, yc, d, self.ridge)
        with np.errstate(divide="ignore", invalid="ignore"):
            condition = np.where(sing_lin[:, -1] > 0, sing_lin[:, 0] / sing_lin[:, -1], np.inf)
        if self.thin_condition is not None and self.order > 1:
            thin = np.flatnonzero((condition > self.thin_condition) & (radius > 0))
            if thin.size:
                coef[thin], rank[thin] = thin_lstsq(
                    unit[thin],
                    omega[thin],
                    xc[thin, :, :d],
                    yc[thin],
                    self.order,
                    self.thin_condition,
                    self.ridge,
                )
        intercept = y_mean - (x_mean[:, None, :] @ coef)[:, 0, :]

        resid = yc - xc @ coef
        residual = np.sqrt((resid**2).sum(axis=(1, 2)))
        spread = np.sqrt((yc**2).sum(axis=(1, 2)))
        with np.errstate(divide="ignore", invalid="ignore"):
            relative = np.where(spread > 0, residual / spread, 0.0)
        degenerate = (radius <= 0) | ~(condition <= self.max_condition)

        slopes = coef[:, :d, :].transpose(0, 2, 1) / (h[:, None, None] * self.scale_)
        if self.discrete_actions_:  # every neighbour has the query's action
            b = np.full((len(x), n, self.action_dim_), np.nan)
        else:
            b = slopes[:, :, n:]
        fit = LocalFit(
            A=slopes[:, :, :n],
            B=b,
            prediction=self._wrap_state(x + intercept),
            residual=residual,
            relative_residual=relative,
            condition=condition,
            rank=rank,
            radius=radius,
            degenerate=degenerate,
        )
        if not polynomial:
            return fit
        return fit, np.concatenate([intercept[:, None, :], coef], axis=1)

    def jacobians(self, states, actions=None) -> tuple[np.ndarray, np.ndarray]:
        """Estimated Jacobians of the ``evolution_steps``-step map.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        actions : array_like of shape (m,) or (batch, m), optional
            Default zero.

        Returns
        -------
        A : ndarray of shape (batch, n, n)
            ``d s' / d s``.
        B : ndarray of shape (batch, n, m)
            ``d s' / d a``.
        """
        fit = self.local_fit(states, actions)
        return fit.A, fit.B

    def predict(self, states, actions=None) -> np.ndarray:
        """Predicted successors ``evolution_steps`` steps later.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        actions : array_like of shape (m,) or (batch, m), optional
            Default zero.

        Returns
        -------
        ndarray of shape (n,) or (batch, n)
            Matching the input's batch shape; periodic coordinates wrapped.
        """
        _, _, single = self._check_queries(states, actions)
        pred = self.local_fit(states, actions).prediction
        return pred[0] if single else pred

    def diagnostics(self, states, actions=None) -> LocalFit:
        """Fit diagnostics (residual, condition number, radius) at a batch of queries.

        Same as :meth:`local_fit`; provided for readability at call sites.
        """
        return self.local_fit(states, actions)

    def along(self, dataset: TrajectoryDataset | None = None, *, return_polynomial: bool = False):
        """Local fits at every sample of a dataset.

        Parameters
        ----------
        dataset : TrajectoryDataset, optional
            Default: the fitted dataset. When it is the fitted dataset, the
            Theiler window excludes each sample's own temporal neighbours.
        return_polynomial : bool, default=False
            Also return the fitted polynomials (as :meth:`local_fit`).

        Returns
        -------
        LocalFit
            One row per sample of ``dataset``.
        polynomial : ndarray of shape (N, p, n)
            Only with ``return_polynomial``.
        """
        check_is_fitted(self, "tree_")
        ds = self._fit_dataset if dataset is None else dataset
        if not isinstance(ds, TrajectoryDataset):
            raise ValueError(f"expected a TrajectoryDataset, got {type(ds).__name__}")
        index = np.arange(ds.n_samples) if self.is_fit_dataset(ds) else None
        actions = ds.actions
        if self.discrete_actions_:
            # An episode's last action is never applied (often padding): use the one before.
            last = np.flatnonzero(ds.steps_left() == 0)
            actions = actions.copy()
            actions[last] = actions[last - 1]
        return self.local_fit(
            ds.states, actions, sample_index=index, return_polynomial=return_polynomial
        )

    def fitted_samples(self):
        """The samples the neighbour search indexes, as local fits see them.

        Returns
        -------
        sample_index : ndarray of int of shape (N,)
            Row of the fitted dataset of each indexed sample (those with a
            successor ``evolution_steps`` later), in the order of ``z``.
        z : ndarray of shape (N, d)
            Their scaled, wrapped search coordinates.
        search : GroupedSearch
            The neighbour search over ``z`` (grouped by action value with
            discrete actions); its indices are rows of ``z``.
        """
        check_is_fitted(self, "tree_")
        return np.flatnonzero(self._row_of_sample >= 0), self._z, self._search

    def holdout_errors(self, fit: LocalFit) -> np.ndarray:
        """Errors of the fits along the data in predicting each sample's own successor.

        A fit at a recorded sample excludes the sample's own transition (and
        its Theiler window) from its neighbours, so its prediction of that
        successor is out of sample: a leave-one-out error of the local map.

        Parameters
        ----------
        fit : LocalFit
            :meth:`along` on the fitted dataset (one row per sample).

        Returns
        -------
        ndarray of shape (n_samples_fit_,)
            Per sample with a successor, the distance between the predicted and
            the recorded successor over the RMS distance a sample moves in
            ``evolution_steps`` (state coordinates divided by ``scale_``):
            0 for an exact map, about 1 for a prediction no better than
            "the successor is the sample". NaN where the fit is not finite.

        Raises
        ------
        ValueError
            With ``theiler_window=None`` (each sample is then its own nearest
            neighbour, and the error is in sample), or for a ``fit`` of
            another size.
        """
        check_is_fitted(self, "tree_")
        if self.theiler_window is None:
            raise ValueError(
                "holdout_errors needs theiler_window >= 0: with None each sample is its own "
                "neighbour and predicts its successor in sample"
            )
        rows = np.flatnonzero(self._row_of_sample >= 0)
        if fit.prediction.shape[0] != self._row_of_sample.size:
            raise ValueError(
                f"fit has {fit.prediction.shape[0]} rows; holdout_errors needs the fits "
                f"along the fitted dataset ({self._row_of_sample.size} samples)"
            )
        scale = self.scale_[: self.state_dim_]
        successor = self._states + self._displacement
        miss = self._wrap_diff(fit.prediction[rows] - successor[self._row_of_sample[rows]])
        step = np.sqrt(np.mean(np.sum((self._displacement / scale) ** 2, axis=1)))
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.linalg.norm(miss / scale, axis=1) / step

    def is_fit_dataset(self, ds: TrajectoryDataset) -> bool:
        """Whether ``ds`` holds the same samples as the fitted dataset.

        Then its samples are the fit's own and queries at them exclude
        themselves and their Theiler window (:meth:`along`).

        Parameters
        ----------
        ds : TrajectoryDataset

        Returns
        -------
        bool
            True for the fitted object itself or an equal copy (same states,
            actions, episodes, ``dt`` and periods).
        """
        check_is_fitted(self, "tree_")
        fit = self._fit_dataset
        return ds is fit or (
            ds.states.shape == fit.states.shape
            and ds.dt == fit.dt
            and ds.periods == fit.periods
            and np.array_equal(ds.episode_ids, fit.episode_ids)
            and np.array_equal(ds.states, fit.states)
            and np.array_equal(ds.actions, fit.actions)
        )


_FIELDS = tuple(LocalFit.__dataclass_fields__)
