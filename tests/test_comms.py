"""Communication graph: cell-list pairs vs brute force, components, spreading, latency, drops."""

from __future__ import annotations

import tracemalloc

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.team.comms import (
    CommsState,
    comm_graph,
    connected_components,
    neighbor_pairs,
    spread,
    topology_metrics,
)
from swarmsearch.errors import SwarmsearchError
from swarmsearch.team.neighbors import neighbor_counts

from oracles.radio_reference import (
    ReferenceComms,
    bfs_components,
    brute_force_pairs,
    degrees,
    reference_spread,
)


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(a, b))


# --------------------------------------------------------------------------- neighbor_pairs


@pytest.mark.parametrize("n_envs,n_robots,comm_range,scale,offset", [
    (1, 50, 1.0, 3.0, 0.0),
    (3, 40, 0.7, 2.0, -50.0),
    (5, 17, 2.5, 10.0, -1e6),
    (2, 200, 0.3, 4.0, 1e4),
    (4, 30, 100.0, 1.0, 0.0),      # range spans everything
    (2, 60, 1e-3, 0.01, -3.0),     # tiny range
    (1, 300, 50.0, 1.0, 0.0),      # one cell: runs of over 64 neighbours, sorted by the heapsort
])
def test_pairs_match_brute_force_random(n_envs, n_robots, comm_range, scale, offset):
    rng = np.random.default_rng(n_robots)
    pos = rng.normal(size=(n_envs, n_robots, 2)) * scale + offset
    got = neighbor_pairs(pos, comm_range)
    ref = brute_force_pairs(pos, comm_range)
    assert len(ref[0]) > 0
    assert _same(got, ref)


def test_pairs_coincident_and_exactly_at_range():
    # a lattice of spacing exactly the range, with every point doubled: coincident pairs,
    # axis neighbours at exactly the range (included), diagonals at sqrt(2) range (excluded)
    r = 0.1  # not exactly representable: the boundary test is dx^2 + dy^2 <= r^2 in floats
    g = np.arange(-4, 5) * r
    xx, yy = np.meshgrid(g, g)
    pts = np.stack([xx.ravel(), yy.ravel()], axis=-1)
    pts = np.concatenate([pts, pts])[None]
    got = neighbor_pairs(pts, r)
    assert _same(got, brute_force_pairs(pts, r))
    # two points exactly 2 m apart with range 2: one pair
    e, i, j = neighbor_pairs(np.array([[[-1.0, -3.0], [1.0, -3.0], [5.0, 5.0]]]), 2.0)
    assert (e.tolist(), i.tolist(), j.tolist()) == ([0], [0], [1])


def test_pairs_points_on_cell_boundaries_far_from_origin():
    # coordinates that are integer multiples of the range, far out: rounding of x / side
    rng = np.random.default_rng(7)
    r = 3.0
    k = rng.integers(-5, 5, size=(2, 300, 2)).astype(float)
    pos = (k + 1e7 / r) * r
    assert _same(neighbor_pairs(pos, r), brute_force_pairs(pos, r))


def test_pairs_output_contract():
    rng = np.random.default_rng(3)
    pos = rng.uniform(-5, 5, size=(3, 80, 2))
    e, i, j = neighbor_pairs(pos, 1.5)
    assert e.dtype == i.dtype == j.dtype == np.int64
    assert np.all(i < j)
    d = np.linalg.norm(pos[e, i] - pos[e, j], axis=-1)
    assert np.all(d <= 1.5)
    # no duplicates
    assert len(set(zip(e.tolist(), i.tolist(), j.tolist()))) == len(e)


@pytest.mark.parametrize("r", [0.0, -1.0])
def test_pairs_nonpositive_range_is_empty(r):
    pos = np.zeros((2, 5, 2))
    e, i, j = neighbor_pairs(pos, r)
    assert e.size == i.size == j.size == 0


def test_pairs_infinite_range_is_complete():
    pos = np.random.default_rng(0).normal(size=(2, 6, 2)) * 1e3
    e, i, j = neighbor_pairs(pos, np.inf)
    assert len(e) == 2 * 15


def test_pairs_bad_input():
    with pytest.raises(SwarmsearchError, match="shape"):
        neighbor_pairs(np.zeros((5, 2)), 1.0)
    with pytest.raises(SwarmsearchError, match="NaN"):
        neighbor_pairs(np.full((1, 3, 2), np.nan), 1.0)


@settings(max_examples=60, deadline=None)
@given(
    n_envs=st.integers(1, 3),
    n_robots=st.integers(0, 25),
    comm_range=st.floats(0.05, 5.0),
    seed=st.integers(0, 2**32 - 1),
    snap=st.booleans(),
)
def test_pairs_property_equals_brute_force(n_envs, n_robots, comm_range, seed, snap):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-4, 4, size=(n_envs, n_robots, 2))
    if snap:  # many coincident points and distances that are multiples of the range
        pos = np.round(pos / comm_range) * comm_range
    assert _same(neighbor_pairs(pos, comm_range), brute_force_pairs(pos, comm_range))


def test_large_swarm_memory_far_below_n_squared():
    n = 10_000
    pos = np.random.default_rng(11).uniform(0, 400, size=(1, n, 2))
    tracemalloc.start()
    try:
        e, i, j = neighbor_pairs(pos, 2.0)
        labels = connected_components(1, n, e, i, j)
        known = np.zeros((1, n, 4), dtype=bool)
        known[0, np.arange(4), np.arange(4)] = True
        out = spread(known, labels)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < n * n / 10  # an N x N bool array would be 1e8 bytes
    # expected pair count for uniform points: C(n, 2) * pi r^2 / A (minus edge effects)
    expected = n * (n - 1) / 2 * np.pi * 4.0 / 400.0**2
    assert 0.85 * expected < len(e) < 1.05 * expected
    # spreading reached exactly the components of the four finders
    for k in range(4):
        assert np.array_equal(out[0, :, k], labels[0] == labels[0, k])


# --------------------------------------------------------------------------- components and spread


def test_components_unique_across_envs_and_match_networkx():
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, 10, size=(3, 40, 2))
    e, i, j = neighbor_pairs(pos, 1.5)
    labels = connected_components(3, 40, e, i, j)
    assert labels.shape == (3, 40)
    assert not set(labels[0]) & set(labels[1]) and not set(labels[1]) & set(labels[2])
    for env in range(3):
        g = comm_graph(pos[env], 1.5)
        comps = list(nx.connected_components(g))
        ours = {frozenset(np.flatnonzero(labels[env] == lab).tolist()) for lab in set(labels[env])}
        assert ours == {frozenset(c) for c in comps}


def _chain(spacing=1.0, n=3):
    """A-B-C... on a line; range 1.2 links only consecutive robots."""
    pos = np.zeros((1, n, 2))
    pos[0, :, 0] = np.arange(n) * spacing
    return pos


def test_nobody_hears_what_it_could_not_have_heard():
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 30, size=(2, 60, 2))
    known = rng.random((2, 60, 3)) < 0.03
    state = CommsState(2, 60, 3, comm_range=2.0)
    out = state.update(pos, known)
    labels = state.last_labels
    for env in range(2):
        for k in range(3):
            finders = np.flatnonzero(known[env, :, k])
            could = np.isin(labels[env], labels[env, finders])
            assert np.array_equal(out[env, :, k], could)
    assert np.all(out >= known)  # nobody forgets
    assert out.sum() > known.sum()  # and some did hear


def test_range_spanning_arena_everyone_knows_at_once():
    rng = np.random.default_rng(4)
    pos = rng.uniform(0, 50, size=(3, 30, 2))
    known = np.zeros((3, 30, 2), dtype=bool)
    known[0, 7, 1] = True
    known[2, 0, 0] = True
    out = CommsState(3, 30, 2, comm_range=50 * np.sqrt(2)).update(pos, known)
    assert out[0, :, 1].all() and not out[0, :, 0].any()
    assert not out[1].any()  # other envs hear nothing
    assert out[2, :, 0].all() and not out[2, :, 1].any()


def test_range_zero_only_the_finder():
    pos = np.zeros((1, 5, 2))  # all at one point
    known = np.zeros((1, 5, 1), dtype=bool)
    known[0, 3, 0] = True
    state = CommsState(1, 5, 1, comm_range=0.0)
    out = state.update(pos, known)
    assert np.array_equal(out, known)
    assert state.n_components.tolist() == [5]


def test_multi_hop_same_step():
    known = np.zeros((1, 3, 1), dtype=bool)
    known[0, 0, 0] = True
    state = CommsState(1, 3, 1, comm_range=1.2)
    out = state.update(_chain(), known)
    assert out[0, :, 0].tolist() == [True, True, True]
    assert state.n_components.tolist() == [1]
    e, i, j = state.last_pairs
    assert list(zip(i.tolist(), j.tolist())) == [(0, 1), (1, 2)]  # A-C not linked


@pytest.mark.parametrize("latency", [1, 3])
def test_multi_hop_with_latency(latency):
    state = CommsState(1, 3, 1, comm_range=1.2, latency=latency)
    known = np.zeros((1, 3, 1), dtype=bool)
    known[0, 0, 0] = True  # A finds at step 0
    pos = _chain()
    for step in range(latency):
        known = state.update(pos, known)
        assert known[0, :, 0].tolist() == [True, False, False], step
    known = state.update(pos, known)  # step L
    assert known[0, :, 0].tolist() == [True, True, True]


def test_latency_delivers_to_the_component_of_the_find_step():
    # step 0: A-B-C linked; afterwards C moves away. C still learns at step L (it was there).
    # D joins B only after step 0: it learns later, from B's (delivered) knowledge.
    latency = 2
    pos0 = np.array([[[0, 0], [1, 0], [2, 0], [50, 0]]], dtype=float)
    pos1 = np.array([[[0, 0], [1, 0], [80, 0], [1.5, 0.5]]], dtype=float)
    state = CommsState(1, 4, 1, comm_range=1.2, latency=latency)
    known = np.zeros((1, 4, 1), dtype=bool)
    known[0, 0, 0] = True
    history = []
    for step in range(6):
        known = state.update(pos0 if step == 0 else pos1, known)
        history.append(known[0, :, 0].tolist())
    assert history[1] == [True, False, False, False]
    assert history[2] == [True, True, True, False]  # B, C: component of step 0
    # at step 1, A's component {A, B, D} knew (A did): delivered at step 3
    assert history[3] == [True, True, True, True]


def test_spread_generic_trailing_axes_and_labels():
    known = np.zeros((2, 3, 2, 2), dtype=bool)  # e.g. per-robot coverage grids
    known[0, 0, 1, 1] = True
    known[0, 2, 0, 1] = True
    known[1, 2, 0, 0] = True
    labels = np.array([[10, 10, 99], [99, -4, -4]])  # labels alone decide who shares
    out = spread(known, labels)
    assert out.shape == known.shape
    assert out[0, 0, 1, 1] and out[0, 1, 1, 1] and not out[0, 2, 1, 1]
    assert out[1, 0, 0, 1] and out[1, 0].sum() == 1
    assert out[1, 1, 0, 0] and out[1, 2, 0, 0] and not out[1, 0, 0, 0]


# --------------------------------------------------------------------------- drops


def _dense_state(drop, seed):
    return CommsState(1, 200, 1, comm_range=3.0, drop=drop, rng=np.random.default_rng(seed))


def test_drop_zero_keeps_all_edges():
    pos = np.random.default_rng(0).uniform(0, 10, size=(1, 200, 2))
    state = _dense_state(0.0, 1)
    state.update(pos, np.zeros((1, 200, 1), dtype=bool))
    assert _same(state.last_pairs, neighbor_pairs(pos, 3.0))


def test_drop_almost_one_removes_almost_all():
    pos = np.random.default_rng(0).uniform(0, 10, size=(1, 200, 2))
    n_pairs = len(neighbor_pairs(pos, 3.0)[0])
    state = _dense_state(1 - 1e-3, 1)
    state.update(pos, np.zeros((1, 200, 1), dtype=bool))
    kept = len(state.last_pairs[0])
    # binomial(n_pairs ~ 5000, 1e-3): mean ~5, essentially never above 30
    assert n_pairs > 3000 and kept < 30
    assert state.n_components[0] > 170


def test_drop_half_is_seeded_and_binomial():
    pos = np.random.default_rng(0).uniform(0, 10, size=(1, 200, 2))
    n_pairs = len(neighbor_pairs(pos, 3.0)[0])
    known = np.zeros((1, 200, 1), dtype=bool)
    known[0, 0] = True
    runs = []
    for seed in (5, 5, 6):
        state = _dense_state(0.5, seed)
        outs = [state.update(pos, known) for _ in range(3)]
        runs.append((state.last_pairs, outs))
    assert _same(runs[0][0], runs[1][0])
    assert all(np.array_equal(a, b) for a, b in zip(runs[0][1], runs[1][1]))
    assert not _same(runs[0][0], runs[2][0])
    kept = len(runs[0][0][0])
    sd = np.sqrt(n_pairs * 0.25)
    assert abs(kept - n_pairs / 2) < 5 * sd


def test_bad_parameters():
    with pytest.raises(SwarmsearchError, match="rng"):
        CommsState(1, 3, 1, 1.0, drop=0.2)
    with pytest.raises(SwarmsearchError, match="drop"):
        CommsState(1, 3, 1, 1.0, drop=1.5, rng=np.random.default_rng())
    with pytest.raises(SwarmsearchError, match="latency"):
        CommsState(1, 3, 1, 1.0, latency=-1)
    state = CommsState(1, 3, 1, 1.0)
    with pytest.raises(SwarmsearchError, match="known"):
        state.update(np.zeros((1, 3, 2)), np.zeros((1, 3, 2), dtype=bool))


# --------------------------------------------------------------------------- networkx views


def test_comm_graph_matches_networkx_geometric_graph():
    rng = np.random.default_rng(9)
    pos = rng.uniform(0, 5, size=(30, 2))
    g = comm_graph(pos, 1.0)
    ref = nx.random_geometric_graph(30, 1.0, pos={n: tuple(p) for n, p in enumerate(pos)})
    assert sorted(g.nodes) == list(range(30))
    assert {frozenset(e) for e in g.edges} == {frozenset(e) for e in ref.edges}
    assert g.nodes[3]["pos"] == pytest.approx(tuple(pos[3]))


def test_topology_path_of_four():
    m = topology_metrics(4, np.array([0, 1, 2]), np.array([1, 2, 3]))
    assert m["components"] == 1 and m["largest_component"] == 4
    assert m["algebraic_connectivity"] == pytest.approx(2 - 2 * np.cos(np.pi / 4), abs=1e-10)
    assert m["algebraic_connectivity"] == pytest.approx(0.5858, abs=1e-4)


def test_topology_disconnected_and_networkx_agree():
    m = topology_metrics(5, np.array([0, 2]), np.array([1, 3]))
    assert m == {"components": 3, "largest_component": 2, "algebraic_connectivity": 0.0}
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 4, size=(40, 2))
    g = comm_graph(pos, 1.6)
    assert nx.is_connected(g)
    _, i, j = neighbor_pairs(pos[None], 1.6)
    m = topology_metrics(40, i, j)
    assert m["components"] == 1 and m["largest_component"] == 40
    ref = nx.algebraic_connectivity(g, method="lanczos", tol=1e-12)
    assert m["algebraic_connectivity"] == pytest.approx(ref, rel=1e-6)


def test_topology_large_ring_sparse_solver():
    n = 2000  # above the dense limit: sparse shift-invert eigensolver
    i = np.arange(n)
    m = topology_metrics(n, i, (i + 1) % n)
    assert m["components"] == 1
    assert m["algebraic_connectivity"] == pytest.approx(2 - 2 * np.cos(2 * np.pi / n), rel=1e-6)


@pytest.mark.parametrize("n_envs,n_robots,comm_range", [(6, 2, 2.5), (6, 8, 2.5), (5, 32, 2.5), (3, 60, 1.5),
                                                    (2, 300, 0.8)])
def test_components_are_the_bfs_labels(n_envs, n_robots, comm_range):
    rng = np.random.default_rng(n_robots)
    pos = rng.uniform(0, 10, size=(n_envs, n_robots, 2))
    env, i, j = neighbor_pairs(pos, comm_range)
    labels = connected_components(n_envs, n_robots, env, i, j)
    assert labels.dtype == np.int64
    # canonical labels: the same numbers, not only the same partition
    assert np.array_equal(labels, bfs_components(n_envs, n_robots, env, i, j))
    assert 1 < labels.max() + 1 < n_envs * n_robots


def test_components_without_edges_and_of_nobody():
    labels = connected_components(2, 3, [], [], [])
    assert labels.tolist() == [[0, 1, 2], [3, 4, 5]]
    assert connected_components(0, 4, [], [], []).shape == (0, 4)
    with pytest.raises(SwarmsearchError, match="out of range"):
        connected_components(1, 3, [0], [0], [3])


@pytest.mark.parametrize("n_robots", [8, 100])
def test_neighbor_counts_are_the_degrees_of_the_disk_graph(n_robots):
    rng = np.random.default_rng(1)
    pos = rng.uniform(-5, 5, size=(3, n_robots, 2))
    ref = degrees(3, n_robots, *brute_force_pairs(pos, 1.7))
    assert np.array_equal(neighbor_counts(pos, 1.7), ref)
    assert not neighbor_counts(pos, 0.0).any()
    state = CommsState(3, n_robots, 1, comm_range=1.7)
    state.update(pos, np.zeros((3, n_robots, 1), dtype=bool))
    assert np.array_equal(state.neighbor_counts, ref)
    assert state.counts_for(pos) is state.neighbor_counts
    moved = pos + 0.3
    assert np.array_equal(state.counts_for(moved), degrees(3, n_robots, *brute_force_pairs(moved, 1.7)))


def test_cell_list_with_clusters_far_apart_and_negative_cells():
    # clusters around cell index -1 and 0 and a cluster 1e6 ranges away: hash collisions and probing
    rng = np.random.default_rng(3)
    r = 0.5
    parts = [rng.normal(size=(80, 2)) * 0.4 - 0.2, rng.normal(size=(80, 2)) * 0.3 + 1e6 * r,
             rng.uniform(-3, 3, size=(80, 2))]
    pos = np.concatenate(parts)[None].repeat(2, axis=0)
    pos[1] *= -1.0
    assert _same(neighbor_pairs(pos, r), brute_force_pairs(pos, r))


@pytest.mark.parametrize("n_robots,latency,drop", [(8, 0, 0.0), (8, 2, 0.3), (60, 0, 0.5), (60, 3, 0.2), (8, 1, 1.0)])
def test_comms_state_equals_the_plain_reference_step_by_step(n_robots, latency, drop):
    n_envs, k = 3, 4
    rng = np.random.default_rng(n_robots + latency)
    pos = rng.uniform(0, 8, size=(n_envs, n_robots, 2))
    state = CommsState(n_envs, n_robots, k, comm_range=1.5, latency=latency, drop=drop,
                       rng=np.random.default_rng(9))
    ref = ReferenceComms(n_envs, n_robots, 1.5, latency=latency, drop=drop, rng=np.random.default_rng(9))
    known = np.zeros((n_envs, n_robots, k), dtype=bool)
    ref_known = known.copy()
    for step in range(12):
        pos = np.clip(pos + rng.normal(scale=0.5, size=pos.shape), 0, 8)
        finds = rng.random(known.shape) < 0.01
        known = state.update(pos, known | finds)
        ref_known = ref.update(pos, ref_known | finds)
        assert np.array_equal(known, ref_known), step
        assert _same(state.last_pairs, ref.pairs), step
        assert np.array_equal(state.last_labels, ref.labels), step
        assert np.array_equal(state.neighbor_counts, ref.degrees), step
        comps = [len(set(ref.labels[e].tolist())) for e in range(n_envs)]
        assert state.n_components.tolist() == comps
    assert known.any()


def test_update_returns_new_arrays_and_keeps_old_ones():
    pos = _chain()
    state = CommsState(1, 3, 1, comm_range=1.2)
    known = np.zeros((1, 3, 1), dtype=bool)
    known[0, 0, 0] = True
    out = state.update(pos, known)
    pairs, labels = state.last_pairs, state.last_labels
    far = pos * 10.0
    out2 = state.update(far, np.zeros_like(known))
    assert out is not out2 and out[0, :, 0].all() and not out2.any()
    assert list(zip(pairs[1].tolist(), pairs[2].tolist())) == [(0, 1), (1, 2)]
    assert labels.tolist() == [[0, 0, 0]] and state.last_labels.tolist() == [[0, 1, 2]]
    assert len(state.last_pairs[0]) == 0


def test_update_rejects_non_finite_positions():
    state = CommsState(1, 3, 1, comm_range=1.2)
    pos = _chain()
    pos[0, 1, 0] = np.nan
    with pytest.raises(SwarmsearchError, match="NaN"):
        state.update(pos, np.zeros((1, 3, 1), dtype=bool))


@settings(max_examples=40, deadline=None)
@given(m=st.integers(1, 12), f=st.integers(0, 5), seed=st.integers(0, 2**32 - 1), wide=st.booleans())
def test_spread_equals_the_plain_reference(m, f, seed, wide):
    rng = np.random.default_rng(seed)
    known = rng.random((1, m, f)) < 0.3
    labels = rng.integers(-1000, 1000, size=(1, m)) if wide else rng.integers(0, m, size=(1, m))
    assert np.array_equal(spread(known, labels), reference_spread(known, labels))


def test_importing_swarmsearch_compiles_no_radio_kernel():
    import subprocess
    import sys

    code = ("import swarmsearch, swarmsearch.team.radio as r, swarmsearch.targets.discovery as d\n"
            "ks = [r.pairs_kernel, r.radio_kernel, r.spread_kernel, r.components_kernel, r.deliver_kernel,\n"
            "      d._changes_kernel, d._everyone_kernel]\n"
            "print(sum(len(k.signatures) for k in ks))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0"
