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

Facts about a system that are not its equations (display name, units, default
landscape ranges and horizon, report planes, the RL task's actuator limit and
control step) live beside the equations in the class attribute ``facts``, a
:class:`SystemFacts`; nothing else keeps tables keyed by system name. A robot
(something with an upright state to reach and an energy to pump) overrides
:attr:`System.upright` and :meth:`System.energy`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from lyapest.conventions import wrap_periodic
from lyapest.integrate import rk4_step
from lyapest.validation import as_actions, as_states

__all__ = ["SystemFacts", "System", "FlowSystem", "MapSystem", "instantiate"]


def _frozen_mapping() -> Mapping:
    return MappingProxyType({})


@dataclass(frozen=True)
class SystemFacts:
    """Facts about a system that are not its equations: how to draw it, default grids, task limits.

    Every field has a neutral default, so a user-defined system needs none of
    them; the built-in systems fill what the landscapes, reports and RL tasks
    use.

    Parameters
    ----------
    title : str, optional
        Display name, e.g. ``"Double pendulum"``; ``None``: the system's ``name``.
    units : mapping of str to str
        Unit of each state coordinate by name (``"rad"``, ``"rad/s"``, ``"m"``);
        a coordinate not listed is dimensionless (``""``).
    ranges : mapping of str to (float, float)
        Default landscape range ``(lo, hi)`` of each non-periodic coordinate, in
        its unit (periodic coordinates span one period around the reference
        state).
    horizon_seconds : float, optional
        Default landscape horizon in s (``None``: no default; give one).
    planes : tuple of (str, str), optional
        Coordinate pairs of the comparison report's landscapes; ``None``: every
        pair.
    invariant_coordinates : tuple of str
        Coordinates the spectrum provably does not depend on (a symmetry of the
        dynamics); cached reward landscapes leave them out of the grid.
    action_limit : float, optional
        Actuator limit of the RL task, in the action's unit (N·m, N).
    control_dt : float, optional
        Control step of the RL task in s.
    report_grid : int, default=41
        Points per axis of the comparison report's landscapes.
    spearman_target : float, optional
        Target of the sample-against-model SuPLE Spearman correlation at covered
        held-out states in the comparison report.
    upright_tolerance : float, optional
        How close (rad, in every angle) a random-start dataset's SuPLE maximum
        must be to upright in the comparison report.

    Raises
    ------
    ValueError
        If a range is not ``lo < hi`` or a number is not finite and positive.
    """

    title: str | None = None
    units: Mapping[str, str] = field(default_factory=_frozen_mapping)
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=_frozen_mapping)
    horizon_seconds: float | None = None
    planes: tuple[tuple[str, str], ...] | None = None
    invariant_coordinates: tuple[str, ...] = ()
    action_limit: float | None = None
    control_dt: float | None = None
    report_grid: int = 41
    spearman_target: float | None = None
    upright_tolerance: float | None = None

    def __post_init__(self):
        # Read-only copies, so that a class's facts cannot be edited through an instance.
        ranges = {}
        for name, bounds in dict(self.ranges).items():
            lo, hi = (float(b) for b in bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"ranges[{name!r}]={tuple(bounds)!r} must be finite with lo < hi")
            ranges[str(name)] = (lo, hi)
        object.__setattr__(self, "ranges", MappingProxyType(ranges))
        units = {str(k): str(v) for k, v in dict(self.units).items()}
        object.__setattr__(self, "units", MappingProxyType(units))
        if self.planes is not None:
            planes = tuple((str(a), str(b)) for a, b in self.planes)
            object.__setattr__(self, "planes", planes)
        object.__setattr__(
            self, "invariant_coordinates", tuple(str(c) for c in self.invariant_coordinates)
        )
        for name in ("horizon_seconds", "action_limit", "control_dt"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} must be a finite positive number or None")
        grid = self.report_grid
        if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
            raise ValueError(f"report_grid={grid!r} must be a whole number >= 2")

    def __reduce__(self):
        # Read-only mappings do not pickle: rebuild from plain dicts (a system holding
        # its facts as a field, like systems.from_step's, must pickle for process pools).
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(units=dict(self.units), ranges=dict(self.ranges))
        return (_facts_from_dict, (values,))

    def unit(self, coordinate: str) -> str:
        """Unit of a state coordinate (``""``: dimensionless or not listed)."""
        return self.units.get(coordinate, "")


def _facts_from_dict(values: dict) -> SystemFacts:
    return SystemFacts(**values)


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
    #: What the landscapes, reports and RL tasks need to know beyond the equations.
    facts: ClassVar[SystemFacts] = SystemFacts()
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

    @property
    def parameters(self) -> dict:
        """The dataclass fields by name, as landscapes record them.

        ``systems.get(system.name, **system.parameters)`` rebuilds a registered
        system; a system with fields that are not plain values (functions)
        overrides this with the plain ones.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def title(self) -> str:
        """Display name: ``facts.title``, else ``name``."""
        return self.facts.title or self.name

    @property
    def upright(self) -> np.ndarray | None:
        """The upright equilibrium a robot is to reach, shape (n,); ``None`` if it has none."""
        return None

    @property
    def typical_state(self) -> np.ndarray | None:
        """A generic state on the attractor, shape (n,); ``None`` if the system names none."""
        return None

    @property
    def reference_state(self) -> np.ndarray:
        """The base state of a landscape: :attr:`upright`, else :attr:`typical_state`, else zeros.

        Returns
        -------
        ndarray of shape (n,)
        """
        for value in (self.upright, self.typical_state):
            if value is not None:
                return np.array(value, dtype=float)
        return np.zeros(self.state_dim)

    @property
    def has_energy(self) -> bool:
        """Whether the system defines :meth:`energy` (true when a subclass overrides it)."""
        return type(self).energy is not System.energy

    def energy(self, x) -> np.ndarray:
        """Total energy in J at states of shape (n,) or (batch, n); zero at rest.

        Robots override this; the base class has no energy.

        Raises
        ------
        NotImplementedError
            If the system does not define an energy (see :attr:`has_energy`).
        """
        raise NotImplementedError(
            f"{type(self).__name__} ({self.name!r}) defines no energy(); "
            "check system.has_energy first, or define energy(x) on the system"
        )

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Map periodic coordinates into ``[-p/2, p/2)``; other coordinates unchanged.

        :func:`lyapest.conventions.wrap_periodic` with :attr:`periods`.
        """
        return wrap_periodic(x, self.periods)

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

    def equations(self, action_tangent: bool = False):
        """``field(x, u, with_jacobians)`` for one step, computing ``dF/du`` only when asked.

        A system that writes :meth:`dynamics` computes all three at once (its
        shared intermediates make ``dF/du`` nearly free); one that writes
        :meth:`vector_field` and :meth:`jacobian` gets :meth:`action_jacobian`
        called only when ``action_tangent`` is true, so state spectra
        (:func:`lyapest.model_spectrum`) need no action Jacobian.

        Parameters
        ----------
        action_tangent : bool, default=False
            Whether the caller needs ``dF/du``.

        Returns
        -------
        callable
            ``field(x, u, with_jacobians) -> (F, dF/dx, dF/du)``; ``dF/du`` is
            ``None`` unless asked for (or free).
        """
        if action_tangent or type(self).dynamics is not System.dynamics:
            return self.dynamics
        return self._state_dynamics

    def _state_dynamics(self, x, u, with_jacobians=False):
        f = self.vector_field(x, u)
        return f, (self.jacobian(x, u) if with_jacobians else None), None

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
        x_next = self.step_batch(x, u)[0]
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
        x_next, a, b = self.step_batch(x, u, tangent=True, action_tangent=action_tangent)
        return (x_next, a, b) if action_tangent else (x_next, a)

    def step_batch(
        self, x: np.ndarray, u: np.ndarray, *, tangent: bool = False, action_tangent: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """One control step of validated batches, without input checks (the engines' hot path).

        :meth:`step` and :meth:`step_with_tangent` check and broadcast their
        inputs, then call this; a loop over many steps of the same batch (the
        model's spectra) checks once and calls this directly.

        Parameters
        ----------
        x : ndarray of shape (batch, n)
            Finite float states.
        u : ndarray of shape (batch, m)
            Finite float actions, held over the step.
        tangent : bool, default=False
            Also return ``d x_next / d x``.
        action_tangent : bool, default=False
            Also return ``d x_next / d u`` (and ``d x_next / d x``).

        Returns
        -------
        x_next : ndarray of shape (batch, n)
        dx_next_dx : ndarray of shape (batch, n, n) or None
        dx_next_du : ndarray of shape (batch, n, m) or None
        """
        return self._step(x, u, tangent, action_tangent)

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
            x = self.step_batch(x, u)[0]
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
                self.equations(action_tangent),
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
        return self.equations(action_tangent)(x, u, tangent or action_tangent)


def instantiate(cls: type[System], params: Mapping, label: str) -> System:
    """``cls(**params)`` for a registry: bad parameters are a ``ValueError`` naming them.

    Parameters
    ----------
    cls : type of System
    params : mapping
        Keyword arguments of the dataclass.
    label : str
        How the messages name the system, e.g. ``"system 'pendulum'"``.

    Raises
    ------
    ValueError
        If a parameter does not exist (the message lists those that do) or the
        constructor refuses a value.
    """
    valid = [f.name for f in fields(cls) if f.init] if is_dataclass(cls) else []
    unknown = sorted(set(params) - set(valid))
    if valid and unknown:
        raise ValueError(
            f"bad parameters for {label}: no parameter "
            f"{', '.join(map(repr, unknown))}; its parameters are {', '.join(valid)}"
        )
    try:
        return cls(**params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for {label}: {exc}") from None
