r"""Task profiles: everything a version of a robot's task changes, in one object.

A robot (:class:`rl.tasks.Task`) has one or more :class:`TaskProfile`\\ s, chosen
by name everywhere a task is made (``gym.make(env_id, profile=...)``,
``suple train --profile``, the ``profile`` field of a
:class:`rl.config.TrainConfig` and of sweep files). Two ship:

``physical`` (the default)
    The project's own tasks: true rest starts, RK4 with 10 substeps, no
    clipping, actuator limits under which a scripted reference controller
    swings up from rest (:mod:`rl.controllers`).
``paper``
    The tasks of the SuPLE authors' public code (GitHub
    ``phunguyen1195/TruncLE``): their integrators, velocity clipping,
    torque limits, resets, cart-pole equations (:class:`lyapest.systems.PaperCartPole`)
    and reward forms (log2, nearest grid point of a 41-point grid).

One environment code path serves both: the environments read every number
below from their profile (``env.profile``), never from a branch on its name.
``docs/rl.md`` ("Task profiles") tabulates them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from lyapest import systems
from lyapest.systems import System

__all__ = [
    "TaskProfile",
    "LyapunovForm",
    "DEFAULT_PROFILE",
]

#: The profile of a task when none is named.
DEFAULT_PROFILE = "physical"


def _frozen(mapping: Mapping | None) -> Mapping:
    return MappingProxyType(dict(mapping or {}))


@dataclass(frozen=True)
class LyapunovForm:
    """How a profile's SuPLE and MaxLE rewards read their landscapes.

    Parameters
    ----------
    base : float, optional
        Log base of the exponents (2: bits per s, the authors'); ``None``:
        natural log (nat/s).
    method : {"linear", "nearest"}, default="linear"
        Interpolation between grid points (:class:`rl.landscape_cache.PeriodicGridInterpolator`);
        ``"nearest"`` reads the closest grid point, as the authors' KD-tree lookup does.
    grid : str or int, optional
        Grid of the model and dataset landscapes (a :func:`lyapest.grid.parse_grid`
        spec); ``None``: the task's ``reward_grid``.
    online_grid : str or int, optional
        Grid of the online landscapes; ``None``: the task's ``online_grid``.
    dataset_grid : str or int, optional
        Grid of the dataset landscapes where it differs from ``grid``, e.g.
        only the part of it the environment can reach: with ``"nearest"``
        lookups and rates clipped by the environment, nodes beyond the clip
        are never the nearest to a visited state, and the data say nothing
        there. ``None``: ``grid``.
    horizon_seconds : float, optional
        Default horizon; ``None``: the system's ``facts.horizon_seconds``.
    landscape_params : mapping, optional
        System parameters that differ for the model landscapes from the
        environment's system (e.g. ``{"substeps": 100}``: the authors computed
        their pendulum landscape with 1-ms RK4 steps while stepping the
        environment with one 0.1-s step).
    """

    base: float | None = None
    method: str = "linear"
    grid: str | int | None = None
    online_grid: str | int | None = None
    dataset_grid: str | int | None = None
    horizon_seconds: float | None = None
    landscape_params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "landscape_params", _frozen(self.landscape_params))
        if self.method not in ("linear", "nearest"):
            raise ValueError(f"method={self.method!r} must be 'linear' or 'nearest'")
        if self.base is not None and not (math.isfinite(self.base) and self.base > 1):
            raise ValueError(f"base={self.base!r} must be a number > 1 or None")


@dataclass(frozen=True)
class TaskProfile:
    """One version of a robot's task: its physics, limits, resets and reward forms.

    Parameters
    ----------
    name : str
        ``"physical"``, ``"paper"``, ...
    system : str
        Registered lyapest system (:func:`lyapest.systems.get`); a variant
        such as ``"cartpole_paper"`` where the equations differ.
    dt : float
        Control step in s.
    substeps : int
        Integration steps per control step.
    integrator : {"rk4", "euler"}, default="rk4"
        :data:`lyapest.integrate.INTEGRATORS`.
    action_limit : float
        Actuator limit (N·m or N) of action 1.
    system_params : mapping, optional
        Further parameters of the system (masses, lengths).
    velocity_limits : mapping of str to float, optional
        Coordinates clipped to ``±limit`` after every control step (the
        authors clip angular rates).
    position_limits : mapping of str to float, optional
        Coordinates clamped to ``±limit`` after every step, their velocity
        left as it is (the authors' cart position), instead of any wall.
    rest_noise : float, default=0.05
        Half-width of the uniform noise around rest at reset, where
        ``reset_half_width`` is not given.
    reset_centre, reset_half_width : sequence of float, optional
        Reset uniformly in ``centre ± half_width`` (angles wrapped) instead
        of rest ± ``rest_noise``.
    random_centre, random_half_width : sequence of float, optional
        The random-reset box (auxiliary exploration); default every angle
        anywhere and the other coordinates over the system's ``facts.ranges``.
    episode_steps : int, default=200
    lyapunov : LyapunovForm, optional
        How SuPLE and MaxLE read their landscapes.
    quadratic, sparse : mapping, optional
        Options of the task rewards (:class:`rl.rewards.QuadraticReward`,
        :class:`rl.rewards.SparseReward`).
    dataset : str, optional
        Built-in dataset of the ``dataset`` reward source; default
        ``"<task>-rest"``.
    reference_controller : str, optional
        ``"module:Class"`` of the scripted reference controller (:mod:`rl.controllers`).
    reference_options : mapping, optional
        Its keyword arguments.
    reference_test_error : float, optional
        Its test error in rad on the profile's test trajectories, drawn by
        ``suple table`` as what a good policy reaches.
    description : str, optional
        One line for listings.
    """

    name: str
    system: str
    dt: float
    substeps: int
    action_limit: float
    integrator: str = "rk4"
    system_params: Mapping[str, Any] = field(default_factory=dict)
    velocity_limits: Mapping[str, float] = field(default_factory=dict)
    position_limits: Mapping[str, float] = field(default_factory=dict)
    rest_noise: float = 0.05
    reset_centre: tuple[float, ...] | None = None
    reset_half_width: tuple[float, ...] | None = None
    random_centre: tuple[float, ...] | None = None
    random_half_width: tuple[float, ...] | None = None
    episode_steps: int = 200
    lyapunov: LyapunovForm = field(default_factory=LyapunovForm)
    quadratic: Mapping[str, Any] = field(default_factory=dict)
    sparse: Mapping[str, Any] = field(default_factory=dict)
    dataset: str | None = None
    reference_controller: str | None = None
    reference_options: Mapping[str, Any] = field(default_factory=dict)
    reference_test_error: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        for name in (
            "system_params",
            "velocity_limits",
            "position_limits",
            "quadratic",
            "sparse",
            "reference_options",
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        for name in ("reset_centre", "reset_half_width", "random_centre", "random_half_width"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, tuple(float(v) for v in value))
        if (self.reset_centre is None) != (self.reset_half_width is None):
            raise ValueError("give both reset_centre and reset_half_width, or neither")
        if (self.random_centre is None) != (self.random_half_width is None):
            raise ValueError("give both random_centre and random_half_width, or neither")
        if not (math.isfinite(self.action_limit) and self.action_limit > 0):
            raise ValueError(f"action_limit={self.action_limit!r} must be a positive number")

    def make_system(self) -> System:
        """The system the environment steps: the profile's variant, step and integrator."""
        return systems.get(
            self.system,
            dt=self.dt,
            substeps=self.substeps,
            integrator=self.integrator,
            **self.system_params,
        )

    def landscape_system(self, system: System | None = None) -> System:
        """The system of the model landscapes: the environment's, with ``landscape_params``."""
        system = self.make_system() if system is None else system
        params = dict(self.lyapunov.landscape_params)
        return dataclasses.replace(system, **params) if params else system

    def limit_arrays(self, system: System) -> tuple[np.ndarray, np.ndarray]:
        """``(velocity_limit, position_limit)`` per state coordinate (``inf``: free)."""
        out = []
        for limits in (self.velocity_limits, self.position_limits):
            unknown = sorted(set(limits) - set(system.state_names))
            if unknown:
                raise ValueError(
                    f"profile {self.name!r}: {', '.join(unknown)} not coordinates of "
                    f"{system.name} ({', '.join(system.state_names)})"
                )
            out.append(np.array([float(limits.get(n, np.inf)) for n in system.state_names]))
        return out[0], out[1]

    def task_reward_options(self, reward: str) -> dict[str, Any]:
        """Keywords of :func:`rl.rewards.make_reward` for a task reward of this profile."""
        return dict(self.quadratic if reward == "quadratic" else self.sparse)

    def lyapunov_options(self, source: str) -> dict[str, Any]:
        """Keywords of :func:`rl.rewards.make_reward` for SuPLE or MaxLE from ``source``.

        Parameters
        ----------
        source : {"model", "dataset", "online"}
        """
        form = self.lyapunov
        options: dict[str, Any] = {"method": form.method, "base": form.base}
        grid = form.online_grid if source == "online" else form.grid
        if source == "dataset" and form.dataset_grid is not None:
            grid = form.dataset_grid
        if grid is not None:
            options["grid"] = grid
        if form.horizon_seconds is not None:
            options["horizon_seconds"] = form.horizon_seconds
        if source == "model" and form.landscape_params:
            options["landscape_params"] = dict(form.landscape_params)
        return options
