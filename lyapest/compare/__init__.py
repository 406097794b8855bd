r"""Model against sample: how far spectra estimated from data are from the exact ones.

:func:`compare` fits an estimator (:class:`~lyapest.SampleLyapunov` by
default, or any unfitted :class:`~lyapest.estimator.SpectrumEstimator`,
cloned for every fit) to a recorded dataset of any system and sets its
truncated spectra beside the exact, model-based ones
(:func:`lyapest.model_spectrum`), at held-out recorded states and over
landscape grids. For a robot (an upright state and an energy,
:func:`is_robot`: the pendulum, the cart-pole, the double pendulum) the
report adds energy and distance to upright; for other systems the ranges,
base state and horizon its facts leave open come from the data.
:func:`write_report` turns the result into ``metrics.json``, ``report.md``,
a self-contained ``report.html`` and PNG figures. ``lyapest compare`` is the
command line of both.

The package's modules, one concern each: :mod:`~lyapest.compare.coverage`
(where the data are), :mod:`~lyapest.compare.metrics` (errors, maxima,
targets), :mod:`~lyapest.compare.comparison` (the comparison itself) and
:mod:`~lyapest.compare.report` (Markdown and HTML); the figures are drawn by
:mod:`lyapest.plotting.reports`.

Definitions
-----------
Held-out states
    The episodes are split (seeded) into training (90%) and held-out (10%)
    episodes; the estimator sees only the training ones. Spectra are compared
    at states drawn from the held-out episodes, over ``horizon`` steps at zero
    action (the paper's Algorithm 2, as the landscapes and the RL rewards use
    it): :meth:`SampleLyapunov.spectrum` against :func:`model_spectrum`.
Coverage
    Where the data are. States are scaled by the training states' standard
    deviation per coordinate (angles wrapped, distances periodic); a state is
    *covered* when its ``k``-th nearest training state (``k`` = the
    estimator's neighbourhood size) is no farther than that of ``quantile``
    (95%) of the training states themselves: it is surrounded by data as
    densely as a typical recorded state. Reported with it, in physical terms:
    the energy relative to the upright state's, ``E(s) / E(upright)``, and the
    distance to upright, the largest wrapped angle error
    ``max_i |wrap(θ_i - θ_i^upright)|``.
Reliability
    From the data alone: along the ``horizon`` predicted steps from a state,
    the largest coverage ratio (``k``-NN distance over the coverage radius;
    above 1 the prediction has left the data), the largest relative fit
    residual and whether any local fit was degenerate. A state is flagged
    *unreliable* when its predicted path leaves coverage or a fit is
    degenerate.
Errors
    Per exponent ``i``: MAE ``mean |λ̂_i - λ_i|``, bias ``mean (λ̂_i - λ_i)``,
    relative error ``MAE / mean |λ_i|`` (normalised by the typical size of
    the exponent rather than state by state, so that single values near zero
    do not blow it up; not given for an exponent that is zero everywhere, as
    the cart-pole's two cart exponents are). SuPLE and
    MaxLE rankings: Spearman's rank correlation between sample and model.

Examples
--------
>>> from lyapest import systems
>>> from lyapest.datasets import record_exploration
>>> from lyapest.compare import compare
>>> pend = systems.get("pendulum", dt=0.1, substeps=10)
>>> import numpy as np
>>> starts = np.random.default_rng(0).uniform(-0.05, 0.05, (40, 2))
>>> ds = record_exploration(pend, starts, 100, max_action=1.25, seed=1)
>>> result = compare(pend, ds, grid=11, n_test=200, learning_fractions=(0.5, 1.0),
...                  neighbor_factors=(2.0,))
>>> result.metrics["held_out"]["suple_spearman"] > 0.9
True
"""

from lyapest.compare.comparison import (
    HELD_OUT_HORIZON_SECONDS,
    Comparison,
    PlaneComparison,
    compare,
)
from lyapest.compare.coverage import (
    Coverage,
    coverage_summary,
    distance_to_upright,
    energy_ratio,
    is_robot,
    robot_names,
)
from lyapest.compare.metrics import error_metrics, path_separation
from lyapest.compare.report import render_html, render_markdown, write_report

__all__ = [
    "is_robot",
    "robot_names",
    "HELD_OUT_HORIZON_SECONDS",
    "Coverage",
    "PlaneComparison",
    "Comparison",
    "compare",
    "coverage_summary",
    "energy_ratio",
    "distance_to_upright",
    "error_metrics",
    "path_separation",
    "render_markdown",
    "render_html",
    "write_report",
]
