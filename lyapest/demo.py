"""The lyapest demo: SuPLE landscapes, Lorenz's spectrum, and spectra from recorded data.

Run with ``make demo`` or ``python -m lyapest.demo --out demo_output``. It

1. computes the model-based SuPLE landscape of the pendulum on the θ–θ̇
   plane, of the cart-pole on its θ–θ̇ plane (cart at rest at the origin)
   and of the double pendulum on its six pairwise planes through upright
   ``(π, 0, 0, 0)`` (the paper's Figure 3), writes their figures and data,
   and prints where each peaks;
2. computes the global spectrum of the Lorenz system and prints it next to
   the literature value (0.9056, 0, −14.5723), with a convergence figure;
3. does the toolkit's main job: estimates truncated spectra from a built-in
   recorded dataset alone (``pendulum-random``: 200 episodes of the pendulum
   under exploratory torques, started anywhere; :class:`lyapest.SampleLyapunov`,
   no equations) and writes the model-against-data comparison report
   (:mod:`lyapest.compare`) into ``compare-pendulum-random/``: held-out
   spectra, SuPLE landscapes from the model and from the data side by side,
   coverage and reliability. Its curves are shortened (two dataset sizes,
   the default neighbourhood) to keep the demo to about a minute; ``lyapest
   compare --system pendulum --dataset pendulum-random`` gives the full one
   (``docs/reports/``).

Horizons are the paper's: 0.4 s (40 steps of 0.01 s) for the pendulum and
the cart-pole, 2 s (200 steps) for the double pendulum, whose instability
at upright needs longer to dominate the transient of the linearised flow.
Grids: 101 × 101 for the 2-D planes; 81 × 81 for each double-pendulum plane,
which keeps the whole demo to about a minute on two cores. ``--quick``
shrinks everything for a smoke test (a quarter of the dataset's episodes).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lyapest import systems
from lyapest.cli import LITERATURE_SPECTRA
from lyapest.landscape import Landscape, compute_landscape, pairwise_landscapes
from lyapest.model import global_spectrum, model_spectrum
from lyapest.plotting import plot_convergence, plot_landscape, plot_planes, save_figure
from lyapest.spectrum import suple

__all__ = ["main"]


def _where(land: Landscape, varied_only: bool = False) -> str:
    state, value = land.peak("suple")
    dims = land.dims if varied_only else range(len(land.state_names))
    coords = ", ".join(f"{land.state_names[d]}={state[d]:+.3f}" for d in dims)
    return f"peak SuPLE {value:.3f} {land.unit} at {coords}"


def _upright_distance(land: Landscape, upright: np.ndarray) -> float:
    """Distance in grid cells from the SuPLE peak to upright (angles wrapped)."""
    state, _ = land.peak("suple")
    system = land.make_system()
    delta = system.wrap(state - upright) if any(system.periods) else state - upright
    cells = [
        abs(delta[d]) / (axis[1] - axis[0]) for d, axis in zip(land.dims, land.axes, strict=True)
    ]
    return float(max(cells))


def _plane(out: Path, name: str, grid: int, horizon: int, vary: tuple[str, str]) -> None:
    system = systems.get(name)
    start = time.perf_counter()
    land = compute_landscape(system, grid, horizon, vary=vary)
    elapsed = time.perf_counter() - start
    land.save(out / f"{name}_suple.npz")
    save_figure(plot_landscape(land, "suple"), out / f"{name}_suple.png")
    print(
        f"{name}: {grid}x{grid} grid on {vary[0]}-{vary[1]}, horizon {horizon} steps "
        f"({horizon * system.dt:g} s), {elapsed:.1f} s"
    )
    print(f"  {_where(land)}")
    print(f"  {_upright_distance(land, system.upright):.0f} grid cells from upright")


def _double_pendulum(out: Path, grid: int, horizon: int) -> None:
    system = systems.get("double_pendulum")
    start = time.perf_counter()
    planes = pairwise_landscapes(system, grid, horizon)
    elapsed = time.perf_counter() - start
    for land in planes:
        land.save(out / f"double_pendulum_{land.names[0]}-{land.names[1]}.npz")
    save_figure(plot_planes(planes, "suple"), out / "double_pendulum_suple_planes.png")
    print(
        f"double_pendulum: six {grid}x{grid} planes through upright, horizon {horizon} "
        f"steps ({horizon * system.dt:g} s), {elapsed:.1f} s"
    )
    for land in planes:
        print(f"  {land.names[0]:>10} / {land.names[1]:<10} {_where(land, varied_only=True)}")
    at_up, at_rest = suple(model_spectrum(system, [system.upright, np.zeros(4)], horizon))
    print(
        f"  SuPLE at upright {at_up:.3f} vs at rest {at_rest:.3f} nat/s ({at_up / at_rest:.1f}x)"
    )


def _lorenz(out: Path, n_steps: int, n_trajectories: int) -> None:
    system = systems.get("lorenz")
    # Several start points near the attractor give a standard error for free:
    # they run together in one batch.
    rng = np.random.default_rng(0)
    x0 = system.typical_state + rng.normal(scale=1.0, size=(n_trajectories, 3))
    start = time.perf_counter()
    result = global_spectrum(system, x0, n_steps=n_steps, transient=1000)
    elapsed = time.perf_counter() - start
    reference = LITERATURE_SPECTRA["lorenz"]
    print(
        f"lorenz: global spectrum, {n_trajectories} trajectories x {n_steps} steps "
        f"({n_steps * system.dt:g} s each), {elapsed:.1f} s"
    )
    print(f"  {'':8}{'estimate':>10} {'± s.e.':>8}  {'literature':>10}")
    for k, (lam, err, ref) in enumerate(
        zip(result.exponents, result.stderr, reference, strict=True)
    ):
        print(f"  lambda_{k + 1}{lam:10.4f} {err:8.4f}  {ref:10.4f}")
    fig = plot_convergence(
        result, reference, title="Lorenz (10, 28, 8/3): running estimate of the spectrum"
    )
    save_figure(fig, out / "lorenz_convergence.png")


def _from_data(out: Path, name: str, quick: bool) -> None:
    from lyapest.compare import compare, write_report
    from lyapest.datasets import BUILTIN, content_digest, load_builtin

    entry = BUILTIN[name]
    data = load_builtin(name)
    if quick:
        data = data.subset(np.arange(data.n_episodes // 4))
    system = entry.recipe.make_system()
    start = time.perf_counter()
    result = compare(
        system,
        data,
        grid=21 if quick else None,
        n_test=300 if quick else 1000,
        learning_fractions=(0.25, 1.0),
        neighbor_factors=(2.0,),
        dataset_kind=entry.recipe.start,
        dataset_info={
            "name": name,
            "path": f"datasets/{entry.filename}",
            "sha256": entry.sha256,
            "recipe": entry.recipe.describe(),
            "content_sha256": content_digest(data),
        },
    )
    report = out / f"compare-{name}"
    write_report(result, report, command=f"python -m lyapest.demo --out {out}")
    m = result.metrics
    print(
        f"{name}: spectra from {m['dataset']['n_train_transitions']:,} recorded transitions "
        f"against the model's, {time.perf_counter() - start:.1f} s"
    )
    held = m["held_out"]
    print(
        f"  held-out states ({held['horizon_seconds']:g} s horizon): SuPLE Spearman "
        f"{held['suple_spearman']:.4f}, median |error| "
        f"{held['covered']['suple']['median_ae']:.3g} {result.planes[0].model.unit}"
    )
    (plane,) = m["landscapes"]
    region = plane["covered"] or plane["grid"]
    state = ", ".join(f"{v:+.3f}" for v in region["sample_argmax"])
    print(
        f"  SuPLE from data peaks at ({state}), {region['distance_cells']} grid cell(s) "
        "from the model's peak"
    )
    print(f"  report: {report / 'report.html'}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the demo; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m lyapest.demo", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("demo_output"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="tiny grids, for a smoke test")
    args = parser.parse_args(argv)
    grid_2d, grid_dp, lorenz_steps = (21, 11, 5_000) if args.quick else (101, 81, 100_000)

    start = time.perf_counter()
    _plane(args.out, "pendulum", grid_2d, 40, ("theta", "theta_dot"))
    _plane(args.out, "cartpole", grid_2d, 40, ("theta", "theta_dot"))
    _double_pendulum(args.out, grid_dp, 200)
    _lorenz(args.out, lorenz_steps, 4)
    _from_data(args.out, "pendulum-random", args.quick)
    print(f"figures and data in {args.out}/ ({time.perf_counter() - start:.0f} s in all)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
