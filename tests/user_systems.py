"""Systems as a user would write them, outside lyapest: for the tests that run by import path.

Not a test module. ``test_compare_any.py`` puts this folder on ``sys.path``
and names these systems as ``user_systems:DampedRotor`` (a class),
``user_systems:ROTOR`` (an instance) and ``user_systems:make_rotor`` (a
factory), exactly as ``lyapest compare --system mypackage.module:name`` would.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from lyapest.systems import MapSystem


@dataclass(frozen=True, eq=False)
class DampedRotor(MapSystem):
    r"""A damped kicked rotor with a torque: a dissipative standard map.

    .. math:: \omega' = b\,\omega + K \sin\theta + u, \qquad \theta' = \theta + \omega'

    ``theta`` is an angle (period ``2 pi``). The Jacobian's determinant is
    ``b`` at every state, so the exponents of any truncated spectrum sum to
    ``log b`` per step exactly. No facts: no ranges, no horizon, no upright,
    no energy, the defaults of a user's system.
    """

    name: ClassVar[str] = "damped_rotor"
    state_names: ClassVar[tuple[str, ...]] = ("theta", "omega")
    action_names: ClassVar[tuple[str, ...]] = ("torque",)
    state_periods: ClassVar[tuple] = (2 * np.pi, None)

    kick: float = 4.0
    damping: float = 0.8

    def vector_field(self, x, u):
        theta, omega = x[:, 0], x[:, 1]
        omega_next = self.damping * omega + self.kick * np.sin(theta) + u[:, 0]
        return np.stack([theta + omega_next, omega_next], axis=1)

    def jacobian(self, x, u):
        c = self.kick * np.cos(x[:, 0])
        jac = np.empty((x.shape[0], 2, 2))
        jac[:, 0, 0], jac[:, 0, 1] = 1.0 + c, self.damping
        jac[:, 1, 0], jac[:, 1, 1] = c, self.damping
        return jac

    def action_jacobian(self, x, u):
        return np.ones((x.shape[0], 2, 1))


ROTOR = DampedRotor(kick=4.0)


def make_rotor() -> DampedRotor:
    """A zero-argument factory, as ``--system user_systems:make_rotor`` takes it."""
    return DampedRotor(kick=4.0)


NOT_A_SYSTEM = 42
