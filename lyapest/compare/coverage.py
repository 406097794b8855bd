"""Where a dataset has data: coverage in state space and in physical terms.

:class:`Coverage` is the k-nearest-neighbour density test behind the
"covered" states of a report; :func:`energy_ratio`, :func:`distance_to_upright`
and :func:`coverage_summary` say in physical terms which part of a robot's
state space a dataset reaches (definitions in :mod:`lyapest.compare`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from lyapest import systems as _systems
from lyapest.conventions import wrap_periodic
from lyapest.dataset import TrajectoryDataset
from lyapest.neighbours import to_box
from lyapest.systems.base import System

__all__ = [
    "is_robot",
    "robot_names",
    "Coverage",
    "coverage_summary",
    "energy_ratio",
    "distance_to_upright",
]


def is_robot(system: System) -> bool:
    """Whether ``system`` is a robot: an upright state and an energy (reports then use both)."""
    return system.upright is not None and system.has_energy


def robot_names() -> tuple[str, ...]:
    """The registered robots, simplest first (fewest coordinates, then by name)."""
    found = [_systems.get(name) for name in _systems.available()]
    return tuple(s.name for s in sorted(found, key=lambda s: (s.state_dim, s.name)) if is_robot(s))


def energy_ratio(system: System, states) -> np.ndarray:
    """Energy relative to the upright state's, ``E(s) / E(upright)``, shape (batch,).

    0 at rest, 1 on the upright state's energy level (the pendulum's
    separatrix); above 1 the system can go over the top.
    """
    states = np.atleast_2d(np.asarray(states, dtype=float))
    up = float(np.asarray(system.energy(system.upright[None])).ravel()[0])
    return np.asarray(system.energy(states), dtype=float).ravel() / up


def distance_to_upright(system: System, states, dims: Sequence[int] | None = None) -> np.ndarray:
    """Largest wrapped angle error from upright, ``max_i |wrap(s_i - up_i)|``, in rad.

    Parameters
    ----------
    system : System
    states : array_like of shape (batch, n)
    dims : sequence of int, optional
        Only these coordinates (the periodic ones among them); default all
        angles.

    Returns
    -------
    ndarray of shape (batch,)
        Zero where no angle is considered.
    """
    states = np.atleast_2d(np.asarray(states, dtype=float))
    angles = [
        i for i, p in enumerate(system.periods) if p is not None and (dims is None or i in dims)
    ]
    if not angles:
        return np.zeros(states.shape[0])
    diff = wrap_periodic(states - system.upright, system.periods)
    return np.abs(diff[:, angles]).max(axis=1)


def coverage_summary(system: System | str, dataset: TrajectoryDataset) -> dict[str, Any]:
    """Which part of the state space a dataset reaches, in physical terms.

    Parameters
    ----------
    system : System or str
    dataset : TrajectoryDataset

    Returns
    -------
    dict
        ``ranges``: 1% and 99% quantiles of every coordinate; for a robot
        (:func:`is_robot`) also ``energy_ratio`` quantiles (50, 90, 99, 100%)
        of ``E / E(upright)``; ``fraction_above_upright_energy`` (``E >= 0.9
        E(upright)``); ``distance_to_upright`` quantiles (0, 1, 50%) in rad;
        ``fraction_near_upright`` (every angle within the system's
        ``facts.upright_tolerance``). Those are ``None`` for other systems.
    """
    system = _systems.get(system) if isinstance(system, str) else system
    states = dataset.states
    ranges = {
        name: [float(v) for v in np.quantile(states[:, i], [0.01, 0.99])]
        for i, name in enumerate(dataset.state_names)
    }
    if not is_robot(system):
        return {
            "energy_ratio": None,
            "fraction_above_upright_energy": None,
            "distance_to_upright": None,
            "upright_tolerance": None,
            "fraction_near_upright": None,
            "ranges": ranges,
        }
    e = energy_ratio(system, states)
    d = distance_to_upright(system, states)
    tol = system.facts.upright_tolerance
    q = np.quantile(e, [0.5, 0.9, 0.99, 1.0])
    dq = np.quantile(d, [0.0, 0.01, 0.5])
    return {
        "energy_ratio": {"p50": q[0], "p90": q[1], "p99": q[2], "max": q[3]},
        "fraction_above_upright_energy": float(np.mean(e >= 0.9)),
        "distance_to_upright": {"min": dq[0], "p1": dq[1], "p50": dq[2]},
        "upright_tolerance": tol,
        "fraction_near_upright": None if tol is None else float(np.mean(d <= tol)),
        "ranges": ranges,
    }


class Coverage:
    """Where a dataset has data: a k-nearest-neighbour density test in state space.

    Parameters
    ----------
    dataset : TrajectoryDataset
        The training data.
    n_neighbors : int
        ``k``: a state is covered when its ``k``-th nearest recorded state is
        within :attr:`radius`.
    quantile : float, default=0.95
        :attr:`radius` is this quantile of the recorded states' own ``k``-NN
        distances (each state's nearest neighbour being itself excluded).
    max_reference : int, default=20000
        Recorded states used for the quantile (a seeded subsample beyond it).

    Attributes
    ----------
    scale : ndarray of shape (n,)
        Per-coordinate standard deviation of the training states.
    radius : float
        Coverage radius in scaled units.
    """

    def __init__(
        self,
        dataset: TrajectoryDataset,
        n_neighbors: int,
        quantile: float = 0.95,
        max_reference: int = 20_000,
    ) -> None:
        if not 0.0 < quantile <= 1.0:
            raise ValueError(f"quantile={quantile!r} must be in (0, 1]")
        states = dataset.states
        self.k = int(min(n_neighbors, states.shape[0] - 1))
        if self.k < 1:
            raise ValueError("coverage needs at least two recorded states")
        self.quantile = float(quantile)
        scale = states.std(axis=0)
        self.scale = np.where(scale > 0, scale, 1.0)
        self._periods = dataset.period_array
        self._box = self._periods / self.scale
        self._periodic = self._box > 0
        self._tree = cKDTree(
            self._scaled(states), boxsize=self._box if self._periodic.any() else None
        )
        rng = np.random.default_rng(0)
        ref = states
        if ref.shape[0] > max_reference:
            ref = ref[rng.choice(ref.shape[0], max_reference, replace=False)]
        # k + 1: the nearest recorded state of a recorded state is itself.
        dist, _ = self._tree.query(self._scaled(ref), k=[self.k + 1])
        self.radius = float(np.quantile(dist[:, 0], quantile))

    def _scaled(self, states: np.ndarray) -> np.ndarray:
        return to_box(np.array(states, dtype=float), self.scale, self._box)

    def ratio(self, states) -> np.ndarray:
        """``k``-NN distance over :attr:`radius` (covered where ``<= 1``), shape (batch,)."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        dist, _ = self._tree.query(self._scaled(states), k=[self.k])
        return dist[:, 0] / self.radius

    def covered(self, states) -> np.ndarray:
        """Whether each state is covered, shape (batch,)."""
        return self.ratio(states) <= 1.0

    def largest_ratio(self, path: np.ndarray) -> np.ndarray:
        """Largest :meth:`ratio` along each path, shape ``path.shape[:-2]``.

        Parameters
        ----------
        path : ndarray of shape (..., n_steps, n)
            E.g. :attr:`lyapest.estimator.SpectrumDiagnostics.path`: above 1
            the predicted path has left the data.
        """
        path = np.asarray(path, dtype=float)
        ratios = self.ratio(path.reshape(-1, path.shape[-1]))
        return ratios.reshape(path.shape[:-1]).max(axis=-1)
