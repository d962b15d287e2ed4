import numpy as np
import point_cloud_utils as pcu
import pytest
import trimesh

from service.geometry.frame import to_canonical
from service.geometry.graph import load_graph, save_graph
from service.geometry.reconstruct import reconstruct
from training.graph import fit
from training.graph.build import GraphSettings, InputMesh, build_graph, select_edges

FAST = GraphSettings(fit=fit.FitSettings(iterations=8, n_source_samples=800, n_target_samples=800, n_eval=800),
                     min_degree=1, max_degree=3)


def family(k: int) -> list[InputMesh]:
    """k mirror-symmetric shapes of a few hundred vertices: boxes, spheres and capsules of varied proportions."""
    rng = np.random.default_rng(7)
    out = []
    for i in range(k):
        base = [trimesh.creation.icosphere(2), trimesh.creation.box().subdivide().subdivide(),
                trimesh.creation.capsule(1.0, 0.4, count=[12, 12])][i % 3]
        v = to_canonical(base.vertices * rng.uniform(0.5, 1.5, 3))
        out.append(InputMesh(f"m{i}", v, np.asarray(base.faces)))
    return out


@pytest.fixture(scope="module")
def graph():
    return build_graph("test", family(5), FAST, workers=1)


def test_fit_brings_a_box_onto_a_sphere():
    s = fit.FitSettings(iterations=15, n_source_samples=1500, n_target_samples=1500, n_eval=1500)
    box = trimesh.creation.box().subdivide().subdivide()
    ball = trimesh.creation.icosphere(3)
    src = fit.prepare(to_canonical(box.vertices), box.faces, s)
    dst = fit.prepare(to_canonical(ball.vertices), ball.faces, s)
    rng = np.random.default_rng(0)
    before = fit.surface_distance(src.vertices, src.faces, dst, rng, 1500)
    dP = fit.fit_pair(src, dst, s)
    after = fit.surface_distance(fit.deformed_vertices(src, dP), src.faces, dst, rng, 1500)
    assert after < 0.5 * before
    # the fitted shape stays mirror-symmetric
    moved = fit.deformed_vertices(src, dP)
    d, _ = __import__("scipy.spatial", fromlist=["cKDTree"]).cKDTree(moved).query(moved * [-1, 1, 1])
    assert d.max() < 1e-9


def test_graph_arrays_and_edges(graph):
    K = 5
    assert graph.n_nodes == K and graph.pairwise_dp.shape == (K, K, 32, 3)
    off = ~np.eye(K, dtype=bool)
    assert (graph.pairwise_error[off] > 0).all()
    assert graph.pairwise_error[off].mean() < graph.pairwise_error_initial[off].mean()
    for c, nb in enumerate(graph.neighbors):
        assert 1 <= len(nb) <= 3 and c not in nb
        # best fit first
        assert list(graph.pairwise_error[c, nb]) == sorted(graph.pairwise_error[c, nb])


def test_correspondences_lie_on_the_neighbour_surface_in_node_order(graph):
    for c, nb in enumerate(graph.neighbors):
        for k, i in enumerate(nb):
            Vci = graph.correspondences[c][k]
            assert Vci.shape == graph.nodes[c].vertices.shape
            target = graph.nodes[i]
            d, _, _ = pcu.closest_points_on_mesh(Vci, target.vertices, target.faces)
            assert np.median(d) < 2e-3  # on the surface up to the symmetrisation
            # symmetric, since node c is: the vertex mirror map carries V_c^i onto its mirror image
            mirror = fit.vertex_mirror_map(graph.nodes[c].vertices)
            assert mirror is not None
            np.testing.assert_allclose(Vci[mirror] * [-1, 1, 1], Vci, atol=1e-9)


def test_saved_graph_reconstructs_like_the_built_one(graph, tmp_path):
    loaded = load_graph(save_graph(graph, tmp_path / "graph.npz"))
    c = 2
    alphas = np.zeros(graph.n_nodes)
    alphas[c] = 0.6
    alphas[graph.neighbors[c]] = 0.4 / len(graph.neighbors[c])
    kappa = np.concatenate([graph.pairwise_dp[c, graph.neighbors[c][0]].ravel(), alphas])
    a = reconstruct(graph, c, kappa).final
    b = reconstruct(loaded, c, kappa).final
    np.testing.assert_allclose(b, a, atol=1e-5)


def test_edge_rule_is_relative_and_keeps_a_minimum_degree():
    err = np.array([[0, 1, 5, 9], [1, 0, 9, 9], [5, 9, 0, 8], [9, 9, 8, 0]], float)
    nb, t = select_edges(err, GraphSettings(edge_quantile=0.25, min_degree=1, max_degree=2))
    assert t == pytest.approx(np.quantile(err[~np.eye(4, dtype=bool)], 0.25))
    assert [list(n) for n in nb] == [[1, 2], [0], [0], [2]]
    # scaling all errors changes nothing: the threshold is relative
    nb2, _ = select_edges(err * 100, GraphSettings(edge_quantile=0.25, min_degree=1, max_degree=2))
    assert [list(n) for n in nb2] == [list(n) for n in nb]


def test_parallel_build_equals_serial():
    meshes = family(3)
    a = build_graph("t", meshes, FAST, workers=1)
    b = build_graph("t", meshes, FAST, workers=2)
    np.testing.assert_allclose(b.pairwise_dp, a.pairwise_dp, atol=1e-12)
    np.testing.assert_allclose(b.pairwise_error, a.pairwise_error, atol=1e-12)
