"""Classic three-dimensional chaotic flows with quadratic or trigonometric fields.

Exponents are natural log per unit time. Values quoted from Sprott (2003)
carry four decimals from finite runs; their tolerance is a few units in the
last place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem
from lyapest.systems.zoo._facts import SPROTT_2003, ZooFacts, field, jacobian_matrix

__all__ = [
    "Chen",
    "Lu",
    "DiffusionlessLorenz",
    "Thomas",
    "Halvorsen",
    "BurkeShaw",
    "Rucklidge",
    "Lorenz84",
    "ShimizuMorioka",
    "MooreSpiegel",
    "HindmarshRose",
]

_XYZ = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Chen(FlowSystem):
    r"""Chen: :math:`\dot x = a(y - x),\ \dot y = (c - a)x - xz + cy,\ \dot z = xy - bz`."""

    name: ClassVar[str] = "zoo.chen"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="G. Chen and T. Ueta, Int. J. Bifurcation Chaos 9, 1465 (1999)",
        exponents=(2.0272, 0.0, -12.0272),
        exponents_source=SPROTT_2003,
        tolerance=5e-3,
    )

    a: float = 35.0
    b: float = 3.0
    c: float = 28.0
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        a, b, c = self.a, self.b, self.c
        return field(a * (y - x), (c - a) * x - x * z + c * y, x * y - b * z)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        a, b, c = self.a, self.b, self.c
        return jacobian_matrix([[-a, a, 0], [c - a - z, c, -x], [y, x, -b]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-10.0, 0.0, 37.0])


@dataclass(frozen=True, eq=False)
class Lu(FlowSystem):
    r"""Lü: :math:`\dot x = a(y - x),\ \dot y = -xz + cy,\ \dot z = xy - bz`."""

    name: ClassVar[str] = "zoo.lu"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="J. Lü and G. Chen, Int. J. Bifurcation Chaos 12, 659 (2002)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    a: float = 36.0
    b: float = 3.0
    c: float = 20.0
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(self.a * (y - x), -x * z + self.c * y, x * y - self.b * z)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        a, b, c = self.a, self.b, self.c
        return jacobian_matrix([[-a, a, 0], [-z, c, -x], [y, x, -b]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 2.0, 15.0])


@dataclass(frozen=True, eq=False)
class DiffusionlessLorenz(FlowSystem):
    r"""Diffusionless Lorenz: :math:`\dot x = -y - x,\ \dot y = -xz,\ \dot z = xy + R`."""

    name: ClassVar[str] = "zoo.diffusionless_lorenz"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="G. van der Schrier and L. R. M. Maas, Physica D 141, 19 (2000)",
        exponents=(0.2101, 0.0, -1.2101),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )

    R: float = 1.0
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(-y - x, -x * z, x * y + self.R)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[-1, -1, 0], [-z, 0, -x], [y, x, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, -1.0, 0.01])


@dataclass(frozen=True, eq=False)
class Thomas(FlowSystem):
    r"""Thomas' cyclically symmetric flow: :math:`\dot x = \sin y - b x` and cyclic."""

    name: ClassVar[str] = "zoo.thomas"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="R. Thomas, Int. J. Bifurcation Chaos 9, 1889 (1999)",
        exponents=(0.0349, 0.0, -0.5749),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )

    b: float = 0.18
    dt: float = 0.05

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        b = self.b
        return field(np.sin(y) - b * x, np.sin(z) - b * y, np.sin(x) - b * z)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        b = self.b
        return jacobian_matrix(
            [[-b, np.cos(y), 0], [0, -b, np.cos(z)], [np.cos(x), 0, -b]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class Halvorsen(FlowSystem):
    r"""Halvorsen: :math:`\dot x = -a x - 4y - 4z - y^2` and cyclic."""

    name: ClassVar[str] = "zoo.halvorsen"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="A. Halvorsen, as given in " + SPROTT_2003,
        exponents=(0.7899, 0.0, -4.6005),
        exponents_source=SPROTT_2003,
        tolerance=5e-3,
    )

    a: float = 1.27
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        a = self.a
        return field(
            -a * x - 4 * y - 4 * z - y * y,
            -a * y - 4 * z - 4 * x - z * z,
            -a * z - 4 * x - 4 * y - x * x,
        )

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        a = self.a
        return jacobian_matrix(
            [[-a, -4 - 2 * y, -4], [-4, -a, -4 - 2 * z], [-4 - 2 * x, -4, -a]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-5.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class BurkeShaw(FlowSystem):
    r"""Burke–Shaw: :math:`\dot x = -U(x + y),\ \dot y = -y - Uxz,\ \dot z = Uxy + V`."""

    name: ClassVar[str] = "zoo.burke_shaw"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="R. Shaw, Z. Naturforsch. 36a, 80 (1981)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    U: float = 10.0
    V: float = 4.272
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        U, V = self.U, self.V
        return field(-U * (x + y), -y - U * x * z, U * x * y + V)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        U = self.U
        return jacobian_matrix([[-U, -U, 0], [-U * z, -1, -U * x], [U * y, U * x, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.6, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class Rucklidge(FlowSystem):
    r"""Rucklidge: :math:`\dot x = -\kappa x + \lambda y - yz,\ \dot y = x,\ \dot z = -z + y^2`."""

    name: ClassVar[str] = "zoo.rucklidge"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="A. M. Rucklidge, J. Fluid Mech. 237, 209 (1992)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    kappa: float = 2.0
    lam: float = 6.7
    dt: float = 0.01

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(-self.kappa * x + self.lam * y - y * z, x, -z + y * y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix(
            [[-self.kappa, self.lam - z, -y], [1, 0, 0], [0, 2 * y, -1]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 0.0, 4.5])


@dataclass(frozen=True, eq=False)
class Lorenz84(FlowSystem):
    r"""Lorenz-84 Hadley circulation.

    :math:`\dot x = -y^2 - z^2 - a x + a F,\ \dot y = xy - bxz - y + G,\ \dot z = bxy + xz - z`.
    """

    name: ClassVar[str] = "zoo.lorenz84"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="E. N. Lorenz, Tellus A 36, 98 (1984)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    a: float = 0.25
    b: float = 4.0
    F: float = 8.0
    G: float = 1.0
    dt: float = 0.01

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        a, b = self.a, self.b
        return field(
            -y * y - z * z - a * x + a * self.F,
            x * y - b * x * z - y + self.G,
            b * x * y + x * z - z,
        )

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        a, b = self.a, self.b
        return jacobian_matrix(
            [[-a, -2 * y, -2 * z], [y - b * z, x - 1, -b * x], [b * y + z, b * x, x - 1]],
            s.shape[0],
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([1.0, 1.0, 1.0])


@dataclass(frozen=True, eq=False)
class ShimizuMorioka(FlowSystem):
    r"""Shimizu–Morioka: :math:`\dot x = y,\ \dot y = x - a y - xz,\ \dot z = -b z + x^2`."""

    name: ClassVar[str] = "zoo.shimizu_morioka"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="T. Shimizu and N. Morioka, Phys. Lett. A 76, 201 (1980)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    a: float = 0.75
    b: float = 0.45
    dt: float = 0.02

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        return field(y, x - self.a * y - x * z, -self.b * z + x * x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        return jacobian_matrix([[0, 1, 0], [1 - z, -self.a, -x], [2 * x, 0, -self.b]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class MooreSpiegel(FlowSystem):
    r"""Moore–Spiegel thermosolutal oscillator.

    :math:`\dot x = y,\ \dot y = z,\ \dot z = -z - (T - R + R x^2) y - T x`.
    """

    name: ClassVar[str] = "zoo.moore_spiegel"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="D. W. Moore and E. A. Spiegel, Astrophys. J. 143, 871 (1966)",
        note="published exponents not confirmed here; the model path gives the reference",
    )

    T: float = 6.0
    R: float = 20.0
    dt: float = 0.005

    def vector_field(self, s, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = s.T
        T, R = self.T, self.R
        return field(y, z, -z - (T - R + R * x * x) * y - T * x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = s.T
        T, R = self.T, self.R
        return jacobian_matrix(
            [[0, 1, 0], [0, 0, 1], [-2 * R * x * y - T, -(T - R + R * x * x), -1]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class HindmarshRose(FlowSystem):
    r"""Hindmarsh–Rose neuron in its chaotic bursting regime: weak chaos.

    :math:`\dot x = y - a x^3 + b x^2 - z + I,\ \dot y = c - d x^2 - y,\
    \dot z = r (s (x - x_R) - z)`.

    The fast pair ``(x, y)`` spikes about every 8 time units; the slow
    adaptation current ``z`` (time scale ``1/r = 200``) switches bursts on
    and off. The chaos lives in the slow switching, so ``lambda_1`` (about
    0.011) is under a tenth of an exponent per mean period of ``x``: the
    zoo's weakly chaotic flow (``lambda_1 T < 0.1``). The most negative
    exponent (about -8.5) sets the step.
    """

    name: ClassVar[str] = "zoo.hindmarsh_rose"
    state_names: ClassVar[tuple[str, ...]] = _XYZ
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="flow",
        equations="J. L. Hindmarsh and R. M. Rose, Proc. R. Soc. Lond. B 221, 87 (1984)",
        note="published exponents not confirmed here; the model path gives the reference "
        "(r = 0.005, I = 3.25: the classical chaotic-bursting parameters)",
    )

    a: float = 1.0
    b: float = 3.0
    c: float = 1.0
    d: float = 5.0
    s: float = 4.0
    x_rest: float = -1.6
    r: float = 0.005
    current: float = 3.25
    dt: float = 0.01

    # The state is ``state`` here: ``s`` is the model's own parameter name.
    def vector_field(self, state, u):
        """Right-hand side, shape (batch, 3)."""
        x, y, z = state.T
        return field(
            y - self.a * x**3 + self.b * x**2 - z + self.current,
            self.c - self.d * x**2 - y,
            self.r * (self.s * (x - self.x_rest) - z),
        )

    def jacobian(self, state, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        x, y, z = state.T
        return jacobian_matrix(
            [
                [-3 * self.a * x * x + 2 * self.b * x, 1, -1],
                [-2 * self.d * x, -1, 0],
                [self.r * self.s, 0, -self.r],
            ],
            state.shape[0],
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor (inside a burst)."""
        return np.array([-1.0, -5.0, 3.0])
