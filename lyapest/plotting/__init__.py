"""Figures, drawn with matplotlib's object API (no ``pyplot``, no global state).

* :mod:`lyapest.plotting.landscapes`: landscapes, their planes, the
  convergence of a global spectrum, axis labels with units, :func:`save_figure`;
* :mod:`lyapest.plotting.reports`: the figures of a model-against-sample
  report (:mod:`lyapest.compare`).
"""

from lyapest.plotting.landscapes import (
    coordinate_label,
    field_label,
    plot_convergence,
    plot_landscape,
    plot_planes,
    save_figure,
)

__all__ = [
    "coordinate_label",
    "field_label",
    "plot_landscape",
    "plot_planes",
    "plot_convergence",
    "save_figure",
]
