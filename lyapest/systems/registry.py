"""The registry of named systems: each system registers itself from its own module.

A system module in :mod:`lyapest.systems` decorates its class with
:func:`register`; :func:`available` and :func:`get` first import every public
module of the package (:func:`pkgutil.iter_modules` over its ``__path__``), so
a new system is one new file and nothing else: no list to extend in
``lyapest/systems/__init__.py``. Registration happens when a module is
imported, and discovery only when a name is looked up, so no import order
matters. Subpackages (the benchmark zoo, with its own namespace
``"zoo.<name>"``) and private modules are not scanned.

A system defined elsewhere (a user's module, a test) becomes known to
:func:`get` by calling ``register(MySystem)`` once; it needs no registration
to be used as an object (``compare(MySystem(), ...)``, ``--system
mypackage.module:MySystem`` on the command line).
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

from lyapest.systems import zoo
from lyapest.systems.base import System, instantiate

__all__ = ["register", "unregister", "available", "get"]

_PACKAGE = "lyapest.systems"
_REGISTRY: dict[str, type[System]] = {}


def _key(name: str) -> str:
    return str(name).strip().lower().replace("-", "_")


def register(cls: type[System]) -> type[System]:
    """Register a system class under its ``name`` (usable as a class decorator).

    Parameters
    ----------
    cls : type
        A :class:`~lyapest.systems.System` subclass with its own ``name``.

    Returns
    -------
    type
        ``cls``, so that ``@register`` leaves the class as it is.

    Raises
    ------
    ValueError
        If ``cls`` is not a System class, or another class holds its name.
    """
    if not (isinstance(cls, type) and issubclass(cls, System)):
        raise ValueError(f"register expects a System subclass, got {cls!r}")
    key = _key(cls.name)
    if key.startswith(zoo.PREFIX):
        raise ValueError(f"system name {cls.name!r}: names starting with 'zoo.' belong to the zoo")
    held = _REGISTRY.get(key)
    # The same class again (a module reloaded) is no conflict; another class is.
    if held is not None and (held.__module__, held.__qualname__) != (
        cls.__module__,
        cls.__qualname__,
    ):
        raise ValueError(
            f"system name {cls.name!r} is already registered by "
            f"{held.__module__}.{held.__qualname__}; give {cls.__qualname__} another name"
        )
    _REGISTRY[key] = cls
    return cls


def unregister(name: str) -> None:
    """Forget a registered system (e.g. one a test registered).

    Raises
    ------
    ValueError
        If no system of that name is registered.
    """
    key = _key(name)
    if _REGISTRY.pop(key, None) is None:
        raise ValueError(f"no system {name!r} is registered; available: {', '.join(available())}")


def _discover() -> None:
    """Import every public module of :mod:`lyapest.systems`, so that each registers its class."""
    package = sys.modules[_PACKAGE]
    for info in pkgutil.iter_modules(package.__path__):
        if not info.ispkg and not info.name.startswith("_"):
            importlib.import_module(f"{_PACKAGE}.{info.name}")


def available() -> list[str]:
    """Names accepted by :func:`get`, sorted (the zoo: :func:`lyapest.systems.zoo.available`)."""
    _discover()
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

    Returns
    -------
    System

    Raises
    ------
    ValueError
        If the name is unknown or a parameter does not exist.
    """
    key = _key(name)
    if key.startswith(zoo.PREFIX):
        return zoo.get(key, **params)
    if key not in _REGISTRY:
        _discover()
    if key not in _REGISTRY:
        raise ValueError(f"unknown system {name!r}; available: {', '.join(available())}")
    return instantiate(_REGISTRY[key], params, f"system {key!r}")
