import numpy as np
import pytest

from service.geometry.graph import GraphError, load_graph, save_graph

from .test_blend import random_graph


def test_graph_round_trip(tmp_path):
    g = random_graph(K=4)
    g.build_info = {"seed": 3}
    path = save_graph(g, tmp_path / "graph.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["graph.npz"]  # no temporary left behind
    with np.load(path, allow_pickle=False) as z:
        assert z["vertices"].dtype == np.float32 and z["lattice"].dtype == np.float64
    h = load_graph(path)
    assert h.category == "test" and h.n_nodes == 4 and h.build_info == {"seed": 3}
    for a, b in zip(g.nodes, h.nodes, strict=True):
        np.testing.assert_allclose(b.vertices, a.vertices, atol=1e-7)
        np.testing.assert_array_equal(b.faces, a.faces)
        np.testing.assert_array_equal(b.lattice, a.lattice)
    for a, b in zip(g.neighbors, h.neighbors, strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(g.correspondences, h.correspondences, strict=True):
        np.testing.assert_allclose(b, a, atol=1e-6)


def test_bernstein_of_a_loaded_node_reproduces_it(tmp_path):
    h = load_graph(save_graph(random_graph(K=3), tmp_path / "graph.npz"))
    for c, node in enumerate(h.nodes):
        np.testing.assert_allclose(h.bernstein(c) @ node.lattice, node.vertices, atol=1e-9)


def test_load_refuses_foreign_and_incomplete_files(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(GraphError, match="bad.npz"):
        load_graph(bad)
    partial = tmp_path / "partial.npz"
    np.savez(partial, names=np.array(["a"]))
    with pytest.raises(GraphError, match="lacks"):
        load_graph(partial)


def test_saved_graph_is_readable_by_others(tmp_path):
    path = save_graph(random_graph(K=2), tmp_path / "graph.npz")
    assert path.stat().st_mode & 0o044 == 0o044
