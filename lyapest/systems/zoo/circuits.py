"""Piecewise-linear circuits and periodically forced oscillators.

The piecewise-linear fields are continuous with a Jacobian that is constant on
each piece and jumps at the breakpoints; the forced oscillators are written
autonomously with the forcing phase ``phi`` as a third, periodic coordinate
(``phi' = omega``; its exponent is exactly 0). Exponents: natural log per
unit time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem
from lyapest.systems.zoo._facts import SPROTT_2003, ZooFacts, field, jacobian_matrix

__all__ = ["Chua", "PiecewiseLinearJerk", "Ueda", "DuffingTwoWell"]


@dataclass(frozen=True, eq=False)
class Chua(FlowSystem):
    r"""Chua's circuit with the piecewise-linear diode (double scroll).

    :math:`\dot x = \alpha (y - x - h(x)),\ \dot y = x - y + z,\ \dot z = -\beta y`,
    :math:`h(x) = m_1 x + \tfrac12 (m_0 - m_1)(|x + 1| - |x - 1|)`.
    """

    name: ClassVar[str] = "zoo.chua"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="circuit",
        equations="L. O. Chua, M. Komuro and T. Matsumoto, IEEE Trans. Circuits Syst. 33, "
        "1072 (1986)",
        exponents=(0.3271, 0.0, -2.5197),
        exponents_source=SPROTT_2003,
        tolerance=5e-3,
    )

    alpha: float = 9.0
    beta: float = 100.0 / 7.0
    m0: float = -8.0 / 7.0
    m1: float = -5.0 / 7.0
    dt: float = 0.01

    def _diode(self, x):
        h = self.m1 * x + 0.5 * (self.m0 - self.m1) * (np.abs(x + 1) - np.abs(x - 1))
        slope = np.where(np.abs(x) < 1, self.m0, self.m1)
        return h, slope

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        h, _ = self._diode(x)
        return field(self.alpha * (y - x - h), x - y + z, -self.beta * y)

    def jacobian(self, s, u):
        """``dF/ds``, piecewise constant, shape (batch, 3, 3)."""
        _, slope = self._diode(s[:, 0])
        a = self.alpha
        return jacobian_matrix(
            [[-a * (1 + slope), a, 0], [1, -1, 1], [0, -self.beta, 0]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.7, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class PiecewiseLinearJerk(FlowSystem):
    r"""Simplest piecewise-linear jerk: :math:`\dddot x = -A \ddot x - \dot x + |x| - 1`."""

    name: ClassVar[str] = "zoo.pwl_jerk"
    state_names: ClassVar[tuple[str, ...]] = ("x", "x_dot", "x_ddot")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="circuit",
        equations="S. J. Linz and J. C. Sprott, Phys. Lett. A 259, 240 (1999)",
        exponents=(0.0362, 0.0, -0.6362),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )

    A: float = 0.6
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y, z, -self.A * z - y + np.abs(x) - 1)

    def jacobian(self, s, u):
        """``dF/ds``, piecewise constant, shape (batch, 3, 3)."""
        x = s[:, 0]
        return jacobian_matrix([[0, 1, 0], [0, 0, 1], [np.sign(x), -1, -self.A]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.0, -1.0, 0.0])


class _ForcedOscillator(FlowSystem):
    """``x'' = g(x, x') + A sin(phi)``, ``phi' = omega``; ``g`` from the subclass."""

    state_names: ClassVar[tuple[str, ...]] = ("x", "x_dot", "phi")
    state_periods: ClassVar[tuple[float | None, ...]] = (None, None, 2 * np.pi)

    def _restoring(self, x, y):  # (force, d force / dx, d force / dy)
        raise NotImplementedError

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, phi = s.T
        g, _, _ = self._restoring(x, y)
        return field(y, g + self.A * np.sin(phi), np.full_like(x, self.omega))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, phi = s.T
        _, gx, gy = self._restoring(x, y)
        return jacobian_matrix([[0, 1, 0], [gx, gy, self.A * np.cos(phi)], [0, 0, 0]], s.shape[0])


@dataclass(frozen=True, eq=False)
class Ueda(_ForcedOscillator):
    r"""Ueda's forced hardening oscillator: :math:`\ddot x + b \dot x + x^3 = A \sin \omega t`."""

    name: ClassVar[str] = "zoo.ueda"
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="oscillator",
        equations="Y. Ueda, J. Stat. Phys. 20, 181 (1979)",
        exponents=(0.1034, 0.0, -0.1534),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )

    b: float = 0.05
    A: float = 7.5
    omega: float = 1.0
    dt: float = 0.02

    def _restoring(self, x, y):
        return -self.b * y - x**3, -3 * x * x, -self.b

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([2.5, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class DuffingTwoWell(_ForcedOscillator):
    r"""Forced two-well Duffing: :math:`\ddot x + b \dot x - x + x^3 = A \sin \omega t`."""

    name: ClassVar[str] = "zoo.duffing_two_well"
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="oscillator",
        equations="P. J. Holmes, Phil. Trans. R. Soc. A 292, 419 (1979)",
        exponents=(0.1497, 0.0, -0.3997),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )

    b: float = 0.25
    A: float = 0.4
    omega: float = 1.0
    dt: float = 0.02

    def _restoring(self, x, y):
        return -self.b * y + x - x**3, 1 - 3 * x * x, -self.b

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.2, 0.0, 0.0])
