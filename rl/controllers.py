r"""Scripted reference controllers: energy-pumping swing-up plus an LQR catch.

Before an agent is trained on a task, a scripted controller shows whether the
task can be solved at all. Each controller here follows the
:class:`rl.evaluate.Policy` protocol (``predict(observation)``), so
:func:`rl.evaluate.evaluate_policy` scores it exactly as it scores an agent:
same environments, same test starts, same success criterion.

Every controller has two modes, chosen from the state alone (no memory, so a
batch of test trajectories is one call):

* **swing-up**: pump energy towards the upright state's energy ``E*``. For a
  torque ``u`` at a joint with velocity ``q̇`` the energy changes at
  ``dE/dt = u q̇``, so ``u = u_max sign(q̇ (E* - E))`` is the fastest pump
  (Åström & Furuta [1]_);
* **catch**: inside a box around upright, a discrete-time LQR designed on the
  exact control-step map linearised at upright (:func:`lqr_gain`), the same map
  the environment steps.

Observations are decoded back into states (:func:`decode_observations`):
angles from their ``(cos, sin)`` pair, the other coordinates as observed (the
environments clip them at limits far above what these controllers reach).

References
----------
.. [1] K. J. Åström and K. Furuta, "Swinging up a pendulum by energy control",
   Automatica 36 (2000) 287-295.
.. [2] M. W. Spong, "The swing up control problem for the Acrobot", IEEE
   Control Systems Magazine 15 (1995) 49-55.
"""

from __future__ import annotations

import importlib
import itertools
from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np
import scipy.linalg

from lyapest.systems.base import System
from rl.envs.base import decode_observations

__all__ = [
    "decode_observations",
    "lqr_gain",
    "ReferenceController",
    "PendulumSwingUp",
    "CartPoleSwingUp",
    "AcrobotSwingUp",
    "PaperAcrobotSwingUp",
    "DoublePendulumSwingUp",
    "reference_controller",
]


def lqr_gain(system: System, state, q_diag, r: float = 1.0) -> np.ndarray:
    """Infinite-horizon discrete LQR gain of the control-step map at an equilibrium.

    Linearises ``s' = f(s, a)`` at ``(state, 0)`` with the system's exact
    tangent maps and solves the discrete algebraic Riccati equation
    (:func:`scipy.linalg.solve_discrete_are`); the feedback is ``a = -K (s - state)``.

    Parameters
    ----------
    system : System
        Its ``dt`` is the control step.
    state : array_like of shape (n,)
        An equilibrium under zero action.
    q_diag : array_like of shape (n,)
        Diagonal of the state cost.
    r : float, default=1.0
        Action cost (the same for every action coordinate).

    Returns
    -------
    ndarray of shape (m, n)
    """
    x0 = np.asarray(state, dtype=float)[None]
    _, a, b = system.step_with_tangent(x0, np.zeros((1, system.action_dim)), action_tangent=True)
    a, b = a[0], b[0]
    q = np.diag(np.asarray(q_diag, dtype=float))
    rr = float(r) * np.eye(system.action_dim)
    p = scipy.linalg.solve_discrete_are(a, b, q, rr)
    return np.linalg.solve(rr + b.T @ p @ b, b.T @ p @ a)


class ReferenceController(ABC):
    """A scripted policy: swing up by energy pumping, catch with LQR.

    Parameters
    ----------
    system : System
        The environment's system (``env.unwrapped.system``), stepped every
        control step ``system.dt``.
    max_action : float
        The environment's actuator limit (action 1 in its scaled action space).
    """

    def __init__(self, system: System, max_action: float) -> None:
        max_action = float(max_action)
        if not (np.isfinite(max_action) and max_action > 0):
            raise ValueError(f"max_action={max_action!r} must be a positive number")
        self.system = system
        self.max_action = max_action
        self.upright = np.asarray(system.upright, dtype=float)
        self.energy_target = float(np.asarray(system.energy(self.upright[None])).ravel()[0])

    def predict(self, observation, deterministic: bool = True):
        """Scaled actions in [-1, 1] for a batch of observations (SB3's signature).

        Returns
        -------
        actions : ndarray of shape (batch, m)
        state : None
        """
        states = decode_observations(self.system, observation)
        offset = self.system.wrap(states - self.upright)
        catch = self.in_catch_region(offset)
        u = self.swing_up(states)
        if catch.any():
            u[catch] = -offset[catch] @ self.gain.T
        return np.clip(u / self.max_action, -1.0, 1.0), None

    @property
    @abstractmethod
    def gain(self) -> np.ndarray:
        """The LQR gain of the catch, shape (m, n)."""

    @abstractmethod
    def in_catch_region(self, offset: np.ndarray) -> np.ndarray:
        """Boolean (batch,): where the LQR takes over; ``offset`` is the state minus upright."""

    @abstractmethod
    def swing_up(self, states: np.ndarray) -> np.ndarray:
        """Actions in physical units, shape (batch, m), away from upright."""

    def _pump(self, states: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Bang-bang energy pump ``u_max sign(q̇ (E* - E))`` through a joint of velocity ``q̇``."""
        deficit = self.energy_target - np.asarray(self.system.energy(states)).ravel()
        direction = np.sign(velocity * deficit)
        direction[direction == 0] = 1.0  # at rest: any push starts the swing
        return self.max_action * direction


class PendulumSwingUp(ReferenceController):
    """Pendulum: bang-bang energy pump, LQR within ``catch_angle`` of upright.

    Parameters
    ----------
    system, max_action
        See :class:`ReferenceController`.
    catch_angle : float, default=0.5
        rad; with ``catch_speed`` (rad/s, default 2) the box where LQR acts.
    """

    def __init__(
        self, system: System, max_action: float, catch_angle: float = 0.5, catch_speed: float = 2.0
    ):
        super().__init__(system, max_action)
        self.catch = np.array([catch_angle, catch_speed])
        self._gain = lqr_gain(system, self.upright, [1.0, 1.0])

    @property
    def gain(self) -> np.ndarray:  # noqa: D102
        return self._gain

    def in_catch_region(self, offset):  # noqa: D102
        return np.all(np.abs(offset) < self.catch, axis=1)

    def swing_up(self, states):  # noqa: D102
        return self._pump(states, states[:, 1])[:, None]


class CartPoleSwingUp(ReferenceController):
    """Cart-pole: pump the pole's energy through the cart's acceleration.

    The pole's energy (about its pivot, zero hanging) ``E = m l² θ̇²/2 + m g l (1 - cos θ)``
    changes at ``dE/dt = -m l a θ̇ cos θ`` for a cart acceleration ``a``. The
    swing-up asks for ``a = -k_E (E* - E) θ̇ cos θ - k_x x - k_v ẋ``, which also
    keeps the cart near the middle of its track, and applies the force
    ``(M + m) a``.

    Parameters
    ----------
    system, max_action
        See :class:`ReferenceController`.
    energy_gain, position_gain, velocity_gain : float
        ``k_E`` (1/(J·s)), ``k_x`` (1/s²), ``k_v`` (1/s).
    catch_angle, catch_speed : float
        rad and rad/s: the box in ``(θ, θ̇)`` where LQR acts (by default any
        speed within 0.5 rad of upright: the pump arrives slowly).
    """

    def __init__(
        self,
        system: System,
        max_action: float,
        energy_gain: float = 150.0,
        position_gain: float = 0.5,
        velocity_gain: float = 1.0,
        catch_angle: float = 0.5,
        catch_speed: float = np.inf,
    ):
        super().__init__(system, max_action)
        self.energy_gain = float(energy_gain)
        self.position_gain = float(position_gain)
        self.velocity_gain = float(velocity_gain)
        self.catch = np.array([catch_angle, catch_speed])
        self._gain = lqr_gain(system, self.upright, [1.0, 1.0, 10.0, 1.0])

    @property
    def gain(self) -> np.ndarray:  # noqa: D102
        return self._gain

    def in_catch_region(self, offset):  # noqa: D102
        return np.all(np.abs(offset[:, 2:]) < self.catch, axis=1)

    def pole_energy(self, states: np.ndarray) -> np.ndarray:
        """Energy of the pole about its pivot in J, zero hanging still."""
        s = self.system
        theta, omega = states[:, 2], states[:, 3]
        m, length = s.pole_mass, s.length
        return 0.5 * m * length**2 * omega**2 + m * s.gravity * length * (1.0 - np.cos(theta))

    def swing_up(self, states):  # noqa: D102
        s = self.system
        target = 2.0 * s.pole_mass * s.gravity * s.length
        deficit = target - self.pole_energy(states)
        x, v, theta, omega = states.T
        accel = (
            -self.energy_gain * deficit * omega * np.cos(theta)
            - self.position_gain * x
            - self.velocity_gain * v
        )
        return ((s.cart_mass + s.pole_mass) * accel)[:, None]


class _BallCatch(ReferenceController):
    """What the double pendulums' controllers share: an LQR catch inside a ball about upright.

    The LQR weighs angles 10 and rates 1; the ball is
    ``|(Δθ1, 0.3 Δθ̇1, Δθ2, 0.3 Δθ̇2)| < catch_radius``.
    """

    def __init__(self, system: System, max_action: float, catch_radius: float) -> None:
        super().__init__(system, max_action)
        self.catch_radius = float(catch_radius)
        self._gain = lqr_gain(system, self.upright, [10.0, 1.0, 10.0, 1.0])

    @property
    def gain(self) -> np.ndarray:  # noqa: D102
        return self._gain

    def in_catch_region(self, offset):  # noqa: D102
        return np.linalg.norm(offset * np.array([1.0, 0.3, 1.0, 0.3]), axis=1) < self.catch_radius


class AcrobotSwingUp(_BallCatch):
    """Double pendulum driven at the elbow: Spong's swing-up with an energy term, LQR catch.

    Away from upright the elbow follows ``θ2* = α arctan(θ̇1)`` through
    collocated partial feedback linearisation [2]_ (the torque that gives the
    elbow the acceleration ``k_p (θ2* - θ2) - k_d θ̇2`` given the shoulder's
    free motion), plus an energy pump ``k_E (E* - E) θ̇2``; the LQR acts inside
    a ball around upright.

    Parameters
    ----------
    system, max_action
        See :class:`ReferenceController`.
    alpha, kp, kd, energy_gain : float
        Swing-up gains.
    catch_radius : float, default=0.3
        Radius of the catch ball in ``(θ1, 0.3 θ̇1, θ2, 0.3 θ̇2)`` about upright.
    """

    def __init__(
        self,
        system: System,
        max_action: float,
        alpha: float = 0.5,
        kp: float = 5.0,
        kd: float = 4.0,
        energy_gain: float = 0.2,
        catch_radius: float = 0.3,
    ):
        super().__init__(system, max_action, catch_radius)
        self.alpha, self.kp, self.kd = float(alpha), float(kp), float(kd)
        self.energy_gain = float(energy_gain)

    def swing_up(self, states):  # noqa: D102
        s = self.system
        w1, th2, w2 = states[:, 1], states[:, 2], states[:, 3]
        m11, m12, m22 = s.mass_matrix(th2)
        # The elbow's acceleration is affine in the torque: its free part is the
        # system's own field at zero torque, and each N·m adds 1 / (M22 - M12²/M11).
        free = s.dynamics(states, np.zeros((len(states), 1)))[0][:, 3]
        elbow = s.wrap(states)[:, 2]
        accel = self.kp * (self.alpha * np.arctan(w1) - elbow) - self.kd * w2
        tau = (m22 - m12 * m12 / m11) * (accel - free)
        deficit = self.energy_target - np.asarray(s.energy(states)).ravel()
        return (tau + self.energy_gain * deficit * w2)[:, None]


class PaperAcrobotSwingUp(_BallCatch):
    """The authors' acrobot (paper profile): a bang-bang search for height, LQR catch.

    With the elbow's rate clipped to ±1 rad/s and the shoulder's to ±4 rad/s
    (the ``paper`` profile of :mod:`rl.tasks`), Spong's elbow-tracking
    swing-up (:class:`AcrobotSwingUp`) cannot move the elbow fast enough
    (0/5 test trajectories). This controller instead tries every bang-bang
    torque sequence over ``horizon`` control steps (``2**horizon`` of them,
    one batch) on the exact step map with the clipping, and applies the first
    torque of the sequence with the largest summed height of the links'
    ends, ``-cos θ1 - cos(θ1 + θ2)`` (2 upright), minus ``speed_weight``
    times the squared rates once that height exceeds 1.5. It is a function of
    the state alone, as every controller here is.

    Parameters
    ----------
    system, max_action
        See :class:`ReferenceController`.
    velocity_limits : mapping of str to float, optional
        Rates clipped after every step, as the environment does.
    horizon : int, default=10
        Control steps searched (1 s).
    speed_weight : float, default=0.2
    catch_radius : float, default=0.6
        Radius of the LQR's ball in ``(θ1, 0.3 θ̇1, θ2, 0.3 θ̇2)`` about upright.
    """

    def __init__(
        self,
        system: System,
        max_action: float,
        velocity_limits: Mapping[str, float] | None = None,
        horizon: int = 10,
        speed_weight: float = 0.2,
        catch_radius: float = 0.6,
    ):
        super().__init__(system, max_action, catch_radius)
        limits = dict(velocity_limits or {})
        self.limits = np.array([limits.get(n, np.inf) for n in system.state_names], dtype=float)
        self.sequences = max_action * np.array(
            list(itertools.product((-1.0, 1.0), repeat=int(horizon)))
        )
        self.speed_weight = float(speed_weight)

    def swing_up(self, states):  # noqa: D102
        n_seq, horizon = self.sequences.shape
        x = np.repeat(states, n_seq, axis=0)
        torques = np.tile(self.sequences, (len(states), 1))
        score = np.zeros(len(x))
        for t in range(horizon):
            x = np.clip(self.system.step(x, torques[:, t : t + 1]), -self.limits, self.limits)
            height = -np.cos(x[:, 0]) - np.cos(x[:, 0] + x[:, 2])
            speed = x[:, 1] ** 2 + x[:, 3] ** 2
            score += height - self.speed_weight * speed * (height > 1.5)
        best = score.reshape(len(states), n_seq).argmax(axis=1)
        return self.sequences[best, :1]


class DoublePendulumSwingUp(_BallCatch):
    """Double pendulum driven at both joints: shoulder energy pump, elbow PD, LQR catch.

    Away from upright the shoulder pumps energy bang-bang,
    ``u1 = u_max sign(θ̇1 (E* - E))``, while the elbow holds the second link
    in line with the first, ``u2 = clip(-k_p θ2 - k_d θ̇2)``, so that the pair
    swings up like one pendulum; the LQR (both torques, on the exact
    control-step map) acts inside a ball around upright.

    Parameters
    ----------
    system, max_action
        See :class:`ReferenceController`; ``system`` has the two actions
        ``(shoulder_torque, elbow_torque)``.
    kp, kd : float
        Elbow gains in N·m/rad and N·m·s/rad.
    catch_radius : float, default=0.5
        Radius of the catch ball in ``(θ1, 0.3 θ̇1, θ2, 0.3 θ̇2)`` about upright.

    Raises
    ------
    ValueError
        If the system does not have two actions.
    """

    def __init__(
        self,
        system: System,
        max_action: float,
        kp: float = 20.0,
        kd: float = 4.0,
        catch_radius: float = 0.5,
    ):
        if system.action_dim != 2:
            raise ValueError(
                f"DoublePendulumSwingUp needs torques at both joints; {system.name!r} has "
                f"{system.action_dim} action(s); use AcrobotSwingUp for the elbow-only one"
            )
        super().__init__(system, max_action, catch_radius)
        self.kp, self.kd = float(kp), float(kd)

    def swing_up(self, states):  # noqa: D102
        shoulder = self._pump(states, states[:, 1])
        elbow = -self.kp * self.system.wrap(states)[:, 2] - self.kd * states[:, 3]
        return np.stack([shoulder, np.clip(elbow, -self.max_action, self.max_action)], axis=1)


def reference_controller(env, **options) -> ReferenceController:
    """The reference controller of an environment's robot, named by its task.

    Parameters
    ----------
    env : rl.envs.base.LyapestEnv or a wrapper of one
    **options
        Gains of the controller class.

    Returns
    -------
    ReferenceController

    Raises
    ------
    ValueError
        If the robot's task (:mod:`rl.tasks`) names no reference controller.
    """
    from rl import tasks

    base = getattr(env, "unwrapped", env)
    name = base.system.name
    profile = getattr(base, "profile", None)
    if profile is None:  # not an rl.envs environment: its system names the task
        task = tasks.TASKS.get(name)
        profile = None if task is None else task.profile()
    if profile is None or profile.reference_controller is None:
        known = [t.system for t in tasks.TASKS.values() if t.reference_controller]
        raise ValueError(
            f"no reference controller for system {name!r}"
            + (f" in profile {profile.name!r}" if profile is not None else "")
            + f"; available: {', '.join(known)}"
        )
    module, _, cls = profile.reference_controller.partition(":")
    controller = getattr(importlib.import_module(module), cls)
    return controller(base.system, base.max_action, **{**profile.reference_options, **options})
