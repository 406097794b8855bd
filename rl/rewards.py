r"""Rewards for the swing-up tasks, computed for a batch of states at once.

Every reward is a callable object ``reward(states, actions=None)`` that takes
the states reached after a step, shape (batch, n) (or one state, shape (n,)),
and the normalised actions that led there, shape (batch, m) in [-1, 1], and
returns one reward per state, shape (batch,) (a scalar for one state). The
environments give ``r_t = R(s_{t+1}, a_t)``: the reward of the state an
action leads to, so the very first action of an episode is rewarded too.

=============  ===============================================================
name           reward
=============  ===============================================================
``quadratic``  ``-(d² + 0.1 Σ v² + 0.001 Σ a²)``: ``d`` the wrapped distance of
               the angles to upright (:func:`upright_error`, rad), ``v`` the
               velocities (the ``*_dot`` coordinates, rad/s or m/s), ``a`` the
               normalised actions. Maximal (0) upright at rest. The weights
               are gymnasium Pendulum's; the cart position is not penalised
               (the track bounds it).
``sparse``     ``1`` where ``d < 0.2`` rad (about 11°), else ``0``.
``suple``      Sum of the positive truncated Lyapunov exponents at the state
               (nat/s), :func:`lyapest.suple`, over a horizon of 0.4 s
               (pendulum, cart-pole) or 2 s (double pendulum) at zero action,
               as in the paper [1]_.
``maxle``      The largest truncated exponent clipped at zero,
               :func:`lyapest.max_le`, same horizon.
=============  ===============================================================

Where the Lyapunov rewards come from (``source``):

``"model"``
    :func:`lyapest.model_spectrum` with the system's exact tangent map, on a
    grid cached on disk and interpolated (:mod:`rl.landscape_cache`).
``"dataset"``
    :class:`lyapest.SampleLyapunov` fitted on a recorded dataset (a
    :class:`lyapest.TrajectoryDataset` or its ``.npz``/``.csv`` file, recorded
    with the control step), its spectra on the same kind of cached grid: no
    equations are used.
``"online"``
    :class:`~rl.lyapunov_rewards.OnlineLandscapeReward`: the same estimator refitted on the
    agent's own transitions as training goes (the paper's Algorithm 1 from
    data). The reward object holds the latest ``"dataset"`` landscape and
    :meth:`~rl.lyapunov_rewards.OnlineLandscapeReward.refit` replaces it; the training loop
    (:class:`rl.online.OnlineRefit`) calls it every K steps on the replay
    buffer and relabels the stored rewards. Zero until the first fit.

References
----------
.. [1] P. Nguyen, D. Polani, S. Tiomkin, "SuPLE: Robot Learning with Lyapunov
   Rewards", ICRA 2025, arXiv:2411.13613.

Examples
--------
>>> import numpy as np
>>> from lyapest import systems
>>> pend = systems.get("pendulum", dt=0.1, substeps=10)
>>> reward = make_reward("quadratic", pend)
>>> reward(np.array([[np.pi, 1.0], [0.0, 0.0]])).round(3)   # upright spinning, rest
array([-0.1 , -9.87])
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from lyapest.systems.base import System
from lyapest.validation import as_actions, as_states, check_real

__all__ = [
    "REWARDS",
    "TASK_REWARDS",
    "LYAPUNOV_REWARDS",
    "SOURCES",
    "Reward",
    "QuadraticReward",
    "SparseReward",
    "upright_error",
    "make_reward",
]

#: Names accepted by :func:`make_reward`.
#: Rewards an environment computes in closed form from the state.
TASK_REWARDS: tuple[str, ...] = ("quadratic", "sparse")
#: Rewards read from a landscape of truncated spectra.
LYAPUNOV_REWARDS: tuple[str, ...] = ("suple", "maxle")
REWARDS: tuple[str, ...] = TASK_REWARDS + LYAPUNOV_REWARDS

#: Sources of the Lyapunov rewards.
SOURCES: tuple[str, ...] = ("model", "dataset", "online")


def upright_error(system: System, states) -> np.ndarray:
    """Wrapped Euclidean distance of the angles to upright, in rad.

    Only the periodic coordinates count: the target is the links' orientation
    (for the cart-pole, the pole's; the cart may stand anywhere on its track).

    Parameters
    ----------
    system : System
        Must have an ``upright`` state.
    states : array_like of shape (n,) or (batch, n)

    Returns
    -------
    ndarray of shape () or (batch,)
        In ``[0, pi * sqrt(n_angles)]``.
    """
    upright = system.upright
    if upright is None:
        raise ValueError(f"{system.name} has no upright state to measure a distance to")
    x, single = as_states(states, system.state_dim)
    mask = system.periodic_mask
    diff = system.wrap(x - upright)[:, mask]
    dist = np.sqrt(np.einsum("bi,bi->b", diff, diff))
    return dist[0] if single else dist


class Reward(ABC):
    """A reward ``R(s', a)`` evaluated for a batch of states.

    Parameters
    ----------
    system : System
        The system whose states are rewarded.
    """

    #: Registered name (:data:`REWARDS`).
    name: ClassVar[str] = "reward"

    def __init__(self, system: System) -> None:
        self.system = system

    def __call__(self, states, actions=None) -> np.ndarray:
        """Rewards at a batch of states.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
            States reached after the step.
        actions : array_like of shape (m,) or (batch, m), optional
            Normalised actions in [-1, 1] that led there; default zero.

        Returns
        -------
        ndarray of shape () or (batch,)
        """
        x, single = as_states(states, self.system.state_dim)
        a = as_actions(actions, x.shape[0], self.system.action_dim, "actions")
        r = self._evaluate(x, a)
        return r[0] if single else r

    @abstractmethod
    def _evaluate(self, x: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Rewards for validated states (batch, n) and actions (batch, m)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(system={self.system.name!r})"


class QuadraticReward(Reward):
    """Negative quadratic cost to upright: ``-(d² + w_v Σ v² + w_a Σ a²)``.

    Parameters
    ----------
    system : System
    velocity_weight : float, default=0.1
        Weight of the squared velocities.
    action_weight : float, default=0.001
        Weight of the squared normalised actions.
    velocities : sequence of str, optional
        The velocity coordinates that are weighted; default every coordinate
        named ``*_dot`` (the authors' cart-pole weighs only ``theta_dot``).
    """

    name = "quadratic"

    def __init__(
        self,
        system: System,
        velocity_weight: float = 0.1,
        action_weight: float = 0.001,
        velocities: Sequence[str] | None = None,
    ) -> None:
        super().__init__(system)
        self.velocity_weight = check_real(velocity_weight, "velocity_weight", 0)
        self.action_weight = check_real(action_weight, "action_weight", 0)
        upright_error(system, np.zeros(system.state_dim))  # fails early without an upright
        names = system.state_names
        if velocities is None:
            self._velocity = np.array([n.endswith("_dot") for n in names])
        else:
            unknown = sorted(set(velocities) - set(names))
            if unknown:
                raise ValueError(
                    f"velocities={list(velocities)!r}: {', '.join(unknown)} not coordinates "
                    f"of {system.name} ({', '.join(names)})"
                )
            self._velocity = np.array([n in velocities for n in names])

    def _evaluate(self, x, a):
        d = upright_error(self.system, x)
        v = x[:, self._velocity]
        return -(
            d * d
            + self.velocity_weight * np.einsum("bi,bi->b", v, v)
            + self.action_weight * np.einsum("bi,bi->b", a, a)
        )


class SparseReward(Reward):
    """``1`` near upright, else ``0``.

    Two forms: within ``tolerance`` of upright (:func:`upright_error`), or,
    with ``cosines``, where ``Σ_k cos(c_k · (s - upright)) >= K - margin``
    for ``K`` rows ``c_k`` (the authors' form: for one link ``cos d >= 0.999``,
    i.e. ``d <= 0.0447`` rad).

    Parameters
    ----------
    system : System
    tolerance : float, default=0.2
        Radius in rad of the rewarded region around upright.
    cosines : array_like of shape (K, n), optional
        Rows of the angle combinations whose cosines are summed (offsets from
        upright, wrapped).
    margin : float, default=0.001
        With ``cosines``: how far below ``K`` the sum may fall.
    """

    name = "sparse"

    def __init__(
        self, system: System, tolerance: float = 0.2, cosines=None, margin: float = 0.001
    ) -> None:
        super().__init__(system)
        tol = float(tolerance)
        if not (math.isfinite(tol) and 0 < tol < np.pi):
            raise ValueError(f"tolerance={tolerance!r} must be in (0, pi) rad")
        self.tolerance = tol
        upright_error(system, np.zeros(system.state_dim))
        self.cosines = None
        if cosines is not None:
            rows = np.atleast_2d(np.asarray(cosines, dtype=float))
            if rows.shape[1] != system.state_dim:
                raise ValueError(
                    f"cosines has {rows.shape[1]} columns; {system.name} has "
                    f"{system.state_dim} state coordinates"
                )
            self.cosines = rows
        self.margin = check_real(margin, "margin", 0)

    def _evaluate(self, x, a):
        if self.cosines is None:
            return (upright_error(self.system, x) < self.tolerance).astype(float)
        offset = self.system.wrap(x - self.system.upright)
        total = np.cos(offset @ self.cosines.T).sum(axis=1)
        return (total >= len(self.cosines) - self.margin).astype(float)


def make_reward(name: str, system: System, *, source: str | None = None, **options) -> Reward:
    """Build a reward by name.

    Parameters
    ----------
    name : {"quadratic", "sparse", "suple", "maxle"}
    system : System
    source : {"model", "dataset", "online"}, optional
        Only for ``"suple"`` and ``"maxle"``; default ``"model"``.
    **options
        Passed to the reward's class: ``velocity_weight``, ``action_weight``
        (quadratic), ``tolerance`` (sparse), or the keywords of
        :meth:`~rl.lyapunov_rewards.LandscapeReward.from_model` / ``from_dataset``
        (which needs ``dataset``) / :class:`~rl.lyapunov_rewards.OnlineLandscapeReward`.

    Returns
    -------
    Reward

    Raises
    ------
    ValueError
        For an unknown name or source (the message lists the valid ones), a
        source given to a reward that has none, or a bad option.
    """
    from rl.lyapunov_rewards import LandscapeReward, OnlineLandscapeReward

    key = str(name).strip().lower()
    if key not in REWARDS:
        raise ValueError(f"unknown reward {name!r}; valid rewards: {', '.join(REWARDS)}")
    if key in TASK_REWARDS:
        if source is not None:
            raise ValueError(
                f"source={source!r} applies only to the Lyapunov rewards (suple, maxle), "
                f"not to {key!r}"
            )
        cls = QuadraticReward if key == "quadratic" else SparseReward
        return _build(cls, key, system, **options)
    source = "model" if source is None else str(source).strip().lower()
    if source not in SOURCES:
        raise ValueError(f"unknown source {source!r}; valid sources: {', '.join(SOURCES)}")
    if source == "online":
        return _build(OnlineLandscapeReward, key, system, key, **options)
    if source == "dataset":
        if options.get("dataset") is None:
            raise ValueError(
                "source='dataset' needs dataset=PATH (a .npz or .csv TrajectoryDataset "
                "recorded with the control step) or a TrajectoryDataset"
            )
        return _build(LandscapeReward.from_dataset, key, system, kind=key, **options)
    return _build(LandscapeReward.from_model, key, system, key, **options)


def _build(factory, key: str, *args, **options):
    """Call ``factory`` after checking that it takes ``options``, naming a bad one."""
    try:
        inspect.signature(factory).bind(*args, **options)
    except TypeError as exc:
        raise ValueError(f"bad option for reward {key!r}: {exc}") from None
    return factory(*args, **options)
