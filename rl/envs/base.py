"""What the three swing-up environments share: stepping a lyapest system, observations, frames.

An environment owns no physics: it holds a :class:`lyapest.systems.System`
built by its task profile (:mod:`rl.profiles`, chosen by ``profile=``; the
``physical`` default: ``dt = 0.1`` s and 10 RK4 substeps), scales the agent's
action from [-1, 1] to the profile's actuator limit, advances the state with
``system.step`` and applies the profile's clipping. Subclasses say which
system, the observation bounds and how to draw a frame.

Observations, in state order: every angle becomes ``(cos, sin)``, every other
coordinate is kept, clipped to ``±observation_limits`` (the raw, unclipped
state is in ``info["state"]``). ``reset`` starts at rest (all zeros) plus
uniform noise of ``±rest_noise`` on every coordinate (or in the profile's
reset box), or, with ``random_reset=True``, uniformly over the box of the
system's default landscape ranges (``facts.ranges``) with angles anywhere
(or the profile's random box: auxiliary exploration).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lyapest.systems.base import System
from lyapest.validation import as_states
from rl import tasks
from rl.rewards import TASK_REWARDS, Reward, make_reward

__all__ = ["LyapestEnv", "Canvas", "step_together", "decode_observations"]


class LyapestEnv(gym.Env[np.ndarray, np.ndarray]):
    """Base class: a swing-up task on a lyapest system.

    Parameters
    ----------
    max_action : float, optional
        Actuator limit (N·m or N) that action 1 is scaled to; default the
        task's (the system's ``facts.action_limit``).
    render_mode : {"rgb_array"}, optional
    random_reset : bool, default=False
        Reset to uniformly random states instead of rest.
    reward : {"quadratic", "sparse"}, default="quadratic"
        The task reward (:mod:`rl.rewards`), in the profile's form.
    profile : str, default="physical"
        The task profile (:mod:`rl.profiles`): the system variant, its
        integrator, limits, clipping, resets and reward forms.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    #: Registered system name (:func:`lyapest.systems.get`), with a task in :mod:`rl.tasks`.
    system_name: ClassVar[str]
    #: Name of the actuator limit in the subclass's signature, for messages.
    action_parameter: ClassVar[str] = "max_action"
    #: Clip bound of each non-angle coordinate in the observation.
    observation_limits: ClassVar[dict[str, float]]

    def __init__(
        self,
        max_action: float | None = None,
        render_mode: str | None = None,
        random_reset: bool = False,
        reward: str = "quadratic",
        profile: str = "physical",
    ) -> None:
        self.task: tasks.Task = tasks.get(self.system_name)
        #: The task profile (:class:`rl.profiles.TaskProfile`) every number below comes from.
        self.profile = self.task.profile(profile)
        max_action = self.profile.action_limit if max_action is None else float(max_action)
        if not (np.isfinite(max_action) and max_action > 0):
            raise ValueError(f"{self.action_parameter}={max_action!r} must be a positive number")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not supported; valid: "
                f"{', '.join(self.metadata['render_modes'])}"
            )
        if reward not in TASK_REWARDS:
            raise ValueError(
                f"reward={reward!r}: an environment computes {' or '.join(TASK_REWARDS)}; "
                "for suple or maxle wrap it: rl.wrappers.LyapunovReward(env, 'suple')"
            )
        self.system: System = self.profile.make_system()
        #: Half-width of the uniform noise around rest, per coordinate.
        self.rest_noise = self.profile.rest_noise
        self.max_action = max_action
        self.render_mode = render_mode
        self.random_reset = bool(random_reset)
        self.task_reward: Reward = make_reward(
            reward, self.system, **self.profile.task_reward_options(reward)
        )
        velocity, position = self.profile.limit_arrays(self.system)
        limits = np.minimum(velocity, position)
        self._clip = (-limits, limits) if np.isfinite(limits).any() else None

        # Observation layout: per state coordinate, (cos, sin) or the clipped value.
        limits = [self.observation_limits[name] for name, p in self._coords() if not p]
        self._limits = np.array(limits, dtype=float)
        obs_high = []
        for name, p in self._coords():
            obs_high += [1.0, 1.0] if p else [self.observation_limits[name]]
        obs_high = np.array(obs_high, dtype=np.float32)
        self.observation_space = spaces.Box(-obs_high, obs_high, dtype=np.float32)
        n_actions = self.system.action_dim
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_actions,), dtype=np.float32)

        if self.profile.random_half_width is None:
            ranges = self.system.facts.ranges
            box = [(-np.pi, np.pi) if p else ranges[name] for name, p in self._coords()]
            self._random_lo, self._random_hi = np.array(box).T
        else:
            self._random_lo, self._random_hi = _box(
                self.profile.random_centre, self.profile.random_half_width, self.system
            )
        self._reset_box = None
        if self.profile.reset_half_width is not None:
            self._reset_box = _box(
                self.profile.reset_centre, self.profile.reset_half_width, self.system
            )
        self.state = np.zeros(self.system.state_dim)

    # -- layout ---------------------------------------------------------------
    def _coords(self):
        return zip(self.system.state_names, self.system.periodic_mask, strict=True)

    def observation(self, state: np.ndarray) -> np.ndarray:
        """The observation of a state.

        Parameters
        ----------
        state : ndarray of shape (n,)

        Returns
        -------
        ndarray of shape (obs_dim,), float32
        """
        return self.observations(np.asarray(state)[None])[0]

    def observations(self, states: np.ndarray) -> np.ndarray:
        """The observations of a batch of states (:meth:`observation` for each).

        Parameters
        ----------
        states : ndarray of shape (batch, n)

        Returns
        -------
        ndarray of shape (batch, obs_dim), float32
        """
        columns = []
        k = 0
        for i, (_, periodic) in enumerate(self._coords()):
            if periodic:
                columns += [np.cos(states[:, i]), np.sin(states[:, i])]
            else:
                columns.append(np.clip(states[:, i], -self._limits[k], self._limits[k]))
                k += 1
        return np.stack(columns, axis=1).astype(np.float32)

    # -- gymnasium API ----------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Seeds ``self.np_random`` (only on the first reset or when given).
        options : dict, optional
            ``"random_reset"`` (bool) overrides the constructor's choice for
            this episode; ``"state"`` (array of shape (n,)) starts exactly
            there (e.g. for evaluation).

        Returns
        -------
        observation : ndarray of shape (obs_dim,)
        info : dict
            ``"state"``: the raw state, shape (n,).
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"random_reset", "state"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; valid: 'random_reset', 'state'"
            )
        if options.get("state") is not None:
            state, single = as_states(options["state"], self.system.state_dim, "options['state']")
            if not single:
                raise ValueError("options['state'] must be one state of shape (n,)")
            self.state = state[0].copy()
        elif options.get("random_reset", self.random_reset):
            state = self.np_random.uniform(self._random_lo, self._random_hi)
            # A profile's box may reach past a period; the default box does not.
            self.state = (
                state if self.profile.random_half_width is None else self.system.wrap(state)
            )
        elif self._reset_box is not None:
            self.state = self.system.wrap(self.np_random.uniform(*self._reset_box))
        else:
            noise = self.rest_noise
            self.state = self.np_random.uniform(-noise, noise, size=self.system.state_dim)
        return self.observation(self.state), self._info()

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Hold the action for one control step of 0.1 s.

        Parameters
        ----------
        action : array_like of shape (m,)
            Normalised to [-1, 1] (clipped), scaled to the actuator limit.

        Returns
        -------
        observation, reward, terminated, truncated, info
            ``terminated`` is always false; episodes end by the time limit
            (``truncated``, from the registration's ``max_episode_steps``).
            ``info["state"]`` is the raw state after the step.
        """
        reward = float(step_together([self], action)[0])
        return self.observation(self.state), reward, False, False, self._info()

    def constrain(self, state: np.ndarray) -> np.ndarray:
        """The state after one control step of free dynamics, with the task's constraints.

        :func:`step_together` (behind :meth:`step`) applies it to each
        environment's row of ``system.step``'s result. The profile's velocity
        and position limits clip the state;
        the physical profiles have none; the cart-pole's track has walls.

        Parameters
        ----------
        state : ndarray of shape (n,)

        Returns
        -------
        ndarray of shape (n,)
        """
        if self._clip is None:
            return state
        return np.clip(state, *self._clip)

    def _info(self) -> dict[str, Any]:
        return {"state": self.state.copy()}

    def render(self) -> np.ndarray | None:
        """An RGB frame of the current state, shape (height, width, 3), uint8."""
        if self.render_mode is None:
            gym.logger.warn(
                f"render() called without a render_mode; make the environment with "
                f'gymnasium.make("{self.spec.id if self.spec else type(self).__name__}", '
                'render_mode="rgb_array")'
            )
            return None
        return self._draw(self.state)

    def _draw(self, state: np.ndarray) -> np.ndarray:
        raise NotImplementedError


def _box(centre, half_width, system: System) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` of a profile's reset box, checked against the system's size."""
    c, h = np.asarray(centre, dtype=float), np.asarray(half_width, dtype=float)
    if c.shape != (system.state_dim,) or h.shape != c.shape:
        raise ValueError(
            f"reset box of {c.size} and {h.size} values for {system.name}, which has "
            f"{system.state_dim} coordinates ({', '.join(system.state_names)})"
        )
    return c - h, c + h


def step_together(envs: Sequence[LyapestEnv], actions) -> np.ndarray:
    """Advance environments of one kind by one control step, their physics as one batch.

    The one place where an environment steps: :meth:`LyapestEnv.step` is a
    batch of one, :class:`rl.vec_env.BatchedVecEnv` and
    :func:`rl.evaluate.evaluate_policy` pass all their environments. Actions
    are clipped to [-1, 1] and scaled to the actuator limit, one
    ``system.step`` call advances every state (it costs about the same for 1
    or 32 states), each environment applies its :meth:`~LyapestEnv.constrain`,
    and one call computes the task rewards.

    Parameters
    ----------
    envs : sequence of LyapestEnv
        Unwrapped, all of one class and actuator limit; their ``state`` is
        updated.
    actions : array_like of shape (len(envs), m)
        Normalised actions.

    Returns
    -------
    ndarray of shape (len(envs),)
        The task rewards of the states reached.
    """
    first = envs[0]
    a = np.asarray(actions, dtype=float).reshape(len(envs), first.system.action_dim)
    a = np.clip(a, -1.0, 1.0)
    stepped = first.system.step(np.stack([env.state for env in envs]), a * first.max_action)
    for env, state in zip(envs, stepped, strict=True):
        env.state = env.constrain(state)
    return first.task_reward(np.stack([env.state for env in envs]), a)


class Canvas:
    """A tiny rasteriser: anti-alias-free segments, discs and boxes on an RGB image.

    World coordinates are in metres with ``y`` up; the world point
    ``centre`` is drawn at the image centre, ``scale`` pixels per metre.

    Parameters
    ----------
    width, height : int
        Image size in pixels.
    scale : float
        Pixels per metre.
    centre : tuple of float, default=(0, 0)
        World point at the image centre.
    """

    def __init__(
        self, width: int, height: int, scale: float, centre: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        self.image = np.full((height, width, 3), 255, dtype=np.uint8)
        cols, rows = np.arange(width) + 0.5, np.arange(height) + 0.5
        # World coordinates of every pixel centre, shape (height, width).
        self._x = (cols[None, :] - width / 2) / scale + centre[0]
        self._y = (height / 2 - rows[:, None]) / scale + centre[1]
        self.scale = scale

    def _paint(self, mask: np.ndarray, color) -> None:
        self.image[mask] = color

    def segment(self, p0, p1, width: float, color) -> None:
        """A thick segment from ``p0`` to ``p1`` (m), ``width`` in m."""
        (x0, y0), (x1, y1) = p0, p1
        dx, dy = x1 - x0, y1 - y0
        length2 = dx * dx + dy * dy
        t = ((self._x - x0) * dx + (self._y - y0) * dy) / length2 if length2 > 0 else 0.0
        t = np.clip(t, 0.0, 1.0)
        dist2 = (self._x - x0 - t * dx) ** 2 + (self._y - y0 - t * dy) ** 2
        self._paint(dist2 <= (0.5 * width) ** 2, color)

    def disc(self, centre, radius: float, color) -> None:
        """A filled disc (m)."""
        cx, cy = centre
        self._paint((self._x - cx) ** 2 + (self._y - cy) ** 2 <= radius * radius, color)

    def box(self, centre, half_width: float, half_height: float, color) -> None:
        """A filled axis-aligned rectangle (m)."""
        cx, cy = centre
        mask = (np.abs(self._x - cx) <= half_width) & (np.abs(self._y - cy) <= half_height)
        self._paint(mask, color)


# Colours of every frame (RGB).
LINK = (204, 77, 77)
JOINT = (40, 40, 40)
TRACK = (150, 150, 150)
CART = (60, 90, 160)


def decode_observations(system: System, observations) -> np.ndarray:
    """States from environment observations (inverse of ``LyapestEnv.observations``).

    Parameters
    ----------
    system : System
    observations : array_like of shape (batch, obs_dim)
        Per state coordinate ``(cos, sin)`` if it is periodic, else its value.

    Returns
    -------
    ndarray of shape (batch, n)
        Angles in ``(-pi, pi]``.
    """
    obs = np.atleast_2d(np.asarray(observations, dtype=float))
    expected = system.state_dim + int(system.periodic_mask.sum())
    if obs.shape[1] != expected:
        raise ValueError(
            f"observations have {obs.shape[1]} columns; {system.name} observations have {expected}"
        )
    states = np.empty((obs.shape[0], system.state_dim))
    k = 0
    for i, periodic in enumerate(system.periodic_mask):
        if periodic:
            states[:, i] = np.arctan2(obs[:, k + 1], obs[:, k])
            k += 2
        else:
            states[:, i] = obs[:, k]
            k += 1
    return states
