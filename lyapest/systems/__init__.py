"""Dynamical systems with exact Jacobians, and a registry to look them up by name.

Each system module registers its class itself (``@register``,
:mod:`lyapest.systems.registry`), and :func:`get` finds every module of this
package: a new system is one new file. The imports below only re-export the
built-in classes.

>>> from lyapest import systems
>>> systems.get("pendulum").state_names
('theta', 'theta_dot')
"""

from __future__ import annotations

# The benchmark zoo lives in its own namespace: systems.get("zoo.chua").
from lyapest.systems import zoo
from lyapest.systems.base import FlowSystem, MapSystem, System, SystemFacts
from lyapest.systems.cartpole import CartPole
from lyapest.systems.chaotic import Henon, Logistic, Lorenz, Rossler
from lyapest.systems.double_pendulum import DoublePendulum, FullyActuatedDoublePendulum
from lyapest.systems.from_step import StepSystem, from_step
from lyapest.systems.linear import LinearFlow, LinearMap
from lyapest.systems.pendulum import Pendulum
from lyapest.systems.registry import available, get, register, unregister

__all__ = [
    "System",
    "SystemFacts",
    "FlowSystem",
    "MapSystem",
    "Pendulum",
    "CartPole",
    "DoublePendulum",
    "FullyActuatedDoublePendulum",
    "Lorenz",
    "Rossler",
    "Henon",
    "Logistic",
    "LinearMap",
    "LinearFlow",
    "StepSystem",
    "from_step",
    "get",
    "available",
    "register",
    "unregister",
    "zoo",
]
