"""What the zoo knows about each of its systems, and the helpers its equations share.

Every zoo system carries one :class:`ZooFacts` as its ``facts`` class
attribute, written beside its equations: the source of the equations and
parameters, and the published Lyapunov exponents where a source publishes
them. :func:`lyapest.systems.zoo.table` collects them; nothing else repeats
them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lyapest.systems.base import SystemFacts

__all__ = ["ZooFacts", "SPROTT_2003", "jacobian_matrix", "field"]

#: The one book most of the zoo's exponents come from.
SPROTT_2003 = (
    "J. C. Sprott, Chaos and Time-Series Analysis, Oxford University Press (2003), Appendix A"
)


@dataclass(frozen=True, kw_only=True)
class ZooFacts(SystemFacts):
    """Provenance of a zoo system and its published exponents.

    A :class:`~lyapest.systems.SystemFacts` (title, units, ranges, ... keep
    their defaults unless a system sets them) with the zoo's own fields.

    Attributes
    ----------
    family : str
        ``"flow"``, ``"jerk"``, ``"circuit"``, ``"oscillator"``, ``"hyperchaotic"``,
        ``"map"``, ``"conservative map"`` or ``"1-D map"``.
    equations : str
        Who introduced the equations (authors, journal, year).
    exponents : tuple of float, optional
        Published leading exponents (natural log per unit time, per iteration
        for maps), in descending order; they may be the first few only.
        ``None`` where no value is published or the zoo's authors could not
        confirm one: :func:`lyapest.global_spectrum` then gives the reference.
    exponents_source : str
        Where ``exponents`` are published (or why they are exact).
    tolerance : float, optional
        Absolute uncertainty of the published values: the precision they are
        quoted to, widened where the source computed them from finite runs.
    exact : bool
        ``exponents`` follow analytically (constant or triangular Jacobians).
    note : str
        Anything a user must know (a parameter changed from the source and why).
    """

    family: str
    equations: str
    exponents: tuple[float, ...] | None = None
    exponents_source: str = ""
    tolerance: float | None = None
    exact: bool = False
    note: str = ""


def field(*components) -> np.ndarray:
    """Stack per-coordinate arrays of shape (batch,) into a field of shape (batch, n)."""
    return np.stack(components, axis=1)


def jacobian_matrix(rows: Sequence[Sequence], batch: int) -> np.ndarray:
    """Build Jacobians of shape (batch, n, n) from rows of scalars or (batch,) arrays.

    Constants (the zeros and parameters of most chaotic fields) broadcast
    over the batch, so the equations read like the matrix on paper.
    """
    n = len(rows)
    out = np.empty((batch, n, n))
    for i, row in enumerate(rows):
        if len(row) != n:
            raise ValueError(f"row {i} of the Jacobian has {len(row)} entries, expected {n}")
        for j, entry in enumerate(row):
            out[:, i, j] = entry
    return out
