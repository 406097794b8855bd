"""Double pendulum: driven at the elbow only (Acrobot), or at both joints.

One Lagrangian, two sets of actuators: :class:`DoublePendulum` has a torque at
the elbow, :class:`FullyActuatedDoublePendulum` one at the shoulder too, and
differs from it only in :meth:`DoublePendulum.joint_torques`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from lyapest.systems._mechanics import kinetic_energy, second_order_field
from lyapest.systems.base import FlowSystem, SystemFacts
from lyapest.systems.registry import register


@register
@dataclass(frozen=True, eq=False)
class DoublePendulum(FlowSystem):
    r"""Acrobot: two rigid links, torque at the elbow only.

    State ``(theta1, theta1_dot, theta2, theta2_dot)``: ``theta1`` in rad from
    hanging down, ``theta2`` relative to the first link; upright is
    ``(pi, 0, 0, 0)``. Action: elbow torque in N·m. Parameters are those of
    Sutton & Barto's Acrobot (gymnasium's ``book`` dynamics). With
    ``c2 = cos(theta2)``, ``s2 = sin(theta2)``, ``s12 = sin(theta1 + theta2)``:

    .. math::

        M_{11} &= m_1 l_{c1}^2 + m_2 (l_1^2 + l_{c2}^2 + 2 l_1 l_{c2} c_2) + I_1 + I_2 \\
        M_{12} &= m_2 (l_{c2}^2 + l_1 l_{c2} c_2) + I_2, \qquad M_{22} = m_2 l_{c2}^2 + I_2 \\
        \phi_1 &= \tau_1 + m_2 l_1 l_{c2} s_2 (2 \dot\theta_1 \dot\theta_2 + \dot\theta_2^2)
                 - (m_1 l_{c1} + m_2 l_1) g \sin\theta_1 - m_2 l_{c2} g s_{12} \\
        \phi_2 &= \tau_2 - m_2 l_1 l_{c2} s_2 \dot\theta_1^2 - m_2 l_{c2} g s_{12}

    and ``M q'' = phi``, with the shoulder torque ``tau_1 = 0`` and the elbow
    torque ``tau_2`` the action (:meth:`joint_torques`).
    """

    name: ClassVar[str] = "double_pendulum"
    state_names: ClassVar[tuple[str, ...]] = ("theta1", "theta1_dot", "theta2", "theta2_dot")
    action_names: ClassVar[tuple[str, ...]] = ("elbow_torque",)
    state_periods: ClassVar[tuple] = (2 * np.pi, None, 2 * np.pi, None)
    # The velocity ranges carry the upright state's 39 J (about 4 rad/s on the
    # shoulder or 8 rad/s on the elbow alone) with a margin; its instability is
    # slower to show than the pendulum's, hence a 2 s horizon; the report shows
    # every pair of coordinates (the paper's Figure 3), on a coarser grid, and
    # allows 0.4 rad for the flat SuPLE ridge along the elbow angle at upright.
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Double pendulum",
        units={
            "theta1": "rad",
            "theta1_dot": "rad/s",
            "theta2": "rad",
            "theta2_dot": "rad/s",
        },
        ranges={"theta1_dot": (-6.0, 6.0), "theta2_dot": (-10.0, 10.0)},
        horizon_seconds=2.0,
        planes=None,
        action_limit=2.0,
        control_dt=0.1,
        report_grid=41,
        spearman_target=0.9,
        upright_tolerance=0.4,
    )
    positive_params: ClassVar[tuple[str, ...]] = ("m1", "m2", "l1", "lc1", "lc2", "i1", "i2")

    m1: float = 1.0
    m2: float = 1.0
    l1: float = 1.0
    lc1: float = 0.5
    lc2: float = 0.5
    i1: float = 1.0
    i2: float = 1.0
    gravity: float = 9.8
    dt: float = 0.01

    def mass_matrix(self, theta2):
        """``(M11, M12, M22)``, each of the shape of ``theta2``."""
        return self._mass(np.cos(theta2))

    def _mass(self, c2):
        k = self.m2 * self.l1 * self.lc2
        m22 = self.m2 * self.lc2**2 + self.i2
        m11 = self.m1 * self.lc1**2 + self.m2 * (self.l1**2 + self.lc2**2) + self.i1 + self.i2
        return m11 + 2.0 * k * c2, m22 + k * c2, m22

    def dynamics(self, x, u, with_jacobians=False):
        """Field on ``(theta1, theta1_dot, theta2, theta2_dot)`` and its Jacobians."""
        th1, w1, th2, w2 = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
        k = self.m2 * self.l1 * self.lc2
        g1 = (self.m1 * self.lc1 + self.m2 * self.l1) * self.gravity
        g2 = self.m2 * self.lc2 * self.gravity
        s1, c1, s2, c2 = np.sin(th1), np.cos(th1), np.sin(th2), np.cos(th2)
        s12, c12 = s1 * c2 + c1 * s2, c1 * c2 - s1 * s2  # sin, cos of theta1 + theta2
        mass = self._mass(c2)
        tau1, tau2, dtau_du = self.joint_torques(u)
        phi1 = tau1 + k * s2 * (2.0 * w1 * w2 + w2 * w2) - g1 * s1 - g2 * s12
        phi2 = tau2 - k * s2 * w1 * w1 - g2 * s12
        if not with_jacobians:
            return second_order_field(x, mass, (phi1, phi2))
        dmass = {2: (-2.0 * k * s2, -k * s2, 0.0)}
        dphi1 = np.empty_like(x)
        dphi1[:, 0] = -g1 * c1 - g2 * c12
        dphi1[:, 1] = 2.0 * k * s2 * w2
        dphi1[:, 2] = k * c2 * (2.0 * w1 * w2 + w2 * w2) - g2 * c12
        dphi1[:, 3] = 2.0 * k * s2 * (w1 + w2)
        dphi2 = np.empty_like(x)
        dphi2[:, 0] = -g2 * c12
        dphi2[:, 1] = -2.0 * k * s2 * w1
        dphi2[:, 2] = -k * c2 * w1 * w1 - g2 * c12
        dphi2[:, 3] = 0.0
        return second_order_field(x, mass, (phi1, phi2), True, dmass, (dphi1, dphi2), dtau_du)

    def joint_torques(self, u):
        """Torques at the shoulder and the elbow that the actions apply, and their derivatives.

        The only place the actuators enter the equations: a subclass with other
        actuators (:class:`FullyActuatedDoublePendulum`) overrides this alone.

        Parameters
        ----------
        u : ndarray of shape (batch, m)
            Actions in N·m.

        Returns
        -------
        tau1, tau2 : ndarray of shape (batch,)
            Shoulder and elbow torques in N·m.
        dtau_du : tuple of two ndarrays of shape (batch, m)
            ``d tau1 / d u`` and ``d tau2 / d u``.
        """
        n = u.shape[0]
        return np.zeros(n), u[:, 0], (np.zeros((n, 1)), np.ones((n, 1)))

    def energy(self, x) -> np.ndarray:
        """Total energy in J, zero at rest."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        th1, th2 = x[:, 0], x[:, 2]
        g1 = (self.m1 * self.lc1 + self.m2 * self.l1) * self.gravity
        g2 = self.m2 * self.lc2 * self.gravity
        potential = g1 * (1.0 - np.cos(th1)) + g2 * (1.0 - np.cos(th1 + th2))
        return kinetic_energy(x, self.mass_matrix(th2)) + potential

    def tip_height(self, x) -> np.ndarray:
        """Height of the second link's end above the pivot, in m (``l1 + l2`` upright).

        Uses ``l2 = 2 lc2`` (centre of mass at the middle of the link).
        """
        x = np.asarray(x, dtype=float)
        return -self.l1 * np.cos(x[..., 0]) - 2 * self.lc2 * np.cos(x[..., 0] + x[..., 2])

    @property
    def upright(self) -> np.ndarray:
        """Both links straight up, at rest."""
        return np.array([np.pi, 0.0, 0.0, 0.0])


@register
@dataclass(frozen=True, eq=False)
class FullyActuatedDoublePendulum(DoublePendulum):
    """The same double pendulum with a torque at the shoulder and one at the elbow.

    State, parameters and equations are :class:`DoublePendulum`'s; the action
    is ``(shoulder_torque, elbow_torque)`` in N·m, entering the equations as
    ``tau_1`` and ``tau_2``. With zero shoulder torque it is the Acrobot.

    The RL task's limit, 4 N·m at each joint (``facts.action_limit``), was
    measured with the reference controller
    (:class:`rl.controllers.DoublePendulumSwingUp`, 0.1-s hold, 20-s
    episodes; docs/results/reference_controllers.md): 3 N·m is the smallest
    limit tried at which it swings up from rest and balances (5/5; 2.5 N·m:
    3/5), but its energy pump takes 12.5-12.9 s; at 4 N·m it takes 9 s,
    leaving time to balance.
    """

    name: ClassVar[str] = "fully_actuated_double_pendulum"
    action_names: ClassVar[tuple[str, ...]] = ("shoulder_torque", "elbow_torque")
    facts: ClassVar[SystemFacts] = replace(
        DoublePendulum.facts, title="Fully actuated double pendulum", action_limit=4.0
    )

    def joint_torques(self, u):
        """Shoulder torque ``u[:, 0]``, elbow torque ``u[:, 1]`` (see the base class)."""
        n = u.shape[0]
        one, zero = np.ones((n, 1)), np.zeros((n, 1))
        return u[:, 0], u[:, 1], (np.hstack([one, zero]), np.hstack([zero, one]))
