"""A toy robot's system file, as it would sit in ``lyapest/systems/`` (see ``test_toy_robot.py``).

Not a test module: ``test_toy_robot`` adds this folder to the package path of
``lyapest.systems``, whose registry then discovers this file like its own.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems.base import FlowSystem, SystemFacts
from lyapest.systems.registry import register


@register
@dataclass(frozen=True, eq=False)
class ToyPendulum(FlowSystem):
    """``phi'' = u - c phi' - (g / l) sin(phi)``, unit mass, ``phi`` from hanging down."""

    name: ClassVar[str] = "toy_pendulum"
    state_names: ClassVar[tuple[str, ...]] = ("phi", "phi_dot")
    action_names: ClassVar[tuple[str, ...]] = ("torque",)
    state_periods: ClassVar[tuple] = (2 * np.pi, None)
    facts: ClassVar[SystemFacts] = SystemFacts(
        title="Toy pendulum",
        units={"phi": "rad", "phi_dot": "rad/s"},
        ranges={"phi_dot": (-8.0, 8.0)},
        horizon_seconds=0.4,
        action_limit=1.0,
        control_dt=0.1,
    )

    gravity: float = 9.81
    length: float = 1.0
    damping: float = 0.05
    dt: float = 0.01

    def vector_field(self, x, u):
        phi, omega = x[:, 0], x[:, 1]
        alpha = u[:, 0] - self.damping * omega - self.gravity / self.length * np.sin(phi)
        return np.stack([omega, alpha], axis=1)

    def jacobian(self, x, u):
        jac = np.zeros((x.shape[0], 2, 2))
        jac[:, 0, 1] = 1.0
        jac[:, 1, 0] = -self.gravity / self.length * np.cos(x[:, 0])
        jac[:, 1, 1] = -self.damping
        return jac

    def action_jacobian(self, x, u):
        jac = np.zeros((x.shape[0], 2, 1))
        jac[:, 1, 0] = 1.0
        return jac

    def energy(self, x):
        x = np.asarray(x, dtype=float)
        return 0.5 * x[..., 1] ** 2 + self.gravity / self.length * (1 - np.cos(x[..., 0]))

    @property
    def upright(self):
        return np.array([np.pi, 0.0])
