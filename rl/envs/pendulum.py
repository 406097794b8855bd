"""Pendulum swing-up with a torque too weak to lift the pendulum directly."""

from __future__ import annotations

import numpy as np

from rl.envs.base import JOINT, LINK, Canvas, LyapestEnv

__all__ = ["PendulumEnv"]


class PendulumEnv(LyapestEnv):
    r"""Swing a pendulum up from rest and hold it upright.

    The physics is :class:`lyapest.systems.Pendulum` (point mass 1 kg on a
    massless 1 m rod, g = 9.81 m/s², no damping), stepped every 0.1 s with 10
    RK4 substeps. The angle is measured from hanging down: rest is
    ``θ = 0``, upright ``θ = π``. The torque limit, 1.25 N·m (the paper's),
    is an eighth of ``m g l``: the pendulum must be swung several times (a
    bang-bang controller needs about 9 s to reach upright).

    Action space
    ------------
    ``Box(-1, 1, (1,), float32)``: the torque at the pivot as a fraction of
    ``max_torque``.

    ======  ==========  ===========
    index   action      unit
    ======  ==========  ===========
    0       torque      max_torque
    ======  ==========  ===========

    Observation space
    -----------------
    ``Box(float32)`` of shape (3,):

    ======  =====================  =====  =====  ======
    index   observation            min    max    unit
    ======  =====================  =====  =====  ======
    0       cos θ                  -1     1
    1       sin θ                  -1     1
    2       θ̇ (clipped)            -16    16     rad/s
    ======  =====================  =====  =====  ======

    ``info["state"]`` is the raw state ``(θ, θ̇)`` (θ not wrapped, so full
    turns can be counted).

    Reward
    ------
    ``reward="quadratic"`` (default): ``-(d² + 0.1 θ̇² + 0.001 a²)`` with ``d``
    the wrapped distance of θ to π; ``reward="sparse"``: 1 where ``d < 0.2``
    rad, else 0. Both are of the state after the step (:mod:`rl.rewards`).
    For SuPLE or MaxLE wrap the environment in
    :class:`rl.wrappers.LyapunovReward`.

    Starting state
    --------------
    Rest plus uniform noise in ±0.05 on θ and θ̇. With ``random_reset=True``
    (or ``reset(options={"random_reset": True})``): θ uniform in [-π, π),
    θ̇ uniform in [-8, 8] rad/s. ``reset(options={"state": s})`` starts at
    ``s``.

    Episode end
    -----------
    Never terminated; truncated after 200 steps (20 s) by the registration's
    ``max_episode_steps``.

    Parameters
    ----------
    render_mode : {"rgb_array"}, optional
        Frames of 500 × 500 pixels.
    max_torque : float, optional
        Torque in N·m that action 1 gives; default 1.25, the pendulum's
        ``facts.action_limit``.
    random_reset : bool, default=False
    reward : {"quadratic", "sparse"}, default="quadratic"
    profile : {"physical", "paper"}, default="physical"
        The task profile (:mod:`rl.profiles`; ``docs/rl.md``, "Task profiles").

    Version history
    ---------------
    * v0: initial version.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import rl.envs
    >>> env = gym.make("lyapest/Pendulum-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["state"].shape
    ((3,), (2,))
    """

    system_name = "pendulum"
    action_parameter = "max_torque"
    observation_limits = {"theta_dot": 16.0}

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
        length = self.system.length
        canvas = Canvas(500, 500, scale=500 / (2.6 * length))
        theta = state[0]
        tip = (length * np.sin(theta), -length * np.cos(theta))
        canvas.segment((0.0, 0.0), tip, 0.08 * length, LINK)
        canvas.disc(tip, 0.08 * length, LINK)
        canvas.disc((0.0, 0.0), 0.04 * length, JOINT)
        return canvas.image
