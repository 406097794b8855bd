"""Recording any gymnasium-API environment into a :class:`~lyapest.TrajectoryDataset`.

:func:`record_env` runs an environment (anything with ``reset(seed=)`` and a
five-tuple ``step``; gymnasium itself is never imported) under a policy and
keeps the *states* a spectrum needs, which are often not the observations:
gymnasium's Pendulum-v1 observes ``(cos θ, sin θ, θ̇)`` where the state is
``(θ, θ̇)`` with θ periodic. Give ``state=`` to read them, e.g. from
``env.unwrapped.state``.

Layout of the result. Episode ``e`` with ``N_e`` steps becomes ``N_e + 1``
samples: the state after reset (after ``reset_hook``), then the state after
every step; ``actions[i]`` is the action taken from sample ``i``. The last
sample of an episode has no successor, so its action is never used; it
repeats the episode's last action (a real value of the action space, where a
NaN would be refused by :class:`~lyapest.TrajectoryDataset`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.progress import progress_bar
from lyapest.validation import positive_float, positive_int

__all__ = ["record_env"]


def _default_state(env, obs, info) -> Any:
    return obs


def _vector(value, what: str, width: int | None) -> np.ndarray:
    try:
        # A copy: environments may update their state array in place.
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(
            f"{what} {value!r} is not numeric: map it to numbers (state= for states, "
            "action= for actions)"
        ) from None
    if width is not None and arr.size != width:
        raise ValueError(f"{what} has {arr.size} entries where the first had {width}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} {arr.tolist()} is not finite")
    return arr


def _env_dt(env) -> float:
    dt = getattr(getattr(env, "unwrapped", env), "dt", None)
    if dt is None:
        raise ValueError(
            f"{type(env).__name__} has no dt attribute (env.unwrapped.dt): give dt, the "
            "time between two steps"
        )
    return positive_float(dt, "env.unwrapped.dt")


def record_env(
    env,
    n_steps: int | None = None,
    *,
    n_episodes: int | None = None,
    policy: Callable | None = None,
    state: Callable | None = None,
    action: Callable | None = None,
    periods: Sequence[float | None] | None = None,
    dt: float | None = None,
    reset_hook: Callable | None = None,
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
    seed: int | None = None,
    progress: bool | Callable[[int], None] = False,
) -> TrajectoryDataset:
    """Record episodes of a gymnasium-API environment as a TrajectoryDataset.

    Parameters
    ----------
    env : gymnasium.Env or alike
        Has ``reset(seed=...) -> (obs, info)`` and ``step(a) -> (obs, reward,
        terminated, truncated, info)``; and ``action_space.sample()`` unless a
        policy is given. Episodes end when ``terminated`` or ``truncated``
        (e.g. gymnasium's time limit).
    n_steps : int, optional
        Transitions to record in all; the last episode is cut when they are
        reached. Give this or ``n_episodes``.
    n_episodes : int, optional
        Whole episodes to record.
    policy : callable, optional
        ``policy(obs) -> a``, e.g. ``lambda obs: model.predict(obs)[0]`` for a
        stable-baselines3 model. Default: ``env.action_space.sample()``,
        seeded from ``seed``.
    state : callable, optional
        ``state(env, obs, info) -> s``, the state to record, shape (n,); e.g.
        ``lambda env, obs, info: env.unwrapped.state``. Default: the
        observation.
    action : callable, optional
        ``action(a) -> value`` recorded for the environment's action ``a``,
        shape (m,): e.g. ``lambda a: [(-1.0, 0.0, 1.0)[a]]`` records Acrobot's
        torque instead of its action index. Default: ``a`` itself.
    periods : sequence of (float or None), optional
        Period of each state coordinate (``2*pi`` for an angle), ``None`` where
        it is not periodic; as for :class:`~lyapest.TrajectoryDataset`.
    dt : float, optional
        Time between steps; default ``env.unwrapped.dt``.
    reset_hook : callable, optional
        ``reset_hook(env, rng)``, called after every ``reset``, to start the
        episode elsewhere (random starts): it may set the state, e.g.
        ``env.unwrapped.state = rng.uniform(-pi, pi, 2)``. It returns the
        ``(obs, info)`` of the new state, or ``None`` when ``state=`` reads the
        environment rather than the observation. The episode's first recorded
        state is the one after the hook. ``rng`` is a
        :class:`numpy.random.Generator` seeded from ``seed``.
    state_names, action_names : sequence of str, optional
        Coordinate names; default ``x0, ...`` and ``u0, ...``.
    seed : int, optional
        Seeds every ``reset``, the default policy's ``action_space`` and the
        hook's ``rng``: the same seed records the same data.
    progress : bool or callable, default=False
        A tqdm bar over steps (or episodes), or ``progress(n)`` after each.

    Returns
    -------
    TrajectoryDataset
        One episode per environment episode; actions as described in the
        module docstring (the last sample of each episode repeats its last
        action); ``actions`` omitted when the actions have no entries.

    Raises
    ------
    ValueError
        If neither or both of ``n_steps`` and ``n_episodes`` are given, ``dt``
        is unknown, a state or action is not a finite numeric vector of
        constant width, or ``reset_hook`` returns ``None`` while the states are
        the observations (the returned observation would be stale).

    Examples
    --------
    >>> import gymnasium as gym
    >>> env = gym.make("Pendulum-v1")
    >>> ds = record_env(env, 400, state=lambda env, obs, info: env.unwrapped.state,
    ...                 periods=(2 * np.pi, None), seed=0)
    >>> ds.n_transitions, ds.n_episodes, ds.dt
    (400, 2, 0.05)
    """
    if (n_steps is None) == (n_episodes is None):
        raise ValueError(
            "give exactly one of n_steps (transitions in all) and n_episodes (whole episodes)"
        )
    budget = (
        positive_int(n_steps, "n_steps")
        if n_steps is not None
        else positive_int(n_episodes, "n_episodes")
    )
    by_steps = n_steps is not None
    for label, fn in (("policy", policy), ("state", state), ("action", action)):
        if fn is not None and not callable(fn):
            raise ValueError(f"{label}={fn!r} must be a function or None")
    if reset_hook is not None and not callable(reset_hook):
        raise ValueError(f"reset_hook={reset_hook!r} must be a function (env, rng) or None")
    dt = _env_dt(env) if dt is None else positive_float(dt, "dt")
    read_state = _default_state if state is None else state
    to_action = (lambda a: a) if action is None else action
    seeds = np.random.SeedSequence(seed)
    hook_rng, policy_seed, reset_rng = (np.random.default_rng(s) for s in seeds.spawn(3))
    if policy is None:
        env.action_space.seed(int(policy_seed.integers(2**31)))

        def policy(obs):
            return env.action_space.sample()

    width: dict[str, int | None] = {"state": None, "action": None}

    def vector(value, kind: str, where: str) -> np.ndarray:
        arr = _vector(value, f"{kind} {where}", width[kind])
        width[kind] = arr.size
        return arr

    states_list, actions_list = [], []
    update, close = progress_bar(
        progress, budget, "step" if by_steps else "episode", "record_env", unit_scale=True
    )
    done = 0
    while done < budget:
        episode = len(states_list)
        obs, info = env.reset(seed=int(reset_rng.integers(2**31)))
        if reset_hook is not None:
            reset = reset_hook(env, hook_rng)
            if reset is not None:
                obs, info = reset
            elif state is None:
                raise ValueError(
                    "reset_hook returned None but the states are the observations, so the "
                    "episode would start from the observation of the state before the hook: "
                    "return (obs, info) of the new state from reset_hook, or give state= "
                    "reading the environment (e.g. env.unwrapped.state)"
                )
        states = [vector(read_state(env, obs, info), "state", f"at reset of episode {episode}")]
        actions = []
        while True:
            a = policy(obs)
            obs, _, terminated, truncated, info = env.step(a)
            t = len(actions)
            actions.append(vector(to_action(a), "action", f"{t} of episode {episode}"))
            states.append(
                vector(read_state(env, obs, info), "state", f"{t + 1} of episode {episode}")
            )
            if by_steps:
                done += 1
                update(1)
            if terminated or truncated or (by_steps and done >= budget):
                break
        actions.append(actions[-1])  # the final sample's action is never used
        states_list.append(np.array(states))
        actions_list.append(np.array(actions))
        if not by_steps:
            done += 1
            update(1)
    close()
    has_actions = width["action"] != 0
    return TrajectoryDataset.from_episodes(
        states_list,
        actions_list if has_actions else None,
        dt=dt,
        state_names=state_names,
        action_names=action_names if has_actions else None,
        periods=periods,
    )
