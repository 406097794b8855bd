"""Exploratory recording: a :class:`~lyapest.dataset.TrajectoryDataset` from a system.

:func:`record` steps a :class:`~lyapest.systems.System` from given starts
with exploratory, temporally correlated (Ornstein–Uhlenbeck) actions;
:func:`record_exploration` does it as a robot would, the applied actions
bounded by the actuator (the built-in datasets, :mod:`lyapest.datasets`, are
recorded with it).
"""

from __future__ import annotations

import numpy as np

from lyapest.dataset import TrajectoryDataset
from lyapest.validation import as_states, nonnegative_int, positive_float, positive_int

__all__ = ["record", "record_exploration"]


def record(
    system,
    starts,
    n_steps: int,
    *,
    action_scale=1.0,
    correlation_time: float | None = None,
    transient: int = 0,
    seed: int | np.random.Generator | None = None,
) -> TrajectoryDataset:
    """Record episodes of a system driven by exploratory Ornstein–Uhlenbeck actions.

    All episodes are stepped together (one batched ``system.step`` per time
    step). The action of every episode follows an independent
    Ornstein–Uhlenbeck process per action coordinate, sampled exactly at the
    control steps:

    ``a_{k+1} = rho a_k + action_scale sqrt(1 - rho^2) xi_k``,
    ``rho = exp(-dt / correlation_time)``, ``xi_k ~ N(0, 1)``,

    started from its stationary law ``N(0, action_scale^2)``.

    Parameters
    ----------
    system : System
        Any :class:`~lyapest.systems.System` (its equations are only used to
        produce the data).
    starts : array_like of shape (n,) or (n_episodes, n)
        Start state of each episode.
    n_steps : int
        Recorded steps per episode; each episode has ``n_steps + 1`` samples.
    action_scale : float or array_like of shape (m,), default=1.0
        Stationary standard deviation of the actions (in the action's units);
        ``0`` records unforced motion. Ignored for an autonomous system.
    correlation_time : float, optional
        Correlation time of the actions, in the units of ``dt``. Default
        ``10 * system.dt``.
    transient : int, default=0
        Steps run (with the same action process) and discarded before recording,
        e.g. to reach an attractor.
    seed : int or numpy.random.Generator, optional
        Seed of the action noise; the same seed gives the same dataset.

    Returns
    -------
    TrajectoryDataset
        With the system's ``dt``, coordinate names and periods; periodic
        coordinates wrapped to ``[-p/2, p/2)``.

    Examples
    --------
    >>> from lyapest import systems
    >>> ds = record(systems.get("pendulum"), [[0.0, 0.0], [1.0, 0.0]], 100, seed=0)
    >>> ds.n_samples, ds.n_episodes, ds.action_dim
    (202, 2, 1)
    """
    x, _ = as_states(starts, system.state_dim, "starts")
    n_steps = positive_int(n_steps, "n_steps")
    transient = nonnegative_int(transient, "transient")
    m = system.action_dim
    dt = float(system.dt)
    tau = (
        10.0 * dt
        if correlation_time is None
        else positive_float(correlation_time, "correlation_time")
    )
    scale = np.broadcast_to(np.asarray(action_scale, dtype=float), (m,)) if m else np.zeros(0)
    if np.any(~np.isfinite(scale)) or np.any(scale < 0):
        raise ValueError(f"action_scale={action_scale!r} must be finite and non-negative")
    rng = np.random.default_rng(seed)
    rho = np.exp(-dt / tau)
    innovation = scale * np.sqrt(1.0 - rho**2)
    n_ep = x.shape[0]
    u = rng.standard_normal((n_ep, m)) * scale

    states = np.empty((n_steps + 1, n_ep, system.state_dim))
    actions = np.empty((n_steps + 1, n_ep, m))
    for k in range(transient + n_steps + 1):
        if k >= transient:
            states[k - transient], actions[k - transient] = x, u
        if k == transient + n_steps:
            break
        with np.errstate(over="ignore", invalid="ignore"):  # divergence is checked below
            x = system.step(x, u)
        u = rho * u + innovation * rng.standard_normal((n_ep, m))
        if not np.all(np.isfinite(x)):
            raise ValueError(
                f"the system diverged after {k + 1} step(s); lower action_scale or choose "
                "other starts"
            )
    # Episode-major layout: each episode's rows contiguous and in time order.
    n_rows = n_ep * (n_steps + 1)
    states = states.transpose(1, 0, 2).reshape(n_rows, system.state_dim)
    actions = actions.transpose(1, 0, 2).reshape(n_rows, m)
    return TrajectoryDataset(
        states,
        actions if m else None,
        dt=dt,
        episode_ids=np.repeat(np.arange(n_ep), n_steps + 1),
        state_names=system.state_names,
        action_names=system.action_names if m else None,
        periods=system.periods,
    )


def record_exploration(
    system,
    starts,
    n_steps: int,
    *,
    max_action: float,
    action_scale: float | None = None,
    correlation_time: float = 1.0,
    feedback=None,
    seed: int | np.random.Generator | None = None,
    state_limits=None,
) -> TrajectoryDataset:
    """Record episodes driven by bounded exploratory actions, as a robot would.

    Like :func:`lyapest.record`, the exploration is an Ornstein–Uhlenbeck
    process per episode and action coordinate, sampled exactly at the
    control steps (``u_{k+1} = rho u_k + scale sqrt(1 - rho^2) xi_k``,
    ``rho = exp(-dt / correlation_time)``, started from its stationary law);
    unlike it, the applied (and recorded) action is bounded by the actuator:

    ``a_k = clip(u_k - K s_k, -max_action, max_action)``.

    With ``action_scale = max_action`` about a third of the actions sit at
    the limits: the bang-bang pushes a swing-up needs.

    Parameters
    ----------
    system : System
        Stepped with ``system.step`` (the action held over each step).
    starts : array_like of shape (n,) or (n_episodes, n)
    n_steps : int
        Steps per episode; each episode has ``n_steps + 1`` samples.
    max_action : float
        Actuator limit, in the action's units.
    action_scale : float, optional
        Stationary standard deviation of ``u``; default ``max_action``.
    correlation_time : float, default=1.0
        In the units of ``system.dt`` (s).
    feedback : array_like of shape (m, n), optional
        State feedback ``K`` (e.g. to keep a cart on its track); default none.
    seed : int or numpy.random.Generator, optional
    state_limits : array_like of shape (n,), optional
        After every step each coordinate is clipped to ``±state_limits``
        (``inf``: free): a task's rate clipping or position clamp.

    Returns
    -------
    TrajectoryDataset
        With the system's ``dt``, names and periods.

    Examples
    --------
    >>> from lyapest import systems
    >>> pend = systems.get("pendulum", dt=0.1, substeps=10)
    >>> ds = record_exploration(pend, [0.0, 0.0], 50, max_action=1.25, seed=0)
    >>> bool(abs(ds.actions).max() <= 1.25), ds.n_samples
    (True, 51)
    """
    x, _ = as_states(starts, system.state_dim, "starts")
    n_steps = positive_int(n_steps, "n_steps")
    max_action = positive_float(max_action, "max_action")
    scale = max_action if action_scale is None else positive_float(action_scale, "action_scale")
    tau = positive_float(correlation_time, "correlation_time")
    n, m = system.state_dim, system.action_dim
    if m == 0:
        raise ValueError(f"{system.name} has no actions to explore with; use lyapest.record")
    gains = np.zeros((m, n)) if feedback is None else np.asarray(feedback, dtype=float)
    if gains.shape != (m, n) or not np.all(np.isfinite(gains)):
        raise ValueError(f"feedback must be finite gains of shape ({m}, {n}), got {gains.shape}")
    limits = None if state_limits is None else np.asarray(state_limits, dtype=float)
    if limits is not None and (limits.shape != (n,) or np.any(limits <= 0)):
        raise ValueError(f"state_limits must be {n} positive bounds (inf: free), got {limits}")
    rng = np.random.default_rng(seed)
    rho = np.exp(-system.dt / tau)
    innovation = scale * np.sqrt(1.0 - rho**2)
    n_ep = x.shape[0]
    u = rng.standard_normal((n_ep, m)) * scale
    states = np.empty((n_steps + 1, n_ep, n))
    actions = np.empty((n_steps + 1, n_ep, m))
    for k in range(n_steps + 1):
        a = np.clip(u - x @ gains.T, -max_action, max_action)
        states[k], actions[k] = x, a
        if k == n_steps:
            break
        x = system.step(x, a)
        if limits is not None:
            x = np.clip(x, -limits, limits)
        u = rho * u + innovation * rng.standard_normal((n_ep, m))
        if not np.all(np.isfinite(x)):
            raise ValueError(f"the system diverged after {k + 1} step(s)")
    rows = n_ep * (n_steps + 1)
    return TrajectoryDataset(
        states.transpose(1, 0, 2).reshape(rows, n),
        actions.transpose(1, 0, 2).reshape(rows, m),
        dt=float(system.dt),
        episode_ids=np.repeat(np.arange(n_ep), n_steps + 1),
        state_names=system.state_names,
        action_names=system.action_names,
        periods=system.periods,
    )
