r"""Grids of states for landscapes: specs, default ranges and horizons, varied coordinates.

A grid gives every state coordinate an axis; :func:`parse_grid` reads them
from a short text spec, as the command line takes them:

``"101"``
    101 points per coordinate over the default ranges.
``"theta=-pi:pi:101,theta_dot=-8:8:81"``
    ``NAME=LO:HI:N`` per coordinate (``LO``/``HI`` may use ``pi``, such as
    ``-pi/2`` or ``2pi``); ``NAME=N`` keeps the default range; ``NAME=LO:HI``
    keeps the default count. Coordinates not named get the default range and
    count; a bare ``N`` anywhere in the spec sets that count.

Default ranges: a periodic coordinate (an angle) spans one full period
centred on the base state, so the upright equilibrium sits in the middle of
the picture (pendulum ``θ ∈ [0, 2π]``, double pendulum ``θ2 ∈ [−π, π]``);
other coordinates use the system's ``facts.ranges``
(:class:`lyapest.systems.SystemFacts`). Both ends are grid points. The
default horizon is ``facts.horizon_seconds`` in steps of ``system.dt``
(:func:`default_horizon`).

Examples
--------
>>> axes = parse_grid("theta=-pi:pi:5,theta_dot=-8:8:3", "pendulum")
>>> axes["theta"].round(3).tolist(), axes["theta_dot"].tolist()
([-3.142, -1.571, 0.0, 1.571, 3.142], [-8.0, 0.0, 8.0])
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

import numpy as np

from lyapest import systems as _systems
from lyapest.conventions import seconds_to_steps
from lyapest.systems.base import System

__all__ = [
    "DEFAULT_POINTS",
    "parse_grid",
    "parse_number",
    "resolve_grid",
    "resolve_vary",
    "resolve_at",
    "grid_states",
    "grid_states_at",
    "reference_state",
    "default_horizon",
    "data_reference_state",
    "data_ranges",
    "data_grid",
]

#: Points per coordinate when a spec does not say (the paper's 41⁴ grid).
DEFAULT_POINTS = 41

_SPEC_HELP = (
    "expected N, NAME=N, NAME=LO:HI or NAME=LO:HI:N separated by commas, "
    "e.g. 'theta=-pi:pi:101,theta_dot=-8:8:81'"
)
_PI_RE = re.compile(r"^([+-]?)(?:(\d+(?:\.\d*)?|\.\d+)\*?)?pi(?:/(\d+(?:\.\d*)?|\.\d+))?$")


# -- systems and defaults ------------------------------------------------------
def _as_system(system: System | str) -> System:
    return _systems.get(system) if isinstance(system, str) else system


def reference_state(system: System | str) -> np.ndarray:
    """The base state of a landscape: the system's ``reference_state``.

    Parameters
    ----------
    system : System or str

    Returns
    -------
    ndarray of shape (n,)
        ``system.upright``, else ``system.typical_state``, else zeros.
    """
    return _as_system(system).reference_state


def default_horizon(system: System | str) -> int:
    """Horizon in steps from the system's ``facts.horizon_seconds`` and ``system.dt``.

    Raises
    ------
    ValueError
        If the system has no default horizon.
    """
    system = _as_system(system)
    seconds = system.facts.horizon_seconds
    if seconds is None:
        raise ValueError(
            f"no default horizon for system {system.name!r}: give horizon (in steps of "
            f"dt={system.dt:g})"
        )
    return seconds_to_steps(seconds, system.dt)


def _default_range(
    system: System, index: int, base_state: np.ndarray, ranges: Mapping | None = None
) -> tuple[float, float]:
    period = system.periods[index]
    if period is not None:
        return base_state[index] - 0.5 * period, base_state[index] + 0.5 * period
    name = system.state_names[index]
    try:
        return {**dict(ranges or {}), **system.facts.ranges}[name]
    except KeyError:
        raise ValueError(
            f"no default range for coordinate {name!r} of system {system.name!r}: "
            f"give it in the grid spec, e.g. '{name}=-1:1:{DEFAULT_POINTS}'"
        ) from None


def data_reference_state(system: System | str, states) -> np.ndarray:
    """A landscape's base state for data: the system's own, else the data's middle.

    A system that names an :attr:`~lyapest.systems.System.upright` or a
    :attr:`~lyapest.systems.System.typical_state` keeps it; otherwise (a
    user's system with default facts) the base state is the per-coordinate
    median of the recorded states, with the circular mean for periodic
    coordinates, so that the planes pass through the data instead of through
    an arbitrary zero.

    Parameters
    ----------
    system : System or str
    states : array_like of shape (N, n)
        Recorded states.

    Returns
    -------
    ndarray of shape (n,)
    """
    system = _as_system(system)
    if system.upright is not None or system.typical_state is not None:
        return system.reference_state
    states = np.asarray(states, dtype=float)
    base = np.median(states, axis=0)
    for i, period in enumerate(system.periods):
        if period is not None:
            phase = 2 * np.pi * states[:, i] / period
            base[i] = period * np.arctan2(np.sin(phase).mean(), np.cos(phase).mean()) / (2 * np.pi)
    return base


def data_ranges(system: System | str, states) -> dict[str, tuple[float, float]]:
    """The recorded extent ``(min, max)`` of every coordinate the system has no range for.

    Periodic coordinates and those in ``facts.ranges`` are left out (they have
    defaults); pass the result as ``ranges=`` to :func:`parse_grid` or
    :func:`resolve_grid` so that a grid covers the data of a system with
    default facts.

    Parameters
    ----------
    system : System or str
    states : array_like of shape (N, n)
        Recorded states.

    Returns
    -------
    dict of str to (float, float)

    Raises
    ------
    ValueError
        If such a coordinate takes a single value in the data.
    """
    system = _as_system(system)
    states = np.asarray(states, dtype=float)
    out = {}
    for i, name in enumerate(system.state_names):
        if system.periods[i] is not None or name in system.facts.ranges:
            continue
        lo, hi = float(states[:, i].min()), float(states[:, i].max())
        if not lo < hi:
            raise ValueError(
                f"coordinate {name!r} of {system.name} takes the single value {lo:g} in the "
                "data, so it spans no range; give its range in the grid spec or in the "
                "system's facts.ranges"
            )
        out[name] = (lo, hi)
    return out


def data_grid(
    system: System | str, states, points: int = DEFAULT_POINTS, *, base_state=None
) -> dict[str, np.ndarray]:
    """Axes for every coordinate: the system's default ranges, else the data's extent.

    ``resolve_grid(points, system, ranges=data_ranges(system, states))``: for a
    system with complete facts, ``parse_grid(points, system)``.

    Parameters
    ----------
    system : System or str
    states : array_like of shape (N, n)
        Recorded states.
    points : int, default=41
        Points per axis.
    base_state : array_like of shape (n,), optional
        Default :func:`reference_state`.

    Returns
    -------
    dict of str to ndarray
    """
    ranges = data_ranges(system, states)
    return resolve_grid(int(points), system, base_state=base_state, ranges=ranges)


# -- grid specs ----------------------------------------------------------------
def parse_number(text: str) -> float:
    """Read a decimal or a multiple of pi (``-pi``, ``2pi``, ``3*pi/2``, ``π/4``).

    Raises
    ------
    ValueError
        If ``text`` is neither, or is not finite.

    Examples
    --------
    >>> parse_number("-pi/2"), parse_number("2.5")
    (-1.5707963267948966, 2.5)
    """
    token = str(text).strip().lower().replace("π", "pi").replace(" ", "")
    try:
        value = float(token)
    except ValueError:
        match = _PI_RE.match(token)
        if match is None:
            raise ValueError(
                f"cannot read {str(text).strip()!r} as a number "
                "(a decimal, or a multiple of pi such as -pi, 2pi, pi/2)"
            ) from None
        sign, factor, divisor = match.groups()
        value = (-1.0 if sign == "-" else 1.0) * float(factor or 1.0) * math.pi
        value /= float(divisor or 1.0)
    if not math.isfinite(value):
        raise ValueError(f"{str(text).strip()!r} is not a finite number")
    return value


def _parse_value(text: str, item: str) -> float:
    try:
        return parse_number(text)
    except ValueError as exc:
        raise ValueError(f"grid spec part {item!r}: {exc}") from None


def _parse_count(text: str, item: str) -> int:
    token = text.strip()
    if not token.isdigit():
        raise ValueError(
            f"grid spec part {item!r}: the number of points {token!r} is not a whole number"
        )
    count = int(token)
    if count < 2:
        raise ValueError(f"grid spec part {item!r}: give at least 2 points per axis, got {count}")
    return count


def parse_grid(
    spec: str | int, system: System | str, *, base_state=None, ranges: Mapping | None = None
) -> dict[str, np.ndarray]:
    """Read a grid spec into one axis per state coordinate.

    Parameters
    ----------
    spec : str or int
        ``N`` or comma-separated ``NAME=LO:HI:N`` / ``NAME=N`` / ``NAME=LO:HI``
        parts (see the module docstring). An int is a bare ``N``.
    system : System or str
        Gives the coordinate names, periods and default ranges.
    base_state : array_like of shape (n,), optional
        Centre of the default range of periodic coordinates; default
        :func:`reference_state`.
    ranges : mapping of str to (float, float), optional
        Default ranges of coordinates the system's facts give none for, e.g.
        the data's extent (:func:`data_ranges`).

    Returns
    -------
    dict of str to ndarray
        ``{name: axis}`` in state order; each axis is ``linspace(LO, HI, N)``,
        in the coordinate's units.

    Raises
    ------
    ValueError
        Naming the part of the spec that does not parse.

    Examples
    --------
    >>> axes = parse_grid("theta=-pi:pi:5,theta_dot=-8:8:3", "pendulum")
    >>> axes["theta"].round(3).tolist(), axes["theta_dot"].tolist()
    ([-3.142, -1.571, 0.0, 1.571, 3.142], [-8.0, 0.0, 8.0])
    """
    system = _as_system(system)
    names = system.state_names
    base = reference_state(system) if base_state is None else np.asarray(base_state, float)
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        spec = str(int(spec))
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"grid spec {spec!r} is empty; {_SPEC_HELP}")

    default_count = DEFAULT_POINTS
    given: dict[str, tuple[float | None, float | None, int | None]] = {}
    bare_count_seen = False
    for raw in spec.split(","):
        item = raw.strip()
        if not item:
            raise ValueError(f"grid spec {spec!r} has an empty part; {_SPEC_HELP}")
        if "=" not in item:
            if ":" in item:
                raise ValueError(
                    f"grid spec part {item!r} has a range but no coordinate name; {_SPEC_HELP}"
                )
            if bare_count_seen:
                raise ValueError(f"grid spec {spec!r} gives more than one bare point count")
            default_count, bare_count_seen = _parse_count(item, item), True
            continue
        name, _, rng = (s.strip() for s in item.partition("="))
        if name not in names:
            raise ValueError(
                f"grid spec part {item!r}: {name!r} is not a coordinate of {system.name} "
                f"(coordinates: {', '.join(names)})"
            )
        if name in given:
            raise ValueError(f"grid spec part {item!r}: coordinate {name!r} is given twice")
        pieces = rng.split(":")
        if len(pieces) == 1:
            given[name] = (None, None, _parse_count(pieces[0], item))
        elif len(pieces) in (2, 3):
            lo, hi = _parse_value(pieces[0], item), _parse_value(pieces[1], item)
            if not lo < hi:
                raise ValueError(f"grid spec part {item!r}: LO={lo:g} must be below HI={hi:g}")
            count = _parse_count(pieces[2], item) if len(pieces) == 3 else None
            given[name] = (lo, hi, count)
        else:
            raise ValueError(f"grid spec part {item!r} has too many ':'; {_SPEC_HELP}")

    axes = {}
    for i, name in enumerate(names):
        lo, hi, count = given.get(name, (None, None, None))
        if lo is None:
            lo, hi = _default_range(system, i, base, ranges)
        axes[name] = np.linspace(lo, hi, count or default_count)
    return axes


def resolve_grid(
    grid, system: System | str, *, base_state=None, ranges: Mapping | None = None
) -> dict[str, np.ndarray]:
    """Turn any accepted grid description into ``{name: axis}`` for every coordinate.

    Parameters
    ----------
    grid : str, int or mapping
        A spec for :func:`parse_grid`, or a mapping from coordinate name to a
        1-D array of values or a ``(lo, hi, n)`` triple; coordinates missing
        from a mapping get their default range and :data:`DEFAULT_POINTS`.
    system : System or str
    base_state : array_like of shape (n,), optional
    ranges : mapping of str to (float, float), optional
        As for :func:`parse_grid`.

    Returns
    -------
    dict of str to ndarray
    """
    system = _as_system(system)
    if not isinstance(grid, Mapping):
        return parse_grid(grid, system, base_state=base_state, ranges=ranges)
    unknown = set(grid) - set(system.state_names)
    if unknown:
        raise ValueError(
            f"grid names {sorted(unknown)}, not coordinates of {system.name} "
            f"(coordinates: {', '.join(system.state_names)})"
        )
    base = reference_state(system) if base_state is None else np.asarray(base_state, float)
    axes = {}
    for i, name in enumerate(system.state_names):
        value = grid.get(name)
        if value is None:
            axes[name] = np.linspace(*_default_range(system, i, base, ranges), DEFAULT_POINTS)
            continue
        if isinstance(value, tuple) and len(value) == 3:
            value = np.linspace(float(value[0]), float(value[1]), int(value[2]))
        axis = np.asarray(value, dtype=float)
        if axis.ndim != 1 or axis.size < 1 or not np.all(np.isfinite(axis)):
            raise ValueError(
                f"grid axis {name!r} must be a non-empty 1-D array of finite values, "
                f"got shape {axis.shape}"
            )
        axes[name] = axis
    return axes


# -- varied coordinates and grid states ------------------------------------------
def resolve_vary(system: System, vary) -> tuple[int, ...]:
    """Indices of the coordinates a landscape varies.

    Parameters
    ----------
    system : System
    vary : str, int or sequence of them, optional
        Names or indices; ``None``: every coordinate.

    Returns
    -------
    tuple of int
        Distinct, in the order given.
    """
    if vary is None:
        return tuple(range(system.state_dim))
    if isinstance(vary, str):
        vary = (vary,)
    dims = []
    for v in vary:
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            if not 0 <= v < system.state_dim:
                raise ValueError(
                    f"vary index {v} is out of range for {system.state_dim} coordinates"
                )
            dims.append(int(v))
        elif v in system.state_names:
            dims.append(system.state_names.index(v))
        else:
            raise ValueError(
                f"vary names {v!r}, not a coordinate of {system.name} "
                f"(coordinates: {', '.join(system.state_names)})"
            )
    if not dims or len(set(dims)) != len(dims):
        raise ValueError(f"vary={tuple(vary)!r} must name distinct coordinates")
    return tuple(dims)


def resolve_at(system: System, at, default=None) -> np.ndarray:
    """The base state of a landscape, shape (n,): the coordinates held fixed.

    Parameters
    ----------
    system : System
    at : array_like of shape (n,) or mapping of str to float, optional
        ``None``: ``default``; a mapping changes only the coordinates it names
        in ``default``.
    default : array_like of shape (n,), optional
        Default :func:`reference_state` (:func:`data_reference_state` for data).
    """
    default = reference_state(system) if default is None else np.array(default, dtype=float)
    if at is None:
        return default
    if isinstance(at, Mapping):
        state = default
        for name, value in at.items():
            if name not in system.state_names:
                raise ValueError(
                    f"at names {name!r}, not a coordinate of {system.name} "
                    f"(coordinates: {', '.join(system.state_names)})"
                )
            state[system.state_names.index(name)] = float(value)
    else:
        state = np.array(at, dtype=float)
    if state.shape != (system.state_dim,) or not np.all(np.isfinite(state)):
        raise ValueError(
            f"at must be a finite state of shape ({system.state_dim},), got {np.shape(at)}"
        )
    return state


def grid_states(base_state, dims, axes, lo: int, hi: int) -> np.ndarray:
    """States ``lo..hi-1`` of a grid in C order, shape (hi - lo, n).

    Parameters
    ----------
    base_state : array_like of shape (n,)
        Values of the coordinates not varied.
    dims : sequence of int
        The varied coordinates.
    axes : sequence of ndarray
        Their values, one axis per entry of ``dims``.
    lo, hi : int
        Flat indices of the first state and one past the last.
    """
    return grid_states_at(base_state, dims, axes, np.arange(lo, hi))


def grid_states_at(base_state, dims, axes, flat: np.ndarray) -> np.ndarray:
    """The grid states of any flat (C-order) node indices, shape (len(flat), n).

    Parameters
    ----------
    base_state, dims, axes
        As for :func:`grid_states`.
    flat : ndarray of int, shape (m,)
        Flat indices into the grid of shape ``[len(a) for a in axes]``.
    """
    shape = tuple(len(a) for a in axes)
    index = np.unravel_index(flat, shape)
    states = np.repeat(np.asarray(base_state, dtype=float)[None, :], len(flat), axis=0)
    for d, axis, i in zip(dims, axes, index, strict=True):
        states[:, d] = axis[i]
    return states
