"""Classic maximum-exponent estimators for scalar series: Rosenstein (1993) and Wolf (1985).

An index of the two methods, which live in modules of their own:
:mod:`lyapest.rosenstein` (:func:`rosenstein`, and :func:`max_lyapunov`,
lyapest's default maximum-exponent path, with its verdict) and
:mod:`lyapest.wolf` (:func:`wolf`); what they share is in
:mod:`lyapest.orbit_pairs`. The full spectrum of an embedded series, with
spurious exponents flagged, is :func:`lyapest.embedded_spectra.embedded_spectrum`.
"""

from __future__ import annotations

from lyapest.rosenstein import RosensteinResult, linear_region, max_lyapunov, rosenstein
from lyapest.wolf import WolfResult, wolf

__all__ = ["rosenstein", "wolf", "max_lyapunov", "linear_region", "RosensteinResult", "WolfResult"]
