"""lyapest: Lyapunov spectra from models and from recorded trajectories.

The layers, bottom up (see ``docs/architecture.md``):

* :mod:`lyapest.conventions`, :mod:`lyapest.validation`: periodic wrapping,
  seconds to steps, argument checks (shared by ``rl``);
* :mod:`lyapest.integrate`: the one RK4 step, with its exact tangent maps;
* :mod:`lyapest.systems`: equations next to their Jacobians, and a registry;
* :mod:`lyapest.spectrum`: the one engine, Jacobians to exponents;
* :mod:`lyapest.model`: model-based truncated and global spectra;
* :mod:`lyapest.dataset`, :mod:`lyapest.local_maps`, :mod:`lyapest.sample`:
  spectra from recorded trajectories alone; :mod:`lyapest.coordinate_checks`,
  what their ``fit`` refuses (angles given as cosine and sine, undeclared periods);
* :mod:`lyapest.embedding`, :mod:`lyapest.embedded_spectra`,
  :mod:`lyapest.classic` (:mod:`lyapest.rosenstein`, :mod:`lyapest.wolf`),
  :mod:`lyapest.smoothing`: scalar or noisy observations;
* :mod:`lyapest.reliability`: the :class:`Verdict` every estimate from data
  carries (reliable, unreliable with reasons, no chaos detected);
* :mod:`lyapest.estimator`: the estimator protocol that the model
  (:class:`ModelEstimator`) and the data (:class:`SampleLyapunov`) implement;
* :mod:`lyapest.landscape`, :mod:`lyapest.compare`, :mod:`lyapest.datasets`:
  landscapes from any estimator, model-against-sample reports, built-in
  datasets.
"""

from lyapest import systems
from lyapest.classic import max_lyapunov, rosenstein, wolf
from lyapest.conventions import seconds_to_steps, wrap_periodic
from lyapest.coordinate_checks import CoordinateError, CoordinateWarning
from lyapest.dataset import TrajectoryDataset, Transitions
from lyapest.datasets import load_builtin
from lyapest.embedded_spectra import embedded_spectrum
from lyapest.embedding import (
    choose_embedding,
    delay_embed,
    embed_dataset,
    false_nearest_neighbors,
    mutual_information_lag,
)
from lyapest.estimator import ModelEstimator, SpectrumDiagnostics, SpectrumEstimator
from lyapest.evolution_steps import choose_evolution_steps
from lyapest.landscape import Landscape, compute_landscape, pairwise_landscapes
from lyapest.local_maps import LocalFit, LocalLinearMaps
from lyapest.minari import from_minari
from lyapest.model import GlobalSpectrum, global_spectrum, model_spectrum
from lyapest.record_env import record_env
from lyapest.recording import record
from lyapest.reliability import Verdict
from lyapest.sample import AlongSpectra, SampleGlobalSpectrum, SampleLyapunov
from lyapest.smoothing import estimate_smoothing, smooth
from lyapest.spectrum import max_le, suple, truncated_spectra, windowed_spectra

__version__ = "0.1.0"

__all__ = [
    # systems and model-based spectra
    "systems",
    "model_spectrum",
    "global_spectrum",
    "GlobalSpectrum",
    # the engine
    "truncated_spectra",
    "windowed_spectra",
    "suple",
    "max_le",
    # recorded data
    "TrajectoryDataset",
    "Transitions",
    "record",
    "record_env",
    "load_builtin",
    "from_minari",
    "LocalLinearMaps",
    "LocalFit",
    "SampleLyapunov",
    "choose_evolution_steps",
    "AlongSpectra",
    "SampleGlobalSpectrum",
    "CoordinateError",
    "CoordinateWarning",
    "Verdict",
    # scalar and noisy series
    "delay_embed",
    "embed_dataset",
    "embedded_spectrum",
    "choose_embedding",
    "mutual_information_lag",
    "false_nearest_neighbors",
    "max_lyapunov",
    "rosenstein",
    "wolf",
    "smooth",
    "estimate_smoothing",
    # conventions
    "wrap_periodic",
    "seconds_to_steps",
    # the estimator protocol
    "SpectrumEstimator",
    "SpectrumDiagnostics",
    "ModelEstimator",
    # landscapes
    "Landscape",
    "compute_landscape",
    "pairwise_landscapes",
]
