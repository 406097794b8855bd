"""Double pendulum (Acrobot) swing-up with a torque at the elbow only."""

from __future__ import annotations

import numpy as np

from rl.envs.base import JOINT, LINK, Canvas, LyapestEnv

__all__ = ["DoublePendulumEnv"]


class DoublePendulumEnv(LyapestEnv):
    r"""Swing both links up from hanging down with the elbow alone, and balance them.

    The physics is :class:`lyapest.systems.DoublePendulum`, Sutton & Barto's
    Acrobot (unit link lengths and masses, centres of mass at 0.5 m, unit
    moments of inertia, g = 9.8 m/s²), stepped every 0.1 s with 10 RK4
    substeps. ``θ1`` is the first link's angle from hanging down, ``θ2`` the
    second link's angle relative to the first: rest is ``(0, 0)``, upright
    ``(π, 0)``.

    The elbow torque limit, 2 N·m, is chosen so that, as for the pendulum, a
    bang-bang energy pump needs a good part of an episode: it brings in the
    upright energy (39.2 J) in about 8.6 s with 2 N·m, but 15.7 s with
    gymnasium Acrobot's 1 N·m, too close to the 20-s episode to leave time to
    balance.

    Action space
    ------------
    ``Box(-1, 1, (1,), float32)``: the elbow torque as a fraction of
    ``max_torque``.

    Observation space
    -----------------
    ``Box(float32)`` of shape (6,):

    ======  =====================  =====  =====  ======
    index   observation            min    max    unit
    ======  =====================  =====  =====  ======
    0       cos θ1                 -1     1
    1       sin θ1                 -1     1
    2       θ̇1 (clipped)           -12    12     rad/s
    3       cos θ2                 -1     1
    4       sin θ2                 -1     1
    5       θ̇2 (clipped)           -20    20     rad/s
    ======  =====================  =====  =====  ======

    ``info["state"]`` is the raw state ``(θ1, θ̇1, θ2, θ̇2)``.

    Reward
    ------
    ``reward="quadratic"`` (default): ``-(d² + 0.1 (θ̇1² + θ̇2²) + 0.001 a²)``
    with ``d`` the wrapped distance of ``(θ1, θ2)`` to ``(π, 0)``;
    ``reward="sparse"``: 1 where ``d < 0.2`` rad, else 0 (:mod:`rl.rewards`).
    For SuPLE or MaxLE wrap the environment in
    :class:`rl.wrappers.LyapunovReward`.

    Starting state
    --------------
    Rest plus uniform noise in ±0.05 on every coordinate. With
    ``random_reset=True``: both angles in [-π, π), θ̇1 in [-6, 6] and θ̇2
    in [-10, 10] rad/s, uniformly.

    Episode end
    -----------
    Never terminated; truncated after 200 steps (20 s).

    Parameters
    ----------
    render_mode : {"rgb_array"}, optional
        Frames of 500 × 500 pixels.
    max_torque : float, optional
        Elbow torque in N·m that action 1 gives; default 2, the double
        pendulum's ``facts.action_limit``.
    random_reset : bool, default=False
    reward : {"quadratic", "sparse"}, default="quadratic"
    profile : {"physical", "paper"}, default="physical"
        The task profile (:mod:`rl.profiles`; ``docs/rl.md``, "Task profiles").

    Version history
    ---------------
    * v0: initial version.
    """

    system_name = "double_pendulum"
    action_parameter = "max_torque"
    observation_limits = {"theta1_dot": 12.0, "theta2_dot": 20.0}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        max_torque: float | None = None,
        random_reset: bool = False,
        reward: str = "quadratic",
        profile: str = "physical",
    ) -> None:
        super().__init__(max_torque, render_mode, random_reset, reward, profile)

    def _draw(self, state: np.ndarray) -> np.ndarray:
        l1, l2 = self.system.l1, 2 * self.system.lc2  # centre of mass mid-link
        canvas = Canvas(500, 500, scale=500 / (2.4 * (l1 + l2)))
        th1, th12 = state[0], state[0] + state[2]
        elbow = (l1 * np.sin(th1), -l1 * np.cos(th1))
        tip = (elbow[0] + l2 * np.sin(th12), elbow[1] - l2 * np.cos(th12))
        width = 0.06 * (l1 + l2)
        canvas.segment((0.0, 0.0), elbow, width, LINK)
        canvas.segment(elbow, tip, width, LINK)
        canvas.disc((0.0, 0.0), 0.6 * width, JOINT)
        canvas.disc(elbow, 0.6 * width, JOINT)
        return canvas.image


class FullyActuatedDoublePendulumEnv(DoublePendulumEnv):
    r"""The same swing-up with a torque at the shoulder and one at the elbow.

    The physics is :class:`lyapest.systems.FullyActuatedDoublePendulum`:
    :class:`DoublePendulumEnv`'s Acrobot with a second actuator at the
    shoulder. Observations, rewards, starts and episodes are
    :class:`DoublePendulumEnv`'s.

    Why both joints: no controller is known to swing the elbow-only double
    pendulum up from rest and catch it at a 0.1-s hold (its saturated LQR
    holds a few per cent of a ±0.3-rad box about upright at 2 N·m), while
    with a shoulder torque an energy pump plus an LQR catch solves it
    (``docs/rl.md``, ``docs/results/reference_controllers.md``).

    Action space
    ------------
    ``Box(-1, 1, (2,), float32)``: shoulder and elbow torques as fractions of
    ``max_torque`` (the same limit at both joints).

    Parameters
    ----------
    render_mode : {"rgb_array"}, optional
    max_torque : float, optional
        Torque in N·m that action 1 gives at each joint; default 4, the
        system's ``facts.action_limit``.
    random_reset : bool, default=False
    reward : {"quadratic", "sparse"}, default="quadratic"

    Version history
    ---------------
    * v0: initial version.
    """

    system_name = "fully_actuated_double_pendulum"
