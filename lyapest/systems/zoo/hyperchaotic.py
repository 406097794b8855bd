"""Hyperchaotic flows: two (or more) positive exponents.

Exponents: natural log per unit time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem
from lyapest.systems.zoo._facts import SPROTT_2003, ZooFacts, field, jacobian_matrix

__all__ = ["RosslerHyperchaos", "ChenHyperchaos", "LuHyperchaos", "Lorenz96"]

_UNCONFIRMED = "published exponents not confirmed here; the model path gives the reference"


@dataclass(frozen=True, eq=False)
class RosslerHyperchaos(FlowSystem):
    r"""Rössler hyperchaos.

    :math:`\dot x = -y - z,\ \dot y = x + a y + w,\ \dot z = b + xz,\ \dot w = -c z + d w`.
    """

    name: ClassVar[str] = "zoo.rossler_hyperchaos"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z", "w")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="hyperchaotic",
        equations="O. E. Rössler, Phys. Lett. A 71, 155 (1979)",
        exponents=(0.112, 0.019),
        exponents_source=SPROTT_2003,
        tolerance=5e-3,
    )

    a: float = 0.25
    b: float = 3.0
    c: float = 0.5
    d: float = 0.05
    dt: float = 0.01

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 4)."""
        x, y, z, w = s.T
        return field(-y - z, x + self.a * y + w, self.b + x * z, -self.c * z + self.d * w)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 4, 4)."""
        x, y, z, w = s.T
        return jacobian_matrix(
            [[0, -1, -1, 0], [1, self.a, 0, 1], [z, 0, x, 0], [0, 0, -self.c, self.d]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-10.0, -6.0, 0.0, 10.0])


@dataclass(frozen=True, eq=False)
class ChenHyperchaos(FlowSystem):
    r"""Hyperchaotic Chen system by state feedback.

    :math:`\dot x = a(y - x) + w,\ \dot y = dx - xz + cy,\ \dot z = xy - bz,\ \dot w = yz + rw`.
    """

    name: ClassVar[str] = "zoo.chen_hyperchaos"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z", "w")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="hyperchaotic",
        equations="Y. Li, W. K. S. Tang and G. Chen, Int. J. Bifurcation Chaos 15, 3367 (2005)",
        note=_UNCONFIRMED,
    )

    a: float = 35.0
    b: float = 3.0
    c: float = 12.0
    d: float = 7.0
    r: float = 0.5
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 4)."""
        x, y, z, w = s.T
        return field(
            self.a * (y - x) + w,
            self.d * x - x * z + self.c * y,
            x * y - self.b * z,
            y * z + self.r * w,
        )

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 4, 4)."""
        x, y, z, w = s.T
        a, b, c, d, r = self.a, self.b, self.c, self.d, self.r
        return jacobian_matrix(
            [[-a, a, 0, 1], [d - z, c, -x, 0], [y, x, -b, 0], [0, z, y, r]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-10.0, 0.0, 37.0, 10.0])


@dataclass(frozen=True, eq=False)
class LuHyperchaos(FlowSystem):
    r"""Hyperchaotic Lü system.

    :math:`\dot x = a(y - x) + w,\ \dot y = -xz + cy,\ \dot z = xy - bz,\ \dot w = xz + dw`.
    """

    name: ClassVar[str] = "zoo.lu_hyperchaos"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z", "w")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="hyperchaotic",
        equations="A. Chen, J. Lu, J. Lü and S. Yu, Physica A 364, 103 (2006)",
        note=_UNCONFIRMED + "; d = 1 rather than the paper's 1.3, where orbits from the "
        "attractor escape to infinity (2 of 16 within 200 time units here)",
    )

    a: float = 36.0
    b: float = 3.0
    c: float = 20.0
    d: float = 1.0
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 4)."""
        x, y, z, w = s.T
        return field(
            self.a * (y - x) + w, -x * z + self.c * y, x * y - self.b * z, x * z + self.d * w
        )

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 4, 4)."""
        x, y, z, w = s.T
        a, b, c, d = self.a, self.b, self.c, self.d
        return jacobian_matrix(
            [[-a, a, 0, 1], [-z, c, -x, 0], [y, x, -b, 0], [z, 0, x, d]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 1.0, 1.0, 1.0])


@dataclass(frozen=True, eq=False)
class Lorenz96(FlowSystem):
    r"""Lorenz-96 ring: :math:`\dot x_i = (x_{i+1} - x_{i-2}) x_{i-1} - x_i + F` (mod ``N``)."""

    name: ClassVar[str] = "zoo.lorenz96"
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="hyperchaotic",
        equations="E. N. Lorenz, Proc. ECMWF Seminar on Predictability, vol. 1, 1 (1996)",
        note="spectra are published for N = 36-40; the model path gives the reference at "
        "the zoo's small N",
    )

    N: int = 6
    F: float = 8.0
    dt: float = 0.005

    @property
    def state_names(self) -> tuple[str, ...]:
        """``x0 .. x{N-1}``."""
        return tuple(f"x{i}" for i in range(self.N))

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, N)."""
        return (np.roll(s, -1, 1) - np.roll(s, 2, 1)) * np.roll(s, 1, 1) - s + self.F

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, N, N)."""
        n, idx = self.N, np.arange(self.N)
        jac = np.zeros((s.shape[0], n, n))
        jac[:, idx, idx] = -1.0
        jac[:, idx, (idx + 1) % n] += s[:, (idx - 1) % n]
        jac[:, idx, (idx - 2) % n] -= s[:, (idx - 1) % n]
        jac[:, idx, (idx - 1) % n] += s[:, (idx + 1) % n] - s[:, (idx - 2) % n]
        return jac

    @property
    def typical_state(self) -> np.ndarray:
        """``F`` everywhere with a small kick (the fixed point ``x_i = F`` is unstable)."""
        x = np.full(self.N, self.F)
        x[0] += 0.01
        return x
