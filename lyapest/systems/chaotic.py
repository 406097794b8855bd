"""Benchmark systems with known Lyapunov spectra: Lorenz, Rössler, Hénon, logistic.

Literature values (natural log per unit time, or per iteration for maps):
Lorenz (10, 28, 8/3): (0.9056, 0, -14.5723); Rössler (0.2, 0.2, 5.7):
lambda_1 ≈ 0.0714; Hénon (1.4, 0.3): (0.41922, -1.62319); logistic r = 4: ln 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem, MapSystem, SystemFacts
from lyapest.systems.registry import register


@register
@dataclass(frozen=True, eq=False)
class Lorenz(FlowSystem):
    r"""Lorenz (1963): :math:`\dot x = \sigma(y - x),\ \dot y = x(\rho - z) - y,\ \dot z = xy - \beta z`."""  # noqa: E501

    name: ClassVar[str] = "lorenz"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    #: Landscape ranges span the attractor.
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Lorenz", ranges={"x": (-20.0, 20.0), "y": (-27.0, 27.0), "z": (0.0, 50.0)}
    )

    sigma: float = 10.0
    rho: float = 28.0
    beta: float = 8.0 / 3.0
    dt: float = 0.01

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s[:, 0], s[:, 1], s[:, 2]
        return np.stack([self.sigma * (y - x), x * (self.rho - z) - y, x * y - self.beta * z], 1)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s[:, 0], s[:, 1], s[:, 2]
        jac = np.zeros((s.shape[0], 3, 3))
        jac[:, 0, 0], jac[:, 0, 1] = -self.sigma, self.sigma
        jac[:, 1, 0], jac[:, 1, 1], jac[:, 1, 2] = self.rho - z, -1.0, -x
        jac[:, 2, 0], jac[:, 2, 1], jac[:, 2, 2] = y, x, -self.beta
        return jac

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 1.0, 20.0])


@register
@dataclass(frozen=True, eq=False)
class Rossler(FlowSystem):
    r"""Rössler (1976): :math:`\dot x = -y - z,\ \dot y = x + a y,\ \dot z = b + z(x - c)`."""

    name: ClassVar[str] = "rossler"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    #: Landscape ranges span the attractor.
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Rossler", ranges={"x": (-11.0, 13.0), "y": (-12.0, 9.0), "z": (0.0, 23.0)}
    )

    a: float = 0.2
    b: float = 0.2
    c: float = 5.7
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s[:, 0], s[:, 1], s[:, 2]
        return np.stack([-y - z, x + self.a * y, self.b + z * (x - self.c)], 1)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, z = s[:, 0], s[:, 2]
        jac = np.zeros((s.shape[0], 3, 3))
        jac[:, 0, 1], jac[:, 0, 2] = -1.0, -1.0
        jac[:, 1, 0], jac[:, 1, 1] = 1.0, self.a
        jac[:, 2, 0], jac[:, 2, 2] = z, x - self.c
        return jac

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 1.0, 0.0])


@register
@dataclass(frozen=True, eq=False)
class Henon(MapSystem):
    r"""Hénon map: :math:`x' = 1 - a x^2 + y,\ y' = b x`."""

    name: ClassVar[str] = "henon"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y")
    #: Landscape ranges span the attractor.
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Henon", ranges={"x": (-1.3, 1.3), "y": (-0.4, 0.4)}
    )

    a: float = 1.4
    b: float = 0.3
    dt: float = 1.0

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s[:, 0], s[:, 1]
        return np.stack([1.0 - self.a * x * x + y, self.b * x], 1)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        jac = np.zeros((s.shape[0], 2, 2))
        jac[:, 0, 0], jac[:, 0, 1] = -2.0 * self.a * s[:, 0], 1.0
        jac[:, 1, 0] = self.b
        return jac

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1])


@register
@dataclass(frozen=True, eq=False)
class Logistic(MapSystem):
    r"""Logistic map :math:`x' = r x (1 - x)`."""

    name: ClassVar[str] = "logistic"
    state_names: ClassVar[tuple[str, ...]] = ("x",)
    #: Landscape ranges span the attractor.
    facts: ClassVar[SystemFacts] = SystemFacts(title="Logistic", ranges={"x": (0.0, 1.0)})

    r: float = 4.0
    dt: float = 1.0

    def vector_field(self, s, u):
        """The map, shape (batch, 1)."""
        return self.r * s * (1.0 - s)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 1, 1)."""
        return (self.r * (1.0 - 2.0 * s))[:, :, None]

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point of ``(0, 1)``."""
        return np.array([0.3141592])
