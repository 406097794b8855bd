"""Linear systems from a user matrix: exact spectra are log-moduli of eigenvalues."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np
import scipy.linalg

from lyapest.systems.base import FlowSystem, MapSystem, SystemFacts
from lyapest.systems.registry import register


def _check_matrices(a, b):
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"A must be a non-empty square matrix, got shape {a.shape}")
    if b is None:
        b = np.zeros((a.shape[0], 0))
    b = np.asarray(b, dtype=float)
    if b.ndim == 1:
        b = b[:, None]
    if b.ndim != 2 or b.shape[0] != a.shape[0]:
        raise ValueError(f"B must have shape ({a.shape[0]}, m), got {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("A and B must be finite")
    return a, b


class _Linear:
    """Shared description of ``A x + B u`` (sizes from the matrices)."""

    @property
    def state_dim(self) -> int:
        return self.A.shape[0]

    @property
    def action_dim(self) -> int:
        return self.B.shape[1]

    @property
    def state_names(self):
        return tuple(f"x{i}" for i in range(self.state_dim))

    @property
    def action_names(self):
        return tuple(f"u{i}" for i in range(self.action_dim))

    def __post_init__(self):
        super().__post_init__()
        a, b = _check_matrices(self.A, self.B)
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)

    def vector_field(self, x, u):
        """``A x + B u``, shape (batch, n)."""
        return x @ self.A.T + u @ self.B.T

    def jacobian(self, x, u):
        """``A`` for every state, shape (batch, n, n)."""
        return np.broadcast_to(self.A, (x.shape[0], *self.A.shape))

    def action_jacobian(self, x, u):
        """``B`` for every state, shape (batch, n, m)."""
        return np.broadcast_to(self.B, (x.shape[0], *self.B.shape))


@register
@dataclass(frozen=True, eq=False)
class LinearMap(_Linear, MapSystem):
    """``x_{t+1} = A x_t + B u_t``; Lyapunov exponents ``log |eig(A)|`` per step."""

    name: ClassVar[str] = "linear_map"
    facts: ClassVar[SystemFacts] = SystemFacts(title="Linear map")
    A: np.ndarray = field(default_factory=lambda: np.eye(2))
    B: np.ndarray | None = None
    dt: float = 1.0


@register
@dataclass(frozen=True, eq=False)
class LinearFlow(_Linear, FlowSystem):
    """``x' = A x + B u``; exponents are the real parts of ``eig(A)``.

    The control step is the exact zero-order-hold discretisation
    ``x_{t+1} = e^{A dt} x_t + (int_0^dt e^{A s} ds) B u_t`` rather than RK4,
    so that its spectrum is exact to rounding error.
    """

    name: ClassVar[str] = "linear_flow"
    facts: ClassVar[SystemFacts] = SystemFacts(title="Linear flow")
    A: np.ndarray = field(default_factory=lambda: -np.eye(2))
    B: np.ndarray | None = None
    dt: float = 0.1

    @cached_property
    def discretization(self) -> tuple[np.ndarray, np.ndarray]:
        """``(e^{A dt}, int_0^dt e^{A s} ds B)`` from one block matrix exponential."""
        n, m = self.state_dim, self.action_dim
        block = np.zeros((n + m, n + m))
        block[:n, :n], block[:n, n:] = self.A, self.B
        e = scipy.linalg.expm(block * self.dt)
        return e[:n, :n], e[:n, n:]

    def _step(self, x, u, tangent, action_tangent):
        n, m = self.state_dim, self.action_dim
        phi, gamma = self.discretization
        x_next = x @ phi.T + u @ gamma.T
        batch = x.shape[0]
        a = np.broadcast_to(phi, (batch, n, n)) if tangent or action_tangent else None
        b = np.broadcast_to(gamma, (batch, n, m)) if action_tangent else None
        return x_next, a, b
