"""Spectra from data at arbitrary states (issue 13): before and after, against the model.

All in one run, on the committed double-pendulum recording
``double_pendulum-random`` (180 000 transitions, 0.1 s control step) at
horizon 10 steps (1 s):

1. ``SampleLyapunov.spectrum`` per state: the implementation before issue 13
   (kept below as :class:`BeforeLocalMaps`: neighbours from the periodic
   cKDTree, every local fit by a truncated SVD), today's local fit per state
   and step (ghost-padded plain KD-tree, QR where the design is provably well
   conditioned; the default) and the blend (``predictor="blend"``: local
   polynomials fitted at the recorded samples, each when first used, the 8
   nearest blended at each state; :mod:`lyapest.predictors.blend`) and the lattice
   (``predictor="lattice"``: the local fits at a lattice's nodes, each when
   first used, interpolated over the simplex around each state, no neighbour
   search; :mod:`lyapest.predictors.lattice`), first call and with their polynomials
   fitted, on the same states; the model's cost per state
   (:func:`lyapest.model_spectrum`) beside them.
2. The 31⁴ landscape from data against the model's: timed on states drawn
   uniformly from the 31⁴ grid (a full grid takes minutes) and extrapolated
   to its 923 521 states; the blend's polynomials counted in full (a bound).
3. An online refit's reward landscape (15⁴ grid, :attr:`rl.tasks.Task.online_grid`)
   on a 180 000-transition buffer: the fit plus the landscape, before, with
   the local fit, the blend and the lattice, on a slice of the grid,
   extrapolated; and how alike the predictors' rewards are there.
4. Speed and SuPLE against the model at held-out recorded states of both
   double-pendulum recordings (fitted on 80 % of the episodes): the local
   fit against blends of 4, 8 and 16 fitted maps and the lattice.
5. The neighbour trees, on every built-in recording and on short rest-start
   ones (an online run's first buffers): the blend's cost per state with
   today's trees (sliding-midpoint split, ghost margin 0.45, bounded search;
   :mod:`lyapest.neighbours`) against session 6's, and how many states'
   spectra agree.
6. With ``--reports``: the held-out SuPLE Spearman of every committed compare
   report (its split and coverage test), local fit against blend and lattice.

The machine may be shared: the load average is printed with the timings, and
ratios within this run are what count. Times are this process's CPU
seconds unless ``--clock wall``.

Run:  PYTHONPATH=. .venv/bin/python benchmarks/bench_data_spectrum.py [--states 1000] [--reports]
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import os
import sys
import time
from functools import partial
from unittest import mock

import numpy as np
from scipy.spatial import cKDTree
from scipy.stats import spearmanr

from lyapest import SampleLyapunov, TrajectoryDataset, model_spectrum, neighbours
from lyapest.datasets import BUILTIN, load_builtin
from lyapest.landscape import (
    compute_landscape,
    data_estimator_params,
    data_landscape,
    reference_state,
    resolve_grid,
)
from lyapest.local_maps import KERNELS, LocalFit, LocalLinearMaps
from lyapest.lstsq import polynomial_features
from lyapest.neighbours import to_box
from lyapest.spectrum import accumulate_log_stretch, suple, to_rate

HORIZON = 10
LANDSCAPE_POINTS = 31
ONLINE_POINTS = 15
_RCOND = 1e-13


class BeforeLocalMaps(LocalLinearMaps):
    """The local fits as they were before issue 13: the baseline of this benchmark.

    Neighbours from the periodic cKDTree, one truncated SVD per
    neighbourhood (plus one of the linear columns for the condition number).
    """

    def _neighbours(self, zq, episode, time, group=None):
        k = self.n_neighbors_
        w = self.theiler_window
        use_theiler = episode is not None and w is not None
        n_query = min(k + (2 * w + 1 if use_theiler else 0), self.n_samples_fit_)
        dist, idx = self.tree_.query(zq, k=n_query)
        dist, idx = dist.reshape(len(zq), n_query), idx.reshape(len(zq), n_query)
        if not use_theiler:
            return dist[:, :k], idx[:, :k]
        excluded = (self._episode[idx] == episode[:, None]) & (
            np.abs(self._time[idx] - time[:, None]) <= w
        )
        order = np.argsort(excluded, axis=1, kind="stable")[:, :k]
        return np.take_along_axis(dist, order, 1), np.take_along_axis(idx, order, 1)

    def _fit_chunk(self, x, u, episode, time, polynomial=False) -> LocalFit:
        n, d = self.state_dim_, self.n_features_
        zq = to_box(np.hstack([x, u]), self.scale_, self.boxsize_)
        dist, idx = self._neighbours(zq, episode, time)
        radius = dist[:, -1]
        h = np.maximum(radius, np.finfo(float).tiny)
        dz = self._z[idx] - zq[:, None, :]
        box = self.boxsize_
        periodic = box > 0
        dz[..., periodic] -= box[periodic] * np.round(dz[..., periodic] / box[periodic])
        unit = dz / h[:, None, None]
        design = polynomial_features(unit, self.order)
        target = self._displacement[idx] + dz[..., :n] * self.scale_[:n]
        weights = KERNELS[self.kernel](np.minimum(dist / (h[:, None] * (1 + 1e-12)), 1.0))
        weights = np.where(radius[:, None] > 0, weights, 1.0)
        omega = weights / weights.sum(axis=1, keepdims=True)
        x_mean = (omega[:, None, :] @ design)[:, 0, :]
        y_mean = (omega[:, None, :] @ target)[:, 0, :]
        root = np.sqrt(omega)[..., None]
        xc = root * (design - x_mean[:, None, :])
        yc = root * (target - y_mean[:, None, :])
        u_svd, sing, vt = np.linalg.svd(xc, full_matrices=False)
        keep = sing > _RCOND * sing[:, :1]
        with np.errstate(divide="ignore", invalid="ignore"):
            filt = np.where(keep, sing / (sing**2 + self.ridge), 0.0)
        sing_lin = sing if self.order == 1 else np.linalg.svd(xc[..., :d], compute_uv=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            condition = np.where(sing_lin[:, -1] > 0, sing_lin[:, 0] / sing_lin[:, -1], np.inf)
        coef = vt.transpose(0, 2, 1) @ (filt[..., None] * (u_svd.transpose(0, 2, 1) @ yc))
        intercept = y_mean - (x_mean[:, None, :] @ coef)[:, 0, :]
        resid = yc - xc @ coef
        residual = np.sqrt((resid**2).sum(axis=(1, 2)))
        spread = np.sqrt((yc**2).sum(axis=(1, 2)))
        with np.errstate(divide="ignore", invalid="ignore"):
            relative = np.where(spread > 0, residual / spread, 0.0)
        slopes = coef[:, :d, :].transpose(0, 2, 1) / (h[:, None, None] * self.scale_)
        return LocalFit(
            A=slopes[:, :, :n],
            B=slopes[:, :, n:],
            prediction=self._wrap_state(x + intercept),
            residual=residual,
            relative_residual=relative,
            condition=condition,
            rank=keep.sum(axis=1),
            radius=radius,
            degenerate=(radius <= 0) | ~(condition <= self.max_condition),
        )


def before_maps(maps: LocalLinearMaps) -> BeforeLocalMaps:
    """The same fitted maps (same data) with the neighbour search and fits of before issue 13.

    The periodic tree over the same points, split at the median as cKDTree
    does by default (:func:`lyapest.neighbours.kd_tree` splits at the
    sliding midpoint since session 7).
    """
    old = copy.copy(maps)
    old.__class__ = BeforeLocalMaps
    tree = maps.tree_
    old.tree_ = cKDTree(tree.data, boxsize=tree.boxsize, balanced_tree=True)
    return old


def predictor_spectrum(maps: LocalLinearMaps, states, horizon: int, dt: float) -> np.ndarray:
    """``SampleLyapunov.spectrum`` at zero action, through the given local maps."""
    x = np.asarray(states, dtype=float)
    u = np.zeros((x.shape[0], maps.action_dim_))

    def steps(x):
        for _ in range(horizon // maps.evolution_steps):
            fit = maps.local_fit(x, u, report=False)
            yield fit.A
            x = fit.prediction

    return to_rate(accumulate_log_stretch(steps(x)).total, horizon, dt, None)


#: The clock of every timing: this process's CPU time by default (``--clock wall``
#: for wall time). On a shared machine CPU time is far less disturbed by other jobs.
CLOCK = {"cpu": time.process_time, "wall": time.perf_counter}


def timed(fn):
    t0 = _clock()
    out = fn()
    return _clock() - t0, out


_clock = CLOCK["cpu"]


def load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def grid_sample(system, points: int, n: int, seed: int) -> np.ndarray:
    """``n`` states drawn uniformly from the landscape grid of ``points`` per axis."""
    axes = list(resolve_grid(points, system, base_state=reference_state(system)).values())
    rng = np.random.default_rng(seed)
    return np.column_stack([ax[rng.integers(0, ax.size, n)] for ax in axes])


def split_episodes(ds: TrajectoryDataset, fraction: float):
    """The first ``1 - fraction`` of the episodes to fit, the states of the rest."""
    episodes = list(ds.episodes())
    cut = int(round((1 - fraction) * len(episodes)))
    train = TrajectoryDataset.from_episodes(
        [ds.states[sl] for sl in episodes[:cut]],
        [ds.actions[sl] for sl in episodes[:cut]],
        dt=ds.dt,
        periods=ds.periods,
    )
    return train, np.vstack([ds.states[sl] for sl in episodes[cut:]])


def online_buffer_costs(ds: TrajectoryDataset) -> None:
    """The rest of an online refit: the buffer read as a dataset, and its relabelling."""
    import gymnasium as gym
    from stable_baselines3.common.buffers import ReplayBuffer

    from rl import tasks
    from rl.lyapunov_rewards import OnlineLandscapeReward
    from rl.online import relabel, replay_dataset

    env = gym.make(tasks.get("double_pendulum").env_id).unwrapped
    tr = ds.transitions()
    n = tr.index.size
    buffer = ReplayBuffer(n, env.observation_space, env.action_space, device="cpu")
    buffer.observations[:, 0] = env.observations(tr.states)
    buffer.next_observations[:, 0] = env.observations(tr.next_states)
    buffer.actions[:, 0] = tr.actions / env.max_action
    buffer.dones[:, 0] = np.r_[np.diff(ds.episode_ids[tr.index]) != 0, True]
    buffer.pos, buffer.full = 0, True
    t_data, data = timed(lambda: replay_dataset(buffer, env))
    # A small grid, built whole (not lazy), so that relabel times the lookups alone.
    reward = OnlineLandscapeReward(env.system, grid=5, lazy=False)
    reward.refit(data)
    t_relabel, _ = timed(lambda: relabel(buffer, env, reward))
    print(
        f"   the buffer's other costs at {n} transitions: replay_dataset {t_data:.2f} s, ", end=""
    )
    print(f"relabel {t_relabel:.2f} s")


def fit_blend(data: TrajectoryDataset, params) -> SampleLyapunov:
    """``SampleLyapunov(predictor="blend")`` with its polynomials computed (not left lazy)."""
    est = SampleLyapunov(**{**params, "predictor": "blend"}).fit(data)
    assert est.blend_ is not None
    return est


def fit_lattice(data: TrajectoryDataset, params) -> SampleLyapunov:
    """``SampleLyapunov(predictor="lattice")``: its nodes are fitted when first used."""
    return SampleLyapunov(**{**params, "predictor": "lattice"}).fit(data)


def _median_split(points, boxsize=None):
    return cKDTree(points, boxsize=boxsize, balanced_tree=True)


class _Session6GhostTree(neighbours.GhostTree):
    """The ghost-padded tree as it was before session 7: margin 0.25, no distance bound.

    A cKDTree split at the median, as then (today's plain trees are pykdtree's).
    """

    def __init__(self, z, box, periodic_tree, margin: float = 0.25) -> None:
        super().__init__(z, box, periodic_tree, margin)
        self.tree = cKDTree(self.tree.data, balanced_tree=True)

    def query(self, zq, k: int):
        dist, idx = self.tree.query(zq, k=k)
        dist, idx = dist.reshape(len(zq), k), self.rows[idx.reshape(len(zq), k)]
        far = np.flatnonzero(~(dist[:, -1] <= self.reach))
        if far.size:
            far_dist, far_idx = self.periodic_tree.query(zq[far], k=k)
            dist[far], idx[far] = far_dist.reshape(-1, k), far_idx.reshape(-1, k)
        return dist, idx


def _tree_cases():
    """Every built-in dataset, then the first 5, 25 and 100 episodes of a rest-start one.

    The short ones stand for an online run's replay buffer in its first refits.
    """
    for name in BUILTIN:
        yield name, name, load_builtin(name)
    name = "fully_actuated_double_pendulum-rest"
    whole = load_builtin(name)
    for episodes in (5, 25, 100):
        part = whole.subset(np.arange(episodes))
        yield f"{name[:27]}, {part.n_transitions} tr.", name, part


class _Session12PlainTree(neighbours.PlainTree):
    """The plain trees before session 13: cKDTree, split at the sliding midpoint."""

    def __init__(self, points) -> None:
        self.data = np.ascontiguousarray(points, dtype=float)
        self.n = len(self.data)
        self._tree = neighbours.kd_tree(self.data)

    def query(self, zq, k: int, distance_upper_bound: float | None = None):
        bound = np.inf if distance_upper_bound is None else distance_upper_bound
        dist, idx = self._tree.query(zq, k=k, distance_upper_bound=bound)
        return dist.reshape(len(zq), k), idx.reshape(len(zq), k)


def _unit_cell_order(points):
    """Session 12's query order, unit cells of the scaled coordinates, as sort keys."""
    keys = np.empty(len(points), dtype=np.int64)
    keys[np.lexsort(np.floor(points).T[::-1])] = np.arange(len(points))
    return keys


@contextlib.contextmanager
def _trees_of(session: str):
    """The neighbour searches of session "6" or "12", or of "today"."""
    patches = {
        "6": {
            "kd_tree": _median_split,
            "GhostTree": _Session6GhostTree,
            "z_order": _unit_cell_order,
        },
        "12": {"PlainTree": _Session12PlainTree, "z_order": _unit_cell_order},
        "today": {},
    }[session]
    with contextlib.ExitStack() as stack:
        for name, value in patches.items():
            stack.enter_context(mock.patch.object(neighbours, name, value))
        yield


def tree_settings(n: int) -> None:
    """The blend's cost per state with the neighbour trees of sessions 6 and 12 and of today.

    Today (:mod:`lyapest.neighbours`): plain trees by pykdtree, queries in
    Z-order; the periodic trees split at the sliding midpoint
    (:func:`~lyapest.neighbours.kd_tree`), a ghost margin of 0.45 of a
    period, the padded tree's search bounded by its reach. Session 12: the
    same with cKDTree's plain trees and the queries sorted by unit cell.
    Session 6: cKDTree's default median split, margin 0.25, unbounded. All
    fitted to the same data, polynomials fitted by a first call, then the
    best of three calls each, interleaved; states drawn from the 31^4 (31^2)
    grid, most of which lies outside a rest-start recording. The neighbours,
    and so the spectra, are the same; the counts of equal spectra say where
    rounding differs.
    """
    print(f"{'dataset':40s} coords  session 6  session 12    today  6->today  12->today  equal")
    params = {
        "horizon": HORIZON,
        "on_degenerate": "ignore",
        "predictor": "blend",
        "n_neighbors": None,
    }
    for label, name, ds in _tree_cases():
        states = grid_sample(BUILTIN[name].recipe.make_system(), LANDSCAPE_POINTS, n, seed=0)
        ests, spectra = {}, {}
        for key in ("6", "12", "today"):
            with _trees_of(key):
                ests[key] = SampleLyapunov(**params).fit(ds)
                spectra[key] = ests[key].spectrum(states)  # fits the polynomials used
        # Far outside the data the iterated predictor diverges and amplifies the
        # rounding of a different neighbour order: count the states that differ.
        same = np.isclose(suple(spectra["6"]), suple(spectra["today"]), rtol=1e-9, atol=1e-9)
        times = {key: [] for key in ests}
        for _ in range(3):
            for key, est in ests.items():
                with _trees_of(key):
                    times[key].append(timed(partial(est.spectrum, states))[0])
        t6, t12, t = (1e6 * min(times[k]) / n for k in ("6", "12", "today"))
        print(
            f"{label:40s} {ests['today'].maps_.scale_.size:6d} {t6:7.0f} us {t12:8.0f} us "
            f"{t:6.0f} us {t6 / t:8.2f}x {t12 / t:9.2f}x  {same.sum():4d} of {n}"
        )


def accuracy_of_predictors(train, pick, model, params) -> None:
    """Speed and SuPLE against the model: local fit, blend (n_blend 4, 8, 16) and lattice."""
    n = len(pick)
    t_fit, local = timed(lambda: SampleLyapunov(**params).fit(train))
    t_blend_fit, blend = timed(lambda: fit_blend(train, params))
    print(
        f"   fit: local fit {t_fit:.1f} s, blend {t_blend_fit:.1f} s; the blend's and the ", end=""
    )
    print("lattice's timings below: their polynomials fitted (by a first call, not timed)")
    variants = [("local fit per query", local, None)]
    variants += [(f"blend of {k} fitted maps", blend, k) for k in (4, 8, 16)]
    variants += [("lattice", fit_lattice(train, params), None)]
    for label, est, k in variants:
        if k is not None:
            est.set_params(n_blend=k)
            est.blend_.n_blend = k  # the same fitted polynomials, blended over k
        if est.predictor != "local_fit":
            est.spectrum(pick)  # fit the polynomials these paths use: time the predictor itself
        t, s = timed(lambda est=est: est.spectrum(pick))
        rho = spearmanr(suple(s), model).statistic
        mae = np.mean(np.abs(suple(s) - model))
        print(f"  {label:25s} {1e6 * t / n:6.0f} us/state  SuPLE Spearman {rho:.4f}  ", end="")
        print(f"mean |error| {mae:.3f} 1/s")


def report_accuracy() -> None:
    """Held-out SuPLE Spearman of every committed compare report, local fit against blend.

    The reports' own split, held-out draw and coverage test (``lyapest compare``,
    seed 0), so the local fit reproduces each report's committed value.
    """
    import json
    from pathlib import Path

    from sklearn.base import clone

    from lyapest.compare import Coverage
    from lyapest.compare.comparison import _TEST_FRACTION, _split
    from lyapest.compare.metrics import error_metrics
    from lyapest.conventions import seconds_to_steps
    from lyapest.estimator import ModelEstimator

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "docs" / "examples"))
    for folder in sorted((root / "docs" / "reports").iterdir()):
        name = folder.name
        if name == "acrobot-v1":
            from acrobot_v1 import acrobot_system

            system, data = acrobot_system(), TrajectoryDataset.load(folder / "acrobot-v1-20k.npz")
        else:
            system, data = BUILTIN[name].recipe.make_system(), load_builtin(name)
        committed = json.loads((folder / "metrics.json").read_text())["suple_spearman"]
        horizon = seconds_to_steps(1.0, system.dt)
        rng = np.random.default_rng(0)
        train, test = _split(data, _TEST_FRACTION, rng)
        base = SampleLyapunov(horizon=horizon, on_degenerate="ignore", n_neighbors=None)
        local = clone(base).fit(train)
        coverage = Coverage(train, local.maps_.n_neighbors_, 0.95)
        pick = rng.choice(test.n_samples, size=min(2000, test.n_samples), replace=False)
        states = test.states[np.sort(pick)]
        covered = coverage.covered(states)
        model = ModelEstimator(system).fit(data).spectrum(states, horizon=horizon)[covered]
        row = [f"{name:24s} committed {committed:.5f}"]
        blend = fit_blend(train, base.get_params())
        lattice = fit_lattice(train, base.get_params())
        for label, est in (("local fit", local), ("blend", blend), ("lattice", lattice)):
            t, s = timed(partial(est.spectrum, states))
            rho = error_metrics(s[covered], model)["suple_spearman"]
            row.append(f"{label} {rho:.5f} ({1e6 * t / len(states):4.0f} us/state, first call)")
        print("  ".join(row), flush=True)


def full_landscapes(ds: TrajectoryDataset, system) -> None:
    """Section 2 in full: the 31^4 landscape from the data (blend, lattice) and from the model."""
    print(f"   in full ({load()}):")
    t_model, model = timed(lambda: compute_landscape(system, LANDSCAPE_POINTS, HORIZON))
    for predictor in ("blend", "lattice"):

        def landscape(predictor=predictor):
            params = data_estimator_params({"predictor": predictor}, HORIZON)
            est = SampleLyapunov(**params).fit(ds)
            return data_landscape(ds, LANDSCAPE_POINTS, HORIZON, spectra=est, system=system)

        t_data, data = timed(landscape)
        rho = spearmanr(suple(data.spectra).ravel(), suple(model.spectra).ravel()).statistic
        what = "polynomial" if predictor == "blend" else "node"
        print(f"data ({predictor}, fit + every {what} it uses + spectra) {t_data / 60:6.2f} min")
        print(f"   data / model {t_data / t_model:.2f} (target <= 2; data under 5 min); ", end="")
        print(f"SuPLE Spearman data vs model over the grid {rho:.4f}")
    print(f"model                                                    {t_model / 60:6.2f} min")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=1000, help="states for sections 1-2")
    parser.add_argument("--online-slice", type=int, default=1000, help="grid states, section 3")
    parser.add_argument("--held-out", type=int, default=1000, help="states, section 4")
    parser.add_argument("--tree-states", type=int, default=600, help="states, section 5")
    parser.add_argument(
        "--reports", action="store_true", help="section 6: every compare report (minutes)"
    )
    parser.add_argument(
        "--full-landscape",
        action="store_true",
        help="section 2 in full: the 31^4 landscapes from data and model (minutes)",
    )
    parser.add_argument("--clock", choices=tuple(CLOCK), default="cpu")
    args = parser.parse_args(argv)
    global _clock
    _clock = CLOCK[args.clock]
    print(f"lyapest on Python {sys.version.split()[0]}, numpy {np.__version__}, ", end="")
    print(f"{os.cpu_count()} CPUs; {load()}")
    print(
        f"times: {args.clock} seconds of this process (one core: numpy unthreaded, pykdtree "
        "at PlainTree.THREADS = 1)\n"
    )

    name = "double_pendulum-random"
    ds = load_builtin(name)
    system = BUILTIN[name].recipe.make_system()
    # The rule's neighbour count (k = 42 here), as every spectrum at states uses.
    params = {"horizon": HORIZON, "on_degenerate": "ignore", "n_neighbors": None}
    t_fit, est = timed(lambda: SampleLyapunov(**params).fit(ds))
    t_blend_fit, blend = timed(lambda: fit_blend(ds, params))
    t_lattice_fit, lattice = timed(lambda: fit_lattice(ds, params))
    old = before_maps(est.maps_)
    n_rows = blend.blend_.sample_index_.size
    print(f"== {name}: {ds.n_transitions} transitions, dt = {ds.dt} s, horizon {HORIZON} steps")
    print(
        f"fit (local maps of order {est.order_}, k = {est.maps_.n_neighbors_}): {t_fit:.2f} s; ",
        end="",
    )
    print(
        f"predictor='blend': {t_blend_fit:.2f} s, predictor='lattice': {t_lattice_fit:.2f} s ",
        end="",
    )
    print("(their polynomials are fitted when first used)")

    # -- 1. per-state cost -------------------------------------------------------------
    n = args.states
    states = grid_sample(system, LANDSCAPE_POINTS, n, seed=0)
    t_before, s_before = timed(lambda: predictor_spectrum(old, states, HORIZON, ds.dt))
    t_local, s_local = timed(lambda: est.spectrum(states))
    t_cold, s_blend = timed(lambda: blend.spectrum(states))
    n_used = blend.blend_.n_fitted_
    t_blend, _ = timed(lambda: blend.spectrum(states))
    t_lattice_cold, s_lattice = timed(lambda: lattice.spectrum(states))
    n_nodes = lattice.lattice_.n_fitted_
    t_lattice, _ = timed(lambda: lattice.spectrum(states))
    t_model, s_model = timed(lambda: model_spectrum(system, states, HORIZON))
    per_poly = max(t_cold - t_blend, 0.0) / max(n_used, 1)  # one polynomial's fit
    t_all_polys = per_poly * n_rows
    print(f"\n== 1. spectrum() at {n} states of the 31^4 grid ({load()})")
    print(f"before issue 13 (periodic tree + SVD per fit): {1e6 * t_before / n:8.0f} us/state")
    print(f"local fit (ghost tree + QR), the default:      {1e6 * t_local / n:8.0f} us/state")
    print(f"blend, first call (fits {n_used} polynomials):  {1e6 * t_cold / n:8.0f} us/state")
    print(f"blend, polynomials fitted:                     {1e6 * t_blend / n:8.0f} us/state")
    print(
        f"lattice, first call (fits {n_nodes} nodes):     {1e6 * t_lattice_cold / n:8.0f} us/state"
    )
    print(f"lattice, nodes fitted:                         {1e6 * t_lattice / n:8.0f} us/state")
    print(f"model_spectrum:                                {1e6 * t_model / n:8.0f} us/state")
    print(
        f"speed-up of the blend (polynomials fitted) over before: {t_before / t_blend:.2f}x, ",
        end="",
    )
    print(f"over the local fit: {t_local / t_blend:.2f}x   (issue target >= 30x, <= 100 us)")
    print(
        f"speed-up of the lattice (nodes fitted) over before: {t_before / t_lattice:.2f}x, ",
        end="",
    )
    print(f"over the blend: {t_blend / t_lattice:.2f}x")
    print("SuPLE Spearman against the model at these states: ", end="")
    print(
        ", ".join(
            f"{label} {spearmanr(suple(s), suple(s_model)).statistic:.4f}"
            for label, s in (("local fit", s_local), ("blend", s_blend), ("lattice", s_lattice))
        )
    )
    print(f"one polynomial: {1e6 * per_poly:.0f} us; all {n_rows}: {t_all_polys:.1f} s")
    print(f"largest |local fit - before|: {np.abs(s_local - s_before).max():.2e} 1/s")

    # -- 2. the 31^4 landscape ---------------------------------------------------------
    total = LANDSCAPE_POINTS**4
    print(f"\n== 2. 31^4 = {total} states, 1-s landscape, extrapolated from section 1's states")
    rows = (("data before", t_before * total / n), ("data local fit", t_local * total / n))
    t_land_blend = t_blend * total / n + t_all_polys  # at most every polynomial
    rows += (("data blend", t_land_blend), ("model", t_model * total / n))
    for label, t in rows:
        print(f"{label:15s} {t / 60:7.1f} min on one core")
    print(f"   (the blend's: its spectra + every polynomial fitted, {t_all_polys:.1f} s, a bound)")
    print(f"data / model: local fit {t_local / t_model:.2f}, blend ", end="")
    print(f"{t_land_blend / (t_model * total / n):.2f}   (issue target <= 2)")
    print("   (the lattice in full only, --full-landscape: its nodes, shared by neighbouring")
    print("   grid states, do not grow with the states, so no per-state rate extrapolates it)")
    if args.full_landscape:
        full_landscapes(ds, system)

    # -- 3. online refit ------------------------------------------------------------------
    online = ONLINE_POINTS**4
    m = args.online_slice
    grid_states = grid_sample(system, ONLINE_POINTS, m, seed=1)
    rows = np.linspace(0, ds.n_samples - 1, m).astype(int)
    t_along_old, _ = timed(lambda: old.local_fit(ds.states[rows], ds.actions[rows], report=False))
    t_old_grid, _ = timed(lambda: predictor_spectrum(old, grid_states, HORIZON, ds.dt))
    t_fit_old = t_fit + t_along_old * ds.n_samples / m
    t_local_grid, s_local_grid = timed(lambda: est.spectrum(grid_states))
    fresh = fit_blend(ds, params)
    t_blend_cold, s_blend_grid = timed(lambda: fresh.spectrum(grid_states))
    used = fresh.blend_.n_fitted_
    t_blend_grid, _ = timed(lambda: fresh.spectrum(grid_states))
    polys = max(t_blend_cold - t_blend_grid, 0.0) / max(used, 1) * n_rows
    fresh_lattice = fit_lattice(ds, params)
    t_lattice_grid, s_lattice_grid = timed(lambda: fresh_lattice.spectrum(grid_states))
    print(f"\n== 3. online refit, {ds.n_transitions} transitions, 15^4 = {online} grid states")
    print(f"   (grid timed on {m} states, extrapolated; {load()})")
    print(f"   the blend fitted {used} of the {n_rows} polynomials on them; counted: all of them")
    costs = {
        "before": (t_fit_old, t_old_grid * online / m, "maps at every sample"),
        "local fit": (t_fit, t_local_grid * online / m, "tree only"),
        "blend": (t_blend_fit + polys, t_blend_grid * online / m, "tree + every polynomial"),
        "lattice": (t_lattice_fit, t_lattice_grid * online / m, "tree; nodes in landscape"),
    }
    before = sum(costs["before"][:2])
    for label, (fit_s, grid_s, what) in costs.items():
        print(f"{label:10s} fit {fit_s:6.1f} s ({what:23s}) + landscape ", end="")
        print(f"{grid_s:6.1f} s = {fit_s + grid_s:6.1f} s   -> {before / (fit_s + grid_s):.2f}x")
    rho = spearmanr(suple(s_blend_grid), suple(s_local_grid)).statistic
    model_grid = suple(model_spectrum(system, grid_states, HORIZON))
    rho_local = spearmanr(suple(s_local_grid), model_grid).statistic
    rho_blend = spearmanr(suple(s_blend_grid), model_grid).statistic
    rho_lattice = spearmanr(suple(s_lattice_grid), model_grid).statistic
    print(
        f"the reward on those grid states: SuPLE Spearman blend vs local fit {rho:.4f}; ", end=""
    )
    print(f"against the model: local fit {rho_local:.4f}, blend {rho_blend:.4f}, ", end="")
    print(f"lattice {rho_lattice:.4f}")

    online_buffer_costs(ds)

    # -- 4. accuracy at held-out states -------------------------------------------------
    print("\n== 4. local fit per query against the blend, fitted on 80% of the episodes;")
    print(f"   SuPLE at {args.held_out} held-out recorded states against the model")
    for data_name in ("double_pendulum-random", "double_pendulum-rest"):
        train, held = split_episodes(load_builtin(data_name), 0.2)
        pick = held[np.random.default_rng(2).choice(len(held), args.held_out, replace=False)]
        model = suple(model_spectrum(system, pick, HORIZON))
        print(f"{data_name} ({load()})")
        accuracy_of_predictors(train, pick, model, params)

    # -- 5. the neighbour trees ----------------------------------------------------------
    print(f"\n== 5. blend at {args.tree_states} grid states per dataset, two neighbour trees")
    print(f"   ({load()})")
    tree_settings(args.tree_states)

    # -- 6. every compare report -----------------------------------------------------------
    if args.reports:
        print("\n== 6. held-out SuPLE Spearman of every compare report (covered states, 1 s)")
        report_accuracy()
    print(f"\n{load()}")


if __name__ == "__main__":
    main()
