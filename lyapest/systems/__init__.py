"""Dynamical systems with exact Jacobians, and a registry to look them up by name.

>>> from lyapest import systems
>>> systems.get("pendulum").state_names
('theta', 'theta_dot')
"""

from __future__ import annotations

# The benchmark zoo lives in its own namespace: systems.get("zoo.chua").
from lyapest.systems import zoo
from lyapest.systems.base import FlowSystem, MapSystem, System, SystemFacts, instantiate
from lyapest.systems.cartpole import CartPole, PaperCartPole
from lyapest.systems.chaotic import Henon, Logistic, Lorenz, Rossler
from lyapest.systems.double_pendulum import DoublePendulum, FullyActuatedDoublePendulum
from lyapest.systems.linear import LinearFlow, LinearMap
from lyapest.systems.pendulum import Pendulum

__all__ = [
    "System",
    "SystemFacts",
    "FlowSystem",
    "MapSystem",
    "Pendulum",
    "CartPole",
    "PaperCartPole",
    "DoublePendulum",
    "FullyActuatedDoublePendulum",
    "Lorenz",
    "Rossler",
    "Henon",
    "Logistic",
    "LinearMap",
    "LinearFlow",
    "get",
    "available",
    "register",
    "zoo",
]

_REGISTRY: dict[str, type[System]] = {}


def register(cls: type[System]) -> type[System]:
    """Register a system class under its ``name`` (usable as a decorator)."""
    _REGISTRY[cls.name] = cls
    return cls


for _cls in (
    Pendulum,
    CartPole,
    PaperCartPole,
    DoublePendulum,
    FullyActuatedDoublePendulum,
    Lorenz,
    Rossler,
    Henon,
    Logistic,
    LinearMap,
    LinearFlow,
):
    register(_cls)


def available() -> list[str]:
    """Names accepted by :func:`get`."""
    return sorted(_REGISTRY)


def get(name: str, **params) -> System:
    """Instantiate a registered system by name.

    Parameters
    ----------
    name : str
        One of :func:`available` (``-`` and ``_`` are interchangeable), or
        ``"zoo.<name>"`` for one of the benchmark zoo's systems
        (:func:`lyapest.systems.zoo.available`).
    **params
        Parameters of the system's dataclass (``dt``, masses, ...).

    Raises
    ------
    ValueError
        If the name is unknown or a parameter does not exist.
    """
    key = str(name).strip().lower().replace("-", "_")
    if key.startswith(zoo.PREFIX):
        return zoo.get(key, **params)
    if key not in _REGISTRY:
        raise ValueError(f"unknown system {name!r}; available: {', '.join(available())}")
    return instantiate(_REGISTRY[key], params, f"system {key!r}")
