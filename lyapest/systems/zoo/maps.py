"""Chaotic maps: dissipative and area-preserving two-dimensional maps, one-dimensional maps.

Exponents: natural log per iteration. Where a coordinate is taken modulo a
period the class declares it in ``state_periods`` and the map returns it in
``[0, p)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import MapSystem
from lyapest.systems.zoo._facts import SPROTT_2003, ZooFacts, field, jacobian_matrix

__all__ = [
    "Lozi",
    "Ikeda",
    "Tinkerbell",
    "DelayedLogistic",
    "Burgers",
    "DuffingMap",
    "DissipativeStandard",
    "HenonGeneralized",
    "Standard",
    "Cat",
    "Gingerbreadman",
    "KaplanYorke",
    "Zaslavsky",
    "Tent",
    "Bernoulli",
    "Sine",
]

_XY = ("x", "y")
_TWO_PI = 2 * np.pi
_UNCONFIRMED = "published exponents not confirmed here; the model path gives the reference"


@dataclass(frozen=True, eq=False)
class Lozi(MapSystem):
    r"""Lozi map (piecewise-linear Hénon): :math:`x' = 1 - a|x| + y,\ y' = b x`."""

    name: ClassVar[str] = "zoo.lozi"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="R. Lozi, J. Phys. Colloques 39, C5-9 (1978)",
        exponents=(0.47023, -1.16338),
        exponents_source=SPROTT_2003,
        tolerance=1e-3,
    )
    a: float = 1.7
    b: float = 0.5

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(1 - self.a * np.abs(x) + y, self.b * x)

    def jacobian(self, s, u):
        """``dF/ds``, piecewise constant, shape (batch, 2, 2)."""
        x = s[:, 0]
        return jacobian_matrix([[-self.a * np.sign(x), 1], [self.b, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-0.1, 0.1])


@dataclass(frozen=True, eq=False)
class Ikeda(MapSystem):
    r"""Ikeda map of a ring cavity.

    :math:`x' = \gamma + \mu (x \cos\phi - y \sin\phi),\ y' = \mu (x \sin\phi + y \cos\phi)`,
    :math:`\phi = \beta - \alpha / (1 + x^2 + y^2)`.
    """

    name: ClassVar[str] = "zoo.ikeda"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="K. Ikeda, Opt. Commun. 30, 257 (1979)",
        exponents=(0.50760, -0.71832),
        exponents_source=SPROTT_2003,
        tolerance=1e-3,
    )
    alpha: float = 6.0
    beta: float = 0.4
    gamma: float = 1.0
    mu: float = 0.9

    def _phase(self, x, y):
        r2 = 1 + x * x + y * y
        return self.beta - self.alpha / r2, 2 * self.alpha / (r2 * r2)

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        phi, _ = self._phase(x, y)
        c, sn = np.cos(phi), np.sin(phi)
        return field(self.gamma + self.mu * (x * c - y * sn), self.mu * (x * sn + y * c))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        x, y = s.T
        phi, k = self._phase(x, y)  # d phi / dx = k x, d phi / dy = k y
        c, sn, mu = np.cos(phi), np.sin(phi), self.mu
        p, q = -x * sn - y * c, x * c - y * sn  # d/d phi of the rotated (x, y)
        return jacobian_matrix(
            [
                [mu * (c + p * k * x), mu * (-sn + p * k * y)],
                [mu * (sn + q * k * x), mu * (c + q * k * y)],
            ],
            s.shape[0],
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1])


@dataclass(frozen=True, eq=False)
class Tinkerbell(MapSystem):
    r"""Tinkerbell map: :math:`x' = x^2 - y^2 + a x + b y,\ y' = 2xy + c x + d y`."""

    name: ClassVar[str] = "zoo.tinkerbell"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="H. E. Nusse and J. A. Yorke, Dynamics: Numerical Explorations, Springer (1994)",
        note=_UNCONFIRMED,
    )
    a: float = 0.9
    b: float = -0.6013
    c: float = 2.0
    d: float = 0.5

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(x * x - y * y + self.a * x + self.b * y, 2 * x * y + self.c * x + self.d * y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        x, y = s.T
        return jacobian_matrix(
            [[2 * x + self.a, -2 * y + self.b], [2 * y + self.c, 2 * x + self.d]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-0.72, -0.64])


@dataclass(frozen=True, eq=False)
class DelayedLogistic(MapSystem):
    r"""Delayed logistic map: :math:`x' = A x (1 - y),\ y' = x`."""

    name: ClassVar[str] = "zoo.delayed_logistic"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="D. G. Aronson, M. A. Chory, G. R. Hall and R. P. McGehee, Commun. Math. "
        "Phys. 83, 303 (1982)",
        exponents=(0.18312, -1.24199),
        exponents_source=SPROTT_2003,
        tolerance=1e-3,
    )
    A: float = 2.27

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(self.A * x * (1 - y), x)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        x, y = s.T
        return jacobian_matrix([[self.A * (1 - y), -self.A * x], [1, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.001, 0.001])


@dataclass(frozen=True, eq=False)
class Burgers(MapSystem):
    r"""Burgers' map: :math:`x' = a x - y^2,\ y' = b y + x y`."""

    name: ClassVar[str] = "zoo.burgers"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="R. R. Whitehead and N. MacDonald, Physica D 13, 401 (1984)",
        note=_UNCONFIRMED,
    )
    a: float = 0.75
    b: float = 1.75

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(self.a * x - y * y, self.b * y + x * y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        x, y = s.T
        return jacobian_matrix([[self.a, -2 * y], [y, self.b + x]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([-0.1, 0.1])


@dataclass(frozen=True, eq=False)
class DuffingMap(MapSystem):
    r"""Holmes' Duffing map: :math:`x' = y,\ y' = -b x + a y - y^3` (determinant ``b``)."""

    name: ClassVar[str] = "zoo.duffing_map"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="P. J. Holmes, Phil. Trans. R. Soc. A 292, 419 (1979)",
        note=_UNCONFIRMED,
    )
    a: float = 2.75
    b: float = 0.2

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(y, -self.b * x + self.a * y - y**3)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        y = s[:, 1]
        return jacobian_matrix([[0, 1], [-self.b, self.a - 3 * y * y]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1])


@dataclass(frozen=True, eq=False)
class DissipativeStandard(MapSystem):
    r"""Dissipative standard map: :math:`y' = b y + k \sin x,\ x' = x + y'` (mod :math:`2\pi`)."""

    name: ClassVar[str] = "zoo.dissipative_standard"
    state_names: ClassVar[tuple[str, ...]] = _XY
    state_periods: ClassVar[tuple[float | None, ...]] = (_TWO_PI, _TWO_PI)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="G. Schmidt and B. W. Wang, Phys. Rev. A 32, 2994 (1985)",
        exponents=(1.46810, -3.77069),
        exponents_source=SPROTT_2003,
        tolerance=3e-3,
    )
    b: float = 0.1
    k: float = 8.8

    def vector_field(self, s, u):
        """The map, shape (batch, 2), in ``[0, 2 pi)``."""
        x, y = s.T
        y_new = self.b * y + self.k * np.sin(x)
        return field(np.mod(x + y_new, _TWO_PI), np.mod(y_new, _TWO_PI))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        kc = self.k * np.cos(s[:, 0])
        return jacobian_matrix([[1 + kc, self.b], [kc, self.b]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1])


@dataclass(frozen=True, eq=False)
class HenonGeneralized(MapSystem):
    r"""Generalised (3-D) Hénon map: :math:`x' = a - y^2 - b z,\ y' = x,\ z' = y`."""

    name: ClassVar[str] = "zoo.henon_3d"
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="G. Baier and M. Klein, Phys. Lett. A 151, 281 (1990)",
        note=_UNCONFIRMED,
    )
    a: float = 1.76
    b: float = 0.1

    def vector_field(self, s, u):
        """The map, shape (batch, 3)."""
        x, y, z = s.T
        return field(self.a - y * y - self.b * z, x, y)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 3, 3)."""
        y = s[:, 1]
        return jacobian_matrix([[0, -2 * y, -self.b], [1, 0, 0], [0, 1, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1, 0.1])


@dataclass(frozen=True, eq=False)
class Standard(MapSystem):
    r"""Chirikov's standard map: :math:`p' = p + K \sin x,\ x' = x + p'`, both mod :math:`2\pi`.

    Canonical coordinates ``(x, p)``: area-preserving, so the exponents come
    in a ``±`` pair.
    """

    name: ClassVar[str] = "zoo.standard"
    state_names: ClassVar[tuple[str, ...]] = ("x", "p")
    state_periods: ClassVar[tuple[float | None, ...]] = (_TWO_PI, _TWO_PI)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="conservative map",
        equations="B. V. Chirikov, Phys. Rep. 52, 263 (1979)",
        note="for large K, lambda_1 -> ln(K/2) (Chirikov 1979), an asymptotic estimate "
        "only; the model path gives the reference",
    )
    K: float = 6.0

    def vector_field(self, s, u):
        """The map, shape (batch, 2), in ``[0, 2 pi)``."""
        x, p = s.T
        p_new = p + self.K * np.sin(x)
        return field(np.mod(x + p_new, _TWO_PI), np.mod(p_new, _TWO_PI))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2), determinant 1."""
        kc = self.K * np.cos(s[:, 0])
        return jacobian_matrix([[1 + kc, 1], [kc, 1]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A point of the chaotic sea."""
        return np.array([0.5, 0.3])


@dataclass(frozen=True, eq=False)
class Cat(MapSystem):
    r"""Arnold's cat map: :math:`x' = 2x + y,\ y' = x + y` (mod 1); exponents ``±ln phi^2``."""

    name: ClassVar[str] = "zoo.cat"
    state_names: ClassVar[tuple[str, ...]] = _XY
    state_periods: ClassVar[tuple[float | None, ...]] = (1.0, 1.0)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="conservative map",
        equations="V. I. Arnold and A. Avez, Ergodic Problems of Classical Mechanics, "
        "Benjamin (1968)",
        exponents=(float(np.log((3 + np.sqrt(5)) / 2)), -float(np.log((3 + np.sqrt(5)) / 2))),
        exponents_source="exact: log |eigenvalues| of the constant Jacobian [[2, 1], [1, 1]]",
        tolerance=1e-9,
        exact=True,
    )

    def vector_field(self, s, u):
        """The map, shape (batch, 2), in ``[0, 1)``."""
        x, y = s.T
        return field(np.mod(2 * x + y, 1.0), np.mod(x + y, 1.0))

    def jacobian(self, s, u):
        """``dF/ds``, constant, shape (batch, 2, 2)."""
        return jacobian_matrix([[2, 1], [1, 1]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point of the torus."""
        return np.array([0.1234567, 0.7654321])


@dataclass(frozen=True, eq=False)
class Gingerbreadman(MapSystem):
    r"""Gingerbreadman map: :math:`x' = 1 - y + |x|,\ y' = x` (area-preserving, PWL)."""

    name: ClassVar[str] = "zoo.gingerbreadman"
    state_names: ClassVar[tuple[str, ...]] = _XY
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="conservative map",
        equations="R. L. Devaney, Physica D 10, 387 (1984)",
        note=_UNCONFIRMED,
    )

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(1 - y + np.abs(x), x)

    def jacobian(self, s, u):
        """``dF/ds``, piecewise constant, shape (batch, 2, 2)."""
        return jacobian_matrix([[np.sign(s[:, 0]), -1], [1, 0]], s.shape[0])

    @property
    def typical_state(self) -> np.ndarray:
        """Sprott's start in the chaotic region."""
        return np.array([0.5, 3.7])


@dataclass(frozen=True, eq=False)
class KaplanYorke(MapSystem):
    r"""Kaplan–Yorke map: :math:`x' = a x \bmod 1,\ y' = -b y + \cos 2\pi x` (``ln a, ln b``)."""

    name: ClassVar[str] = "zoo.kaplan_yorke"
    state_names: ClassVar[tuple[str, ...]] = _XY
    state_periods: ClassVar[tuple[float | None, ...]] = (1.0, None)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="J. L. Kaplan and J. A. Yorke, Lecture Notes in Math. 730, 204 (1979)",
        exponents=(float(np.log(3.0)), float(np.log(0.2))),
        exponents_source="exact: the Jacobian is triangular with diagonal (a, -b)",
        tolerance=1e-9,
        exact=True,
        note="a = 3 instead of the paper's 2: x -> 2x mod 1 reaches 0 exactly in binary "
        "floating point within 53 iterations",
    )
    a: float = 3.0
    b: float = 0.2

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        return field(np.mod(self.a * x, 1.0), -self.b * y + np.cos(_TWO_PI * x))

    def jacobian(self, s, u):
        """``dF/ds``, lower triangular, shape (batch, 2, 2)."""
        x = s[:, 0]
        return jacobian_matrix(
            [[self.a, 0], [-_TWO_PI * np.sin(_TWO_PI * x), -self.b]], s.shape[0]
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point."""
        return np.array([0.1234567, 0.1])


@dataclass(frozen=True, eq=False)
class Zaslavsky(MapSystem):
    r"""Zaslavsky map of a kicked damped rotor.

    :math:`x' = x + \nu(1 + \mu y) + \varepsilon\nu\mu\cos 2\pi x \pmod 1,\
    y' = e^{-r}(y + \varepsilon\cos 2\pi x)`, :math:`\mu = (1 - e^{-r})/r`;
    the Jacobian determinant is :math:`e^{-r}`.
    """

    name: ClassVar[str] = "zoo.zaslavsky"
    state_names: ClassVar[tuple[str, ...]] = _XY
    state_periods: ClassVar[tuple[float | None, ...]] = (1.0, None)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="map",
        equations="G. M. Zaslavsky, Phys. Lett. A 69, 145 (1978)",
        note=_UNCONFIRMED,
    )
    eps: float = 0.3
    nu: float = 400.0 / 3.0
    r: float = 3.0

    @property
    def _mu(self) -> float:
        return (1 - np.exp(-self.r)) / self.r

    def vector_field(self, s, u):
        """The map, shape (batch, 2)."""
        x, y = s.T
        mu, c = self._mu, np.cos(_TWO_PI * x)
        x_new = x + self.nu * (1 + mu * y) + self.eps * self.nu * mu * c
        return field(np.mod(x_new, 1.0), np.exp(-self.r) * (y + self.eps * c))

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 2, 2)."""
        x = s[:, 0]
        mu, sn, e = self._mu, np.sin(_TWO_PI * x), np.exp(-self.r)
        return jacobian_matrix(
            [
                [1 - _TWO_PI * self.eps * self.nu * mu * sn, self.nu * mu],
                [-_TWO_PI * self.eps * e * sn, e],
            ],
            s.shape[0],
        )

    @property
    def typical_state(self) -> np.ndarray:
        """A point near the attractor."""
        return np.array([0.1, 0.1])


@dataclass(frozen=True, eq=False)
class Tent(MapSystem):
    r"""Tent map :math:`x' = \mu \min(x, 1 - x)`; exponent ``ln mu`` (``|f'| = mu`` everywhere)."""

    name: ClassVar[str] = "zoo.tent"
    state_names: ClassVar[tuple[str, ...]] = ("x",)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="1-D map",
        equations="E. Ott, Chaos in Dynamical Systems, Cambridge University Press (2002)",
        exponents=(float(np.log(1.9)),),
        exponents_source="exact: |f'(x)| = mu everywhere",
        tolerance=1e-9,
        exact=True,
        note="mu = 1.9, not 2: the mu = 2 tent map reaches 0 exactly in binary floating point",
    )
    mu: float = 1.9

    def vector_field(self, s, u):
        """The map, shape (batch, 1)."""
        return self.mu * np.minimum(s, 1 - s)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 1, 1)."""
        return np.where(s < 0.5, self.mu, -self.mu)[:, :, None]

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point."""
        return np.array([0.3141592])


@dataclass(frozen=True, eq=False)
class Bernoulli(MapSystem):
    r"""Bernoulli (beta) shift :math:`x' = \beta x \bmod 1`; exponent ``ln beta``."""

    name: ClassVar[str] = "zoo.bernoulli"
    state_names: ClassVar[tuple[str, ...]] = ("x",)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="1-D map",
        equations="A. Rényi, Acta Math. Acad. Sci. Hungar. 8, 477 (1957)",
        exponents=(float(np.log(2.5)),),
        exponents_source="exact: f'(x) = beta everywhere",
        tolerance=1e-9,
        exact=True,
        note="beta = 2.5, not 2: x -> 2x mod 1 reaches 0 in binary floating point",
    )
    beta: float = 2.5

    def vector_field(self, s, u):
        """The map, shape (batch, 1), in ``[0, 1)``."""
        return np.mod(self.beta * s, 1.0)

    def jacobian(self, s, u):
        """``dF/ds``, constant, shape (batch, 1, 1)."""
        return np.full((s.shape[0], 1, 1), self.beta)

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point."""
        return np.array([0.3141592])


@dataclass(frozen=True, eq=False)
class Sine(MapSystem):
    r"""Sine map :math:`x' = A \sin(\pi x)`."""

    name: ClassVar[str] = "zoo.sine"
    state_names: ClassVar[tuple[str, ...]] = ("x",)
    facts: ClassVar[ZooFacts] = ZooFacts(
        family="1-D map",
        equations="as given in " + SPROTT_2003,
        note=_UNCONFIRMED,
    )
    A: float = 1.0

    def vector_field(self, s, u):
        """The map, shape (batch, 1)."""
        return self.A * np.sin(np.pi * s)

    def jacobian(self, s, u):
        """``dF/ds``, shape (batch, 1, 1)."""
        return (self.A * np.pi * np.cos(np.pi * s))[:, :, None]

    @property
    def typical_state(self) -> np.ndarray:
        """A generic point of ``(0, 1)``."""
        return np.array([0.3141592])
