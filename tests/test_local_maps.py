import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from lyapest import LocalLinearMaps, TrajectoryDataset, record, systems
from lyapest.local_maps import KERNELS, default_n_neighbors, n_coefficients
from lyapest.lstsq import centred_lstsq, svd_lstsq
from lyapest.neighbours import GhostTree

A_TRUE = np.array([[0.9, 0.2, 0.0], [-0.1, 0.7, 0.3], [0.0, 0.05, -0.5]])
B_TRUE = np.array([[0.0], [1.0], [0.5]])


@pytest.fixture(scope="module")
def linear_dataset():
    """Noise-free linear map, many short episodes from random starts, OU actions."""
    sys = systems.LinearMap(A=A_TRUE, B=B_TRUE)
    starts = np.random.default_rng(0).normal(size=(100, 3))
    return sys, record(sys, starts, 20, seed=1)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_linear_map_jacobians_are_exact(linear_dataset, order):
    sys, ds = linear_dataset
    maps = LocalLinearMaps(order=order).fit(ds)
    along = maps.along()
    np.testing.assert_allclose(along.A, np.broadcast_to(A_TRUE, along.A.shape), atol=1e-6)
    np.testing.assert_allclose(along.B, np.broadcast_to(B_TRUE, along.B.shape), atol=1e-6)
    # Away from the recorded samples too.
    rng = np.random.default_rng(5)
    x, u = rng.normal(size=(50, 3)), rng.normal(size=(50, 1))
    a, b = maps.jacobians(x, u)
    np.testing.assert_allclose(a, np.broadcast_to(A_TRUE, a.shape), atol=1e-6)
    np.testing.assert_allclose(b, np.broadcast_to(B_TRUE, b.shape), atol=1e-6)
    np.testing.assert_allclose(maps.predict(x, u), sys.step(x, u), atol=1e-8)
    assert along.relative_residual.max() < 1e-8 and not along.degenerate.any()


def test_evolution_steps_fit_the_multi_step_map():
    sys = systems.LinearMap(A=A_TRUE)
    ds = record(sys, np.random.default_rng(0).normal(size=(100, 3)), 10)
    maps = LocalLinearMaps(order=2, evolution_steps=3).fit(ds)
    a, _ = maps.jacobians(np.random.default_rng(1).normal(size=(5, 3)))
    np.testing.assert_allclose(
        a, np.broadcast_to(np.linalg.matrix_power(A_TRUE, 3), a.shape), atol=1e-6
    )
    assert maps.n_samples_fit_ == ds.n_samples - 3 * ds.n_episodes


@settings(max_examples=15, deadline=None)
@given(
    st.lists(st.floats(-1.5, 1.5), min_size=4, max_size=4),
    st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),
    st.sampled_from([1, 2]),
)
def test_random_linear_maps_property(a_entries, b_entries, order):
    a = np.array(a_entries).reshape(2, 2)
    # A singular map collapses the recorded states onto a line: a degenerate design.
    assume(abs(np.linalg.det(a)) > 0.05)
    b = np.array(b_entries).reshape(2, 1)
    sys = systems.LinearMap(A=a, B=b)
    starts = np.random.default_rng(0).normal(size=(60, 2))
    ds = record(sys, starts, 3, seed=0)  # short episodes: no blow-up for |eig| > 1
    maps = LocalLinearMaps(order=order).fit(ds)
    est_a, est_b = maps.jacobians(np.random.default_rng(1).normal(size=(10, 2)))
    scale = 1.0 + np.abs(a).max()
    np.testing.assert_allclose(est_a, np.broadcast_to(a, est_a.shape), atol=1e-6 * scale)
    np.testing.assert_allclose(est_b, np.broadcast_to(b, est_b.shape), atol=1e-6 * scale)


def brute_force_fit(maps, ds, x, u):
    """One query by loops and np.linalg.lstsq: the reference for the batched path."""
    tr = ds.transitions()
    feats = np.hstack([tr.states, tr.actions]) / maps.scale_
    q = np.r_[x, u] / maps.scale_
    d = feats - q
    box = maps.boxsize_
    per = box > 0
    d[:, per] -= box[per] * np.round(d[:, per] / box[per])
    dist = np.sqrt((d**2).sum(1))
    nn = np.argsort(dist, kind="stable")[: maps.n_neighbors_]
    h = dist[nn[-1]]
    w = KERNELS[maps.kernel](dist[nn] / h)
    n = ds.state_dim
    disp = tr.next_states[nn] - tr.states[nn]
    per_s = np.array([p is not None for p in ds.periods])
    p_arr = ds.period_array
    disp[:, per_s] -= p_arr[per_s] * np.round(disp[:, per_s] / p_arr[per_s])
    y = disp + d[nn, :n] * maps.scale_[:n]
    design = np.hstack([np.ones((nn.size, 1)), d[nn] / h])
    sw = np.sqrt(w)[:, None]
    coef = np.linalg.lstsq(design * sw, y * sw, rcond=None)[0]
    slopes = coef[1:].T / (h * maps.scale_)
    return slopes[:, :n], slopes[:, n:]


def test_batched_fit_matches_brute_force_on_the_pendulum():
    pend = systems.get("pendulum")
    rng = np.random.default_rng(2)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 40), rng.uniform(-4, 4, 40)])
    ds = record(pend, starts, 50, seed=3)
    maps = LocalLinearMaps(n_neighbors=12, order=1).fit(ds)
    # Queries include angles on both sides of the +-pi seam.
    x = np.array([[np.pi - 0.01, 0.5], [-np.pi + 0.01, -0.5], [0.3, 1.0]])
    u = np.array([[0.1], [-0.2], [0.0]])
    fit = maps.local_fit(x, u)
    for i in range(3):
        a_ref, b_ref = brute_force_fit(maps, ds, x[i], u[i])
        np.testing.assert_allclose(fit.A[i], a_ref, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fit.B[i], b_ref, rtol=1e-9, atol=1e-9)


def test_pendulum_jacobians_across_the_angle_seam():
    pend = systems.get("pendulum")
    rng = np.random.default_rng(4)
    starts = np.column_stack([rng.uniform(-np.pi, np.pi, 100), rng.uniform(-5, 5, 100)])
    ds = record(pend, starts, 100, seed=5)
    maps = LocalLinearMaps(order=3).fit(ds)
    x = np.array([[np.pi - 1e-3, 1.0], [-np.pi + 1e-3, 1.0], [np.pi - 0.05, -2.0]])
    u = np.zeros((3, 1))
    _, a_true, b_true = pend.step_with_tangent(x, u, action_tangent=True)
    a, b = maps.jacobians(x, u)
    np.testing.assert_allclose(a, a_true, atol=1e-4)
    np.testing.assert_allclose(b, b_true, atol=1e-4)
    pred = maps.predict(x, u)
    assert np.all(np.abs(pred[:, 0]) <= np.pi)
    np.testing.assert_allclose(pred, pend.wrap(pend.step(x, u)), atol=1e-6)


def test_torus_map_jacobians_where_the_displacement_wraps():
    """Arnold's cat map on the unit torus: the local maps are its constant matrix everywhere.

    A map's displacement s' - s spans the whole circle, so its wrapped value
    jumps by a period between neighbours on either side of a cut; fitted
    before the successors were wrapped relative to each other, about 7 % of
    the fits crossed such a cut and lambda_1 came out 12.6 % high (zoo, N = 2e4).
    """
    cat = systems.get("zoo.cat")
    x = cat.wrap(cat.rollout(np.array([0.1, 0.3]), n_steps=3000))
    ds = TrajectoryDataset(x, dt=1.0, periods=cat.periods)
    maps = LocalLinearMaps().fit(ds)
    a, _ = maps.jacobians(x[:-1:10])
    np.testing.assert_allclose(a, np.broadcast_to([[2.0, 1.0], [1.0, 1.0]], a.shape), atol=1e-8)


def test_scale_equivariance(linear_dataset):
    """Rescaling a state coordinate transforms the Jacobian as S A S^-1."""
    _, ds = linear_dataset
    s = np.diag([1.0, 100.0, 0.01])
    scaled = TrajectoryDataset(ds.states @ s, ds.actions, dt=ds.dt, episode_ids=ds.episode_ids)
    a1 = LocalLinearMaps().fit(ds).along().A
    a2 = LocalLinearMaps().fit(scaled).along().A
    np.testing.assert_allclose(a2, s @ a1 @ np.linalg.inv(s), rtol=1e-6, atol=1e-9)


def test_theiler_window_excludes_temporal_neighbours():
    henon = systems.get("henon")
    ds = record(henon, henon.typical_state, 400, transient=10)
    fits = {w: LocalLinearMaps(n_neighbors=20, theiler_window=w).fit(ds) for w in (None, 50)}
    # A query at a recorded sample: with no window its own sample is its nearest
    # neighbour (radius includes distance 0); a window removes it and its orbit-mates.
    zero = fits[None].local_fit(ds.states[:5])
    windowed = fits[50].local_fit(ds.states[:5], sample_index=np.arange(5))
    assert np.all(windowed.radius >= zero.radius)
    dist, idx = fits[50]._neighbours(fits[50]._z[:5], ds.episode_ids[:5], ds.time_index()[:5])
    assert np.all(np.abs(fits[50]._time[idx] - np.arange(5)[:, None]) > 50)


def test_diagnostics_flag_thin_data():
    pend = systems.get("pendulum")
    ds = record(pend, [[0.5, 0.0]], 500, action_scale=0.0)  # one unforced orbit: a curve
    # Fitted with the torque as a regressor (action_kind="auto" would match the one
    # recorded torque exactly: tests/test_discrete_actions.py).
    maps = LocalLinearMaps(order=1, on_degenerate="ignore", action_kind="continuous").fit(ds)
    fit = maps.diagnostics([[0.5, 0.0]], [[0.0]])
    # Every neighbour has the same (zero) torque: the action direction is unseen.
    assert fit.degenerate[0] and fit.condition[0] == np.inf
    assert np.all(np.isfinite(fit.A)) and np.all(np.isfinite(fit.B))


def test_identical_neighbours_are_flagged_not_nan():
    # A stuck stretch inside data that move: a wholly constant recording is
    # refused at fit time (test_constant_data_is_refused_at_fit_with_the_count).
    moving = 10.0 + np.arange(10)[:, None] * np.array([1.0, 2.0])
    ds = TrajectoryDataset(np.vstack([np.ones((50, 2)), moving]), dt=1.0)
    maps = LocalLinearMaps(n_neighbors=5).fit(ds)
    with pytest.warns(RuntimeWarning, match="1 of 1 neighbourhoods are degenerate"):
        fit = maps.local_fit([1.0, 1.0])
    assert fit.degenerate[0] and fit.radius[0] == 0.0
    assert np.all(np.isfinite(fit.A)) and np.all(np.isfinite(fit.prediction))
    strict = LocalLinearMaps(n_neighbors=5, on_degenerate="raise").fit(ds)
    with pytest.raises(ValueError, match="degenerate"):
        strict.jacobians([1.0, 1.0])


def test_constant_data_is_refused_at_fit_with_the_count():
    ds = TrajectoryDataset(np.ones((50, 2)), dt=1.0)
    with pytest.raises(ValueError, match="only 1 distinct state.*50 samples.*n_neighbors=5"):
        LocalLinearMaps(n_neighbors=5).fit(ds)


def test_rank_deficient_neighbourhood_is_flagged():
    # Samples on a line in the plane: the transverse direction is never seen.
    t = np.linspace(0, 1, 60)[:, None]
    ds = TrajectoryDataset(np.hstack([t, 2 * t]), dt=1.0)
    maps = LocalLinearMaps(n_neighbors=6, on_degenerate="ignore").fit(ds)
    fit = maps.local_fit([[0.5, 1.0]])
    assert fit.degenerate[0] and fit.rank[0] < 2
    assert np.all(np.isfinite(fit.A))


def test_defaults_from_the_fit_dimension(linear_dataset):
    _, ds = linear_dataset
    assert n_coefficients(4, 1) == 5 and n_coefficients(4, 2) == 15 and n_coefficients(3, 3) == 20
    maps = LocalLinearMaps(order=2).fit(ds)
    assert maps.n_neighbors_ == default_n_neighbors(4, 2) == 30
    assert maps.n_coefficients_ == 15


# -- scikit-learn conventions ----------------------------------------------------
def test_sklearn_conventions(linear_dataset):
    _, ds = linear_dataset
    est = LocalLinearMaps(n_neighbors=12, order=2, kernel="uniform")
    assert est.get_params()["n_neighbors"] == 12
    copy = clone(est)
    assert copy.get_params() == est.get_params() and not hasattr(copy, "tree_")
    est.set_params(n_neighbors=20, ridge=1e-9)
    assert est.n_neighbors == 20 and est.ridge == 1e-9
    for method in (est.jacobians, est.predict, est.diagnostics):
        with pytest.raises(NotFittedError):
            method(np.zeros(3), np.zeros(1))
    with pytest.raises(NotFittedError):
        est.along()
    assert est.fit(ds) is est and est.n_neighbors_ == 20


# -- bad input ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("params", "match"),
    [
        (
            {"n_neighbors": 3},
            r"n_neighbors=3 must exceed the fit dimension 5 \(order-1 polynomial in 4 "
            r"coordinates, intercept included\); increase n_neighbors\.",
        ),
        ({"n_neighbors": 10, "order": 2}, "n_neighbors=10 must exceed the fit dimension 15"),
        ({"n_neighbors": 5000}, "n_neighbors=5000 exceeds the 2000 usable transitions"),
        ({"n_neighbors": 0}, "n_neighbors=0 must be a whole number >= 1 or None"),
        ({"n_neighbors": 2.5}, "n_neighbors=2.5 must be a whole number >= 1 or None"),
        ({"order": 4}, r"order=4 must be one of \[1, 2, 3\]"),
        ({"kernel": "box"}, "kernel='box' must be one of"),
        ({"ridge": -1.0}, "ridge=-1.0 must be >= 0.0"),
        ({"evolution_steps": 0}, "evolution_steps=0 must be a whole number >= 1"),
        ({"evolution_steps": 50}, "evolution_steps=50 is longer than every episode"),
        ({"theiler_window": -1}, "theiler_window=-1 must be a whole number >= 0 or None"),
        ({"scale": "mad"}, "scale='mad' must be 'std', None or a 1-D array"),
        ({"scale": [1.0, 0.0, 1.0, 1.0]}, "must be 'std', None or a 1-D array of positive"),
        ({"scale": [1.0, 1.0]}, "scale must have one entry per state and action coordinate"),
        ({"max_condition": 0.5}, "max_condition=0.5 must be > 1.0"),
        ({"on_degenerate": "skip"}, "on_degenerate='skip' must be one of"),
    ],
)
def test_parameter_errors(linear_dataset, params, match):
    _, ds = linear_dataset
    with pytest.raises(ValueError, match=match):
        LocalLinearMaps(**params).fit(ds)


def test_query_errors(linear_dataset):
    _, ds = linear_dataset
    maps = LocalLinearMaps().fit(ds)
    with pytest.raises(ValueError, match="states must have shape"):
        maps.jacobians(np.zeros(2))
    with pytest.raises(ValueError, match="states contain NaN"):
        maps.predict([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="actions contains NaN"):
        maps.predict(np.zeros(3), [np.nan])
    with pytest.raises(ValueError, match=r"sample_index must have shape \(1,\)"):
        maps.local_fit(np.zeros(3), sample_index=[0, 1])
    with pytest.raises(ValueError, match="fit expects a TrajectoryDataset"):
        LocalLinearMaps().fit(np.zeros((10, 3)))


def test_theiler_window_too_wide():
    ds = TrajectoryDataset(np.random.default_rng(0).normal(size=(30, 2)))
    maps = LocalLinearMaps(n_neighbors=5, theiler_window=20).fit(ds)
    with pytest.raises(ValueError, match="theiler_window=20 leaves fewer than n_neighbors=5"):
        maps.along()


# -- fast paths against their references ---------------------------------------------
def _weighted_designs(rng, batch, k, q, n, rank=None):
    xc = rng.normal(size=(batch, k, q))
    if rank is not None:  # the last columns are combinations of the first: rank-deficient
        xc[..., rank:] = xc[..., :rank] @ rng.normal(size=(rank, q - rank))
    return xc, rng.normal(size=(batch, k, n))


@pytest.mark.parametrize("ridge", [0.0, 1e-6])
def test_qr_solution_matches_the_truncated_svd(ridge):
    rng = np.random.default_rng(0)
    full = _weighted_designs(rng, 40, 30, 14, 3)
    thin = _weighted_designs(rng, 10, 30, 14, 3, rank=9)
    xc = np.concatenate([full[0], thin[0]])
    yc = np.concatenate([full[1], thin[1]])
    xc[5, :, 2] *= 1e-9  # badly scaled column: falls back to the SVD
    coef, rank, sing_lin = centred_lstsq(xc, yc, 4, ridge)
    ref_coef, ref_rank, ref_sing = svd_lstsq(xc, yc, 4, ridge)
    np.testing.assert_array_equal(rank, ref_rank)
    assert ridge > 0 or np.all(rank[40:] == 9)
    np.testing.assert_allclose(coef, ref_coef, rtol=1e-9, atol=1e-9 * np.abs(ref_coef).max())
    np.testing.assert_allclose(sing_lin, ref_sing, rtol=1e-12)
    # Independent check of the well-conditioned rows: numpy's least squares.
    for i in set(range(40)) - {5}:
        aug_x = np.vstack([xc[i], np.sqrt(ridge) * np.eye(14)])
        aug_y = np.vstack([yc[i], np.zeros((14, 3))])
        ref = np.linalg.lstsq(aug_x, aug_y, rcond=None)[0]
        np.testing.assert_allclose(coef[i], ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("margin", [0.5, 0.7, 0.0, -0.1, float("nan")])
def test_ghost_tree_refuses_a_margin_outside_zero_to_one_half(margin):
    z = np.random.default_rng(0).uniform(0, 1, size=(20, 2))
    box = np.array([1.0, 0.0])
    with pytest.raises(ValueError, match="margin"):
        GhostTree(z, box, cKDTree(z, boxsize=box), margin=margin)


@pytest.mark.parametrize("margin", [0.1, 0.25, 0.45])
@pytest.mark.parametrize("n_points", [3000, 60])  # dense; sparse: most queries beyond reach
def test_ghost_tree_finds_the_periodic_neighbours(margin, n_points):
    rng = np.random.default_rng(1)
    box = np.array([2.0, 0.0, 3.0])
    z = rng.uniform(0, 1, size=(n_points, 3)) * np.where(box > 0, box, 1.0)
    periodic = cKDTree(z, boxsize=np.where(box > 0, box, 0.0))
    ghost = GhostTree(z, box, periodic, margin=margin)
    # Queries at the seams, in the middle, and far outside the data (the fallback).
    q = np.vstack(
        [
            rng.uniform(0, 1, size=(300, 3)) * np.where(box > 0, box, 1.0),
            [[1e-9, 0.5, 2.999999], [1.999999, 0.1, 0.0], [0.0, 0.0, 0.0]],
            [[1.0, 40.0, 1.5]],
        ]
    )
    for k in (1, 7, 40):
        dist, idx = ghost.query(q, k)
        ref_dist, ref_idx = periodic.query(q, k)
        np.testing.assert_array_equal(idx, ref_idx.reshape(len(q), k))
        np.testing.assert_allclose(dist, ref_dist.reshape(len(q), k), rtol=1e-12, atol=1e-15)
