"""A benchmark zoo of chaotic flows and maps, with exact Jacobians and literature exponents.

The zoo is a namespace of its own, so that its systems do not crowd
:func:`lyapest.systems.available` (the robots and the textbook systems):

>>> from lyapest import systems
>>> systems.get("zoo.chua").state_names
('x', 'y', 'z')
>>> len(systems.zoo.available(kind="flow")) >= 25
True

Each system is a frozen dataclass (:class:`~lyapest.systems.FlowSystem` or
:class:`~lyapest.systems.MapSystem`) with its equations, their Jacobian, its
parameters, a ``typical_state`` near the attractor and a
:class:`~lyapest.systems.zoo.ZooFacts` (source of the equations, published
exponents where there are any). :func:`table` lists them all; the reference
spectrum of any of them is :func:`lyapest.global_spectrum` on the model.
"""

from __future__ import annotations

from lyapest.systems.base import System, instantiate
from lyapest.systems.zoo import circuits, flows_classic, hyperchaotic, jerk, maps
from lyapest.systems.zoo._facts import ZooFacts

__all__ = ["ZooFacts", "available", "get", "table", "PREFIX"]

#: Registry names of the zoo's systems start with this.
PREFIX = "zoo."

_REGISTRY: dict[str, type[System]] = {
    cls.name.removeprefix(PREFIX): cls
    for module in (flows_classic, jerk, circuits, hyperchaotic, maps)
    for cls in (getattr(module, n) for n in module.__all__)
}


def _key(name: str) -> str:
    return str(name).strip().lower().replace("-", "_").removeprefix(PREFIX)


def available(kind: str | None = None) -> list[str]:
    """Names of the zoo's systems, without the ``zoo.`` prefix.

    Parameters
    ----------
    kind : {"flow", "map"}, optional
        Only flows or only maps; default all.
    """
    if kind not in (None, "flow", "map"):
        raise ValueError(f"kind={kind!r} must be 'flow', 'map' or None")
    return sorted(
        name for name, cls in _REGISTRY.items() if kind is None or cls.is_flow == (kind == "flow")
    )


def get(name: str, **params) -> System:
    """Instantiate a zoo system by name (with or without the ``zoo.`` prefix).

    Parameters
    ----------
    name : str
        One of :func:`available` (``-`` and ``_`` are interchangeable).
    **params
        Parameters of the system's dataclass (``dt``, ``substeps``, its constants).

    Raises
    ------
    ValueError
        If the name is unknown or a parameter does not exist.
    """
    key = _key(name)
    if key not in _REGISTRY:
        raise ValueError(f"unknown zoo system {name!r}; available: {', '.join(available())}")
    return instantiate(_REGISTRY[key], params, f"zoo system {key!r}")


def table() -> list[dict]:
    """One row per zoo system: name, kind, dimension, family and its :class:`ZooFacts`.

    Returns
    -------
    list of dict
        Keys ``name``, ``kind`` (``"flow"`` or ``"map"``), ``dim``, ``family``,
        ``equations``, ``exponents`` (published, or ``None``),
        ``exponents_source``, ``tolerance``, ``exact``, ``note``.
    """
    rows = []
    for name in available():
        cls = _REGISTRY[name]
        facts: ZooFacts = cls.facts
        rows.append(
            {
                "name": name,
                "kind": "flow" if cls.is_flow else "map",
                "dim": cls().state_dim,
                "family": facts.family,
                "equations": facts.equations,
                "exponents": facts.exponents,
                "exponents_source": facts.exponents_source,
                "tolerance": facts.tolerance,
                "exact": facts.exact,
                "note": facts.note,
            }
        )
    return rows
