"""The protocol every system follows: a flow or a map, with exact Jacobians.

A system is a frozen dataclass of its parameters. It describes

* ``state_dim``, ``action_dim``, ``state_names``, ``periods`` (the period of each
  periodic coordinate, ``None`` for the others) and ``dt``, the control step;
* its equations, in one of two ways:

  - ``vector_field(x, u)`` and ``jacobian(x, u)`` (plus ``action_jacobian`` when
    it has actions): enough for a user-defined system;
  - or ``dynamics(x, u, with_jacobians)``, returning all three at once, so that
    mechanical systems compute their shared intermediates (mass matrix,
    trigonometric terms) once.

From these the base classes build the control-step map :meth:`System.step` and
its exact tangent :meth:`System.step_with_tangent`: RK4 with ``substeps`` inner
steps for a :class:`FlowSystem`, the map itself for a :class:`MapSystem`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from lyapest._validation import as_actions, as_states
from lyapest.integrate import rk4_step

__all__ = ["System", "FlowSystem", "MapSystem"]


@dataclass(frozen=True, eq=False)
class System:
    """Base class of controlled dynamical systems ``s_{t+1} = f(s_t, a_t)``.

    Subclasses set the class attributes below (or override the properties for
    systems whose size depends on a parameter) and write their equations.
    """

    name: ClassVar[str] = "system"
    is_flow: ClassVar[bool] = True
    state_names: ClassVar[tuple[str, ...]] = ()
    action_names: ClassVar[tuple[str, ...]] = ()
    #: Period of each state coordinate, ``None`` where it is not periodic.
    state_periods: ClassVar[tuple[float | None, ...] | None] = None
    #: Parameters that must be positive (masses, lengths, inertias); ``dt`` always is.
    positive_params: ClassVar[tuple[str, ...]] = ()

    dt: float = 1.0

    def __post_init__(self) -> None:
        # Checked once at construction: a zero mass or a negative dt would
        # otherwise surface as division warnings, NaN exponents or time running
        # backwards deep inside a computation.
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, numbers.Real) and not math.isfinite(value):
                raise ValueError(
                    f"{type(self).__name__}: {f.name}={value!r} must be a finite number"
                )
        for name in ("dt", *self.positive_params):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or value <= 0:
                raise ValueError(
                    f"{type(self).__name__}: {name}={value!r} must be a positive number; "
                    f"give {name} > 0"
                )

    # -- description -------------------------------------------------------
    @property
    def state_dim(self) -> int:
        """Number of state coordinates ``n``."""
        return len(self.state_names)

    @property
    def action_dim(self) -> int:
        """Number of action coordinates ``m`` (0 for autonomous systems)."""
        return len(self.action_names)

    @property
    def periods(self) -> tuple[float | None, ...]:
        """Period of each state coordinate (``None``: not periodic)."""
        return self.state_periods or (None,) * self.state_dim

    @property
    def periodic_mask(self) -> np.ndarray:
        """Boolean array of shape (n,), true for periodic coordinates."""
        return np.array([p is not None for p in self.periods])

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Map periodic coordinates into ``[-p/2, p/2)``; other coordinates unchanged."""
        x = np.array(x, dtype=float, copy=True)
        for i, p in enumerate(self.periods):
            if p is not None:
                x[..., i] = (x[..., i] + 0.5 * p) % p - 0.5 * p
        return x

    # -- equations: override either dynamics() or vector_field()/jacobian() --
    def vector_field(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Right-hand side ``F(x, u)`` (the map itself for a map), shape (batch, n)."""
        return self.dynamics(x, u, False)[0]

    def jacobian(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dF/dx``, shape (batch, n, n)."""
        return self.dynamics(x, u, True)[1]

    def action_jacobian(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dF/du``, shape (batch, n, m)."""
        if type(self).dynamics is not System.dynamics:
            return self.dynamics(x, u, True)[2]
        if self.action_dim == 0:
            return np.zeros((x.shape[0], self.state_dim, 0))
        raise NotImplementedError(
            f"{type(self).__name__} has actions but does not define action_jacobian()"
        )

    def dynamics(
        self, x: np.ndarray, u: np.ndarray, with_jacobians: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """``(F, dF/dx, dF/du)`` at a batch; the Jacobians are ``None`` unless asked for."""
        if type(self).vector_field is System.vector_field:
            raise NotImplementedError(
                f"{type(self).__name__} must define vector_field() and jacobian(), or dynamics()"
            )
        if not with_jacobians:
            return self.vector_field(x, u), None, None
        return self.vector_field(x, u), self.jacobian(x, u), self.action_jacobian(x, u)

    # -- the control-step map -----------------------------------------------
    def step(self, states, action=None) -> np.ndarray:
        """Advance states by one control step ``dt``.

        Parameters
        ----------
        states : array_like of shape (n,) or (batch, n)
        action : array_like of shape (m,) or (batch, m), optional
            Held constant over the step; default zero.

        Returns
        -------
        ndarray of the same shape as ``states``
        """
        x, single = as_states(states, self.state_dim)
        u = as_actions(action, x.shape[0], self.action_dim)
        x_next = self._step(x, u, False, False)[0]
        return x_next[0] if single else x_next

    def step_with_tangent(self, states, action=None, *, action_tangent: bool = False):
        """Advance by one control step and return the exact Jacobians of that map.

        Parameters
        ----------
        states : array_like of shape (batch, n)
        action : array_like of shape (m,) or (batch, m), optional
        action_tangent : bool, default=False
            Also return the Jacobian with respect to the action.

        Returns
        -------
        x_next : ndarray of shape (batch, n)
        dx_next_dx : ndarray of shape (batch, n, n)
        dx_next_du : ndarray of shape (batch, n, m)
            Only when ``action_tangent`` is true.
        """
        x, _ = as_states(states, self.state_dim)
        u = as_actions(action, x.shape[0], self.action_dim)
        x_next, a, b = self._step(x, u, True, action_tangent)
        return (x_next, a, b) if action_tangent else (x_next, a)

    def _step(self, x, u, tangent, action_tangent):
        raise NotImplementedError

    def rollout(self, state, actions=None, n_steps: int | None = None) -> np.ndarray:
        """Trajectory from ``state`` under a sequence of actions.

        Parameters
        ----------
        state : array_like of shape (n,) or (batch, n)
        actions : array_like of shape (T, m) or (T, batch, m), optional
        n_steps : int, optional
            Number of steps when ``actions`` is omitted (zero action).

        Returns
        -------
        ndarray of shape (T + 1, n) or (T + 1, batch, n)
        """
        x, single = as_states(state, self.state_dim, "state")
        if actions is None:
            if n_steps is None:
                raise ValueError("give actions or n_steps")
            actions = np.zeros((n_steps, self.action_dim))
        actions = np.asarray(actions, dtype=float)
        out = np.empty((actions.shape[0] + 1, *x.shape))
        out[0] = x
        for t, a in enumerate(actions):
            u = as_actions(a, x.shape[0], self.action_dim)
            x = self._step(x, u, False, False)[0]
            out[t + 1] = x
        return out[:, 0] if single else out


@dataclass(frozen=True, eq=False)
class FlowSystem(System):
    """A continuous-time system ``x' = F(x, u)``, stepped by RK4.

    Attributes
    ----------
    dt : float
        Control step in seconds (the action is held constant over it).
    substeps : int
        RK4 steps per control step (integration step ``dt / substeps``).
    """

    is_flow: ClassVar[bool] = True
    substeps: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        s = self.substeps
        if isinstance(s, bool) or not isinstance(s, numbers.Integral) or s <= 0:
            raise ValueError(
                f"{type(self).__name__}: substeps={s!r} must be a positive whole number"
            )

    def _step(self, x, u, tangent, action_tangent):
        h = self.dt / self.substeps
        a_total = b_total = None
        for _ in range(self.substeps):
            x, a, b = rk4_step(
                self.dynamics,
                x,
                u,
                h,
                tangent=tangent or action_tangent,
                action_tangent=action_tangent,
            )
            if action_tangent:
                b_total = b if b_total is None else a @ b_total + b
            if tangent or action_tangent:
                a_total = a if a_total is None else a @ a_total
        return x, a_total, b_total


@dataclass(frozen=True, eq=False)
class MapSystem(System):
    """A discrete-time system ``x_{t+1} = F(x_t, u_t)``; ``vector_field`` is the map."""

    is_flow: ClassVar[bool] = False

    def _step(self, x, u, tangent, action_tangent):
        f, a, b = self.dynamics(x, u, tangent or action_tangent)
        return f, a, b
