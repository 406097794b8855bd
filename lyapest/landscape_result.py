"""A landscape: truncated spectra over a grid of states, with SuPLE, MaxLE and npz IO.

:class:`Landscape` is the result of the builder in :mod:`lyapest.landscape`
(:func:`~lyapest.landscape.compute_landscape` and its relatives): the grid,
the spectra at its states, the planes through the base state, the peaks, and
a self-describing ``.npz`` file (:meth:`Landscape.save`, :meth:`Landscape.load`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from lyapest import systems as _systems
from lyapest.atomic import atomic_path
from lyapest.grid import grid_states
from lyapest.spectrum import max_le, suple
from lyapest.systems.base import System

__all__ = ["Landscape", "jsonable"]


@dataclass(frozen=True, eq=False)
class Landscape:
    """Truncated spectra over a grid of states, with SuPLE and MaxLE.

    The grid varies the coordinates ``dims`` over ``axes``; every other
    coordinate is held at its value in ``base_state``. Grid index ``(i, j, ...)``
    is the state with ``state[dims[0]] = axes[0][i]``, ``state[dims[1]] =
    axes[1][j]``, ... (``indexing="ij"``: axis 0 is the first varied
    coordinate, drawn horizontally by :mod:`lyapest.plotting`).

    Attributes
    ----------
    system : str
        Registered system name (``lyapest.systems.get(system, **parameters)``
        rebuilds it; see :meth:`make_system`).
    parameters : dict
        The system's dataclass fields (``dt``, masses, ...).
    state_names : tuple of str, length n
        All coordinates of the system.
    dims : tuple of int, length d
        Indices of the varied coordinates.
    axes : tuple of ndarray, each of shape (n_k,)
        Grid values of the varied coordinates, in their units.
    base_state : ndarray of shape (n,)
        Values of the fixed coordinates (entries at ``dims`` are ignored).
    spectra : ndarray of shape (n_1, ..., n_d, n)
        Truncated spectrum at every grid state, sorted in descending order.
    horizon : int
        Steps per truncated spectrum; the time horizon is ``horizon * dt``.
    dt : float
        Control step of the system in s (1 for maps).
    base : float or None
        Logarithm base of the exponents (``None``: natural log).
    action : ndarray of shape (m,)
        Constant action held during every horizon.
    unit : str
        Unit of the exponents, such as ``"nat/s"`` or ``"bit/s"``.
    suple, max_le : ndarray of shape (n_1, ..., n_d)
        Computed from ``spectra`` on first access.
    """

    system: str
    parameters: dict[str, Any]
    state_names: tuple[str, ...]
    dims: tuple[int, ...]
    axes: tuple[np.ndarray, ...]
    base_state: np.ndarray
    spectra: np.ndarray
    horizon: int
    dt: float
    base: float | None = None
    action: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    unit: str = "nat/s"

    _FORMAT = "lyapest.Landscape"
    _VERSION = 1

    # -- derived fields -----------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Names of the varied coordinates, in axis order."""
        return tuple(self.state_names[d] for d in self.dims)

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape ``(n_1, ..., n_d)``."""
        return tuple(a.size for a in self.axes)

    @property
    def horizon_seconds(self) -> float:
        """Time horizon ``horizon * dt`` in s (steps for maps)."""
        return self.horizon * self.dt

    @cached_property
    def suple(self) -> np.ndarray:
        """Sum of the positive exponents at every grid state, shape (n_1, ..., n_d)."""
        return suple(self.spectra)

    @cached_property
    def max_le(self) -> np.ndarray:
        """Largest exponent clipped at zero at every grid state, shape (n_1, ..., n_d)."""
        return max_le(self.spectra)

    def values(self, field: str = "suple") -> np.ndarray:
        """``"suple"``, ``"max_le"`` or ``"lambda_k"`` (k from 1) over the grid."""
        if field in ("suple", "max_le"):
            return getattr(self, field)
        match = re.fullmatch(r"lambda_(\d+)", field)
        if match and 1 <= int(match.group(1)) <= self.spectra.shape[-1]:
            return self.spectra[..., int(match.group(1)) - 1]
        raise ValueError(
            f"field={field!r} must be 'suple', 'max_le' or 'lambda_k' with "
            f"1 <= k <= {self.spectra.shape[-1]}"
        )

    def states(self) -> np.ndarray:
        """All grid states, shape (n_1, ..., n_d, n)."""
        flat = grid_states(self.base_state, self.dims, self.axes, 0, math.prod(self.shape))
        return flat.reshape(*self.shape, len(self.state_names))

    def peak(self, field: str = "suple") -> tuple[np.ndarray, float]:
        """The grid state where ``field`` is largest, and that value.

        Among equal maxima (to 1e-12 relative, as along the cart position of
        the cart-pole, which the dynamics ignore) the one nearest the base
        state, in grid cells, wins: the peak then marks the interesting point
        rather than a corner of a plateau.

        Returns
        -------
        state : ndarray of shape (n,)
        value : float
            In :attr:`unit`.
        """
        vals = self.values(field)
        if np.all(np.isnan(vals)):
            raise ValueError(f"{field} is NaN everywhere on this landscape")
        top = np.nanmax(vals)
        ties = np.argwhere(vals >= top - 1e-12 * max(1.0, abs(top)))
        cells = [
            (axis[ties[:, k]] - self.base_state[d]) / (np.ptp(axis) / max(axis.size - 1, 1) or 1.0)
            for k, (d, axis) in enumerate(zip(self.dims, self.axes, strict=True))
        ]
        index = tuple(ties[np.argmin(np.sum(np.square(cells), axis=0))])
        state = np.array(self.base_state, dtype=float)
        for d, axis, i in zip(self.dims, self.axes, index, strict=True):
            state[d] = axis[i]
        return state, float(vals[index])

    def plane(self, first: str, second: str, at=None) -> Landscape:
        """The 2-D slice along two varied coordinates of a larger grid.

        The other varied coordinates are held at the grid values nearest
        ``at`` (default :attr:`base_state`); no new spectra are computed.

        Parameters
        ----------
        first, second : str
            Names of two varied coordinates (the slice's axes, in that order).
        at : array_like of shape (n,), optional

        Returns
        -------
        Landscape
        """
        for name in (first, second):
            if name not in self.names:
                raise ValueError(f"{name!r} is not a varied coordinate ({', '.join(self.names)})")
        if first == second:
            raise ValueError("give two different coordinates")
        at = self.base_state if at is None else np.asarray(at, dtype=float)
        base_state = np.array(self.base_state, dtype=float)
        index: list[int | slice] = []
        for d, axis in zip(self.dims, self.axes, strict=True):
            if self.state_names[d] in (first, second):
                index.append(slice(None))
            else:
                k = int(np.argmin(np.abs(axis - at[d])))
                index.append(k)
                base_state[d] = axis[k]
        spectra = self.spectra[tuple(index)]
        i, j = self.names.index(first), self.names.index(second)
        if i > j:  # put ``first`` on axis 0
            spectra = np.swapaxes(spectra, 0, 1)
        return dataclasses.replace(
            self,
            dims=(self.dims[i], self.dims[j]),
            axes=(self.axes[i], self.axes[j]),
            base_state=base_state,
            spectra=np.ascontiguousarray(spectra),
        )

    def make_system(self) -> System:
        """Rebuild the system the landscape was computed for."""
        return _systems.get(self.system, **self.parameters)

    # -- persistence ----------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Write the landscape to an ``.npz`` file, atomically.

        The file holds plain arrays (``spectra``, ``suple``, ``max_le``,
        ``axis_0``, ``axis_1``, ..., ``base_state``, ``action``) and a JSON
        string ``meta``; it loads without pickles, from any numpy.
        """
        meta = {
            "format": self._FORMAT,
            "version": self._VERSION,
            "system": self.system,
            "parameters": jsonable(self.parameters),
            "state_names": list(self.state_names),
            "dims": list(self.dims),
            "horizon": self.horizon,
            "dt": self.dt,
            "base": self.base,
            "unit": self.unit,
        }
        arrays = {f"axis_{k}": a for k, a in enumerate(self.axes)}
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            # A file object, so numpy does not append ".npz" to the temporary name.
            np.savez(
                fh,
                meta=np.array(json.dumps(meta)),
                spectra=self.spectra,
                suple=self.suple,
                max_le=self.max_le,
                base_state=self.base_state,
                action=self.action,
                **arrays,
            )

    @classmethod
    def load(cls, path: str | os.PathLike) -> Landscape:
        """Read a landscape written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            try:
                meta = json.loads(str(data["meta"]))
            except (KeyError, ValueError):
                raise ValueError(f"{os.fspath(path)!r} is not a lyapest landscape file") from None
            if meta.get("format") != cls._FORMAT or meta.get("version") != cls._VERSION:
                raise ValueError(
                    f"{os.fspath(path)!r} is not a version-{cls._VERSION} lyapest landscape"
                )
            dims = tuple(meta["dims"])
            return cls(
                system=meta["system"],
                parameters=meta["parameters"],
                state_names=tuple(meta["state_names"]),
                dims=dims,
                axes=tuple(data[f"axis_{k}"] for k in range(len(dims))),
                base_state=data["base_state"],
                spectra=data["spectra"],
                horizon=int(meta["horizon"]),
                dt=float(meta["dt"]),
                base=meta["base"],
                action=data["action"],
                unit=meta["unit"],
            )


def jsonable(value):
    """Plain JSON types for metadata: numpy values unwrapped, NaN and inf as None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN
    return value
