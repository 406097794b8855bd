"""Any step function ``x_{t+1} = step(x, u)`` as a lyapest system.

:func:`from_step` wraps a simulator nobody wrote for lyapest (a gymnasium
environment's physics, a compiled model, a learned model) as a
:class:`~lyapest.systems.MapSystem`, so that :func:`lyapest.model_spectrum`,
:func:`lyapest.global_spectrum` and :func:`lyapest.compute_landscape` take it
like a built-in system. Where no Jacobian is given, it is taken by central
differences of the step function.

Step size of the central differences: coordinate ``j`` is moved by
``h_j = rel_step * max(|x_j|, 1)``. The error of a central difference is the
truncation ``O(h^2 f''')`` plus the rounding ``O(eps |f| / h)``; they balance at
``h ~ eps^(1/3)``, the default (``6e-6`` in double precision), where the
derivative is good to about ``eps^(2/3) ~ 1e-10`` relative. A simulator that
computes in single precision needs ``rel_step ~ 1e-2`` (``eps^(1/3)`` of
float32 is ``5e-3``). Differences of periodic coordinates of the result are
wrapped, so a step that wraps an angle into ``[-pi, pi)`` differentiates
correctly across the seam.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lyapest.conventions import wrap_periodic
from lyapest.systems.base import MapSystem, SystemFacts
from lyapest.validation import positive_float, positive_int

__all__ = ["from_step", "StepSystem", "DEFAULT_REL_STEP"]

#: Relative step of the central differences: ``eps^(1/3)`` of a double.
DEFAULT_REL_STEP = float(np.finfo(float).eps ** (1.0 / 3.0))


@dataclass(frozen=True, eq=False)
class StepSystem(MapSystem):
    """A map system whose step is a user's function; build it with :func:`from_step`.

    The fields mirror :func:`from_step`'s arguments (see there); the class
    attributes of :class:`~lyapest.systems.System` (``name``, ``state_names``,
    ``state_periods``, ``facts``) become properties read from them.
    """

    step_function: Callable | None = None
    n_states: int = 1
    n_actions: int = 0
    coordinate_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    period_values: tuple[float | None, ...] = ()
    jacobian_function: Callable | None = None
    action_jacobian_function: Callable | None = None
    vectorized: bool = False
    rel_step: float = DEFAULT_REL_STEP
    label: str = "step"
    system_facts: SystemFacts = field(default_factory=SystemFacts)
    upright_state: tuple[float, ...] | None = None

    # -- the System description, from the fields ------------------------------
    @property
    def name(self) -> str:  # type: ignore[override]
        """The name given to :func:`from_step`."""
        return self.label

    @property
    def state_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """Names of the state coordinates."""
        return self.coordinate_names

    @property
    def action_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """Names of the action coordinates."""
        return self.control_names

    @property
    def state_periods(self) -> tuple[float | None, ...]:  # type: ignore[override]
        """Period of each state coordinate (``None``: not periodic)."""
        return self.period_values

    @property
    def facts(self) -> SystemFacts:  # type: ignore[override]
        """The facts given to :func:`from_step` (ranges, units, horizon)."""
        return self.system_facts

    @property
    def upright(self) -> np.ndarray | None:
        """The ``upright`` state given to :func:`from_step`, or ``None``."""
        return None if self.upright_state is None else np.array(self.upright_state)

    @property
    def parameters(self) -> dict:
        """Plain values only (a function is named ``module:qualname``), for landscape files."""

        def named(fn):
            if fn is None:
                return None
            return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"

        return {
            "dt": self.dt,
            "step": named(self.step_function),
            "jacobian": named(self.jacobian_function),
            "action_jacobian": named(self.action_jacobian_function),
            "state_dim": self.n_states,
            "action_dim": self.n_actions,
            "periods": self.period_values,
            "vectorized": self.vectorized,
            "rel_step": self.rel_step,
        }

    # -- equations ------------------------------------------------------------
    def _call(self, fn: Callable, x: np.ndarray, u: np.ndarray, shape: tuple) -> np.ndarray:
        """``fn`` over a batch: once if vectorised, else row by row; checked shape."""
        if self.vectorized:
            out = np.array(fn(x, u), dtype=float)
        elif x.shape[0] == 0:
            out = np.zeros((0, *shape))
        else:
            # Copy each result: simulators often hand back their own state array.
            out = np.array(
                [np.array(fn(xi, ui), dtype=float) for xi, ui in zip(x, u, strict=True)]
            )
        want = (x.shape[0], *shape)
        if out.shape != want:
            name = getattr(fn, "__name__", "the function")
            if self.vectorized:
                raise ValueError(
                    f"{name} of system {self.label!r} returned shape {out.shape} for a batch of "
                    f"{x.shape[0]}, expected {want}; if it takes one state at a time, leave "
                    "vectorized=False"
                )
            raise ValueError(
                f"{name} of system {self.label!r} returned shape {out.shape[1:]} per state, "
                f"expected {shape}"
            )
        return out

    def vector_field(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The step map ``x_{t+1} = step(x, u)``, shape (batch, n)."""
        return self._call(self.step_function, x, u, (self.n_states,))

    def _central_differences(self, x: np.ndarray, u: np.ndarray, wrt: str) -> np.ndarray:
        """``d step / d x`` (``wrt="x"``) or ``d step / d u`` by central differences."""
        base = x if wrt == "x" else u
        batch, k = base.shape
        h = self.rel_step * np.maximum(np.abs(base), 1.0)  # (batch, k)
        # All 2k perturbed copies in one batch: one call of a vectorised step.
        offsets = np.einsum("bj,jl->jbl", h, np.eye(k))  # (k, batch, k)
        shifted = np.concatenate([base[None] + offsets, base[None] - offsets])
        flat = shifted.reshape(2 * k * batch, k)
        other = np.tile(u if wrt == "x" else x, (2 * k, 1))
        xs, us = (flat, other) if wrt == "x" else (other, flat)
        f = self.vector_field(xs, us).reshape(2, k, batch, self.n_states)
        diff = wrap_periodic(f[0] - f[1], self.periods)  # (k, batch, n)
        return (diff / (2.0 * h.T[:, :, None])).transpose(1, 2, 0)

    def jacobian(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``d step / d x``, shape (batch, n, n): the given function, else central differences."""
        if self.jacobian_function is not None:
            return self._call(self.jacobian_function, x, u, (self.n_states, self.n_states))
        return self._central_differences(x, u, "x")

    def action_jacobian(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``d step / d u``, shape (batch, n, m): the given function, else central differences."""
        if self.n_actions == 0:
            return np.zeros((x.shape[0], self.n_states, 0))
        if self.action_jacobian_function is not None:
            return self._call(self.action_jacobian_function, x, u, (self.n_states, self.n_actions))
        return self._central_differences(x, u, "u")


def _names(names, count: int, prefix: str, what: str) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}{i}" for i in range(count))
    names = tuple(str(s) for s in names)
    if len(names) != count or len(set(names)) != count:
        raise ValueError(f"{what}={names!r} must be {count} distinct names")
    return names


def _periods(periods, n: int) -> tuple[float | None, ...]:
    if periods is None:
        return (None,) * n
    periods = tuple(periods)
    if len(periods) != n:
        raise ValueError(f"periods={periods!r} must have one entry per state coordinate (n={n})")
    return tuple(
        None if p is None else positive_float(p, f"periods[{i}]") for i, p in enumerate(periods)
    )


def from_step(
    step: Callable,
    state_dim: int,
    action_dim: int = 0,
    dt: float = 1.0,
    *,
    periods: Sequence[float | None] | None = None,
    jacobian: Callable | None = None,
    action_jacobian: Callable | None = None,
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
    name: str = "step",
    vectorized: bool = False,
    rel_step: float = DEFAULT_REL_STEP,
    facts: SystemFacts | None = None,
    upright: Any = None,
) -> StepSystem:
    """A step function ``x_{t+1} = step(x, u)`` as a system of lyapest.

    Parameters
    ----------
    step : callable
        ``step(x, u) -> x_next``: one control step of length ``dt``, with
        ``x`` of shape (n,) and ``u`` of shape (m,) (``m = 0``: an empty
        array), returning shape (n,); with ``vectorized=True`` shapes
        (batch, n), (batch, m) -> (batch, n). ``x`` is a view of lyapest's
        array: a simulator that keeps its state array must copy it
        (``env.unwrapped.state = np.array(x)``); the result is copied.
    state_dim : int
        ``n``.
    action_dim : int, default=0
        ``m``; 0 for an autonomous map.
    dt : float, default=1.0
        Length of one step in time units; exponents come out per unit of it.
    periods : sequence of (float or None), optional
        Period of each state coordinate (``2*pi`` for an angle), ``None`` where
        it is not periodic; periodic differences are wrapped.
    jacobian : callable, optional
        ``jacobian(x, u) -> d x_next / d x`` of shape (n, n) (or (batch, n, n)
        when vectorised). Default: central differences (module docstring).
    action_jacobian : callable, optional
        ``d x_next / d u`` of shape (n, m) (or batched). Default: central
        differences, computed only when a caller asks for it
        (``step_with_tangent(..., action_tangent=True)``); spectra never do.
    state_names, action_names : sequence of str, optional
        Default ``x0, x1, ...`` and ``u0, u1, ...``.
    name : str, default="step"
        How messages, landscapes and reports name the system.
    vectorized : bool, default=False
        Whether ``step`` (and the Jacobians) take batches. Otherwise they are
        called once per state, a Python loop: give batches where you can, a
        landscape calls ``step`` ``(2n + 1) * horizon`` times per state.
    rel_step : float, default=DEFAULT_REL_STEP
        Relative step of the central differences (about ``6e-6``; use ``1e-2``
        for a single-precision simulator).
    facts : SystemFacts, optional
        Units, default landscape ranges and horizon, for landscapes and reports.
    upright : array_like of shape (n,), optional
        A state to reach (the landscapes' base state).

    Returns
    -------
    StepSystem
        A :class:`~lyapest.systems.MapSystem`; picklable (for process pools)
        when ``step`` is.

    Raises
    ------
    ValueError
        If a dimension, ``dt``, a period or ``rel_step`` is not valid, or
        ``step`` is not callable.

    Examples
    --------
    >>> import numpy as np
    >>> import lyapest
    >>> henon = lyapest.systems.from_step(
    ...     lambda x, u: np.array([1 - 1.4 * x[0] ** 2 + x[1], 0.3 * x[0]]), state_dim=2
    ... )
    >>> lyapest.global_spectrum(henon, x0=[0.1, 0.1], n_steps=20000).exponents.round(2)
    array([ 0.42, -1.62])
    """
    if not callable(step):
        raise ValueError(f"step={step!r} must be a function step(x, u) -> x_next")
    for label, fn in (("jacobian", jacobian), ("action_jacobian", action_jacobian)):
        if fn is not None and not callable(fn):
            raise ValueError(f"{label}={fn!r} must be a function of (x, u) or None")
    n = positive_int(state_dim, "state_dim")
    m = 0 if action_dim == 0 else positive_int(action_dim, "action_dim")
    if upright is not None:
        upright = np.asarray(upright, dtype=float)
        if upright.shape != (n,) or not np.all(np.isfinite(upright)):
            raise ValueError(f"upright must be {n} finite numbers, got {upright!r}")
        upright = tuple(upright.tolist())
    return StepSystem(
        dt=positive_float(dt, "dt"),
        step_function=step,
        n_states=n,
        n_actions=m,
        coordinate_names=_names(state_names, n, "x", "state_names"),
        control_names=_names(action_names, m, "u", "action_names"),
        period_values=_periods(periods, n),
        jacobian_function=jacobian,
        action_jacobian_function=action_jacobian,
        vectorized=bool(vectorized),
        rel_step=positive_float(rel_step, "rel_step"),
        label=str(name),
        system_facts=SystemFacts() if facts is None else facts,
        upright_state=upright,
    )
