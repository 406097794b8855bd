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

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from lyapest import systems
from lyapest.datasets import EPISODE_STEPS, REST_NOISE, SUBSTEPS
from lyapest.systems import System, SystemFacts
from rl.profiles import DEFAULT_PROFILE, LyapunovForm, TaskProfile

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
    profiles : mapping of str to TaskProfile, optional
        The task's profiles (:mod:`rl.profiles`) by name. A ``"physical"``
        profile is built from the fields above unless one is given.
    legacy_profile : str, default="physical"
        The profile of run configurations written before profiles existed.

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
    profiles: Mapping[str, TaskProfile] = field(default_factory=dict)
    legacy_profile: str = DEFAULT_PROFILE

    def __post_init__(self) -> None:
        profiles = dict(self.profiles)
        if DEFAULT_PROFILE not in profiles:
            profiles = {DEFAULT_PROFILE: self._physical_profile(), **profiles}
        for name, profile in profiles.items():
            if profile.name != name:
                raise ValueError(f"profiles[{name!r}] is named {profile.name!r}")
        object.__setattr__(self, "profiles", MappingProxyType(profiles))

    def _physical_profile(self) -> TaskProfile:
        """Today's task: rest starts, RK4 with ``substeps``, the system's own limits."""
        facts = systems.get(self.system).facts
        return TaskProfile(
            DEFAULT_PROFILE,
            self.system,
            dt=facts.control_dt or 0.1,  # a missing fact fails in register(), by name
            substeps=self.substeps,
            action_limit=facts.action_limit or 1.0,
            rest_noise=self.rest_noise,
            episode_steps=self.episode_steps,
            lyapunov=LyapunovForm(grid=self.reward_grid, online_grid=self.online_grid),
            dataset=f"{self.system}-rest",
            reference_controller=self.reference_controller,
            reference_test_error=self.reference_test_error,
            description="rest starts, RK4 (10 substeps), no clipping, the system's limits",
        )

    def profile(self, name: str | None = None) -> TaskProfile:
        """A profile of the task by name (default ``"physical"``).

        Raises
        ------
        ValueError
            For an unknown name; the message lists the task's profiles.
        """
        key = DEFAULT_PROFILE if name is None else str(name).strip().lower()
        if key not in self.profiles:
            raise ValueError(
                f"unknown profile {name!r} for {self.system}; valid profiles: "
                f"{', '.join(self.profiles)}"
            )
        return self.profiles[key]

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
        """The task's own system at its control step and substeps.

        That is the system of its ``legacy_profile`` (for the double
        pendulum the elbow-only acrobot, whose ``physical`` profile is the
        fully actuated variant); a profile's system is
        ``task.profile(name).make_system()``.
        """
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
    for profile in task.profiles.values():
        profile.limit_arrays(profile.make_system())  # a bad variant or limit, too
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
# The authors' tasks (GitHub phunguyen1195/TruncLE, Custom_envs/Custom_envs/envs/
# *_le_v0.py; docs/rl.md, "Task profiles", has the line references). Their
# rewards: log2 exponents read at the nearest point of a 41-point-per-coordinate
# grid, landscapes of the free dynamics with small RK4 steps (400 x 1 ms for the
# pendulum and the cart-pole, 200 x 10 ms for the double pendulum); their
# sparse rewards are cosine sums against 1 - 0.001 per link; their pendulum
# and cart-pole quadratic velocity weight is config.yml's alpha1.
_PAPER_VELOCITY_WEIGHT = 0.020051244039549988
_PAPER_SPARSE_MARGIN = 0.001
_PAPER_DP_GRID = "41,theta1_dot=-4:4,theta2_dot=-4:4"
_PAPER_DP_RATES = {"theta1_dot": 4.0, "theta2_dot": 1.0}

PAPER_PENDULUM = TaskProfile(
    "paper",
    "pendulum",
    dt=0.1,
    substeps=1,  # one RK4 step of 0.1 s per control step
    action_limit=1.25,  # action ±5, divided by 4 inside their RungeKutta
    velocity_limits={"theta_dot": 8.0},
    reset_centre=(0.0, 0.0),
    reset_half_width=(math.pi / 64, 8.0),  # hanging ± pi/64, any speed up to 8 rad/s
    random_centre=(0.0, 0.0),
    random_half_width=(math.pi, 8.0),
    lyapunov=LyapunovForm(
        base=2.0,
        method="nearest",
        grid=41,
        online_grid=41,
        horizon_seconds=0.4,
        landscape_params={"substeps": 100},
    ),
    quadratic={"velocity_weight": _PAPER_VELOCITY_WEIGHT, "action_weight": 0.0},
    sparse={"cosines": [[1.0, 0.0]], "margin": _PAPER_SPARSE_MARGIN},
    dataset="pendulum-paper",
    reference_controller="rl.controllers:PendulumSwingUp",
    reference_test_error=0.30,  # 5/5 (docs/results/reference_controllers.md)
    description="the authors' pendulum: one RK4 step, rate clipped at 8 rad/s, random rates",
)
PAPER_CARTPOLE = TaskProfile(
    "paper",
    "cartpole_paper",  # their hard-coded equations (reversed centrifugal force)
    dt=0.1,
    substeps=1,
    action_limit=2.0,  # action ±8 / 4
    velocity_limits={"theta_dot": 8.0},
    position_limits={"x": 2.0},  # clamped, x_dot untouched: no wall
    reset_centre=(0.0, 0.0, 0.0, 0.0),
    reset_half_width=(2.0, 1.0, math.pi / 2, 8.0),  # pole anywhere in the lower half
    random_centre=(0.0, 0.0, 0.0, 0.0),
    random_half_width=(2.0, 1.0, math.pi, 8.0),
    lyapunov=LyapunovForm(
        base=2.0,
        method="nearest",
        grid=41,
        online_grid=41,
        horizon_seconds=0.4,
        landscape_params={"substeps": 100},
    ),
    quadratic={
        "velocity_weight": _PAPER_VELOCITY_WEIGHT,
        "action_weight": 0.0,
        "velocities": ["theta_dot"],  # -(theta^2 + alpha1 theta_dot^2): no cart terms
    },
    sparse={"cosines": [[0.0, 0.0, 1.0, 0.0]], "margin": _PAPER_SPARSE_MARGIN},
    dataset="cartpole-paper",
    reference_controller="rl.controllers:CartPoleSwingUp",
    reference_test_error=0.62,  # 5/5
    description="the authors' cart-pole: their equations, one RK4 step, x clamped at ±2 m",
)
PAPER_DOUBLE_PENDULUM = TaskProfile(
    "paper",
    "double_pendulum",
    dt=0.1,
    substeps=1,
    integrator="euler",  # x + f dt + g dt u: one explicit Euler step of 0.1 s
    action_limit=7.0,  # no division by 4 in their double pendulum
    velocity_limits=_PAPER_DP_RATES,
    reset_centre=(0.0, 0.0, math.pi, 0.0),  # link 1 hanging, elbow folded
    reset_half_width=(math.pi / 64, 4.0, math.pi / 64, 4.0),
    random_centre=(0.0, 0.0, 0.0, 0.0),  # their close_to_goal mode
    random_half_width=(math.pi, 4.0, math.pi, 4.0),
    lyapunov=LyapunovForm(
        base=2.0,
        method="nearest",
        grid=_PAPER_DP_GRID,
        # The environment clips theta2_dot at ±1, so a visited state's nearest
        # node has |theta2_dot| <= 1: the dataset landscape needs those 11 of the
        # 41 nodes (the same nodes, spacing 0.2), not the 30 the data never reach.
        dataset_grid="41,theta1_dot=-4:4,theta2_dot=-1:1:11",
        # Theirs has no online source; ours spans the rates the environment reaches.
        online_grid="15,theta1_dot=-4:4,theta2_dot=-1:1:5",
        horizon_seconds=2.0,
        landscape_params={"integrator": "rk4", "substeps": 10},  # 200 RK4 steps of 10 ms
    ),
    # Their weights alpha1-alpha3 are unpublished: 1 on the elbow angle (the
    # distance to upright), the pendulum's alpha1 on both rates.
    quadratic={"velocity_weight": _PAPER_VELOCITY_WEIGHT, "action_weight": 0.0},
    # sin(t1) + sin(t1 - t2) >= 1.999 in their angles: the elbow enters with
    # the sign opposite to the tip's height (their code, kept as it is).
    sparse={"cosines": [[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, -1.0, 0.0]], "margin": 0.001},
    dataset="double_pendulum-paper",
    reference_controller="rl.controllers:PaperAcrobotSwingUp",
    reference_options={"velocity_limits": _PAPER_DP_RATES},
    reference_test_error=1.18,  # 4/5
    description=(
        "the authors' acrobot: 7 N·m, one explicit Euler step, rates clipped at 4 and 1 rad/s"
    ),
)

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
        profiles={"paper": PAPER_PENDULUM},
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
        profiles={"paper": PAPER_CARTPOLE},
    )
)
# The double pendulum: its physical profile is the fully actuated variant
# (torque at both joints, 4 N·m: a scripted swing-up solves it from rest, 5/5),
# because no elbow-only acrobot at sane limits has been shown solvable
# (docs/results/reference_controllers.md: 0/5 at 2 and 7 N·m). The elbow-only
# task every earlier run used stays as the profile "elbow" (and configs
# written before profiles existed read as it); the authors' is "paper".
FULLY_ACTUATED = register(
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
_ELBOW = Task(
    "double_pendulum",
    "lyapest/DoublePendulum-v0",
    "rl.envs.double_pendulum:DoublePendulumEnv",
    reward_grid=31,
    online_grid=15,
    reference_controller="rl.controllers:AcrobotSwingUp",  # solves 0/5 (see above)
)
register(
    dataclasses.replace(
        _ELBOW,
        profiles={
            "physical": dataclasses.replace(
                FULLY_ACTUATED.profile(),
                description="torque at both joints (4 N·m), rest starts, RK4 (10 substeps)",
            ),
            "elbow": dataclasses.replace(
                _ELBOW.profile(),
                name="elbow",
                description="elbow torque only (2 N·m), rest starts, RK4: the earlier runs' task",
            ),
            "paper": PAPER_DOUBLE_PENDULUM,
        },
        legacy_profile="elbow",
    )
)
