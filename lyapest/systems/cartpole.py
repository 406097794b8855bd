"""Cart-pole: a pendulum on a cart pushed by a horizontal force."""

from __future__ import annotations

from dataclasses import dataclass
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
        force = (u[:, 0] + m * l * s * omega**2, -m * g * l * s)
        if not with_jacobians:
            return second_order_field(x, mass, force)
        dmass = {2: (0.0, -m * l * s, 0.0)}
        df1 = np.zeros_like(x)
        df1[:, 2] = m * l * c * omega**2
        df1[:, 3] = 2.0 * m * l * s * omega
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
