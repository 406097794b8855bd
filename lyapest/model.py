"""Model-based Lyapunov spectra: the system's exact tangent map fed to the engine."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from lyapest.progress import progress_bar
from lyapest.spectrum import LogStretch, accumulate_log_stretch, to_rate
from lyapest.systems.base import System
from lyapest.validation import as_actions, as_states, log_base, nonnegative_int, positive_int

__all__ = ["model_spectrum", "global_spectrum", "GlobalSpectrum", "tangent_steps"]


#: A state coordinate beyond this magnitude has escaped: one more step of a
#: polynomial map (Hénon squares it) would overflow a double.
ESCAPE_RADIUS = 1e100


def tangent_steps(
    system: System,
    x: np.ndarray,
    u: np.ndarray,
    n_steps: int,
    out: dict | None = None,
    *,
    escape_radius: float | None = None,
    done: int = 0,
) -> Iterator[np.ndarray]:
    """Yield the step Jacobians along the trajectory from ``x`` under constant ``u``.

    Parameters
    ----------
    system : System
    x : ndarray of shape (batch, n)
        Validated start states.
    u : ndarray of shape (batch, m)
        Validated actions, held for every step.
    n_steps : int
    out : dict, optional
        Receives the final states under key ``"state"`` when the generator ends.
    escape_radius : float, optional
        Stop with a ``ValueError`` when a coordinate leaves ``[-r, r]`` (or is
        NaN): an orbit that runs off to infinity has no Lyapunov spectrum, and
        would otherwise give NaN after a flood of overflow warnings. Long runs
        (:func:`global_spectrum`) pass :data:`ESCAPE_RADIUS`.
    done : int, default=0
        Steps taken before this call, for the message.
    """
    for k in range(n_steps):
        x_next, jac, _ = system.step_batch(x, u, tangent=True)
        # One reduction per step (NaN fails the comparison too): cheap next to the step.
        if escape_radius is not None and not np.abs(x_next).max() < escape_radius:
            escaped = ~(np.abs(x_next) < escape_radius).all(axis=1)
            row = int(np.flatnonzero(escaped)[0])
            raise ValueError(
                f"the orbit of {system.name} escaped to infinity after {done + k + 1} steps "
                f"(trajectory {row} of x0, last bounded state "
                f"{np.array2string(x[row], precision=4)}): no Lyapunov spectrum; start "
                "inside the attractor's basin, e.g. at system.typical_state"
            )
        x = x_next
        yield jac
    if out is not None:
        out["state"] = x


def model_spectrum(
    system: System,
    states,
    horizon: int,
    *,
    action=None,
    base: float | None = None,
    chunk_size: int = 4096,
    progress: bool | Callable[[int], None] = False,
) -> np.ndarray:
    """Truncated Lyapunov spectra at a batch of states (the paper's Algorithm 2).

    From each state the system runs ``horizon`` control steps at a constant
    action; the exact tangent maps of those steps go through the spectrum
    engine.

    Parameters
    ----------
    system : System
    states : array_like of shape (n,) or (batch, n)
    horizon : int
        Number of control steps ``T``; the time horizon is ``T * system.dt``.
    action : array_like of shape (m,) or (batch, m), optional
        Constant action during the horizon; default zero.
    base : float, optional
        Logarithm base (``None``: natural log per unit time; ``2``: bits).
    chunk_size : int, default=4096
        States processed together: large enough to amortise numpy's per-call
        overhead, small enough for the temporaries to stay in cache.
    progress : bool or callable, default=False
        Show a tqdm bar over chunks, or call ``progress(n_done)`` after each chunk.

    Returns
    -------
    spectra : ndarray of shape (n,) or (batch, n)
        Sorted in descending order, matching the input's batch shape.

    Examples
    --------
    >>> from lyapest import systems
    >>> lam = model_spectrum(systems.get("pendulum"), [0.0, 0.0], horizon=100)
    >>> # The unforced pendulum preserves area, RK4 to its truncation error:
    >>> bool(abs(lam.sum()) < 1e-8), bool(lam[0] > 0)
    (True, True)
    """
    x, single = as_states(states, system.state_dim)
    horizon = positive_int(horizon, "horizon")
    chunk_size = positive_int(chunk_size, "chunk_size")
    base = log_base(base)
    u = as_actions(action, x.shape[0], system.action_dim)
    out = np.empty(x.shape)
    update, close = progress_bar(progress, x.shape[0], unit_scale=True)
    for start in range(0, x.shape[0], chunk_size):
        sl = slice(start, start + chunk_size)
        acc = accumulate_log_stretch(tangent_steps(system, x[sl], u[sl], horizon))
        out[sl] = to_rate(acc.total, horizon, system.dt, base)
        update(min(chunk_size, x.shape[0] - start))
    close()
    _warn_minus_inf(out, system)
    return out[0] if single else out


def _warn_minus_inf(spectra: np.ndarray, system: System) -> None:
    """One warning when exponents are -inf, naming how many states and why."""
    bad = np.isneginf(spectra).any(axis=1)
    if bad.any():
        warnings.warn(
            f"{int(bad.sum())} of {bad.size} states have an exponent of -inf: a step "
            f"Jacobian of {system.name!r} along their horizon is singular (a coordinate "
            "the step forgets, such as a velocity held at a clip limit, gives a zero "
            "row); their spectra are finite only without that clip or with a shorter "
            "horizon that avoids it",
            RuntimeWarning,
            stacklevel=3,
        )


@dataclass(frozen=True)
class GlobalSpectrum:
    """Long-run Lyapunov spectrum from one or more trajectories.

    Attributes
    ----------
    exponents : ndarray of shape (n,)
        Mean over trajectories, sorted in descending order.
    stderr : ndarray of shape (n,)
        Standard error of the mean over trajectories (NaN for a single one).
    per_trajectory : ndarray of shape (n_trajectories, n)
    running : ndarray of shape (n_checkpoints, n)
        Mean running estimate, for convergence plots.
    running_steps : ndarray of shape (n_checkpoints,)
        Steps accumulated at each checkpoint.
    final_states : ndarray of shape (n_trajectories, n)
    n_steps, transient : int
    dt : float
    base : float or None
    """

    exponents: np.ndarray
    stderr: np.ndarray
    per_trajectory: np.ndarray
    running: np.ndarray
    running_steps: np.ndarray
    final_states: np.ndarray
    n_steps: int
    transient: int
    dt: float
    base: float | None


def global_spectrum(
    system: System,
    x0=None,
    n_steps: int = 100_000,
    transient: int = 1000,
    *,
    action=None,
    base: float | None = None,
    n_checkpoints: int = 100,
    progress: bool | Callable[[int], None] = False,
) -> GlobalSpectrum:
    """Long-run Lyapunov spectrum along trajectories from ``x0``.

    Parameters
    ----------
    system : System
    x0 : array_like of shape (n,) or (n_trajectories, n), optional
        Start states; default ``system.typical_state``. Several rows are run
        together and averaged; their spread gives ``stderr``.
    n_steps : int, default=100000
        Steps accumulated after the transient.
    transient : int, default=1000
        Steps discarded first, for the state to reach the attractor and the
        frame to align with the Lyapunov vectors.
    action : array_like, optional
        Constant action; default zero.
    base : float, optional
        Logarithm base.
    n_checkpoints : int, default=100
        Number of points in the running estimate.
    progress : bool or callable, default=False
        Show a tqdm bar over the steps (transient included), or call
        ``progress(n_steps_done)`` after each block of steps.

    Returns
    -------
    GlobalSpectrum

    Examples
    --------
    >>> from lyapest import systems
    >>> res = global_spectrum(systems.get("henon"), n_steps=20000)
    >>> res.exponents.round(2)
    array([ 0.42, -1.62])
    """
    if x0 is None:
        x0 = system.typical_state
        if x0 is None:
            raise ValueError(f"{type(system).__name__} has no typical_state: give x0")
    x, _ = as_states(x0, system.state_dim, "x0")
    n_steps = positive_int(n_steps, "n_steps")
    transient = nonnegative_int(transient, "transient")
    n_checkpoints = positive_int(n_checkpoints, "n_checkpoints")
    base = log_base(base)
    u = as_actions(action, x.shape[0], system.action_dim)

    state: dict = {}
    frame = None
    update, close = progress_bar(
        progress, transient + n_steps, "step", system.name, unit_scale=True
    )
    if transient:
        warm = accumulate_log_stretch(
            tangent_steps(system, x, u, transient, state, escape_radius=ESCAPE_RADIUS)
        )
        x, frame = state["state"], warm.frame
        update(transient)

    # Accumulate in blocks so the running estimate costs n_checkpoints arrays.
    bounds = np.unique(np.linspace(0, n_steps, n_checkpoints + 1).round().astype(int))
    total = np.zeros((x.shape[0], system.state_dim))
    running = []
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        block: LogStretch = accumulate_log_stretch(
            tangent_steps(
                system, x, u, hi - lo, state, escape_radius=ESCAPE_RADIUS, done=transient + lo
            ),
            frame,
        )
        x, frame = state["state"], block.frame
        total += block.total
        running.append(to_rate(total.mean(0), hi, system.dt, base))
        update(hi - lo)
    close()
    per_traj = to_rate(total, n_steps, system.dt, base)
    n_traj = per_traj.shape[0]
    stderr = (
        per_traj.std(0, ddof=1) / np.sqrt(n_traj)
        if n_traj > 1
        else np.full(system.state_dim, np.nan)
    )
    return GlobalSpectrum(
        exponents=per_traj.mean(0),
        stderr=stderr,
        per_trajectory=per_traj,
        running=np.array(running),
        running_steps=bounds[1:],
        final_states=x,
        n_steps=n_steps,
        transient=transient,
        dt=system.dt,
        base=base,
    )
