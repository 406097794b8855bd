r"""The estimator protocol: anything that gives truncated spectra at states.

Landscapes (:func:`lyapest.landscape.compute_landscape`), comparison reports
(:mod:`lyapest.compare`), the command line and the RL rewards take an
*estimator* rather than a system or a dataset, so that a new way of getting
spectra reaches all of them by implementing two methods:

``fit(dataset)``
    Learn what is needed from a :class:`~lyapest.dataset.TrajectoryDataset`
    (or check it, or accept ``None`` when nothing is learned); returns
    ``self``.
``spectrum(states, action=None, horizon=None, *, return_diagnostics=False)``
    Truncated spectra at a batch of states, shape (batch, n), over
    ``horizon`` steps at a constant action; with ``return_diagnostics`` also a
    :class:`SpectrumDiagnostics`.

and the attribute ``base`` (the logarithm base of the exponents, ``None`` for
natural log), which fixes their unit.

Two implementations ship with lyapest: :class:`ModelEstimator`, the exact
spectra of a system's equations (:func:`lyapest.model_spectrum`), and
:class:`lyapest.SampleLyapunov`, spectra from recorded data alone.

Examples
--------
>>> import numpy as np
>>> from lyapest import systems
>>> est = ModelEstimator(systems.get("pendulum")).fit()
>>> isinstance(est, SpectrumEstimator)
True
>>> lam = est.spectrum([[np.pi, 0.0]], horizon=40)
>>> bool(lam[0, 0] > 0)   # upright is unstable
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from typing import Protocol, runtime_checkable

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from lyapest.dataset import TrajectoryDataset, check_matches
from lyapest.grid import default_horizon
from lyapest.model import model_spectrum
from lyapest.systems.base import System
from lyapest.validation import check_int, log_base, validate_params

__all__ = [
    "SpectrumEstimator",
    "SpectrumDiagnostics",
    "ModelEstimator",
    "as_estimator",
]


@dataclass(frozen=True)
class SpectrumDiagnostics:
    """How the truncated spectra at a batch of states were obtained.

    Attributes
    ----------
    degenerate : ndarray of bool of shape (batch,)
        Whether any Jacobian along the horizon came from a degenerate local
        fit (always false for the model).
    relative_residual : ndarray of shape (batch,)
        Largest relative residual of the local fits along the horizon (0 for
        the model, whose Jacobians are exact).
    radius : ndarray of shape (batch,)
        Largest neighbourhood radius of those fits, in the estimator's scaled
        units (0 for the model).
    path : ndarray of shape (batch, n_maps, n) or None
        The states at which the ``n_maps`` Jacobians were taken (the start
        state first), so that a caller can test them against the data, e.g.
        with :class:`lyapest.compare.Coverage`; ``None`` where the estimator
        does not record it (the model).
    """

    degenerate: np.ndarray
    relative_residual: np.ndarray
    radius: np.ndarray
    path: np.ndarray | None = None

    @classmethod
    def exact(cls, batch: int) -> SpectrumDiagnostics:
        """Diagnostics of exact Jacobians: nothing degenerate, no residual."""
        return cls(np.zeros(batch, dtype=bool), np.zeros(batch), np.zeros(batch))

    @classmethod
    def concatenate(cls, parts: Sequence[SpectrumDiagnostics]) -> SpectrumDiagnostics:
        """Join the diagnostics of consecutive batches along the batch axis."""
        paths = [p.path for p in parts]
        return cls(
            np.concatenate([p.degenerate for p in parts]),
            np.concatenate([p.relative_residual for p in parts]),
            np.concatenate([p.radius for p in parts]),
            None if any(p is None for p in paths) else np.concatenate(paths),
        )

    def reshape(self, shape: tuple[int, ...]) -> SpectrumDiagnostics:
        """The same diagnostics with the batch axis reshaped to ``shape`` (e.g. a grid's)."""
        path = None if self.path is None else self.path.reshape(*shape, *self.path.shape[1:])
        return SpectrumDiagnostics(
            self.degenerate.reshape(shape),
            self.relative_residual.reshape(shape),
            self.radius.reshape(shape),
            path,
        )


@runtime_checkable
class SpectrumEstimator(Protocol):
    """What landscapes, reports, the CLI and the rewards need of an estimator.

    Attributes
    ----------
    base : float or None
        Logarithm base of the exponents (``None``: natural log; 2: bits).
    """

    base: float | None

    def fit(self, dataset: TrajectoryDataset | None = None) -> SpectrumEstimator:
        """Learn from (or check) a recorded dataset; return ``self``."""
        ...

    def spectrum(
        self, states, action=None, horizon: int | None = None, *, return_diagnostics: bool = False
    ):
        """Truncated spectra at states, shape (batch, n) (and a :class:`SpectrumDiagnostics`)."""
        ...


class ModelEstimator(BaseEstimator):
    """The exact truncated spectra of a system's equations, as an estimator.

    :meth:`spectrum` is :func:`lyapest.model_spectrum`: the system's exact
    tangent maps over the horizon through the one spectrum engine. There is
    nothing to learn; :meth:`fit` only checks that a dataset, if given, is a
    recording of this system.

    Parameters
    ----------
    system : System
    horizon : int, optional
        Default steps of :meth:`spectrum`; ``None``: the system's default
        (:func:`lyapest.grid.default_horizon`).
    base : float, optional
        Logarithm base (``None``: natural log per unit time; 2: bits).
    chunk_size : int, optional
        States per call of the engine; ``None``: the whole batch at once (the
        landscape builder already cuts grids into chunks).

    Attributes
    ----------
    state_dim_, action_dim_ : int
    dt_ : float
    """

    #: Parameter limits, declared once (:func:`lyapest.validation.validate_params`).
    PARAM_CHECKS = {
        "horizon": partial(check_int, low=1, allow_none=True),
        "chunk_size": partial(check_int, low=1, allow_none=True),
        "base": log_base,
    }

    def __init__(
        self,
        system: System,
        horizon: int | None = None,
        *,
        base: float | None = None,
        chunk_size: int | None = None,
    ) -> None:
        self.system = system
        self.horizon = horizon
        self.base = base
        self.chunk_size = chunk_size

    def fit(self, dataset: TrajectoryDataset | None = None, y=None) -> ModelEstimator:
        """Check the parameters and, if given, that ``dataset`` matches the system.

        Parameters
        ----------
        dataset : TrajectoryDataset, optional
        y : None
            Ignored (scikit-learn convention).

        Returns
        -------
        self

        Raises
        ------
        ValueError
            If ``system`` is not a System, or the dataset's dimensions, ``dt``
            or periodic coordinates differ from it.
        """
        if not isinstance(self.system, System):
            raise ValueError(
                f"system={self.system!r} must be a System, e.g. lyapest.systems.get('pendulum')"
            )
        validate_params(self.get_params(), self.PARAM_CHECKS)
        if dataset is not None:
            check_matches(self.system, dataset)
        self.state_dim_ = self.system.state_dim
        self.action_dim_ = self.system.action_dim
        self.dt_ = float(self.system.dt)
        return self

    def spectrum(
        self, states, action=None, horizon: int | None = None, *, return_diagnostics: bool = False
    ):
        """Exact truncated spectra at states (the paper's Algorithm 2).

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        action : array_like of shape (m,) or (batch, m), optional
            Held constant over the horizon; default zero.
        horizon : int, optional
            Steps; default the estimator's ``horizon``.
        return_diagnostics : bool, default=False
            Also return :meth:`SpectrumDiagnostics.exact`.

        Returns
        -------
        spectra : ndarray of shape (n,) or (batch, n)
            Sorted in descending order, matching the input's batch shape.
        diagnostics : SpectrumDiagnostics
            Only with ``return_diagnostics``.
        """
        check_is_fitted(self, "dt_")
        if horizon is None:
            horizon = default_horizon(self.system) if self.horizon is None else self.horizon
        batch = max(1, np.asarray(states).size // max(self.state_dim_, 1))
        out = model_spectrum(
            self.system,
            states,
            horizon,
            action=action,
            base=self.base,
            chunk_size=self.chunk_size or batch,
        )
        if return_diagnostics:
            return out, SpectrumDiagnostics.exact(out.shape[0] if out.ndim == 2 else 1)
        return out


def as_estimator(
    system: System, spectra: SpectrumEstimator | None = None, *, base: float | None = None
) -> SpectrumEstimator:
    """The fitted estimator behind a landscape or a reward: ``spectra``, or the model.

    Parameters
    ----------
    system : System
        Gives ``dt``, which a fitted estimator must share.
    spectra : SpectrumEstimator, optional
        A fitted estimator; default ``ModelEstimator(system, base=base).fit()``.
    base : float, optional
        Logarithm base of the model's exponents; an estimator brings its own.

    Returns
    -------
    SpectrumEstimator

    Raises
    ------
    ValueError
        If ``spectra`` is not an estimator, is given with ``base``, or was fitted
        with another ``dt``; or ``base`` is not a valid logarithm base.
    """
    if spectra is None:
        if base is not None:
            base = log_base(float(base))
        return ModelEstimator(system, base=base).fit()
    if not isinstance(spectra, SpectrumEstimator):
        raise ValueError(
            f"spectra={type(spectra).__name__} is not an estimator: give a fitted object "
            "with fit(dataset), spectrum(states, action, horizon) and base, such as "
            "lyapest.SampleLyapunov(...).fit(dataset)"
        )
    if base is not None:
        raise ValueError(
            f"base={base!r} applies to the model only; the estimator's own base "
            f"({spectra.base!r}) sets the units of spectra={type(spectra).__name__}"
        )
    dt = getattr(spectra, "dt_", None)
    if dt is not None and not math.isclose(dt, system.dt, rel_tol=1e-9):
        raise ValueError(
            f"spectra={type(spectra).__name__} was fitted with dt={dt:g} but {system.name} "
            f"steps dt={system.dt:g}; build the system with dt={dt:g}"
        )
    return spectra
