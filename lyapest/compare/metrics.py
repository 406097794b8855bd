"""Numbers of a comparison: errors, rank correlations, where the maxima are, targets.

:func:`error_metrics` compares sample-based spectra with model-based ones at
the same states; the plane analysis locates the SuPLE maxima of a model and a
sample landscape (inside the data's coverage and over the whole grid) and
:func:`path_separation` measures how far the data's predicted path drifts
from the model's; ``_targets`` turns the metrics into the report's targets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.stats import spearmanr

from lyapest.compare.coverage import distance_to_upright
from lyapest.landscape import Landscape
from lyapest.local_maps import LocalLinearMaps
from lyapest.spectrum import max_le, suple
from lyapest.systems.base import System

if TYPE_CHECKING:
    from lyapest.compare.comparison import PlaneComparison

__all__ = ["error_metrics", "path_separation"]

#: Relative tolerance under which two model SuPLE values count as the same maximum.
_TIE = 1e-6


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(spearmanr(a, b).statistic)


def error_metrics(sample: np.ndarray, model: np.ndarray) -> dict[str, Any]:
    """Errors of sample-based spectra against model-based ones.

    Parameters
    ----------
    sample, model : ndarray of shape (batch, n)

    Returns
    -------
    dict
        ``exponents``: per exponent ``mae``, ``bias``, ``relative_error``
        (MAE over ``mean |λ_model|``; NaN for an exponent that is zero to 1%
        of the largest, such as the cart's, where it would only measure
        noise) and ``median_ae``; ``suple`` and ``max_le``: the same for the
        scalars; ``suple_spearman``, ``maxle_spearman``; ``n_states``.
    """
    typical = float(np.abs(model).mean(axis=0).max()) if model.size else 0.0

    def scalar(s: np.ndarray, m: np.ndarray) -> dict[str, float]:
        err = s - m
        scale = float(np.mean(np.abs(m))) if m.size else 0.0
        mae = float(np.mean(np.abs(err))) if err.size else float("nan")
        return {
            "mae": mae,
            "median_ae": float(np.median(np.abs(err))) if err.size else float("nan"),
            "bias": float(np.mean(err)) if err.size else float("nan"),
            "relative_error": mae / scale if scale > 0.01 * typical else float("nan"),
            "model_mean": float(np.mean(m)) if m.size else float("nan"),
        }

    s_sup, m_sup = suple(sample), suple(model)
    s_max, m_max = max_le(sample), max_le(model)
    return {
        "n_states": int(sample.shape[0]),
        "exponents": [
            {"index": i + 1, **scalar(sample[:, i], model[:, i])} for i in range(sample.shape[1])
        ],
        "suple": scalar(s_sup, m_sup),
        "max_le": scalar(s_max, m_max),
        "suple_spearman": _spearman(s_sup, m_sup),
        "maxle_spearman": _spearman(s_max, m_max),
    }


def _curve_row(sample: np.ndarray, model: np.ndarray) -> dict[str, float]:
    m = error_metrics(sample, model)
    return {
        "suple_spearman": m["suple_spearman"],
        "suple_mae": m["suple"]["mae"],
        "suple_median_ae": m["suple"]["median_ae"],
        "exponent_mae": [e["mae"] for e in m["exponents"]],
    }


# -- landscape maxima ---------------------------------------------------------------
def _grid_cells(plane: Landscape, system: System, i: tuple, j: tuple) -> int:
    """Chebyshev distance in grid cells between two grid indices (periodic axes wrap)."""
    worst = 0
    for k, (d, axis) in enumerate(zip(plane.dims, plane.axes, strict=True)):
        delta = abs(int(i[k]) - int(j[k]))
        period = system.periods[d]
        cells = axis.size - 1
        span = axis[-1] - axis[0]
        if period is not None and math.isclose(span, period, rel_tol=1e-9):
            delta = min(delta, cells - delta)  # both ends are the same angle
        worst = max(worst, delta)
    return worst


def _masked_argmax(values: np.ndarray, mask: np.ndarray, plane: Landscape):
    """Grid index of the largest value where ``mask`` holds; ties go to the base state."""
    if not mask.any():
        return None
    vals = np.where(mask, values, -np.inf)
    top = vals.max()
    ties = np.argwhere(vals >= top - 1e-12 * max(1.0, abs(top)))
    cells = [
        (axis[ties[:, k]] - plane.base_state[d]) / (np.ptp(axis) / max(axis.size - 1, 1) or 1.0)
        for k, (d, axis) in enumerate(zip(plane.dims, plane.axes, strict=True))
    ]
    return tuple(int(v) for v in ties[np.argmin(np.sum(np.square(cells), axis=0))])


def _state_at(plane: Landscape, index: tuple) -> np.ndarray:
    state = np.array(plane.base_state, dtype=float)
    for d, axis, i in zip(plane.dims, plane.axes, index, strict=True):
        state[d] = axis[i]
    return state


def _analyse_plane(pc: PlaneComparison, system: System) -> dict[str, Any]:
    """Where the model's and the sample's SuPLE maxima are, inside coverage and overall."""
    model, sample = pc.model.suple, pc.sample.suple
    plane = pc.model
    out: dict[str, Any] = {
        "plane": list(plane.names),
        "covered_fraction": float(pc.covered.mean()),
        "unreliable_fraction": float(pc.unreliable.mean()),
        "cell_size": [float(np.ptp(a) / (a.size - 1)) for a in plane.axes],
    }
    # Distances to upright only where there is an upright (a robot's).
    varied_angles = [
        d for d in plane.dims if system.periods[d] is not None and system.upright is not None
    ]
    for region, mask in (("covered", pc.covered), ("grid", np.ones_like(pc.covered))):
        im = _masked_argmax(model, mask, plane)
        js = _masked_argmax(sample, mask, plane)
        if im is None:
            out[region] = None
            continue
        s_model, s_sample = _state_at(plane, im), _state_at(plane, js)
        top = float(model[im])
        # The model's maximum can be a set: mirror images under the pendulums' symmetry
        # (theta, theta_dot) -> (-theta, -theta_dot) tie exactly. The distance is to the
        # nearest of them.
        ties = np.argwhere(mask & (model >= top - _TIE * max(1.0, abs(top))))
        distance = min(_grid_cells(plane, system, tuple(t), js) for t in ties)
        out[region] = {
            "model_argmax": s_model.tolist(),
            "model_max": top,
            "model_argmax_ties": int(len(ties)),
            "sample_argmax": s_sample.tolist(),
            "sample_max": float(sample[js]),
            "distance_cells": distance,
            # How flat the model is between the two maxima: its value at the
            # sample's argmax, relative to its maximum.
            "model_at_sample_argmax": float(model[js]),
            "model_shortfall": float((top - model[js]) / top) if top > 0 else 0.0,
            "sample_at_model_argmax": float(sample[im]),
            "sample_argmax_unreliable": bool(pc.unreliable[js]),
            "sample_argmax_coverage_ratio": float(pc.coverage_ratio[js]),
            "sample_argmax_angle_distance": (
                float(distance_to_upright(system, s_sample[None], varied_angles)[0])
                if varied_angles
                else None
            ),
            "model_argmax_angle_distance": (
                float(distance_to_upright(system, s_model[None], varied_angles)[0])
                if varied_angles
                else None
            ),
        }
    return out


def path_separation(
    system: System, maps: LocalLinearMaps, state, horizon: int, threshold: float = 0.1
) -> dict[str, Any]:
    """How far the data's predicted path from a state drifts from the model's path.

    Both run ``horizon`` steps at zero action from ``state``: the model with
    ``system.step``, the data with the local maps' predictions. At an
    unstable equilibrium (upright) the model stays put forever, while any
    bias of the prediction grows like ``exp(λ t)``: the predicted path falls
    off and collects less stretching, which lowers the sample-based SuPLE
    there.

    Parameters
    ----------
    system : System
    maps : LocalLinearMaps
        Fitted.
    state : array_like of shape (n,)
    horizon : int
        Steps; a multiple of ``maps.evolution_steps``.
    threshold : float, default=0.1
        Angle difference in rad that counts as "left the model's path".

    Returns
    -------
    dict
        ``max_angle_difference`` (rad, largest wrapped angle difference along
        the path), ``final_angle_difference`` and ``seconds_to_threshold``
        (None if never reached).
    """
    tau = maps.evolution_steps
    x_model = np.asarray(state, dtype=float)[None].copy()
    x_data = x_model.copy()
    u = np.zeros((1, system.action_dim))
    periods = np.array([0.0 if p is None else p for p in system.periods])
    angles = periods > 0
    diffs = []
    for _ in range(horizon // tau):
        for _ in range(tau):
            x_model = system.step(x_model, u)
        x_data = maps.local_fit(x_data, u, report=False).prediction
        d = (x_data - x_model)[0, angles]
        # Wrapped as x - p round(x / p), not with conventions.wrap_periodic: the two
        # differ in the last bit, and the committed reports' metrics keep this one.
        d -= periods[angles] * np.round(d / periods[angles])
        diffs.append(float(np.abs(d).max()) if d.size else 0.0)
    diffs_arr = np.array(diffs)
    over = np.flatnonzero(diffs_arr > threshold)
    return {
        "max_angle_difference": float(diffs_arr.max()),
        "final_angle_difference": float(diffs_arr[-1]),
        "threshold": threshold,
        "seconds_to_threshold": None if over.size == 0 else float((over[0] + 1) * tau * system.dt),
    }


def _argmax_summary(planes: Sequence[PlaneComparison]) -> dict[str, Any]:
    """The overall SuPLE maximum over all planes, from the model and from the data."""
    out: dict[str, Any] = {}
    for region in ("covered", "grid"):
        rows = [pc.analysis[region] for pc in planes if pc.analysis.get(region)]
        if not rows:
            out[region] = None
            continue
        m = max(rows, key=lambda r: r["model_max"])
        s = max(rows, key=lambda r: r["sample_max"])
        out[region] = {
            "model_argmax": m["model_argmax"],
            "model_max": m["model_max"],
            "sample_argmax": s["sample_argmax"],
            "sample_max": s["sample_max"],
        }
    return out


def _targets(system: System, metrics: dict, kind: str | None) -> list[dict[str, Any]]:
    """The issue's must-show targets, each with its value and whether it is met."""
    rows = []
    rho = metrics["held_out"]["suple_spearman"]
    goal = system.facts.spearman_target
    if goal is not None:
        rows.append(
            {
                "id": "suple_spearman",
                "description": (
                    f"SuPLE Spearman, sample vs model, covered held-out states, horizon "
                    f"{metrics['held_out']['horizon_seconds']:g} s >= {goal}"
                ),
                "value": rho,
                "threshold": goal,
                "passed": bool(np.isfinite(rho) and rho >= goal),
            }
        )
    curve = metrics["learning_curve"]
    if len(curve) >= 2:
        first, last = curve[0], curve[-1]
        falls = last["suple_median_ae"] < first["suple_median_ae"]
        rows.append(
            {
                "id": "learning_curve_falls",
                "description": (
                    "SuPLE median absolute error falls from the smallest to the largest "
                    f"training set ({first['n_transitions']:,} -> {last['n_transitions']:,} "
                    "transitions)"
                ),
                "value": [first["suple_median_ae"], last["suple_median_ae"]],
                "passed": bool(falls),
            }
        )
    for plane in metrics["landscapes"]:
        cov = plane["covered"]
        label = "-".join(plane["plane"])
        rows.append(
            {
                "id": f"argmax_in_coverage:{label}",
                "description": (
                    f"{label}: sample SuPLE maximum within one grid cell of the model's, "
                    "over the covered cells"
                ),
                "value": None if cov is None else cov["distance_cells"],
                "threshold": 1,
                "passed": None if cov is None else bool(cov["distance_cells"] <= 1),
                "note": "no covered cell in this plane" if cov is None else None,
            }
        )
    tol = system.facts.upright_tolerance
    if kind == "random" and tol is not None:
        for plane in metrics["landscapes"]:
            label = "-".join(plane["plane"])
            region = plane["covered"] or plane["grid"]
            dist = region["sample_argmax_angle_distance"]
            if dist is None:
                continue
            rows.append(
                {
                    "id": f"argmax_upright:{label}",
                    "description": (
                        f"{label}: sample SuPLE maximum within {tol} rad of upright in every "
                        "varied angle (random-start data)"
                    ),
                    "value": dist,
                    "threshold": tol,
                    "passed": bool(dist <= tol),
                }
            )
    return rows
