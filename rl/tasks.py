"""The RL task of each robot, in one place: one :class:`Task` object per robot.

A task says which lyapest system is controlled, under which gymnasium id its
environment is registered, how finely its Lyapunov reward landscapes are
gridded, and reads the actuator limit and control step from the system's own
:class:`~lyapest.systems.SystemFacts` (they live with the equations, because
the library's recorded datasets need them too and the library never imports
``rl``). The rest of ``rl`` asks this module, never a table keyed by name.

The numbers every task shares (RK4 substeps per control step, episode
length, rest noise) are those the built-in datasets are recorded with
(:mod:`lyapest.datasets`), so that the datasets and the environments cannot
drift apart.

Adding a robot: its system (with ``facts``, ``upright`` and ``energy``) in
lyapest's registry, its environment (a :class:`rl.envs.base.LyapestEnv`
subclass), and one :func:`register` call here; ``tests/rl/test_toy_robot.py``
does it for a robot defined inside the test.

>>> from rl import tasks
>>> task = tasks.get("pendulum")
>>> task.env_id, task.action_limit, task.control_dt, task.reward_grid
('lyapest/Pendulum-v0', 1.25, 0.1, 201)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from lyapest import systems
from lyapest.datasets import EPISODE_STEPS, REST_NOISE, SUBSTEPS
from lyapest.systems import System, SystemFacts

__all__ = [
    "Task",
    "register",
    "get",
    "available",
    "grids",
    "TASKS",
    "DEFAULT_REWARD_GRID",
    "DEFAULT_ONLINE_GRID",
]

#: Reward-landscape grid points per coordinate of a task that does not say, and
#: of a system without a task.
DEFAULT_REWARD_GRID = 41
#: Online-landscape grid points per coordinate of a task that does not say.
DEFAULT_ONLINE_GRID = 21


@dataclass(frozen=True)
class Task:
    """One robot's RL task.

    Parameters
    ----------
    system : str
        Registered name of the lyapest system (:func:`lyapest.systems.get`).
    env_id : str
        gymnasium id of its environment, e.g. ``"lyapest/Pendulum-v0"``.
    entry_point : str or callable
        The environment class, or ``"module:Class"``.
    reward_grid : int, default=DEFAULT_REWARD_GRID
        Points per varied coordinate of the cached model and dataset reward
        landscapes (:meth:`rl.lyapunov_rewards.LandscapeReward.from_model`).
    online_grid : int, default=DEFAULT_ONLINE_GRID
        Points per varied coordinate of the online landscapes, rebuilt at
        every refit (:class:`rl.lyapunov_rewards.OnlineLandscapeReward`).
    reference_controller : str, optional
        ``"module:Class"`` of the task's scripted reference controller
        (:mod:`rl.controllers`), resolved by
        :func:`rl.controllers.reference_controller`.
    reference_test_error : float, optional
        Test error in rad of a scripted controller that solves the task from
        rest on all test trajectories, drawn by ``suple table`` as what a good
        policy reaches (most of it the unavoidable swing-up time).

    Attributes
    ----------
    substeps : int
        RK4 steps per control step (:data:`lyapest.datasets.SUBSTEPS`).
    episode_steps : int
        Steps per episode, the registration's ``max_episode_steps``.
    rest_noise : float
        Half-width of the uniform noise around rest at reset.
    """

    system: str
    env_id: str
    entry_point: str | Callable[..., Any]
    reward_grid: int = DEFAULT_REWARD_GRID
    online_grid: int = DEFAULT_ONLINE_GRID
    reference_controller: str | None = None
    reference_test_error: float | None = None
    substeps: int = SUBSTEPS
    episode_steps: int = EPISODE_STEPS
    rest_noise: float = REST_NOISE

    @property
    def facts(self) -> SystemFacts:
        """The system's facts (:attr:`lyapest.systems.System.facts`)."""
        return systems.get(self.system).facts

    @property
    def control_dt(self) -> float:
        """Control step in s, from the system's facts."""
        return self._fact("control_dt")

    @property
    def action_limit(self) -> float:
        """Actuator limit (N·m or N) that action 1 is scaled to, from the system's facts."""
        return self._fact("action_limit")

    def _fact(self, name: str) -> float:
        value = getattr(self.facts, name)
        if value is None:
            raise ValueError(
                f"system {self.system!r} has no {name} in its facts: set "
                f"facts = SystemFacts({name}=...) on its class to give it an RL task"
            )
        return value

    def make_system(self) -> System:
        """The system at the task's control step and substeps."""
        return systems.get(self.system, dt=self.control_dt, substeps=self.substeps)


_TASKS: dict[str, Task] = {}
#: The registered tasks by system name (read-only; add with :func:`register`).
TASKS = MappingProxyType(_TASKS)


def register(task: Task) -> Task:
    """Register a task and its gymnasium environment (once per id).

    Parameters
    ----------
    task : Task
        Its system must be in lyapest's registry and carry an action limit
        and a control step in its facts.

    Returns
    -------
    Task
        ``task``, so that a module can write ``TASK = register(Task(...))``.

    Raises
    ------
    ValueError
        If the system is unknown or its facts lack the task's numbers.
    """
    from gymnasium.envs.registration import register as gym_register
    from gymnasium.envs.registration import registry

    task.make_system()  # a missing system or fact fails here, not at the first step
    _TASKS[task.system] = task
    # Importing twice (or reloading) must not register twice: gymnasium warns then.
    if task.env_id not in registry:
        gym_register(
            id=task.env_id, entry_point=task.entry_point, max_episode_steps=task.episode_steps
        )
    return task


def grids(system: str | System) -> tuple[int, int]:
    """``(reward_grid, online_grid)`` of a system's task, or the defaults without one."""
    name = system.name if isinstance(system, System) else str(system)
    task = _TASKS.get(name)
    if task is None:
        return DEFAULT_REWARD_GRID, DEFAULT_ONLINE_GRID
    return task.reward_grid, task.online_grid


def available() -> list[str]:
    """System names that have a task, in registration order."""
    return list(_TASKS)


def get(system: str | System) -> Task:
    """The task of a system.

    Parameters
    ----------
    system : str or System
        A system name (``-`` and ``_`` are interchangeable) or a system.

    Raises
    ------
    ValueError
        If the system has no task; the message lists those that have one.
    """
    name = system.name if isinstance(system, System) else str(system)
    key = name.strip().lower().replace("-", "_")
    if key not in _TASKS:
        raise ValueError(f"unknown system {name!r}; valid systems: {', '.join(_TASKS)}")
    return _TASKS[key]


# Grids of the cached landscapes: a 201² pendulum or cart-pole landscape costs
# seconds; the double pendulum needs a full 4-D grid, 31⁴ ≈ 0.9 million states
# (about 5 minutes on one core, once). Online landscapes are rebuilt at every
# refit, so coarser: a 101² landscape from 10^4-10^5 transitions takes 3-11 s
# on one core (201²: 13-23 s) with an interpolation error of 0.003 nat/s on
# average for the pendulum (tests/rl/test_rewards.py); the double pendulum's
# 31⁴ would cost minutes per refit, 15⁴ is a compromise. ``docs/rl.md`` lists
# the interpolation errors (``benchmarks/bench_reward.py``).
# Scripted references (energy pump, then LQR near upright: rl.controllers)
# solve the pendulum, the cart-pole and the fully actuated double pendulum from
# rest on all 5 test trajectories with these test errors
# (docs/results/reference_controllers.md: 1.068, 0.665, 1.012;
# tests/rl/test_controllers.py holds them); none solves the elbow-only double
# pendulum.
register(
    Task(
        "pendulum",
        "lyapest/Pendulum-v0",
        "rl.envs.pendulum:PendulumEnv",
        reward_grid=201,
        online_grid=101,
        reference_controller="rl.controllers:PendulumSwingUp",
        reference_test_error=1.07,
    )
)
register(
    Task(
        "cartpole",
        "lyapest/CartPole-v0",
        "rl.envs.cartpole:CartPoleEnv",
        reward_grid=201,
        online_grid=101,
        reference_controller="rl.controllers:CartPoleSwingUp",
        reference_test_error=0.67,
    )
)
register(
    Task(
        "double_pendulum",
        "lyapest/DoublePendulum-v0",
        "rl.envs.double_pendulum:DoublePendulumEnv",
        reward_grid=31,
        online_grid=15,
        reference_controller="rl.controllers:AcrobotSwingUp",  # solves 0/5 (see above)
    )
)
register(
    Task(
        "fully_actuated_double_pendulum",
        "lyapest/FullyActuatedDoublePendulum-v0",
        "rl.envs.double_pendulum:FullyActuatedDoublePendulumEnv",
        reward_grid=31,
        online_grid=15,
        reference_controller="rl.controllers:DoublePendulumSwingUp",
        reference_test_error=1.01,
    )
)
