r"""Figures of landscapes and spectra, drawn with matplotlib's object API.

Every function builds a :class:`matplotlib.figure.Figure` directly (or draws
into an ``ax`` the caller gives), never through ``pyplot``: no global figure
state, no GUI backend, safe in worker processes and on headless machines.
:func:`save_figure` writes PNGs with the Agg renderer, atomically.

>>> from lyapest import systems
>>> from lyapest.landscape import compute_landscape
>>> fig = plot_landscape(compute_landscape(systems.get("pendulum"), 11, 10))
>>> fig.axes[0].get_xlabel()
'$\\theta$ (rad)'
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MultipleLocator

from lyapest import systems as _systems
from lyapest.atomic import atomic_path
from lyapest.landscape import Landscape
from lyapest.model import GlobalSpectrum
from lyapest.systems.base import System

__all__ = [
    "coordinate_label",
    "field_label",
    "plot_landscape",
    "plot_planes",
    "plot_convergence",
    "save_figure",
]

_GREEK = {"theta", "phi", "psi", "omega", "alpha", "beta"}
_FIELDS = {"suple": "SuPLE", "max_le": "MaxLE"}


def _symbol(name: str) -> str:
    """Mathtext for a coordinate name: ``theta1_dot`` gives a dotted theta with index 1."""
    dot = name.endswith("_dot")
    stem = name[: -len("_dot")] if dot else name
    letters = stem.rstrip("0123456789")
    index = stem[len(letters) :]
    core = f"\\{letters}" if letters in _GREEK else letters
    core = f"\\dot{{{core}}}" if dot else core
    return f"{core}_{{{index}}}" if index else core


def _registered(system: System | str) -> System | None:
    """The system, or the registered one of that name; None for an unknown name."""
    if isinstance(system, System):
        return system
    try:
        return _systems.get(system)
    except ValueError:
        return None


def _unit(system: System | str, name: str) -> str:
    """Unit of a coordinate from the system's facts (``""`` if unknown)."""
    found = _registered(system)
    return "" if found is None else found.facts.unit(name)


def coordinate_label(system: System | str, name: str) -> str:
    r"""Axis label with units, e.g. ``'$\dot{\theta}$ (rad/s)'``.

    Parameters
    ----------
    system : System or str
        A system or a registered name: its ``facts.units`` give the unit.
    name : str
        State coordinate name.
    """
    unit = _unit(system, name)
    label = f"${_symbol(name)}$"
    return f"{label} ({unit})" if unit else label


def field_label(field: str, unit: str) -> str:
    """Colour-bar label such as ``'SuPLE (nat/s)'``."""
    if field.startswith("lambda_"):
        return f"$\\lambda_{{{field[len('lambda_') :]}}}$ ({unit})"
    return f"{_FIELDS.get(field, field)} ({unit})"


def _title(system: str) -> str:
    found = _registered(system)
    return system.replace("_", " ").capitalize() if found is None else found.title


def _pi_multiple(value: float, mathtext: bool = True) -> str | None:
    """``value`` as a multiple of pi/2 (such as 3pi/2 in mathtext), or None if not one."""
    k = round(2 * value / math.pi)
    if not math.isclose(value, k * math.pi / 2, rel_tol=0, abs_tol=1e-9):
        return None
    if k == 0:
        return "0"
    sign = "-" if k < 0 else ""
    k = abs(k)
    if k % 2 == 0:
        text = f"{sign}{'' if k == 2 else k // 2}PI"
    else:
        text = f"{sign}{'' if k == 1 else k}PI/2"
    if mathtext:
        return "$" + text.replace("PI", r"\pi") + "$"
    return text.replace("PI", "π")


def _format_state(state: np.ndarray) -> str:
    """``(π, 0, 0, 0)``: multiples of pi written as such, others to 3 digits."""
    parts = [_pi_multiple(v, mathtext=False) or f"{v:.3g}" for v in state]
    return "(" + ", ".join(parts) + ")"


def _pi_ticks(axis, lo: float, hi: float) -> None:
    """Ticks at multiples of pi/2 for an angle axis, labelled in pi."""
    if hi - lo < math.pi / 2:
        return  # a narrow window: plain decimals read better
    axis.set_major_locator(MultipleLocator(math.pi / 2))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: _pi_multiple(v) or f"{v:.2f}"))


def _new_axes(ax: Axes | None, figsize) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def _draw_plane(ax: Axes, land: Landscape, field: str, vmin, vmax, mark_peak: bool, cmap: str):
    """Heatmap of one 2-D landscape on ``ax``; returns the mappable."""
    if len(land.dims) != 2:
        raise ValueError(
            f"a heatmap needs a 2-D landscape, this one varies {len(land.dims)} coordinates "
            "(use Landscape.plane to slice it)"
        )
    values = land.values(field)
    x, y = land.axes
    # values[i, j] belongs to (x[i], y[j]); pcolormesh wants rows along y.
    mesh = ax.pcolormesh(
        x, y, values.T, shading="nearest", cmap=cmap, vmin=vmin, vmax=vmax, rasterized=True
    )
    names = land.names
    ax.set_xlabel(coordinate_label(land.system, names[0]))
    ax.set_ylabel(coordinate_label(land.system, names[1]))
    for d, axis, (lo, hi) in zip(
        land.dims, (ax.xaxis, ax.yaxis), (x[[0, -1]], y[[0, -1]]), strict=True
    ):
        if _unit(land.system, land.state_names[d]) == "rad":
            _pi_ticks(axis, lo, hi)
    # Different units on the two axes: a square box, not equal data scales.
    ax.set_box_aspect(1)
    ref = land.base_state[list(land.dims)]
    # A hollow ring, so that it stays visible around a peak marker on top of it.
    ax.plot(
        *ref,
        marker="o",
        markerfacecolor="none",
        markeredgecolor="white",
        markersize=13,
        mew=1.5,
        linestyle="none",
        label="base state",
        clip_on=False,
    )
    if mark_peak and not np.all(np.isnan(values)):
        state, value = land.peak(field)
        px, py = state[list(land.dims)]
        ax.plot(
            px,
            py,
            marker="x",
            color="red",
            markersize=9,
            mew=2,
            linestyle="none",
            label=f"peak {value:.3g}",
            clip_on=False,
        )
    return mesh


def plot_landscape(
    land: Landscape,
    field: str = "suple",
    *,
    ax: Axes | None = None,
    mark_peak: bool = True,
    cmap: str = "viridis",
    title: str | None = None,
) -> Figure:
    """Heatmap of a 2-D landscape (a line for a 1-D one), with its peak marked.

    Parameters
    ----------
    land : Landscape
        Varying one or two coordinates; slice larger grids with
        :meth:`Landscape.plane`.
    field : str, default="suple"
        ``"suple"``, ``"max_le"`` or ``"lambda_k"``.
    ax : matplotlib.axes.Axes, optional
        Draw here; default a new figure.
    mark_peak : bool, default=True
        Red cross at the maximum (white plus: the base state, e.g. upright).
    cmap : str, default="viridis"
    title : str, optional
        Default: system, field and horizon.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _new_axes(ax, (6.0, 5.0))
    label = field_label(field, land.unit)
    default_title = (
        f"{_title(land.system)}: {_FIELDS.get(field, field)}, "
        f"horizon {land.horizon_seconds:g} s ({land.horizon} steps)"
    )
    if len(land.dims) == 1:
        values = land.values(field)
        ax.plot(land.axes[0], values, color="C0")
        ax.set_xlabel(coordinate_label(land.system, land.names[0]))
        ax.set_ylabel(label)
        if mark_peak:
            state, value = land.peak(field)
            ax.plot(state[land.dims[0]], value, "x", color="red", mew=2, label="peak")
        ax.set_title(title or default_title)
        return fig
    mesh = _draw_plane(ax, land, field, None, None, mark_peak, cmap)
    fig.colorbar(mesh, ax=ax, label=label, shrink=0.9)
    ax.legend(loc="upper right", fontsize="small", framealpha=0.6)
    ax.set_title(title or default_title, fontsize="medium")
    return fig


def plot_planes(
    planes: Sequence[Landscape],
    field: str = "suple",
    *,
    mark_peak: bool = True,
    cmap: str = "viridis",
    title: str | None = None,
) -> Figure:
    """The pairwise planes of a higher-dimensional system in one figure.

    One shared colour scale, so that the planes compare (the paper's
    Figure 3 for the double pendulum).

    Parameters
    ----------
    planes : sequence of Landscape
        2-D landscapes, e.g. from :func:`lyapest.landscape.pairwise_landscapes`
        or :meth:`Landscape.plane` of a full grid.
    field, mark_peak, cmap, title
        As for :func:`plot_landscape`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not planes:
        raise ValueError("no planes to plot")
    n = len(planes)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(4.2 * ncols + 1.2, 3.9 * nrows + 0.6), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    stack = np.concatenate([p.values(field).ravel() for p in planes])
    vmin, vmax = float(np.nanmin(stack)), float(np.nanmax(stack))
    mesh = None
    for ax, land in zip(axes.flat, planes, strict=False):
        mesh = _draw_plane(ax, land, field, vmin, vmax, mark_peak, cmap)
        _, value = land.peak(field)
        ax.set_title(f"peak {value:.3g} {land.unit}", fontsize="small")
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    first = planes[0]
    fig.colorbar(mesh, ax=axes, label=field_label(field, first.unit), shrink=0.8)
    base = _format_state(first.base_state)
    fig.suptitle(
        title
        or (
            f"{_title(first.system)}: {_FIELDS.get(field, field)}, horizon "
            f"{first.horizon_seconds:g} s; other coordinates at {base}"
        )
    )
    return fig


def plot_convergence(
    result: GlobalSpectrum,
    reference: Sequence[float | None] | None = None,
    *,
    reference_label: str = "literature",
    time_label: str = "time (s)",
    title: str | None = None,
) -> Figure:
    """Running estimate of each exponent against the time accumulated.

    Parameters
    ----------
    result : GlobalSpectrum
        From :func:`lyapest.global_spectrum`; uses ``running`` (shape
        (n_checkpoints, n)) and ``running_steps``.
    reference : sequence of float or None, optional
        Known values (same units as ``result``) drawn as dashed lines;
        ``None`` entries are skipped.
    reference_label : str, default="literature"
        Legend text for the reference lines.
    time_label : str, default="time (s)"
        Use ``"iterations"`` for maps.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        One panel per exponent (scales differ by orders of magnitude), on a
        logarithmic time axis where the ``1/t`` approach reads as a straight
        line.
    """
    running = np.asarray(result.running)
    time = np.asarray(result.running_steps) * result.dt
    n = running.shape[1]
    unit = "nat" if result.base is None else "bit" if result.base == 2 else f"log{result.base:g}"
    unit += "/s" if time_label.startswith("time") else "/step"
    fig = Figure(figsize=(6.5, 1.9 * n + 1.0), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for k, ax in enumerate(axes):
        final = result.exponents[k]
        ax.plot(time, running[:, k], color=f"C{k}", label=f"running estimate (final {final:.4f})")
        ref = None if reference is None or k >= len(reference) else reference[k]
        if ref is not None:
            ax.axhline(
                ref, color="black", linestyle="--", linewidth=1, label=f"{reference_label} {ref:g}"
            )
        ax.set_ylabel(f"$\\lambda_{{{k + 1}}}$ ({unit})")
        ax.legend(loc="best", fontsize="small")
        ax.grid(alpha=0.3)
    axes[-1].set_xscale("log")
    axes[-1].set_xlabel(time_label)
    fig.suptitle(title or f"Convergence of the global spectrum ({result.n_steps} steps)")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: int = 130) -> None:
    """Write a figure as a PNG, atomically (a temporary file, then ``os.replace``)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
