"""How truncated spectra depend on coordinate order and units: the same Acrobot-v1 step.

Run: ``python docs/examples/coordinate_conventions.py``. Acrobot-v1's step is
``double_pendulum(dt=0.2, substeps=1)`` in gymnasium's order (θ1, θ2, θ̇1, θ̇2)
instead of lyapest's (θ1, θ̇1, θ2, θ̇2). The same map, reordered or with its
angles in degrees, gives other truncated SuPLE values at the same states; the
differences shrink as the horizon grows, and the sum of all exponents (the
volume growth) does not change.
"""

import numpy as np

import lyapest

DP = lyapest.systems.get("double_pendulum", dt=0.2, substeps=1)
ORDER = [0, 2, 1, 3]  # gymnasium's Acrobot order <-> lyapest's (its own inverse)
DEGREES = np.array([180 / np.pi, 1.0, 180 / np.pi, 1.0])  # angles in degrees


def gym_order_step(x, u):
    """The double pendulum's step on states in gymnasium's order."""
    return DP.step(x[:, ORDER], u)[:, ORDER]


def gym_order_jacobian(x, u):
    """Its exact Jacobian: the lyapest one with rows and columns reordered."""
    return DP.step_with_tangent(x[:, ORDER], u)[1][:, ORDER][:, :, ORDER]


def degrees_step(x, u):
    """The double pendulum's step on states whose angles are in degrees."""
    return DEGREES * DP.step(x / DEGREES, u)


def degrees_jacobian(x, u):
    """Its exact Jacobian ``D J D^-1``."""
    return DEGREES[:, None] * DP.step_with_tangent(x / DEGREES, u)[1] / DEGREES


def main(n_states: int = 2000, horizons=(5, 10, 25)) -> dict:
    """Print and return the largest changes (nat/s) of SuPLE and of the exponents' sum.

    Keys ``(convention, horizon in steps)``, values ``(suple_change, sum_change)``.
    """
    rng = np.random.default_rng(0)
    states = rng.uniform([-np.pi, -6, -np.pi, -10], [np.pi, 6, np.pi, 10], (n_states, 4))
    conventions = {
        "gymnasium order": (gym_order_step, gym_order_jacobian, states[:, ORDER]),
        "angles in degrees": (degrees_step, degrees_jacobian, states * DEGREES),
    }
    out = {}
    for label, (step, jacobian, moved) in conventions.items():
        system = lyapest.systems.from_step(
            step, 4, 1, DP.dt, jacobian=jacobian, vectorized=True, name=label
        )
        for horizon in horizons:
            ref = lyapest.model_spectrum(DP, states, horizon)
            new = lyapest.model_spectrum(system, moved, horizon)
            change = np.abs(lyapest.suple(new) - lyapest.suple(ref))
            volume = np.abs(new.sum(1) - ref.sum(1)).max()
            out[label, horizon] = (float(change.max()), float(volume))
            print(
                f"{label:17s} T = {horizon * DP.dt:3.1f} s: SuPLE changes by up to "
                f"{change.max():.2f} nat/s (median {np.median(change):.3f}), "
                f"the sum of the exponents by {volume:.0e}"
            )
    return out


if __name__ == "__main__":
    main()
