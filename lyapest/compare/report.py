"""The report writer: ``metrics.json``, ``report.md`` and a self-contained ``report.html``.

The report is first built as a list of blocks (headings, paragraphs, tables,
images), then rendered twice, to Markdown and to HTML; the figures come from
:func:`lyapest.plotting.reports.render_figures`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from lyapest.compare.comparison import Comparison
from lyapest.plotting.reports import FIGURES as _FIGURES
from lyapest.plotting.reports import render_figures, span

__all__ = ["render_markdown", "render_html", "write_report"]


def _g(value, digits: int = 4) -> str:
    """A number for a table: 4 significant digits; n/a for None."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return f"{int(value):,}"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "n/a"
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return " → ".join(_g(v, digits) for v in value)
    return str(value)


def _state(names: Sequence[str], state) -> str:
    if state is None:
        return "n/a"
    return "(" + ", ".join(f"{n}={v:.3g}" for n, v in zip(names, state, strict=True)) + ")"


def _explain(metrics: dict, target: dict, names: Sequence[str], system, unit: str) -> str | None:
    """Why a target was missed, in numbers from the metrics; None when it was met."""
    if target["passed"] is not False:
        return None
    tid = target["id"]
    if tid == "suple_spearman":
        cov = metrics["held_out"]["covered"]["suple"]
        curve = metrics["learning_curve"]
        trend = ""
        if len(curve) >= 2:
            a, b = curve[-2]["suple_spearman"], curve[-1]["suple_spearman"]
            trend = (
                f" The Spearman rose from {_g(a)} to {_g(b)} over the last doubling of the data, "
                + ("so more data would help." if b - a > 0.005 else "so it has levelled off.")
            )
        rel = metrics["reliability"]
        return (
            f"Missed by {_g(target['threshold'] - target['value'], 3)}: the SuPLE median "
            f"absolute error is {_g(cov['median_ae'])} {unit} but the mean {_g(cov['mae'])}: a "
            f"few states with large errors; {_g(100 * rel['unreliable_fraction_held_out'], 3)}% "
            f"of the held-out states are flagged unreliable (mean error there "
            f"{_g(rel['suple_mae_unreliable'])} against {_g(rel['suple_mae_reliable'])} "
            f"elsewhere).{trend}"
        )
    if tid == "learning_curve_falls":
        return (
            "The median error did not fall with more data: the estimate is limited by the "
            "local fits' bias (order, neighbourhood size), not by the amount of data."
        )
    plane = next(p for p in metrics["landscapes"] if "-".join(p["plane"]) == tid.split(":", 1)[1])
    if tid.startswith("argmax_in_coverage"):
        c = plane["covered"]
        flat = c["model_shortfall"] < 0.05
        why = (
            f"the model's SuPLE there is only {_g(100 * c['model_shortfall'], 2)}% below its "
            "maximum: a flat ridge, on which the two maxima are near ties"
            if flat
            else f"the model's SuPLE there is {_g(100 * c['model_shortfall'], 2)}% below its "
            f"maximum, so the data overestimate it there (sample {_g(c['sample_max'])} against "
            f"model {_g(c['model_at_sample_argmax'])} {unit}; coverage ratio along the horizon "
            f"{_g(c['sample_argmax_coverage_ratio'], 3)}"
            + (", flagged unreliable)" if c["sample_argmax_unreliable"] else ")")
        )
        sep = c.get("path_separation_at_model_argmax") or {}
        drift = ""
        if sep.get("seconds_to_threshold") is not None:
            drift = (
                f" From the model's maximum the data's predicted path leaves the model's "
                f"after {span(sep['seconds_to_threshold'], system, 2)} (angle difference over "
                f"{sep['threshold']} rad, {_g(sep['final_angle_difference'], 2)} rad at the "
                f"end of the horizon): there the sample SuPLE is {_g(c['sample_at_model_argmax'])}"
                f" against the model's {_g(c['model_max'])} {unit}."
            )
        nearest = (
            f" (the nearest of its {c['model_argmax_ties']} tied maxima)"
            if c.get("model_argmax_ties", 1) > 1
            else ""
        )
        return (
            f"The sample maximum {_state(names, c['sample_argmax'])} is {c['distance_cells']} "
            f"cells from the model's {_state(names, c['model_argmax'])}{nearest}: "
            f"{why}.{drift}"
        )
    if tid.startswith("argmax_upright"):
        region = plane["covered"] or plane["grid"]
        dm = region["model_argmax_angle_distance"]
        own = (
            f"the model's own maximum over the same cells is {_g(dm, 3)} rad from upright, so "
            "the landscape itself peaks away from upright in this plane at this horizon"
            if dm is not None and dm > target["threshold"]
            else f"the model's own maximum is {_g(dm, 3)} rad from upright"
        )
        sep = region.get("path_separation_at_model_argmax") or {}
        drift = ""
        if dm is not None and dm <= target["threshold"] and sep.get("seconds_to_threshold"):
            drift = (
                f" At the model's maximum the data's predicted path leaves the model's after "
                f"{span(sep['seconds_to_threshold'], system, 2)}, so the sample SuPLE there "
                f"({_g(region['sample_at_model_argmax'])} {unit}) falls below the model's "
                f"({_g(region['model_max'])}) and a point farther out wins."
            )
        return (
            f"The sample maximum {_state(names, region['sample_argmax'])} is "
            f"{_g(target['value'], 3)} rad from upright (target {target['threshold']}); "
            f"{own}.{drift}"
        )
    return None


def _robot_rows(c: dict) -> list[list[str]]:
    """The coverage table's physical rows (energy, distance to upright); none for a non-robot."""
    if c["energy_ratio"] is None:
        return []
    return [
        [
            "E / E(upright): median, 90%, 99%, max",
            ", ".join(_g(c["energy_ratio"][k], 3) for k in ("p50", "p90", "p99", "max")),
        ],
        ["fraction with E ≥ 0.9 E(upright)", _g(c["fraction_above_upright_energy"], 3)],
        [
            "distance to upright (rad): min, 1%, median",
            ", ".join(_g(c["distance_to_upright"][k], 3) for k in ("min", "p1", "p50")),
        ],
        [
            f"fraction within {c['upright_tolerance']} rad of upright",
            _g(c["fraction_near_upright"], 3),
        ],
    ]


def _blocks(result: Comparison, command: str | None) -> list[tuple]:
    """The report as a list of blocks, rendered to Markdown and to HTML."""
    m = result.metrics
    system = result.system
    names = system.state_names
    ds = m["dataset"]
    title = f"Model against sample: {system.name}, {ds.get('name') or 'dataset'}"
    b: list[tuple] = [("h1", title)]
    if command:
        b.append(("p", "Regenerate this report with:"))
        b.append(("pre", command))
    par = m["parameters"]
    how = [type(result.estimator).__name__ if result.estimator is not None else "SampleLyapunov"]
    if par["n_neighbors"] is not None:
        how.append(f"{par['n_neighbors']} neighbours")
    if par["order"] is not None:
        how.append(f"order {par['order']}")
    unit = result.planes[0].model.unit
    held_span = span(m["held_out"]["horizon_seconds"], system)
    b.append(
        (
            "p",
            f"Truncated Lyapunov spectra estimated from recorded data only "
            f"(`{how[0]}`{''.join(', ' + h for h in how[1:])}) against the exact ones from the "
            f"model, at held-out states (horizon {held_span}) and over landscape grids "
            f"(horizon {span(par['landscape_horizon_seconds'], system)}).",
        )
    )

    b.append(("h2", "Targets"))
    rows = []
    notes = []
    for t in m["targets"]:
        met = "n/a" if t["passed"] is None else ("met" if t["passed"] else "**missed**")
        rows.append([t["description"], _g(t["value"]), met])
        why = _explain(m, t, names, system, unit)
        if why:
            notes.append(f"{t['id']}: {why}")
        elif t.get("note"):
            notes.append(f"{t['id']}: {t['note']}.")
    b.append(("table", ["target", "value", "status"], rows))
    for note in notes:
        b.append(("p", note))

    c = m["coverage"]
    b.append(("h2", "Dataset and coverage"))
    b.append(
        (
            "table",
            ["", ""],
            [
                ["dataset", f"{ds.get('name') or ''} {ds.get('path') or ''}".strip() or "n/a"],
                ["content sha256", ds.get("content_sha256") or "n/a"],
                ["recipe", ds.get("recipe") or "n/a"],
                [
                    "samples / episodes",
                    f"{ds['n_samples']:,} / {ds['n_episodes']:,} (dt = {ds['dt']:g} s)",
                ],
                [
                    "training / held-out episodes",
                    f"{ds['n_train_episodes']:,} ({ds['n_train_transitions']:,} transitions) / "
                    f"{ds['n_test_episodes']:,}",
                ],
                *_robot_rows(c),
                ["held-out states covered", _g(c["held_out_covered_fraction"], 3)],
                [
                    "landscape cells covered",
                    ", ".join(
                        f"{k}: {_g(v, 3)}" for k, v in c["landscape_covered_fraction"].items()
                    ),
                ],
            ],
        )
    )
    b.append(("p", f"Coverage: {c['definition']}; that distance is {_g(c['radius_scaled'], 3)}."))
    b.append(
        (
            "img",
            _FIGURES["coverage"],
            "energy, distance to upright and recorded states"
            if c["energy_ratio"] is not None
            else "recorded states",
        )
    )

    h = m["held_out"]
    b.append(("h2", "Held-out states"))
    b.append(
        (
            "p",
            f"{h['n_states']:,} states from the held-out episodes, {h['n_covered']:,} of them "
            f"covered; spectra over {h['horizon_steps']} steps"
            + (f" ({h['horizon_seconds']:g} s)" if system.is_flow else "")
            + " at "
            f"zero action. SuPLE Spearman {_g(h['covered']['suple_spearman'])} on the covered "
            f"states ({_g(h['all']['suple_spearman'])} on all), MaxLE Spearman "
            f"{_g(h['covered']['maxle_spearman'])}.",
        )
    )
    rows = []
    for label, e in [
        *((f"λ{e['index']}", e) for e in h["covered"]["exponents"]),
        ("SuPLE", h["covered"]["suple"]),
        ("MaxLE", h["covered"]["max_le"]),
    ]:
        rows.append(
            [
                label,
                _g(e["model_mean"]),
                _g(e["mae"]),
                _g(e["median_ae"]),
                _g(e["bias"]),
                _g(e["relative_error"], 3),
            ]
        )
    b.append(
        (
            "table",
            [f"(covered, {unit})", "model mean", "MAE", "median AE", "bias", "relative error"],
            rows,
        )
    )
    b.append(("img", _FIGURES["scatter"], "sample against model SuPLE at held-out states"))

    b.append(("h2", "Landscapes"))
    through = (
        "upright (the other coordinates at upright)"
        if system.upright is not None
        else f"the base state {_state(names, result.planes[0].model.base_state)} (the other "
        "coordinates held there)"
    )
    b.append(
        (
            "p",
            f"SuPLE over grids through {through}; the "
            "maxima are compared over the covered cells (the region where both can be "
            "trusted to describe the same thing) and over the whole grid.",
        )
    )
    rows = []
    for p in m["landscapes"]:
        for region in ("covered", "grid"):
            r = p[region]
            if r is None:
                rows.append(["-".join(p["plane"]), region, "no covered cell", "", "", "", ""])
                continue
            rows.append(
                [
                    "-".join(p["plane"]),
                    f"{region} ({_g(p['covered_fraction'], 3)})"
                    if region == "covered"
                    else region,
                    f"{_state(names, r['model_argmax'])}: {_g(r['model_max'])}",
                    f"{_state(names, r['sample_argmax'])}: {_g(r['sample_max'])}",
                    str(r["distance_cells"]),
                    _g(100 * r["model_shortfall"], 3) + "%",
                    _g(r["sample_argmax_angle_distance"], 3),
                ]
            )
    b.append(
        (
            "table",
            [
                "plane",
                "region (covered fraction)",
                "model max",
                "sample max",
                "cells apart",
                "model below its max at the sample's",
                "sample max to upright (rad)",
            ],
            rows,
        )
    )
    b.append(("img", _FIGURES["landscapes"], "model and sample SuPLE landscapes"))

    b.append(("h2", "Accuracy against dataset size and neighbour count"))
    for key, label, fig in (
        ("learning_curve", "training transitions", _FIGURES["learning"]),
        ("neighbor_curve", "neighbours", _FIGURES["neighbors"]),
    ):
        x_key = "n_transitions" if key == "learning_curve" else "n_neighbors"
        b.append(
            (
                "table",
                [label, "SuPLE Spearman", "SuPLE MAE", "SuPLE median AE"],
                [
                    [
                        _g(r[x_key]),
                        _g(r["suple_spearman"]),
                        _g(r["suple_mae"]),
                        _g(r["suple_median_ae"]),
                    ]
                    for r in m[key]
                ],
            )
        )
        b.append(("img", fig, label))

    r = m["reliability"]
    b.append(("h2", "Where the estimate is unreliable"))
    b.append(
        (
            "p",
            f"From the data alone: {_g(100 * r['unreliable_fraction_held_out'], 3)}% of the "
            f"held-out states and {_g(100 * r['unreliable_fraction_grid'], 3)}% of the landscape "
            f"cells are flagged (predicted path leaves coverage, or a degenerate fit). The "
            "diagnostic ranks the true error: Spearman "
            f"{_g(r['spearman_error_vs_coverage_ratio'], 3)} "
            "between |SuPLE error| and the coverage ratio, "
            f"{_g(r['spearman_error_vs_relative_residual'], 3)} with the relative fit residual; "
            f"mean |SuPLE error| {_g(r['suple_mae_reliable'])} {unit} where reliable, "
            f"{_g(r['suple_mae_unreliable'])} where flagged.",
        )
    )
    b.append(("img", _FIGURES["reliability"], "error and reliability maps"))

    b.append(("h2", "Parameters"))
    b.append(("pre", _json_text(m["parameters"])))
    t = m["timing_seconds"]
    b.append(("p", "Run time (s): " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()) + "."))
    return b


def _json_text(value) -> str:
    import json

    return json.dumps(value, indent=2, sort_keys=True)


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: list[tuple]) -> str:
    """Markdown of report blocks (images as links to the PNG files beside it)."""
    out = []
    for block in blocks:
        kind = block[0]
        if kind == "h1":
            out.append(f"# {block[1]}")
        elif kind == "h2":
            out.append(f"## {block[1]}")
        elif kind == "p":
            out.append(block[1])
        elif kind == "pre":
            out.append(f"```\n{block[1]}\n```")
        elif kind == "img":
            out.append(f"![{block[2]}]({block[1]})")
        elif kind == "table":
            header, rows = block[1], block[2]
            lines = ["| " + " | ".join(_md_cell(h) for h in header) + " |"]
            lines.append("|" + "---|" * len(header))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
            out.append("\n".join(lines))
    return "\n\n".join(out) + "\n"


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 1180px;
       margin: 2em auto; padding: 0 1em; color: #1a1a1a; line-height: 1.45; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
pre { background: #f6f6f6; padding: 0.7em; overflow-x: auto; font-size: 0.85em; }
img { max-width: 100%; height: auto; display: block; margin: 0.8em 0; }
code { background: #f2f2f2; padding: 0 0.2em; }
.missed { color: #b00020; font-weight: 600; } .met { color: #1b6e20; }
#render-check { color: #666; font-size: 0.8em; }
"""

# Sets a line the headless-browser test reads: how many images decoded.
_CHECK_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.getElementById("render-check").textContent =
    "images decoded: " + ok + " of " + imgs.length;
});
"""


def render_html(blocks: list[tuple], images: Mapping[str, bytes]) -> str:
    """A self-contained HTML page: inline CSS, images embedded as base64 data URIs."""
    import base64
    import html
    import re

    def inline(text: str) -> str:
        text = html.escape(str(text))
        text = re.sub(r"\*\*(.+?)\*\*", r'<span class="missed">\1</span>', text)
        return re.sub(r"`(.+?)`", r"<code>\1</code>", text)

    title = next((blk[1] for blk in blocks if blk[0] == "h1"), "lyapest report")
    body = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2"):
            body.append(f"<{kind}>{inline(block[1])}</{kind}>")
        elif kind == "p":
            body.append(f"<p>{inline(block[1])}</p>")
        elif kind == "pre":
            body.append(f"<pre>{html.escape(block[1])}</pre>")
        elif kind == "img":
            data = base64.b64encode(images[block[1]]).decode("ascii")
            body.append(
                f'<img src="data:image/png;base64,{data}" alt="{html.escape(block[2])}" '
                f'title="{html.escape(block[1])}">'
            )
        elif kind == "table":
            header, rows = block[1], block[2]
            head = "".join(f"<th>{inline(h)}</th>" for h in header)
            cells = "".join(
                "<tr>" + "".join(f"<td>{inline(c)}</td>" for c in row) + "</tr>" for row in rows
            )
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{cells}</tbody></table>")
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + '\n<p id="render-check">images not checked (scripts disabled)</p>\n'
        + f"<script>{_CHECK_SCRIPT}</script>\n</body>\n</html>\n"
    )


def write_report(result: Comparison, out_dir, *, command: str | None = None) -> list[str]:
    """Write ``metrics.json``, ``report.md``, ``report.html`` and the PNG figures.

    Everything is rendered in memory first and each file is then written
    atomically (a temporary file renamed into place), so an error leaves no
    file half-written and, before the writing starts, none written at all.
    Other files in ``out_dir`` (a screenshot, notes) are left alone.

    Parameters
    ----------
    result : Comparison
    out_dir : str or path-like
        Created if needed.
    command : str, optional
        The command that regenerates the report, quoted in it.

    Returns
    -------
    list of str
        Paths written, metrics last.
    """
    import json
    from pathlib import Path

    from lyapest.atomic import atomic_path

    out = Path(out_dir)
    figures = render_figures(result)
    blocks = _blocks(result, command)
    files: dict[str, bytes] = dict(figures)
    files["report.md"] = render_markdown(blocks).encode("utf-8")
    files["report.html"] = render_html(blocks, figures).encode("utf-8")
    files["metrics.json"] = (
        json.dumps(result.metrics, indent=2, sort_keys=True, allow_nan=False) + "\n"
    ).encode("utf-8")
    written = []
    for name, data in files.items():  # metrics.json last: its presence marks a complete set
        path = out / name
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
        written.append(str(path))
    return written
