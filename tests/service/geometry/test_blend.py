import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.geometry import blend, ffd
from service.geometry.graph import CategoryGraph, Node
from service.geometry.reconstruct import reconstruct


def random_graph(K=5, n=60, seed=0) -> CategoryGraph:
    rng = np.random.default_rng(seed)
    nodes, neighbors, corr = [], [], []
    for c in range(K):
        half = rng.uniform(-0.5, 0.5, (n // 2, 3))
        v = np.concatenate([half, half * [-1, 1, 1]])
        lo, hi = ffd.lattice_box(v)
        nodes.append(Node(f"m{c}", v, rng.integers(0, n, (n, 3)), ffd.control_points(lo, hi)))
        nb = np.array([i for i in range(K) if i != c][: 1 + c % 3])
        neighbors.append(nb)
        corr.append(v[None] + rng.normal(0, 0.05, (len(nb), n, 3)))
    return CategoryGraph("test", nodes, neighbors, corr, np.zeros((K, K, 32, 3)), np.zeros((K, K)))


def test_kappa_round_trip():
    rng = np.random.default_rng(1)
    dP, alphas = rng.normal(size=(32, 3)), rng.normal(size=7)
    kappa = blend.pack_kappa(dP, alphas)
    assert kappa.shape == (103,)
    np.testing.assert_allclose(kappa[:3], dP[0])  # row-major
    dP2, a2 = blend.unpack_kappa(kappa, 7)
    np.testing.assert_array_equal(dP2, dP)
    np.testing.assert_array_equal(a2, alphas)
    with pytest.raises(ValueError, match="96 \\+ K"):
        blend.unpack_kappa(kappa, 8)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 4), st.integers(0, 2**32 - 1))
def test_one_hot_alpha_gives_the_ffd(node, seed):
    g = random_graph()
    rng = np.random.default_rng(seed)
    dP = rng.uniform(-0.2, 0.2, (32, 3))
    alphas = np.zeros(g.n_nodes)
    alphas[node] = 1.0
    r = reconstruct(g, node, blend.pack_kappa(dP, alphas))
    n = g.nodes[node]
    expected = ffd.bernstein_matrix(n.vertices, n.lattice) @ (n.lattice + ffd.expand_symmetric(dP))
    np.testing.assert_allclose(r.ffd, expected, atol=1e-12)
    np.testing.assert_allclose(r.final, r.ffd, atol=1e-12)
    np.testing.assert_array_equal(r.faces, n.faces)


def test_blend_formula_with_neighbours():
    g = random_graph()
    node = 2
    nb = g.neighbors[node]
    alphas = np.zeros(g.n_nodes)
    alphas[node], alphas[nb] = 0.5, 0.5 / len(nb)
    dP = np.full((32, 3), 0.01)
    r = reconstruct(g, node, blend.pack_kappa(dP, alphas))
    V = g.nodes[node].vertices
    disp = r.ffd - V  # B Phi dP
    expected = 0.5 * r.ffd + sum(0.5 / len(nb) * (g.correspondences[node][k] + disp) for k in range(len(nb)))
    np.testing.assert_allclose(r.final, expected, atol=1e-12)


def test_alphas_are_normalised_and_masked_to_the_subgraph():
    g = random_graph()
    node = 1
    rng = np.random.default_rng(3)
    alphas = np.zeros(g.n_nodes)
    alphas[node] = 0.7
    alphas[g.neighbors[node]] = rng.uniform(0.1, 0.3, len(g.neighbors[node]))
    base = reconstruct(g, node, blend.pack_kappa(np.zeros((32, 3)), alphas)).final
    scaled = reconstruct(g, node, blend.pack_kappa(np.zeros((32, 3)), 3 * alphas)).final
    np.testing.assert_allclose(scaled, base, atol=1e-12)
    outside = [i for i in range(g.n_nodes) if i != node and i not in g.neighbors[node]]
    noisy = alphas.copy()
    noisy[outside] = 5.0
    np.testing.assert_allclose(reconstruct(g, node, blend.pack_kappa(np.zeros((32, 3)), noisy)).final, base,
                               atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 4), st.integers(0, 2**32 - 1))
def test_mixed_sign_alphas_blend_convexly(node, seed):
    # a regressed alpha vector can be small and mixed in sign; dividing by its sum would
    # extrapolate. The blend clips at 0, so every vertex stays in the hull of its correspondences.
    g = random_graph()
    rng = np.random.default_rng(seed)
    nb = g.neighbors[node]
    alphas = np.zeros(g.n_nodes)
    alphas[node] = rng.uniform(-0.05, 0.05)
    alphas[nb] = rng.uniform(-0.05, 0.05, len(nb))
    r = reconstruct(g, node, blend.pack_kappa(np.zeros((32, 3)), alphas))
    a_c, w = blend.blend_weights(alphas, node, nb)
    assert a_c >= 0 and np.all(w >= 0) and np.isclose(a_c + w.sum(), 1.0)
    clipped = np.clip(alphas, 0, None)
    if clipped[node] + clipped[nb].sum() < blend.MIN_ALPHA_SUM:
        np.testing.assert_allclose(r.final, g.nodes[node].vertices, atol=1e-12)
        return
    candidates = np.concatenate([g.nodes[node].vertices[None], g.correspondences[node]])  # (k + 1, n, 3)
    assert np.all(r.final >= candidates.min(axis=0) - 1e-12)
    assert np.all(r.final <= candidates.max(axis=0) + 1e-12)
    np.testing.assert_allclose(r.final, np.tensordot(np.concatenate([[a_c], w]), candidates, axes=1), atol=1e-12)


def test_negative_alphas_are_clipped_before_normalising():
    g = random_graph()
    node = 3
    nb = g.neighbors[node]
    alphas = np.zeros(g.n_nodes)
    alphas[node], alphas[nb[0]] = 0.02, -0.015  # sum 0.005: plain normalising would give a_c = 4
    a_c, w = blend.blend_weights(alphas, node, nb)
    assert a_c == 1.0 and np.all(w == 0)


def test_near_zero_alpha_sum_falls_back_to_the_ffd():
    g = random_graph()
    r = reconstruct(g, 0, np.zeros(96 + g.n_nodes))
    np.testing.assert_allclose(r.final, g.nodes[0].vertices, atol=1e-9)
    assert r.node_weight == 1.0


def test_bad_node_index_is_refused():
    g = random_graph()
    from service.geometry.graph import GraphError

    with pytest.raises(GraphError):
        reconstruct(g, g.n_nodes, np.zeros(96 + g.n_nodes))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 4), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_the_blend_gain_moves_linearly_from_the_ffd_to_the_full_blend(node, gain, seed):
    g = random_graph()
    rng = np.random.default_rng(seed)
    alphas = rng.uniform(0, 1, g.n_nodes)
    kappa = blend.pack_kappa(rng.uniform(-0.1, 0.1, (32, 3)), alphas)
    full = reconstruct(g, node, kappa)
    part = reconstruct(g, node, kappa, gain)
    np.testing.assert_allclose(part.final, full.ffd + gain * (full.final - full.ffd), atol=1e-12)
    assert np.isclose(part.node_weight + part.weights.sum(), 1.0) and np.all(part.weights >= 0)
    np.testing.assert_allclose(reconstruct(g, node, kappa, 0.0).final, full.ffd, atol=1e-12)


def test_a_blend_gain_outside_0_1_is_refused():
    g = random_graph()
    with pytest.raises(ValueError, match="gain"):
        reconstruct(g, 0, np.zeros(96 + g.n_nodes), 1.5)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 4), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_the_node_shrink_moves_kappa_towards_the_bare_node(node, shrink, seed):
    g = random_graph()
    rng = np.random.default_rng(seed)
    kappa = blend.pack_kappa(rng.uniform(-0.1, 0.1, (32, 3)), rng.uniform(0, 1, g.n_nodes))
    shrunk = blend.shrink_kappa(kappa, node, shrink)
    dP, alphas = blend.unpack_kappa(shrunk, g.n_nodes)
    np.testing.assert_allclose(dP, shrink * kappa[:96].reshape(32, 3), atol=1e-15)
    bare = np.eye(g.n_nodes)[node]
    np.testing.assert_allclose(alphas, bare + shrink * (kappa[96:] - bare), atol=1e-15)
    part = reconstruct(g, node, kappa, 0.5, shrink)
    np.testing.assert_allclose(part.final, reconstruct(g, node, shrunk, 0.5).final, atol=1e-12)


def test_node_shrink_0_gives_the_template_and_1_the_kappa_as_given():
    g = random_graph()
    rng = np.random.default_rng(3)
    kappa = blend.pack_kappa(rng.uniform(-0.1, 0.1, (32, 3)), rng.uniform(0, 1, g.n_nodes))
    bare = reconstruct(g, 2, kappa, 1.0, 0.0)
    np.testing.assert_allclose(bare.final, g.nodes[2].vertices, atol=1e-12)
    np.testing.assert_allclose(bare.ffd, g.nodes[2].vertices, atol=1e-12)
    np.testing.assert_array_equal(reconstruct(g, 2, kappa, 1.0, 1.0).final, reconstruct(g, 2, kappa).final)
    with pytest.raises(ValueError, match="shrink"):
        reconstruct(g, 0, kappa, 1.0, -0.1)
    with pytest.raises(ValueError, match="96"):
        reconstruct(g, 0, np.zeros(5), 1.0, 0.5)
