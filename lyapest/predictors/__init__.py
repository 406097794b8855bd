"""Predictors from data at arbitrary states: successor and Jacobian, step after step.

:meth:`lyapest.SampleLyapunov.spectrum` iterates one of three predictors
(``predictor=``) and sends its Jacobians through the spectrum engine
(:func:`predictor_spectra`):

``"local_fit"``
    A local fit at every state and step
    (:meth:`lyapest.local_maps.LocalLinearMaps.local_fit`,
    :func:`~lyapest.predictors.local.local_step`).
``"blend"``
    The local polynomials fitted once at the recorded samples, the nearest
    few blended at each state (:class:`BlendedMaps`).
``"lattice"``
    The local polynomials fitted once at the nodes of a lattice,
    interpolated over the simplex around each state (:class:`LatticeMaps`).

Each predictor's ``step(x, u)`` returns the successor, the Jacobian and the
fit's diagnostics (degenerate, relative residual, radius) for a batch. The
blend and the lattice store their polynomials the same way
(:mod:`lyapest.predictors.polynomials`) and take the local fit at the query
where they are far from the data (:func:`~lyapest.predictors.local.with_local_fits`).
"""

from lyapest.predictors.blend import BlendedMaps
from lyapest.predictors.lattice import LatticeMaps
from lyapest.predictors.spectra import predictor_spectra

__all__ = ["PREDICTORS", "BlendedMaps", "LatticeMaps", "predictor_spectra"]

#: How :meth:`lyapest.SampleLyapunov.spectrum` predicts at arbitrary states: a local
#: fit per state and step, the blend of the fits at the nearest samples, or the
#: interpolation of the fits at a lattice's nodes.
PREDICTORS = ("local_fit", "blend", "lattice")
