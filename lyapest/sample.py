"""Lyapunov spectra from recorded data: local maps fed to the one spectrum engine.

:class:`SampleLyapunov` fits :class:`~lyapest.local_maps.LocalLinearMaps` to a
:class:`~lyapest.dataset.TrajectoryDataset` and turns the estimated Jacobians
into exponents with :func:`lyapest.spectrum.accumulate_log_stretch`, exactly as
the model-based path does with exact Jacobians. Three products:

* :meth:`SampleLyapunov.spectra_along`: the truncated spectrum at every
  recorded state over its recorded future (Eckmann–Ruelle / Sano–Sawada);
* :meth:`SampleLyapunov.spectrum`: truncated spectra at arbitrary states by
  iterating the fitted local predictor (a data-driven Algorithm 2, the
  counterpart of :func:`lyapest.model_spectrum`);
* :meth:`SampleLyapunov.global_spectrum`: the long-run spectrum along the
  recorded episodes with a block-bootstrap confidence interval.

References
----------
.. [1] Eckmann, Kamphorst, Ruelle & Ciliberto, Phys. Rev. A 34, 4971 (1986).
.. [2] Sano & Sawada, Phys. Rev. Lett. 55, 1082 (1985).
.. [3] Künsch, "The jackknife and the bootstrap for general stationary
   observations", Ann. Statist. 17, 1217 (1989).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from lyapest.dataset import TrajectoryDataset
from lyapest.evolution_steps import shortest_mean_period
from lyapest.local_maps import PARAM_CHECKS as _MAP_CHECKS
from lyapest.local_maps import LocalFit, LocalLinearMaps, default_n_neighbors
from lyapest.map_choices import auto_order, neighbor_ladder, order_by_holdout
from lyapest.predictors import PREDICTORS, BlendedMaps, LatticeMaps, predictor_spectra
from lyapest.reliability import GLOBAL_LIMITS, Verdict, global_verdict
from lyapest.spectrum import accumulate_log_stretch, to_rate
from lyapest.validation import (
    check_int,
    check_option,
    check_real,
    positive_int,
    validate_params,
)

__all__ = [
    "SampleLyapunov",
    "AlongSpectra",
    "SampleGlobalSpectrum",
    "predictor_spectra",
]

_MAP_PARAMS = (
    "n_neighbors",
    "order",
    "evolution_steps",
    "theiler_window",
    "kernel",
    "ridge",
    "scale",
    "max_condition",
    "thin_condition",
    "on_degenerate",
    "chunk_size",
    "check_coordinates",
    "action_kind",
)

#: Parameter limits, declared once: the local maps' and the spectrum's own
#: (:func:`lyapest.validation.validate_params`).
PARAM_CHECKS = {
    **_MAP_CHECKS,
    "horizon": partial(check_int, low=1),
    "n_bootstrap": partial(check_int, low=1),
    "confidence": partial(check_real, low=0.0, low_inclusive=False),
    "block_length": partial(check_int, low=1, allow_none=True),
    "transient": partial(check_int, low=0),
    "base": partial(check_real, low=1.0, low_inclusive=False, allow_none=True),
    "order": partial(check_option, options=(None, "auto", 1, 2, 3)),
    "checks": partial(check_option, options=("full", "fast")),
    "predictor": partial(check_option, options=PREDICTORS),
    "n_blend": partial(check_int, low=1),
    "lattice_spacing": partial(check_real, low=0.0, low_inclusive=False),
}


def _check_n_neighbors(value, name: str):
    """``n_neighbors``: None, a positive int, or ``"auto"``."""
    if isinstance(value, str):
        return check_option(value, name, options=("auto",))
    return check_int(value, name, low=1, allow_none=True)


PARAM_CHECKS["n_neighbors"] = _check_n_neighbors


@dataclass(frozen=True)
class AlongSpectra:
    """Truncated spectra at the recorded states of a dataset.

    Attributes
    ----------
    spectra : ndarray of shape (N, n)
        Row ``i``: spectrum at sample ``i`` over the next ``horizon`` recorded
        steps, sorted in descending order. Rows where ``valid`` is false are
        zero and are not estimates.
    valid : ndarray of bool of shape (N,)
        True where the episode continues at least ``horizon`` steps after the
        sample (the spectrum exists).
    degenerate : ndarray of bool of shape (N,)
        True where one of the local fits of the window was flagged degenerate.
    horizon : int
        Steps ``T``.
    dt : float
    base : float or None
    """

    spectra: np.ndarray
    valid: np.ndarray
    degenerate: np.ndarray
    horizon: int
    dt: float
    base: float | None

    def compressed(self) -> np.ndarray:
        """Return the spectra of the valid samples only, shape (n_valid, n)."""
        return self.spectra[self.valid]


@dataclass(frozen=True)
class SampleGlobalSpectrum:
    """Long-run spectrum from recorded episodes, with a bootstrap interval.

    Attributes
    ----------
    exponents : ndarray of shape (n,)
        Sorted in descending order (natural log per unit time unless ``base``).
    ci_low, ci_high : ndarray of shape (n,)
        Percentile bootstrap interval at level ``confidence``.
    stderr : ndarray of shape (n,)
        Standard deviation of the bootstrap replicates.
    confidence : float
    per_block : ndarray of shape (n_blocks, n)
        Exponents of each block alone (in frame order, not sorted).
    block_steps : ndarray of shape (n_blocks,)
        Steps accumulated in each block.
    n_steps : int
        Steps accumulated in total.
    n_bootstrap : int
    degenerate_fraction : float
        Fraction of the local fits along the data flagged degenerate.
    dt : float
    base : float or None
    verdict : Verdict
        How far the estimate can be trusted, from the estimator's consistency
        checks (:mod:`lyapest.reliability`): ``"reliable"``, ``"unreliable"``
        with the reasons, or ``"no chaos detected"``. Exponents the data cannot
        determine (singular local maps, e.g. on a recording that repeats
        itself exactly) are NaN, never ``-inf``.
    """

    exponents: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    stderr: np.ndarray
    confidence: float
    per_block: np.ndarray
    block_steps: np.ndarray
    n_steps: int
    n_bootstrap: int
    degenerate_fraction: float
    dt: float
    base: float | None
    verdict: Verdict | None = None


class SampleLyapunov(BaseEstimator):
    """Lyapunov spectra of recorded dynamics, without equations.

    Parameters
    ----------
    n_neighbors : int, "auto" or None, default="auto"
        Neighbours per local fit. ``"auto"`` chooses the count from the data:
        the rule's count (``None``, from the fit dimension:
        :func:`~lyapest.local_maps.default_n_neighbors`), doubled until the
        global ``lambda_1`` at a count and at twice it agree within the
        verdict's ``neighbours`` limit (:data:`~lyapest.reliability.GLOBAL_LIMITS`),
        at most :data:`~lyapest.map_choices.AUTO_NEIGHBORS_MAX` and a tenth of
        the transitions; where no count settles, the one ``lambda_1`` moved
        least from (and the verdict says it did not settle). Where the rule's
        count settles at once (41 of the benchmark zoo's 44 clean series) the
        estimate is the rule's, bit for bit, and the fit costs two global
        spectra more (the second is the verdict's ``neighbours`` check, which
        then costs nothing; its ``evolution`` check chooses its own count the
        same way). Where it does not, the rule's estimate was wrong:
        on the zoo's clean series Hindmarsh–Rose −63 % against its record's
        own exponent, +1.5 % with 160 neighbours; the piecewise-linear jerk
        +46 %, +6.6 % with 80; and with 0.5 % measurement noise the rule's
        neighbourhoods are a few noise widths across and their maps stretch
        the noise (Chen: ``lambda_1`` +909 %, −1 % with 160 neighbours;
        ``docs/validation.md``). The counts tried and their ``lambda_1`` are in
        ``n_neighbors_path_``. ``None``: the rule's count, one fit; what
        spectra at arbitrary states use (landscapes, rewards, comparison
        reports), whose accuracy was measured at it and whose fits are many.
    horizon : int, default=20
        Steps ``T`` of the truncated spectra; a multiple of ``evolution_steps``.
    order : {1, 2, 3, "auto"}, optional
        Polynomial order of the local maps; default :func:`~lyapest.map_choices.auto_order` of the
        number of state and action coordinates (cubic up to 3). Higher orders
        make the linear part the Jacobian at the sample instead of a secant
        over the neighbourhood. On Lorenz (``dt = 0.01``, ``N = 20000``) the
        linear, quadratic and cubic fits give ``lambda_1`` within 8%, 0.3%,
        0.3% and ``lambda_3`` within 37%, 1.7%, 0.15%. ``"auto"`` fits every
        order up to that default and keeps the one whose maps best predict
        each sample's successor with the sample left out
        (:func:`~lyapest.map_choices.choose_order`; the errors are in ``order_path_``): the default
        on clean data, a lower order where measurement noise makes the extra
        coefficients fit the noise. Every order fits the neighbourhoods of
        the default order's count (with ``n_neighbors="auto"``, the count
        the ladder chose for the default order), so the orders differ only
        in the polynomial. It costs one fit per order.
    evolution_steps : int, default=1
        Steps per local map (Sano–Sawada evolution time); the spectra use
        products of ``evolution_steps``-step Jacobians. For a finely sampled
        flow, :func:`lyapest.choose_evolution_steps` picks about a fortieth
        of a mean period (one-step maps put Chen's λ1 43 % low at 200 points
        per period, 5-step maps 3 %).
    theiler_window : int, optional, default=0
        Same-episode samples at most this many steps from a recorded query are
        not its neighbours (0: only the sample itself).
    kernel : str, default="tricube"
    ridge : float, default=0.0
        Tikhonov penalty on the local slopes (rank deficiency is already
        handled by a truncated SVD). Shrinking biases the contracting
        exponents: on Lorenz, ``ridge=1e-12`` moves ``lambda_3`` by 3%.
    scale : "std", None or array_like, default="std"
    max_condition : float, default=1e8
    thin_condition : float, optional
        Directions a neighbourhood spans less than ``1 / thin_condition`` of
        its widest extent enter its fit linearly only (with ``order`` above
        1); see :class:`~lyapest.local_maps.LocalLinearMaps`.
    on_degenerate : {"warn", "raise", "ignore"}, default="warn"
        See :class:`~lyapest.local_maps.LocalLinearMaps`.
    chunk_size : int, default=4096
    check_coordinates : {"raise", "warn", "ignore"}, default="raise"
        Checks at :meth:`fit` for embedded angles (a cosine–sine pair) and
        undeclared periodic coordinates; see
        :class:`~lyapest.local_maps.LocalLinearMaps`.
    action_kind : {"auto", "continuous", "discrete"}, default="auto"
        Discrete actions (``"auto"``: at most 16 distinct recorded values) are
        matched exactly: local maps of the state alone per action value, an
        action Jacobian that is NaN (unidentifiable), and :meth:`spectrum` only
        at recorded action values; ``order`` and ``n_neighbors`` default to
        those of continuous actions. See :class:`~lyapest.local_maps.LocalLinearMaps`.
    base : float, optional
        Logarithm base of the exponents (``None``: natural log; 2: bits).
    n_bootstrap : int, default=1000
        Bootstrap replicates of :meth:`global_spectrum`.
    confidence : float, default=0.95
        Level of the bootstrap interval, in (0, 1).
    block_length : int, optional
        Steps per bootstrap block (blocks never span two episodes). Default:
        about 40 blocks over the data, and at least 10 steps per block.
    transient : int, default=0
        Steps at the start of each episode that :meth:`global_spectrum`
        propagates but does not count (frame alignment).
    random_state : int or numpy.random.Generator, optional
        Seed of the bootstrap.
    checks : {"full", "fast"}, default="full"
        Consistency checks behind :attr:`SampleGlobalSpectrum.verdict`:
        ``"full"`` refits with twice the neighbours and with maps over twice the
        steps (about three times the cost of a fit), ``"fast"`` uses only this
        fit (halves of the data, the flow's zero exponent, degenerate fits).
    predictor : {"local_fit", "blend", "lattice"}, default="local_fit"
        How :meth:`spectrum` predicts at arbitrary states. ``"local_fit"``:
        a local fit at every state and step. ``"blend"``: the local
        polynomials fitted at the recorded samples (each once, when a state
        first needs it), the ``n_blend`` nearest blended
        with inverse-square distance weights, and the exact Jacobian of that
        blend (:class:`~lyapest.predictors.BlendedMaps`): several times faster per
        state at the accuracy of the local fit. ``"lattice"``: the local fits
        at the nodes of a lattice (each once, when a state first needs it),
        interpolated over the simplex around each state
        (:class:`~lyapest.predictors.LatticeMaps`): no neighbour search per state
        and step; on the double pendulum 3-6 times faster than the blend
        once its nodes are fitted, as accurate as the local fit, but slower
        than the blend on a few scattered states, which need nodes of their
        own (``docs/performance.md``).
    n_blend : int, default=8
        Fitted samples blended at each state with ``predictor="blend"``.
    lattice_spacing : float, default=0.5
        With ``predictor="lattice"``: the lattice's spacing, as a fraction of
        the median neighbourhood radius of the local fits.

    Attributes
    ----------
    order_ : int
        The polynomial order used.
    order_path_ : list of (int, float) or None
        ``order="auto"``: each order tried and the median of its held-out
        one-step errors (:meth:`LocalLinearMaps.holdout_errors`). None
        otherwise.
    n_neighbors_path_ : list of (int, float) or None
        ``n_neighbors="auto"``: each neighbour count tried and its global
        ``lambda_1``; the count used is ``maps_.n_neighbors_``. None otherwise.
    maps_ : LocalLinearMaps
        The fitted local maps.
    jacobians_ : ndarray of shape (N, n, n)
        Estimated ``evolution_steps``-step Jacobians at the fitted samples.
    fit_diagnostics_ : LocalFit
        Diagnostics of those fits. With ``on_degenerate="ignore"`` and
        ``predictor="local_fit"`` both are computed on first use
        (:meth:`spectrum` does not need them).
    blend_ : BlendedMaps or None
        The local polynomials at the recorded samples (``predictor="blend"``),
        each fitted when a query first blends it.
    lattice_ : LatticeMaps or None
        The local fits at the lattice's nodes (``predictor="lattice"``), each
        fitted when a query first needs it.
    state_dim_, action_dim_ : int
    dt_ : float

    Examples
    --------
    >>> from lyapest import record, systems
    >>> henon = systems.get("henon")
    >>> ds = record(henon, henon.typical_state, 4999, transient=1000)
    >>> est = SampleLyapunov(random_state=0).fit(ds)
    >>> est.global_spectrum().exponents.round(2)
    array([ 0.42, -1.62])
    """

    #: The parameter limits :meth:`fit` checks (:data:`PARAM_CHECKS`).
    param_checks = PARAM_CHECKS

    def __init__(
        self,
        n_neighbors: int | str | None = "auto",
        horizon: int = 20,
        *,
        order: int | None = None,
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
        base: float | None = None,
        n_bootstrap: int = 1000,
        confidence: float = 0.95,
        block_length: int | None = None,
        transient: int = 0,
        random_state=None,
        checks: str = "full",
        predictor: str = "local_fit",
        n_blend: int = 8,
        lattice_spacing: float = 0.5,
    ) -> None:
        self.n_neighbors = n_neighbors
        self.horizon = horizon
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
        self.base = base
        self.n_bootstrap = n_bootstrap
        self.confidence = confidence
        self.block_length = block_length
        self.transient = transient
        self.random_state = random_state
        self.checks = checks
        self.predictor = predictor
        self.n_blend = n_blend
        self.lattice_spacing = lattice_spacing

    # -- fitting ----------------------------------------------------------------
    def _validate(self) -> None:
        params = self.get_params()
        validate_params(params, self.param_checks)
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence={self.confidence!r} must be in (0, 1)")
        if self.horizon % self.evolution_steps:
            raise ValueError(
                f"horizon={self.horizon} must be a multiple of evolution_steps="
                f"{self.evolution_steps}"
            )

    def fit(self, dataset: TrajectoryDataset, y=None) -> SampleLyapunov:
        """Fit local maps to the dataset and estimate the Jacobians along it.

        Parameters
        ----------
        dataset : TrajectoryDataset
        y : None
            Ignored (scikit-learn convention).

        Returns
        -------
        self
        """
        self._validate()
        params = self.get_params()
        if not isinstance(dataset, TrajectoryDataset):
            raise ValueError(
                f"fit expects a TrajectoryDataset, got {type(dataset).__name__}; build one "
                "with TrajectoryDataset.from_arrays(states, actions, dt=...)"
            )
        n_features = dataset.state_dim + dataset.action_dim
        map_params = {k: params[k] for k in _MAP_PARAMS}
        # Reset on every fit: the verdict reuses the neighbours path's lambda_1.
        self.order_path_ = self.n_neighbors_path_ = None
        # order="auto" starts from the default order (and its neighbour count).
        self.order_ = auto_order(n_features) if self.order in (None, "auto") else self.order
        rung = None  # n_neighbors="auto": the ladder's estimator at the chosen count
        if self.n_neighbors == "auto":
            map_params["n_neighbors"], self.n_neighbors_path_, rung = self._auto_neighbors(dataset)
        chosen = None  # order="auto": the chosen order's maps and fits along the data
        if self.order == "auto":
            k = map_params["n_neighbors"]
            k = default_n_neighbors(n_features, self.order_) if k is None else k
            self.order_, self.order_path_, chosen = order_by_holdout(dataset, map_params, k)
        map_params["order"] = self.order_
        self.state_dim_ = dataset.state_dim
        self.action_dim_ = dataset.action_dim
        self.dt_ = dataset.dt
        self._dataset = dataset
        # The blend and the lattice fit their polynomials when a query first needs them.
        self.blend_ = self.lattice_ = None
        # A choice made from the data has fitted the maps already, and their fits along it.
        if chosen is not None:  # order="auto"
            maps, along = chosen
        elif rung is not None:  # n_neighbors="auto": the ladder's estimator, predictor and all
            maps, along = rung.maps_, rung._along
            self.blend_, self.lattice_ = rung.blend_, rung.lattice_
        else:
            maps, along = LocalLinearMaps(**map_params).fit(dataset), None
        self.maps_ = maps.set_params(on_degenerate=self.on_degenerate)
        if self.predictor == "blend" and self.blend_ is None:
            self.blend_ = BlendedMaps(maps, dataset, self.n_blend)
            along = None  # the blend's one pass gives them with every polynomial
        elif self.predictor == "lattice" and self.lattice_ is None:
            self.lattice_ = LatticeMaps(maps, dataset, self.lattice_spacing)
        # The fits along the data cost as much as the spectra of a landscape and only the
        # along-data products read them: with nothing to report (on_degenerate="ignore")
        # they wait for their first use; otherwise the fit reports degenerate data now.
        self._along = along
        if along is not None:
            maps.report_degenerate(along.degenerate)
        elif self.on_degenerate != "ignore":
            self._along = self._fits_along()
        return self

    def _auto_neighbors(self, dataset: TrajectoryDataset):
        """``n_neighbors="auto"`` (:func:`~lyapest.map_choices.neighbor_ladder`).

        Returns the count, the ladder's path and the estimator fitted at the count
        (None if the ladder fitted none): its maps and fits along the data are
        the ones :meth:`fit` would compute again.
        """
        rungs = {}

        def lambda1(count: int) -> float:
            rungs[count] = self._refit(dataset, n_neighbors=count, checks="fast", n_bootstrap=1)
            return np.nan if rungs[count] is None else rungs[count][1]

        start = default_n_neighbors(dataset.state_dim + dataset.action_dim, self.order_)
        limit = GLOBAL_LIMITS["neighbours"][0]
        count, path = neighbor_ladder(lambda1, start, dataset.n_transitions, limit)
        rung = rungs.get(count)
        return count, path, None if rung is None else rung[0]

    def _fits_along(self) -> LocalFit:
        # With the blend, one pass gives the fits along the data and every polynomial.
        return self.maps_.along(self._dataset) if self.blend_ is None else self.blend_.along_

    @property
    def fit_diagnostics_(self) -> LocalFit:
        """Diagnostics of the local fits at the fitted samples (one row per sample).

        Computed by :meth:`fit`, or on first use when ``on_degenerate="ignore"``.
        """
        check_is_fitted(self, "maps_")
        if self._along is None:
            self._along = self._fits_along()
        return self._along

    @property
    def jacobians_(self) -> np.ndarray:
        """Estimated Jacobians at the fitted samples, shape (N, n, n)."""
        return self.fit_diagnostics_.A

    # -- truncated spectra along recorded data ------------------------------------
    def _jacobians_for(self, dataset) -> tuple[TrajectoryDataset, LocalFit]:
        if dataset is None or self.maps_.is_fit_dataset(dataset):
            return self._dataset, self.fit_diagnostics_
        if not isinstance(dataset, TrajectoryDataset):
            raise ValueError(f"expected a TrajectoryDataset, got {type(dataset).__name__}")
        if (dataset.state_dim, dataset.action_dim) != (self.state_dim_, self.action_dim_):
            raise ValueError(
                f"dataset has state_dim={dataset.state_dim}, action_dim={dataset.action_dim}"
                f" but the estimator was fitted with {self.state_dim_}, {self.action_dim_}"
            )
        if not np.isclose(dataset.dt, self.dt_):
            raise ValueError(f"dataset has dt={dataset.dt} but the fit used dt={self.dt_}")
        return dataset, self.maps_.along(dataset)

    def spectra_along(self, dataset: TrajectoryDataset | None = None) -> AlongSpectra:
        """Truncated spectrum at every recorded state over its recorded future.

        The spectrum at sample ``t`` multiplies the estimated Jacobians at the
        recorded states ``t, t + tau, ..., t + T - tau`` (``tau =
        evolution_steps``) of its own episode.

        Parameters
        ----------
        dataset : TrajectoryDataset, optional
            Default: the fitted dataset (with the Theiler window applied).
            Another dataset (same dimensions and ``dt``) is evaluated with the
            fitted maps.

        Returns
        -------
        AlongSpectra
            States with fewer than ``horizon`` future steps in their episode
            are marked absent (``valid`` false), never NaN.
        """
        check_is_fitted(self, "maps_")
        ds, fit = self._jacobians_for(dataset)
        horizon, tau = self.horizon, self.evolution_steps
        n_maps = horizon // tau
        starts = np.flatnonzero(ds.steps_left() >= horizon)
        spectra = np.zeros((ds.n_samples, ds.state_dim))
        degenerate = np.zeros(ds.n_samples, dtype=bool)
        for lo in range(0, starts.size, self.chunk_size):
            rows = starts[lo : lo + self.chunk_size]
            steps = (fit.A[rows + j * tau] for j in range(n_maps))
            acc = accumulate_log_stretch(steps)
            spectra[rows] = to_rate(acc.total, horizon, ds.dt, self.base)
            degenerate[rows] = np.any(
                [fit.degenerate[rows + j * tau] for j in range(n_maps)], axis=0
            )
        valid = np.zeros(ds.n_samples, dtype=bool)
        valid[starts] = True
        return AlongSpectra(
            spectra=spectra,
            valid=valid,
            degenerate=degenerate,
            horizon=horizon,
            dt=ds.dt,
            base=self.base,
        )

    # -- truncated spectra at arbitrary states --------------------------------------
    def spectrum(
        self, states, action=None, horizon: int | None = None, *, return_diagnostics: bool = False
    ):
        """Truncated spectra at arbitrary states by iterating the local predictor.

        From each state the fitted local map is applied ``horizon /
        evolution_steps`` times at a constant action; the Jacobians of those
        local maps go through the spectrum engine. This is the data-driven
        counterpart of :func:`lyapest.model_spectrum` (the paper's Algorithm 2),
        and :class:`SampleLyapunov`'s side of the estimator protocol
        (:mod:`lyapest.estimator`).

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        action : array_like of shape (m,) or (batch, m), optional
            Held constant over the horizon; default zero. With discrete actions
            it must be a recorded value, and the default is zero only where
            zero is recorded with values on both sides of it (``{-1, 0, 1}``):
            on ``{0, 1, 2}`` (likely indices) or ``{-1, 1}`` it must be given
            (:func:`~lyapest.discrete_actions.default_action`).
        horizon : int, optional
            Steps ``T``; default the estimator's ``horizon``.
        return_diagnostics : bool, default=False
            Also return how the local fits along each predicted path went.

        Returns
        -------
        spectra : ndarray of shape (n,) or (batch, n)
            Sorted in descending order, matching the input's batch shape.
        diagnostics : SpectrumDiagnostics
            Only with ``return_diagnostics``: per state the largest relative
            residual and radius of the local fits along the path, whether any
            was degenerate, and the path itself.
        """
        check_is_fitted(self, "maps_")
        horizon = self.horizon if horizon is None else positive_int(horizon, "horizon")
        return predictor_spectra(
            self._predictor_maps(),
            states,
            action,
            horizon,
            base=self.base,
            chunk_size=self.chunk_size,
            return_diagnostics=return_diagnostics,
        )

    # -- global spectrum ----------------------------------------------------------
    def global_spectrum(self) -> SampleGlobalSpectrum:
        """Long-run spectrum along the fitted episodes, with a bootstrap interval.

        The frame runs along each episode through the estimated
        ``evolution_steps``-step Jacobians (one chain per phase when
        ``evolution_steps > 1``). The accumulated ``log R_ii`` are cut into
        blocks that never span two episodes; resampling blocks with
        replacement (a block bootstrap [3]_) gives the percentile interval.

        Returns
        -------
        SampleGlobalSpectrum

        Notes
        -----
        The interval covers the sampling variability of the finite record, not
        the bias of the local fits; :attr:`SampleGlobalSpectrum.degenerate_fraction`
        and the fit diagnostics show where the data are thin.
        """
        check_is_fitted(self, "maps_")
        ds, fit, tau = self._dataset, self.fit_diagnostics_, self.evolution_steps
        chains = []  # (rows of successive maps) per episode and phase
        for sl in ds.episodes():
            n_usable = sl.stop - sl.start - tau  # samples with a successor tau later
            for phase in range(min(tau, n_usable)):
                rows = np.arange(sl.start + phase, sl.start + n_usable, tau)
                if rows.size > self.transient // tau:
                    chains.append(rows)
        if not chains:
            raise ValueError(
                f"transient={self.transient} leaves no steps to accumulate in any episode"
            )
        block_maps = self._block_maps(sum(c.size for c in chains) * tau, tau)
        skip = self.transient // tau
        sums, counts = [], []
        # Chains of equal length run together as one batch through the engine.
        lengths = np.array([c.size for c in chains])
        for length in np.unique(lengths):
            group = np.stack([chains[i] for i in np.flatnonzero(lengths == length)])
            acc = accumulate_log_stretch(
                (fit.A[group[:, j]] for j in range(length)), keep_running=True
            )
            running = np.concatenate([np.zeros((1, *acc.total.shape)), acc.running])
            edges = np.unique(np.r_[np.arange(skip, length, block_maps), length])
            if edges.size > 2 and edges[-1] - edges[-2] < block_maps // 2:
                edges = np.delete(edges, -2)  # merge a short tail into the last block
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                sums.append(running[hi] - running[lo])  # (chains in group, n)
                counts.append(np.full(group.shape[0], (hi - lo) * tau))
        sums = np.concatenate(sums)
        counts = np.concatenate(counts)
        with np.errstate(invalid="ignore"):
            sums = np.where(np.isfinite(sums), sums, -np.inf)

        exponents = to_rate(sums.sum(0), counts.sum(), ds.dt, self.base)
        # A direction the local maps annihilate (singular fits) has no rate the
        # data determine: NaN, sorted last, rather than a plausible-looking -inf.
        exponents = np.where(np.isfinite(exponents), exponents, np.nan)
        rng = np.random.default_rng(self.random_state)
        draws = rng.integers(0, sums.shape[0], size=(self.n_bootstrap, sums.shape[0]))
        boot = to_rate(
            sums[draws].sum(axis=1), counts[draws].sum(axis=1)[:, None], ds.dt, self.base
        )
        alpha = 0.5 * (1.0 - self.confidence)
        finite = np.isfinite(boot).all(axis=1)
        if finite.any():
            low, high = np.quantile(boot[finite], [alpha, 1.0 - alpha], axis=0)
            stderr = (
                boot[finite].std(axis=0, ddof=1) if finite.sum() > 1 else np.zeros(exponents.shape)
            )
        else:
            low = high = exponents
            stderr = np.zeros(exponents.shape)
        per_block = sums / (counts[:, None] * ds.dt)
        return SampleGlobalSpectrum(
            exponents=exponents,
            ci_low=low,
            ci_high=high,
            stderr=stderr,
            confidence=self.confidence,
            per_block=per_block,
            block_steps=counts,
            n_steps=int(counts.sum()),
            n_bootstrap=self.n_bootstrap,
            degenerate_fraction=float(fit.degenerate.mean()),
            dt=ds.dt,
            base=self.base,
            verdict=self._verdict(exponents, per_block, counts, fit),
        )

    def _verdict(self, exponents, per_block, counts, fit) -> Verdict:
        """The global spectrum's verdict: this fit's checks, and refits' with checks="full"."""
        variants = None
        if self.checks == "full":
            fast = {"checks": "fast", "n_bootstrap": 1}
            tau = 2 * self.evolution_steps
            twice = min(2 * self.maps_.n_neighbors_, self._dataset.n_samples - 1)
            # n_neighbors="auto" measured lambda_1 at twice its count already.
            known = dict(self.n_neighbors_path_ or ())
            variants = {
                "neighbours": (
                    partial(known.get, twice)
                    if twice in known
                    else partial(self._refit_lambda1, self._dataset, n_neighbors=twice, **fast)
                ),
                "evolution": partial(
                    self._refit_lambda1,
                    self._dataset,
                    evolution_steps=tau,
                    horizon=tau * -(-self.horizon // tau),
                    **fast,
                ),
            }
        ds = self._dataset
        try:
            period = shortest_mean_period(ds) * ds.dt  # time units
        except ValueError:  # no episode long enough to measure one: the largest |lambda_i| only
            rate_scale = None
        else:  # one e-fold per period, in the exponents' unit
            rate_scale = 1.0 / (period * (np.log(self.base) if self.base else 1.0))
        return global_verdict(
            exponents, per_block, counts, fit, ds.states, variants, rate_scale=rate_scale
        )

    def _predictor_maps(self):
        """What :meth:`spectrum` iterates: the blend, the lattice or the local maps."""
        if self.blend_ is not None:
            return self.blend_
        return self.maps_ if self.lattice_ is None else self.lattice_

    def _refit_lambda1(self, dataset: TrajectoryDataset, **changes) -> float:
        """``lambda_1`` of a copy of this estimator with ``changes``, fitted to ``dataset``."""
        refit = self._refit(dataset, **changes)
        return np.nan if refit is None else refit[1]

    def _refit(self, dataset: TrajectoryDataset, **changes):
        """A copy of this estimator with ``changes``, fitted to ``dataset``, and its ``lambda_1``.

        None where the variant does not fit these data (too few samples).
        """
        from sklearn.base import clone

        # The refits keep this fit's order (and with order="auto" its neighbour
        # count, the default order's): the checks vary one choice at a time. With
        # n_neighbors="auto" the maps over twice the steps choose their own count,
        # as a fit with that step would: noise shrinks the maps by an amount that
        # depends on the step, and the check is to see it (docs/validation.md).
        fixed = {"order": self.order_}
        if self.order == "auto" and "n_neighbors" not in changes:
            fixed["n_neighbors"] = self.maps_.n_neighbors_
        est = clone(self).set_params(on_degenerate="ignore", **{**fixed, **changes})
        try:
            return est, float(est.fit(dataset).global_spectrum().exponents[0])
        except ValueError:  # the variant does not fit these data (too few samples)
            return None

    def _block_maps(self, total_steps: int, tau: int) -> int:
        if self.block_length is not None:
            return max(1, self.block_length // tau)
        return max(1, max(10, total_steps // 40) // tau)
