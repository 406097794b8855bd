"""Cart-pole swing-up on a bounded track: the pole is driven only through the cart."""

from __future__ import annotations

import numpy as np

from rl import tasks
from rl.envs.base import CART, JOINT, LINK, TRACK, Canvas, LyapestEnv

__all__ = ["CartPoleEnv"]


class CartPoleEnv(LyapestEnv):
    r"""Swing the pole up from hanging down by pushing the cart, and balance it.

    The physics is :class:`lyapest.systems.CartPole` (frictionless cart 1 kg,
    point-mass pole 0.1 kg at 0.5 m, g = 9.81 m/s²), stepped every 0.1 s with
    10 RK4 substeps. The pole angle is measured from hanging down: rest is
    ``θ = 0``, upright ``θ = π``.

    The force limit, 2 N, is chosen so that the task needs pumping, as the
    pendulum's does: an energy-pumping controller needs about 6.6 s (three
    swings) to bring the pole up, moving the cart by about ±0.5 m; with 5 N
    or more one push nearly flips the pole.

    The track is bounded by walls at ``x = ±2.4`` m (gymnasium CartPole's
    track). Episodes are not terminated at the walls, because termination
    would reward leaving the track under a negative reward (quadratic) and
    punish it under a positive one (SuPLE, sparse); every reward sees the
    same 200-step episodes instead. A cart that crosses a wall during a step
    is put back on it and stopped by an inelastic impulse on the cart. The
    impulse changes the pole's rate too, by ``Δθ̇ = Δẋ · (∂θ̈/∂F) / (∂ẍ/∂F)``:
    an impulse ``J`` changes the velocities by ``J M⁻¹ e_x``, which is the
    system's own action Jacobian (for this cart-pole, ``Δθ̇ = -cos θ Δẋ / l``),
    so no equation is written twice. The collision is resolved at the
    control step (0.1 s), not at the instant of contact.

    Action space
    ------------
    ``Box(-1, 1, (1,), float32)``: the horizontal force on the cart as a
    fraction of ``max_force``.

    Observation space
    -----------------
    ``Box(float32)`` of shape (5,):

    ======  =====================  =====  =====  ======
    index   observation            min    max    unit
    ======  =====================  =====  =====  ======
    0       x                      -2.4   2.4    m
    1       ẋ (clipped)            -10    10     m/s
    2       cos θ                  -1     1
    3       sin θ                  -1     1
    4       θ̇ (clipped)            -20    20     rad/s
    ======  =====================  =====  =====  ======

    ``info["state"]`` is the raw state ``(x, ẋ, θ, θ̇)``; ``info["wall"]`` is
    true after a step that hit a wall.

    Reward
    ------
    ``reward="quadratic"`` (default): ``-(d² + 0.1 (ẋ² + θ̇²) + 0.001 a²)``
    with ``d`` the wrapped distance of θ to π (the cart position is free);
    ``reward="sparse"``: 1 where ``d < 0.2`` rad, else 0 (:mod:`rl.rewards`).
    For SuPLE or MaxLE wrap the environment in
    :class:`rl.wrappers.LyapunovReward`.

    Starting state
    --------------
    Rest plus uniform noise in ±0.05 on every coordinate. With
    ``random_reset=True``: x in [-2.4, 2.4] m, ẋ in [-5, 5] m/s, θ in
    [-π, π), θ̇ in [-10, 10] rad/s, uniformly.

    Episode end
    -----------
    Never terminated; truncated after 200 steps (20 s).

    Parameters
    ----------
    render_mode : {"rgb_array"}, optional
        Frames of 600 × 300 pixels.
    max_force : float, optional
        Force in N that action 1 gives; default 2, the cart-pole's
        ``facts.action_limit``.
    track_limit : float, optional
        Half-length of the track in m; default 2.4, or the profile's clamp
        of ``x`` (the ``paper`` profile: 2 m, a clamp without walls).
    random_reset : bool, default=False
    reward : {"quadratic", "sparse"}, default="quadratic"
    profile : {"physical", "paper"}, default="physical"
        The task profile (:mod:`rl.profiles`). ``paper`` is the authors'
        cart-pole (:class:`lyapest.systems.PaperCartPole`): one RK4 step,
        θ̇ clipped at ±8 rad/s, x clamped at ±2 m with ẋ untouched.

    Version history
    ---------------
    * v0: initial version.
    """

    system_name = "cartpole"
    action_parameter = "max_force"
    observation_limits = {"x": 2.4, "x_dot": 10.0, "theta_dot": 20.0}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        max_force: float | None = None,
        track_limit: float | None = None,
        random_reset: bool = False,
        reward: str = "quadratic",
        profile: str = "physical",
    ) -> None:
        clamp = tasks.get(self.system_name).profile(profile).position_limits.get("x")
        # A profile that clamps x has no walls: the clamp is its track.
        self._walls = clamp is None
        if track_limit is None:
            track_limit = 2.4 if clamp is None else clamp
        track_limit = float(track_limit)
        if not (np.isfinite(track_limit) and track_limit > 0):
            raise ValueError(f"track_limit={track_limit!r} must be a positive number of metres")
        # Instance copy: the observation bound of x follows the track.
        self.observation_limits = {**self.observation_limits, "x": track_limit}
        self.track_limit = track_limit
        super().__init__(max_force, render_mode, random_reset, reward, profile)
        self._random_lo[0], self._random_hi[0] = -track_limit, track_limit
        self._hit_wall = False
        names = self.system.state_names
        self._x, self._v = names.index("x"), names.index("x_dot")
        self._theta, self._w = names.index("theta"), names.index("theta_dot")

    def constrain(self, state: np.ndarray) -> np.ndarray:
        """Stop the cart at a wall; see :meth:`rl.envs.base.LyapestEnv.constrain`."""
        new = np.array(super().constrain(state), dtype=float)  # the caller's array stays
        if not self._walls:
            return new
        side = np.sign(new[self._x])
        self._hit_wall = bool(abs(new[self._x]) > self.track_limit)
        if self._hit_wall:
            new[self._x] = side * self.track_limit
            if new[self._v] * side > 0:  # still moving into the wall: stop the cart
                # Velocity change per unit impulse on the cart: M^-1 e_x, the
                # velocity rows of the field's action Jacobian (affine in u).
                response = self.system.action_jacobian(new[None], np.zeros((1, 1)))[0, :, 0]
                dv = -new[self._v]
                new[self._w] += dv * response[self._w] / response[self._v]
                new[self._v] = 0.0
        return new

    def reset(self, *, seed=None, options=None):
        """Start an episode; see :meth:`rl.envs.base.LyapestEnv.reset`."""
        self._hit_wall = False
        return super().reset(seed=seed, options=options)

    def _info(self):
        return {**super()._info(), "wall": self._hit_wall}

    def _draw(self, state: np.ndarray) -> np.ndarray:
        length = self.system.length
        limit = self.track_limit
        canvas = Canvas(600, 300, scale=600 / (2 * limit + 4 * length))
        x, theta = state[self._x], state[self._theta]
        canvas.segment((-limit - 0.1, -0.1), (limit + 0.1, -0.1), 0.02, TRACK)
        for wall in (-limit - 0.1, limit + 0.1):
            canvas.segment((wall, -0.1), (wall, 0.2), 0.03, TRACK)
        canvas.box((x, 0.0), 0.2, 0.08, CART)
        tip = (x + length * np.sin(theta), -length * np.cos(theta))
        canvas.segment((x, 0.0), tip, 0.04, LINK)
        canvas.disc(tip, 0.05, LINK)
        canvas.disc((x, 0.0), 0.025, JOINT)
        return canvas.image
