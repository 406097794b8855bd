"""Cart-pole: a pendulum on a cart pushed by a horizontal force."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from lyapest.systems._mechanics import kinetic_energy, second_order_field
from lyapest.systems.base import FlowSystem, SystemFacts
from lyapest.systems.registry import register


@register
@dataclass(frozen=True, eq=False)
class CartPole(FlowSystem):
    r"""Frictionless cart-pole with a point-mass pole.

    State ``(x, x_dot, theta, theta_dot)``: cart position in m, pole angle in
    rad from hanging down (upright is ``pi``). Action: force on the cart in N.
    With ``q = (x, theta)``, ``s = sin(theta)``, ``c = cos(theta)``:

    .. math::

        \begin{pmatrix} M + m & m l c \\ m l c & m l^2 \end{pmatrix} \ddot q =
        \begin{pmatrix} F + m l s \dot\theta^2 \\ -m g l s \end{pmatrix}

    Parameters
    ----------
    cart_mass, pole_mass, length, gravity : float
        kg, kg, m (pivot to the pole's mass), m/s².
    """

    name: ClassVar[str] = "cartpole"
    state_names: ClassVar[tuple[str, ...]] = ("x", "x_dot", "theta", "theta_dot")
    action_names: ClassVar[tuple[str, ...]] = ("force",)
    state_periods: ClassVar[tuple] = (None, None, 2 * np.pi, None)
    # Cart limits follow gymnasium's CartPole (±2.4 m); the pole's velocity range
    # covers 2 sqrt(g/l) = 8.9 rad/s. The dynamics do not depend on the cart's
    # position or velocity (Galilean invariance), so neither does the spectrum.
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Cart-pole",
        units={"x": "m", "x_dot": "m/s", "theta": "rad", "theta_dot": "rad/s"},
        ranges={"x": (-2.4, 2.4), "x_dot": (-5.0, 5.0), "theta_dot": (-10.0, 10.0)},
        horizon_seconds=0.4,
        planes=(("theta", "theta_dot"),),
        invariant_coordinates=("x", "x_dot"),
        action_limit=2.0,
        control_dt=0.1,
        report_grid=61,
        spearman_target=0.85,
        upright_tolerance=0.2,
    )
    positive_params: ClassVar[tuple[str, ...]] = ("cart_mass", "pole_mass", "length")
    #: Sign of the centrifugal force ``m l sin(θ) θ̇²`` on the cart: +1 is physics;
    #: :class:`PaperCartPole` has -1.
    centrifugal_sign: ClassVar[float] = 1.0

    cart_mass: float = 1.0
    pole_mass: float = 0.1
    length: float = 0.5
    gravity: float = 9.81
    dt: float = 0.01

    def _mass(self, cos_theta):
        m, l = self.pole_mass, self.length
        return self.cart_mass + m, m * l * cos_theta, m * l * l

    def dynamics(self, x, u, with_jacobians=False):
        """Field on ``(x, x_dot, theta, theta_dot)`` and its Jacobians."""
        m, l, g = self.pole_mass, self.length, self.gravity
        theta, omega = x[:, 2], x[:, 3]
        s, c = np.sin(theta), np.cos(theta)
        mass = self._mass(c)
        k = self.centrifugal_sign
        force = (u[:, 0] + k * m * l * s * omega**2, -m * g * l * s)
        if not with_jacobians:
            return second_order_field(x, mass, force)
        dmass = {2: (0.0, -m * l * s, 0.0)}
        df1 = np.zeros_like(x)
        df1[:, 2] = k * m * l * c * omega**2
        df1[:, 3] = 2.0 * k * m * l * s * omega
        df2 = np.zeros_like(x)
        df2[:, 2] = -m * g * l * c
        du = (np.ones((x.shape[0], 1)), np.zeros((x.shape[0], 1)))
        return second_order_field(x, mass, force, True, dmass, (df1, df2), du)

    def energy(self, x) -> np.ndarray:
        """Total energy in J, zero at rest; ``2 m g l`` with the pole upright at rest."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        mgl = self.pole_mass * self.gravity * self.length
        e = kinetic_energy(x, self._mass(np.cos(x[:, 2]))) + mgl * (1.0 - np.cos(x[:, 2]))
        return e

    @property
    def upright(self) -> np.ndarray:
        """Pole upright, cart at the origin, at rest."""
        return np.array([0.0, 0.0, np.pi, 0.0])


@register
@dataclass(frozen=True, eq=False)
class PaperCartPole(CartPole):
    r"""The cart-pole of the SuPLE authors' public code, with its reversed centrifugal force.

    The authors' ``cartpole_le_v0.py`` (GitHub ``phunguyen1195/TruncLE``,
    ``Custom_envs/Custom_envs/envs/cartpole_le_v0.py``, lines 77-94, and
    ``Precal_scripts/precal_cartpole.py``) hard-codes its equations with
    numbers. Read back, they are a point-mass cart-pole with cart mass
    ``21/11 ≈ 1.909`` kg, pole mass ``1/11 ≈ 0.0909`` kg, length 1.1 m and
    g = 9.8 m/s², except that the centrifugal force ``m l sin(θ) θ̇²`` has
    the opposite sign (in both the cart's and the pole's equation, which
    both inherit it through the mass matrix):

    .. math::
        \begin{pmatrix} M + m & m l c \\ m l c & m l^2 \end{pmatrix} \ddot q =
        \begin{pmatrix} F - m l s \dot\theta^2 \\ -m g l s \end{pmatrix}

    Their state has θ = 0 upright and a cart axis pointing the other way;
    here, as for every lyapest robot, θ is measured from hanging down
    (``θ = θ_theirs + π``) and ``x = -x_theirs`` (with ``F`` in the
    direction of ``x``), which turns their equations into the ones above
    exactly. The pole's equation uses neither ``x`` nor ``ẋ``. The energy is
    the physical cart-pole's, which these equations do not conserve.
    """

    name: ClassVar[str] = "cartpole_paper"
    centrifugal_sign: ClassVar[float] = -1.0
    facts: ClassVar[SystemFacts] = replace(
        CartPole.facts,
        title="Cart-pole (authors' equations)",
        ranges={"x": (-2.0, 2.0), "x_dot": (-1.0, 1.0), "theta_dot": (-8.0, 8.0)},
    )

    cart_mass: float = 21.0 / 11.0
    pole_mass: float = 1.0 / 11.0
    length: float = 1.1
    gravity: float = 9.8
