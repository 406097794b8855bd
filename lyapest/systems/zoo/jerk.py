r"""Sprott's simple chaotic flows and jerk equations :math:`\dddot x = J(x, \dot x, \ddot x)`.

Most of them are weakly chaotic: a largest exponent of a few hundredths per
unit time against a mean period of several time units. Sprott's cases B–S are
from Sprott (1994), whose table quotes the largest exponent to three decimals
(case B is the diffusionless Lorenz flow, ``zoo.diffusionless_lorenz``, after
a change of variables, so it is not repeated). Exponents: natural log per
unit time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem
from lyapest.systems.zoo._facts import SPROTT_2003, ZooFacts, field, jacobian_matrix

__all__ = [
    "SprottC",
    "SprottD",
    "SprottE",
    "SprottF",
    "SprottJ",
    "SprottS",
    "QuadraticJerk",
    "CubicJerk",
    "Windmi",
]

_XYZ = ("x", "y", "z")
_SPROTT_1994 = "J. C. Sprott, Phys. Rev. E 50, R647 (1994)"
_JERK = ("x", "x_dot", "x_ddot")


def _sprott_case(letter: str, lam1: float) -> ZooFacts:
    return ZooFacts(
        family="flow",
        equations=f"{_SPROTT_1994}, case {letter}",
        exponents=(lam1,),
        exponents_source=f"{_SPROTT_1994}, Table I",
        tolerance=5e-3,
    )


@dataclass(frozen=True, eq=False)
class SprottC(FlowSystem):
    r"""Sprott C: :math:`\dot x = yz,\ \dot y = x - y,\ \dot z = 1 - x^2`."""

    name: ClassVar[str] = "zoo.sprott_c"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("C", 0.163)
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y * z, x - y, 1 - x * x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, z, y], [1, -1, 0], [-2 * x, 0, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class SprottD(FlowSystem):
    r"""Sprott D: :math:`\dot x = -y,\ \dot y = x + z,\ \dot z = xz + 3y^2`."""

    name: ClassVar[str] = "zoo.sprott_d"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("D", 0.103)
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(-y, x + z, x * z + 3 * y * y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, -1, 0], [1, 0, 1], [z, 6 * y, x]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class SprottE(FlowSystem):
    r"""Sprott E: :math:`\dot x = yz,\ \dot y = x^2 - y,\ \dot z = 1 - 4x`."""

    name: ClassVar[str] = "zoo.sprott_e"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("E", 0.078)
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y * z, x * x - y, 1 - 4 * x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, z, y], [2 * x, -1, 0], [-4, 0, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class SprottF(FlowSystem):
    r"""Sprott F: :math:`\dot x = y + z,\ \dot y = -x + a y,\ \dot z = x^2 - z`."""

    name: ClassVar[str] = "zoo.sprott_f"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("F", 0.117)
    a: float = 0.5
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y + z, -x + self.a * y, x * x - z)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 1, 1], [-1, self.a, 0], [2 * x, 0, -1]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class SprottJ(FlowSystem):
    r"""Sprott J: :math:`\dot x = 2z,\ \dot y = -2y + z,\ \dot z = -x + y + y^2`."""

    name: ClassVar[str] = "zoo.sprott_j"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("J", 0.076)
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(2 * z, -2 * y + z, -x + y + y * y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 0, 2], [0, -2, 1], [-1, 1 + 2 * y, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class SprottS(FlowSystem):
    r"""Sprott S: :math:`\dot x = -x - 4y,\ \dot y = x + z^2,\ \dot z = 1 + x`."""

    name: ClassVar[str] = "zoo.sprott_s"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = _sprott_case("S", 0.188)
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(-x - 4 * y, x + z * z, 1 + x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[-1, -4, 0], [1, 0, 2 * z], [1, 0, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class QuadraticJerk(FlowSystem):
    r"""Simplest quadratic dissipative jerk: :math:`\dddot x = -A \ddot x + \dot x^2 - x`."""

    name: ClassVar[str] = "zoo.quadratic_jerk"
    state_names: ClassVar[tuple[str, ...]] = _JERK
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="jerk",
        equations="J. C. Sprott, Phys. Lett. A 228, 271 (1997)",
        exponents=(0.0551, 0.0, -2.0721),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )
    A: float = 2.017
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y, z, -self.A * z + y * y - x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 1, 0], [0, 0, 1], [-1, 2 * y, -self.A]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-0.9, 0.0, 0.5])


@dataclass(frozen=True, eq=False)
class CubicJerk(FlowSystem):
    r"""Simplest cubic jerk: :math:`\dddot x = -A \ddot x + x \dot x^2 - x`."""

    name: ClassVar[str] = "zoo.cubic_jerk"
    state_names: ClassVar[tuple[str, ...]] = _JERK
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="jerk",
        equations="J.-M. Malasoma, Phys. Lett. A 264, 383 (2000)",
        exponents=(0.0837, 0.0, -2.1117),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )
    A: float = 2.028
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y, z, -self.A * z + x * y * y - x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 1, 0], [0, 0, 1], [y * y - 1, 2 * x * y, -self.A]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.0, 0.96, 0.0])


@dataclass(frozen=True, eq=False)
class Windmi(FlowSystem):
    r"""WINDMI magnetospheric model as a jerk: :math:`\dddot x = -a \ddot x - \dot x + b - e^x`."""

    name: ClassVar[str] = "zoo.windmi"
    state_names: ClassVar[tuple[str, ...]] = _JERK
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="jerk",
        equations="W. Horton and I. Doxas, J. Geophys. Res. 103, 4561 (1998); jerk form in "
        + SPROTT_2003,
        note="published exponents not confirmed here; the model path gives the reference",
    )
    a: float = 0.7
    b: float = 2.5
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y, z, -self.a * z - y + self.b - np.exp(x))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 1, 0], [0, 0, 1], [-np.exp(x), -1, -self.a]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.0, 0.8, 0.0])
