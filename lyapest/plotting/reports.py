"""Figures of a model-against-sample report (:mod:`lyapest.compare`).

Each ``_figure_*`` function draws one PNG from a
:class:`~lyapest.compare.Comparison`; :func:`render_figures` returns them all
by file name (:data:`FIGURES`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from lyapest.landscape import Landscape
from lyapest.plotting.landscapes import _draw_plane, _pi_ticks, coordinate_label, field_label
from lyapest.spectrum import suple
from lyapest.systems.base import System

if TYPE_CHECKING:
    from lyapest.compare import Comparison

__all__ = ["FIGURES", "render_figures", "span"]

FIGURES = {
    "landscapes": "landscapes.png",
    "coverage": "coverage.png",
    "scatter": "suple_scatter.png",
    "learning": "learning_curve.png",
    "neighbors": "neighbors.png",
    "reliability": "reliability.png",
}


def span(seconds: float, system: System, digits: int | None = None) -> str:
    """A duration: a flow's seconds, or a map's steps (whose "seconds" count steps of dt)."""
    if not system.is_flow:
        steps = round(seconds / system.dt)
        return f"{steps} step" + ("" if steps == 1 else "s")
    return f"{seconds:g} s" if digits is None else f"{seconds:.{digits}g} s"


def _num(value, spec: str) -> str:
    """A number for a title; n/a where the metrics hold None (NaN in JSON)."""
    return "n/a" if value is None else format(value, spec)


def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def _plane_grid(n_planes: int, per_plane: int):
    """A figure with ``per_plane`` panels per plane, planes laid out two per row for six."""
    from matplotlib.figure import Figure

    planes_per_row = 1 if n_planes == 1 else 2
    rows = math.ceil(n_planes / planes_per_row)
    cols = planes_per_row * per_plane
    fig = Figure(figsize=(3.9 * cols + 1.0, 3.6 * rows + 0.8), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    groups = [
        [axes[i // planes_per_row, (i % planes_per_row) * per_plane + j] for j in range(per_plane)]
        for i in range(n_planes)
    ]
    return fig, axes, groups


def _mask_overlay(ax, plane: Landscape, covered: np.ndarray) -> None:
    """Grey veil over the uncovered cells and a black line around the covered ones."""
    from matplotlib.colors import ListedColormap

    x, y = plane.axes
    veil = np.where(covered, np.nan, 1.0).T
    ax.pcolormesh(
        x,
        y,
        veil,
        shading="nearest",
        cmap=ListedColormap(["#d9d9d9"]),
        alpha=0.72,
        vmin=0,
        vmax=1,
        rasterized=True,
    )
    if covered.any() and not covered.all():
        ax.contour(x, y, covered.T.astype(float), levels=[0.5], colors="black", linewidths=1.0)


def _mark(ax, plane: Landscape, state, marker: str, color: str, label: str) -> None:
    if state is None:
        return
    px, py = np.asarray(state)[list(plane.dims)]
    ax.plot(
        px,
        py,
        marker=marker,
        color=color,
        markersize=10,
        mew=2,
        markerfacecolor="none",
        linestyle="none",
        label=label,
        clip_on=False,
    )


def _axis_labels(ax, system: System, plane: Landscape) -> None:
    """Coordinate labels with units, angle axes ticked in multiples of pi/2."""
    for d, axis, values in zip(plane.dims, (ax.xaxis, ax.yaxis), plane.axes, strict=True):
        axis.set_label_text(coordinate_label(system, system.state_names[d]))
        if system.periods[d] is not None:
            _pi_ticks(axis, values[0], values[-1])
    ax.set_box_aspect(1)


def _figure_landscapes(result: Comparison) -> bytes:
    planes = result.planes
    fig, axes, groups = _plane_grid(len(planes), 2)
    vmin = min(float(np.nanmin(pc.model.suple)) for pc in planes)
    vmax = max(float(np.nanmax(pc.model.suple)) for pc in planes)
    mesh = None
    for pc, (ax_m, ax_s) in zip(planes, groups, strict=True):
        cov = pc.analysis.get("covered")
        for ax, land, who in ((ax_m, pc.model, "model"), (ax_s, pc.sample, "sample")):
            mesh = _draw_plane(ax, land, "suple", vmin, vmax, False, "viridis")
            _mask_overlay(ax, land, pc.covered)
            if cov is not None:
                _mark(ax, land, cov["model_argmax"], "o", "red", "model max (covered)")
                if who == "sample":
                    _mark(ax, land, cov["sample_argmax"], "x", "red", "sample max (covered)")
            ax.set_title(
                f"{'model' if who == 'model' else 'from data'}: {'-'.join(pc.names)}",
                fontsize="small",
            )
        ax_s.legend(loc="upper right", fontsize="x-small", framealpha=0.7)
    for ax in axes.flat[2 * len(planes) :]:
        ax.set_visible(False)
    fig.colorbar(
        mesh, ax=axes, label=field_label("suple", planes[0].model.unit), shrink=0.8, extend="max"
    )
    first = planes[0].model
    fig.suptitle(
        f"{result.system.name}: SuPLE from the model (left) and from data (right), horizon "
        f"{span(first.horizon_seconds, result.system)}\ngrey veil: outside the data's "
        "coverage (black line: its edge)",
        fontsize="medium",
    )
    return _png(fig)


def _figure_coverage(result: Comparison) -> bytes:
    from matplotlib.figure import Figure

    if result.train_energy_ratio is None:  # not a robot: the recorded states only
        fig = Figure(figsize=(5.6, 4.3), layout="constrained")
        ax_p = fig.subplots(1, 1)
    else:
        fig = Figure(figsize=(15.0, 4.3), layout="constrained")
        ax_e, ax_d, ax_p = fig.subplots(1, 3)
        _energy_and_distance(ax_e, ax_d, result)
    _recorded_states(ax_p, result)
    return _png(fig)


def _energy_and_distance(ax_e, ax_d, result: Comparison) -> None:
    """Histograms of a robot's recorded energy ratio and distance to upright."""
    e = result.train_energy_ratio
    ax_e.hist(np.clip(e, 0, None), bins=80, color="C0")
    ax_e.axvline(1.0, color="red", linestyle="--", label="upright energy")
    ax_e.set_xlabel("E / E(upright)")
    ax_e.set_ylabel("recorded states")
    ax_e.set_yscale("log")
    ax_e.legend(fontsize="small")
    ax_e.set_title("energy relative to upright", fontsize="medium")
    ax_d.hist(result.train_distance, bins=80, color="C1")
    tolerance = result.metrics["coverage"]["upright_tolerance"]
    if tolerance is not None:
        ax_d.axvline(tolerance, color="red", linestyle="--", label="tolerance")
    ax_d.set_xlabel("distance to upright: max wrapped angle error (rad)")
    ax_d.set_yscale("log")
    ax_d.legend(fontsize="small")
    ax_d.set_title("distance to upright", fontsize="medium")


def _recorded_states(ax_p, result: Comparison) -> None:
    """Recorded states over the first plane, with the edge of its covered cells."""
    system = result.system
    pc = result.planes[0]
    plane = pc.model
    i, j = plane.dims
    x, y = plane.axes
    xs = result.train_states[:, i].copy()
    period = system.periods[i]
    if period is not None:  # the grid is centred on upright: map angles into its window
        xs = (xs - x[0]) % period + x[0]
    ys = result.train_states[:, j]
    h, xe, ye = np.histogram2d(xs, ys, bins=(x.size, y.size), range=((x[0], x[-1]), (y[0], y[-1])))
    with np.errstate(divide="ignore"):
        img = ax_p.pcolormesh(xe, ye, np.log10(h.T), cmap="Blues", rasterized=True)
    ax_p.figure.colorbar(img, ax=ax_p, label="log10 recorded states per cell")
    if pc.covered.any():
        ax_p.contour(x, y, pc.covered.T.astype(float), levels=[0.5], colors="red", linewidths=1.2)
    ax_p.set_xlim(x[0], x[-1])
    ax_p.set_ylim(y[0], y[-1])
    _axis_labels(ax_p, system, plane)
    others = [n for k, n in enumerate(system.state_names) if k not in (i, j)]
    if pc.covered.all():
        note = "every cell of the landscape is covered"
    elif not pc.covered.any():
        note = "no cell of the landscape is covered"
    else:
        note = "red: edge of the landscape's covered cells"
    ax_p.set_title(
        "recorded states"
        + (f" (projection over {', '.join(others)})" if others else "")
        + f"\n{note}",
        fontsize="small",
    )
    # The base state of the planes: upright for a robot.
    base = np.asarray(plane.base_state)[[i, j]]
    ax_p.plot(*base, marker="o", mfc="none", mec="black", ms=12, ls="none")


def _figure_scatter(result: Comparison) -> bytes:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 5.0), layout="constrained")
    ax, ax_r = fig.subplots(1, 2)
    m, s = suple(result.held_out_model), suple(result.held_out_sample)
    cov = result.held_out_covered
    e = result.held_out_energy_ratio
    if e is None:  # not a robot: no energy to colour by
        pts = ax.scatter(m[cov], s[cov], s=8, color="C0", label="covered")
    else:
        pts = ax.scatter(m[cov], s[cov], c=e[cov], s=8, cmap="plasma", label="covered")
    ax.scatter(m[~cov], s[~cov], s=14, marker="x", color="0.55", label="not covered")
    lo = float(min(m.min(), np.percentile(s, 0.5)))
    hi = float(max(m.max(), np.percentile(s, 99.5)))
    ax.plot([lo, hi], [lo, hi], color="black", linewidth=1, label="sample = model")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    unit = result.planes[0].model.unit
    ax.set_xlabel(f"SuPLE from the model ({unit})")
    ax.set_ylabel(f"SuPLE from data ({unit})")
    rho = result.metrics["held_out"]["suple_spearman"]
    ax.set_title(
        f"held-out states, horizon "
        f"{span(result.metrics['held_out']['horizon_seconds'], result.system)}: "
        f"Spearman {_num(rho, '.4f')} (covered)",
        fontsize="medium",
    )
    ax.legend(fontsize="small", loc="upper left")
    if e is not None:
        fig.colorbar(pts, ax=ax, label="E / E(upright)")
    err = np.abs(s - m)
    # A diverging prediction can reach huge ratios; clip so that the bulk stays readable.
    ratio = np.clip(result.held_out_diagnostics["coverage_ratio"], 0.05, 100.0)
    floor = max(float(np.percentile(err, 1)), 1e-12)
    ax_r.scatter(ratio, np.maximum(err, floor), s=6, c=np.where(cov, "C0", "0.55"))
    ax_r.axvline(1.0, color="red", linestyle="--", label="edge of coverage")
    ax_r.set_xscale("log")
    ax_r.set_yscale("log")
    ax_r.set_xlabel("largest coverage ratio on the predicted path (clipped to 100)")
    ax_r.set_ylabel(f"|SuPLE error| ({unit})")
    rel = result.metrics["reliability"]["spearman_error_vs_coverage_ratio"]
    ax_r.set_title(
        f"error against the reliability diagnostic (Spearman {_num(rel, '.2f')})",
        fontsize="medium",
    )
    ax_r.legend(fontsize="small")
    return _png(fig)


def _figure_curve(rows: list[dict], x_key: str, x_label: str, title: str, log_x: bool) -> bytes:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    ax, ax_r = fig.subplots(1, 2)
    if rows:
        xs = [r[x_key] for r in rows]
        ax.plot(xs, [r["suple_mae"] for r in rows], "o-", label="SuPLE mean abs. error")
        ax.plot(xs, [r["suple_median_ae"] for r in rows], "s-", label="SuPLE median abs. error")
        n_exp = len(rows[0]["exponent_mae"])
        for k in range(n_exp):
            ax.plot(
                xs,
                [r["exponent_mae"][k] for r in rows],
                ":",
                marker=".",
                label=f"$\\lambda_{{{k + 1}}}$ mean abs. error",
            )
        errors = [v for r in rows for v in (r["suple_mae"], *r["exponent_mae"])]
        if any(v is not None and v > 0 for v in errors):  # an exact estimator has none
            ax.set_yscale("log")
        # 1 - rho on a log axis: values near 1 stay readable, and "falls" means better.
        gap = [max(1.0 - r["suple_spearman"], 1e-9) for r in rows]
        ax_r.plot(xs, gap, "o-", color="C3")
        ax_r.set_yscale("log")
        if log_x:
            from matplotlib.ticker import NullFormatter

            for a in (ax, ax_r):
                a.set_xscale("log")
                a.xaxis.set_minor_formatter(NullFormatter())  # labelled minor ticks collide
    ax.set_xlabel(x_label)
    ax.set_ylabel("error (nat/s)")
    if rows:
        ax.legend(fontsize="x-small")
    else:
        for a in (ax, ax_r):
            a.text(0.5, 0.5, "not measured", ha="center", va="center", transform=a.transAxes)
    ax.grid(alpha=0.3, which="both")
    ax_r.set_xlabel(x_label)
    ax_r.set_ylabel("1 - SuPLE Spearman, sample vs model")
    ax_r.grid(alpha=0.3)
    fig.suptitle(title)
    return _png(fig)


def _figure_reliability(result: Comparison) -> bytes:
    from matplotlib.colors import LogNorm

    planes = result.planes
    fig, axes, groups = _plane_grid(len(planes), 2)
    errs = [np.abs(pc.sample.suple - pc.model.suple) for pc in planes]
    # A log scale from the covered cells' small errors to the large ones outside, where a
    # diverging prediction errs by tens of nat/s: on a linear scale either end is lost.
    every = np.concatenate([e.ravel() for e in errs])
    covered_errs = np.concatenate([e[pc.covered] for e, pc in zip(errs, planes, strict=True)])
    pool = covered_errs if covered_errs.size else every
    emin = max(float(np.nanpercentile(pool, 5)), 1e-9)
    emax = max(float(np.nanpercentile(every, 99)), 100 * emin)
    error_norm = LogNorm(vmin=emin, vmax=emax)
    # Ratios beyond 10 (far outside the data; diverged predictions reach 1e18) saturate.
    norm = LogNorm(vmin=0.1, vmax=10.0)
    mesh_e = mesh_r = None
    for pc, err, (ax_e, ax_r) in zip(planes, errs, groups, strict=True):
        x, y = pc.model.axes
        mesh_e = ax_e.pcolormesh(
            x,
            y,
            np.clip(err, emin, None).T,
            shading="nearest",
            cmap="magma",
            norm=error_norm,
            rasterized=True,
        )
        mesh_r = ax_r.pcolormesh(
            x,
            y,
            np.clip(pc.coverage_ratio, 0.1, 10.0).T,
            shading="nearest",
            cmap="cividis_r",
            norm=norm,
            rasterized=True,
        )
        for ax in (ax_e, ax_r):
            if pc.unreliable.any() and not pc.unreliable.all():
                ax.contour(x, y, pc.unreliable.T.astype(float), levels=[0.5], colors="red")
            _axis_labels(ax, result.system, pc.model)
        ax_e.set_title(f"|SuPLE error| (needs the model): {'-'.join(pc.names)}", fontsize="small")
        ax_r.set_title("coverage ratio along the horizon (data only)", fontsize="small")
    for ax in axes.flat[2 * len(planes) :]:
        ax.set_visible(False)
    # Error and ratio panels alternate across the columns: one colour bar below, one right.
    fig.colorbar(
        mesh_e,
        ax=axes,
        location="bottom",
        label="|sample - model| SuPLE (nat/s), error panels",
        shrink=0.45,
        aspect=40,
        extend="both",
    )
    fig.colorbar(mesh_r, ax=axes, label="coverage ratio (>1: no data)", shrink=0.8, extend="both")
    fig.suptitle(
        f"{result.system.name}: where the estimate is unreliable\nred line: edge of the "
        "reliable region (beyond it the predicted path leaves the data or a local fit is "
        "degenerate)",
        fontsize="medium",
    )
    return _png(fig)


def render_figures(result: Comparison) -> dict[str, bytes]:
    """All PNG figures of a report, by file name."""
    m = result.metrics
    return {
        FIGURES["landscapes"]: _figure_landscapes(result),
        FIGURES["coverage"]: _figure_coverage(result),
        FIGURES["scatter"]: _figure_scatter(result),
        FIGURES["learning"]: _figure_curve(
            m["learning_curve"],
            "n_transitions",
            "training transitions",
            "Error against dataset size (covered held-out states)",
            True,
        ),
        FIGURES["neighbors"]: _figure_curve(
            m["neighbor_curve"],
            "n_neighbors",
            "neighbours per local fit",
            f"Error against neighbour count (fit dimension {m['parameters']['fit_dimension']})"
            if m["neighbor_curve"]
            else "Error against neighbour count: the estimator has no neighbourhood size",
            False,
        ),
        FIGURES["reliability"]: _figure_reliability(result),
    }
