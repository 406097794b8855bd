"""Torque-driven pendulum (point mass on a massless rod)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem, SystemFacts
from lyapest.systems.registry import register


@register
@dataclass(frozen=True, eq=False)
class Pendulum(FlowSystem):
    r"""Pendulum with a torque at the pivot.

    State ``(theta, theta_dot)``, ``theta`` in rad from hanging down (upright is
    ``pi``); action: torque ``u`` in N·m.

    .. math:: m l^2 \ddot\theta = u - b \dot\theta - m g l \sin\theta

    Parameters
    ----------
    mass, length, gravity, damping : float
        kg, m, m/s², N·m·s/rad.
    dt : float
        Control step in s.
    substeps : int
        RK4 steps per control step.
    """

    name: ClassVar[str] = "pendulum"
    state_names: ClassVar[tuple[str, ...]] = ("theta", "theta_dot")
    action_names: ClassVar[tuple[str, ...]] = ("torque",)
    state_periods: ClassVar[tuple] = (2 * np.pi, None)
    # The velocity range covers the separatrix's 2 sqrt(g/l) = 6.3 rad/s at the
    # bottom with a margin (gymnasium uses ±8); 0.4 s is the paper's horizon;
    # 1.25 N·m is too weak to lift the pendulum directly (a swing-up must pump).
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Pendulum",
        units={"theta": "rad", "theta_dot": "rad/s"},
        ranges={"theta_dot": (-8.0, 8.0)},
        horizon_seconds=0.4,
        planes=(("theta", "theta_dot"),),
        action_limit=1.25,
        control_dt=0.1,
        report_grid=61,
        spearman_target=0.95,
        upright_tolerance=0.2,
    )
    positive_params: ClassVar[tuple[str, ...]] = ("mass", "length")

    mass: float = 1.0
    length: float = 1.0
    gravity: float = 9.81
    damping: float = 0.0
    dt: float = 0.01

    def dynamics(self, x, u, with_jacobians=False):
        """Field ``(theta_dot, theta_ddot)`` and its Jacobians."""
        theta, omega = x[:, 0], x[:, 1]
        inertia = self.mass * self.length**2
        mgl = self.mass * self.gravity * self.length
        alpha = (u[:, 0] - self.damping * omega - mgl * np.sin(theta)) / inertia
        f = np.stack([omega, alpha], axis=1)
        if not with_jacobians:
            return f, None, None
        jac = np.zeros((x.shape[0], 2, 2))
        jac[:, 0, 1] = 1.0
        jac[:, 1, 0] = -mgl * np.cos(theta) / inertia
        jac[:, 1, 1] = -self.damping / inertia
        jac_u = np.zeros((x.shape[0], 2, 1))
        jac_u[:, 1, 0] = 1.0 / inertia
        return f, jac, jac_u

    def energy(self, x) -> np.ndarray:
        """Total energy in J, zero at rest; ``2 m g l`` at upright."""
        x = np.asarray(x, dtype=float)
        theta, omega = x[..., 0], x[..., 1]
        mgl = self.mass * self.gravity * self.length
        return 0.5 * self.mass * self.length**2 * omega**2 + mgl * (1.0 - np.cos(theta))

    @property
    def upright(self) -> np.ndarray:
        """The upright equilibrium ``(pi, 0)``."""
        return np.array([np.pi, 0.0])
