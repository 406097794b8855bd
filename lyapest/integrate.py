"""The integrators of lyapest: one RK4 step and one explicit Euler step, with exact tangents.

Every flow system and every tangent propagation goes through
:func:`rk4_step` (or, for a system that asks for it, :func:`euler_step`), so
the state and its Jacobian are always advanced by the same discrete map.
:data:`INTEGRATORS` names them for :class:`lyapest.systems.FlowSystem`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["rk4_step", "euler_step", "INTEGRATORS"]

#: ``field(x, u, with_jacobians)`` -> ``(dx, A, B)``; ``A``/``B`` may be ``None``
#: when ``with_jacobians`` is false.
FieldWithJacobians = Callable[
    [np.ndarray, np.ndarray, bool], tuple[np.ndarray, np.ndarray | None, np.ndarray | None]
]


def rk4_step(
    field: FieldWithJacobians,
    x: np.ndarray,
    u: np.ndarray,
    h: float,
    *,
    tangent: bool = False,
    action_tangent: bool = False,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Advance ``x' = F(x, u)`` by one RK4 step of length ``h`` with ``u`` held fixed.

    Parameters
    ----------
    field : callable
        ``field(x, u, with_jacobians)`` returning ``(F, dF/dx, dF/du)`` with shapes
        ``(batch, n)``, ``(batch, n, n)`` and ``(batch, n, m)``.
    x : ndarray of shape (batch, n)
        States.
    u : ndarray of shape (batch, m)
        Actions, constant over the step (zero-order hold); ``m`` may be 0.
    h : float
        Step length in time units.
    tangent : bool, default=False
        Also return the exact Jacobian of the step map with respect to ``x``.
    action_tangent : bool, default=False
        Also return the exact Jacobian of the step map with respect to ``u``.

    Returns
    -------
    x_next : ndarray of shape (batch, n)
    dx_next_dx : ndarray of shape (batch, n, n) or None
        Derivative of the RK4 map itself (not of the exact flow), so that the
        tangent dynamics are consistent with the discrete trajectory.
    dx_next_du : ndarray of shape (batch, n, m) or None

    Notes
    -----
    With stages ``k1 = F(x)``, ``k2 = F(x + h/2 k1)``, ``k3 = F(x + h/2 k2)``,
    ``k4 = F(x + h k3)``, the chain rule gives ``dk2 = A2 (I + h/2 dk1)`` and so
    on, where ``Ai`` is the Jacobian of ``F`` at stage ``i``.
    """
    need = tangent or action_tangent
    k1, a1, b1 = field(x, u, need)
    k2, a2, b2 = field(x + 0.5 * h * k1, u, need)
    k3, a3, b3 = field(x + 0.5 * h * k2, u, need)
    k4, a4, b4 = field(x + h * k3, u, need)
    x_next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    dx = du = None
    if tangent:
        # dki/dx, each (batch, n, n): stage Jacobian times the stage's input derivative.
        # In place: these (batch, n, n) temporaries dominate the step's cost.
        d2 = _chain(a2, a1, 0.5 * h)
        d3 = _chain(a3, d2, 0.5 * h)
        d4 = _chain(a4, d3, h)
        d2 += d3
        d2 *= 2.0
        d2 += a1
        d2 += d4
        d2 *= h / 6.0
        dx = d2
        dx += np.eye(x.shape[-1])
    if action_tangent:
        e1 = b1
        e2 = b2 + 0.5 * h * (a2 @ e1)
        e3 = b3 + 0.5 * h * (a3 @ e2)
        e4 = b4 + h * (a4 @ e3)
        du = (h / 6.0) * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
    return x_next, dx, du


def _chain(a: np.ndarray, d: np.ndarray, c: float) -> np.ndarray:
    """``a + c * (a @ d)``: the derivative of stage ``F(x + c k)`` given ``dk = d``."""
    out = np.matmul(a, d)
    out *= c
    out += a
    return out


def euler_step(
    field: FieldWithJacobians,
    x: np.ndarray,
    u: np.ndarray,
    h: float,
    *,
    tangent: bool = False,
    action_tangent: bool = False,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Advance ``x' = F(x, u)`` by one explicit Euler step ``x + h F(x, u)``.

    First order and not energy-conserving (it pumps energy into an undamped
    oscillator): it exists because published RL tasks step their robots
    this way (the SuPLE authors' double pendulum), and a task that does
    must have its spectra taken of the same map.

    Parameters
    ----------
    field, x, u, h, tangent, action_tangent
        As for :func:`rk4_step`.

    Returns
    -------
    x_next : ndarray of shape (batch, n)
    dx_next_dx : ndarray of shape (batch, n, n) or None
        ``I + h dF/dx``, the exact Jacobian of the Euler map.
    dx_next_du : ndarray of shape (batch, n, m) or None
        ``h dF/du``.
    """
    need = tangent or action_tangent
    f, a, b = field(x, u, need)
    x_next = x + h * f
    dx = du = None
    if tangent:
        dx = h * a
        dx += np.eye(x.shape[-1])
    if action_tangent:
        du = h * b
    return x_next, dx, du


#: The integrators by name, as :attr:`lyapest.systems.FlowSystem.integrator` names them.
INTEGRATORS = {"rk4": rk4_step, "euler": euler_step}
