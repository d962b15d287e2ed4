from dataclasses import replace

import numpy as np
import pytest

from service.geometry.graph import CategoryGraph, Node, load_graph
from service.geometry.reconstruct import reconstruct
from service.geometry.surface import sample_points
from training.data import sampler

# draws wild enough that many end nearer to another node than to their own
WILD = replace(sampler.SamplerSettings(), dp_scale=1.0, node_concentration=1.0, p_neighbour=1.0)


@pytest.fixture(scope="module")
def graph(graph_path):
    return load_graph(graph_path)


@pytest.fixture(scope="module")
def distances(graph):
    return sampler.NodeDistances(graph)


def test_is_nearest():
    d = np.array([0.5, 0.2, 0.21])
    assert sampler.is_nearest(d, 1, 1.0) and not sampler.is_nearest(d, 1, 0.9)
    assert not sampler.is_nearest(d, 0, 1.0)
    assert sampler.is_nearest(np.array([0.3]), 0, 0.9)


def test_every_bare_node_is_nearest_to_itself(graph, distances):
    rng = np.random.default_rng(0)
    for j, node in enumerate(graph.nodes):
        d = distances(node.vertices, node.faces, rng)
        assert d.shape == (graph.n_nodes,) and np.argmin(d) == j
        assert sampler.is_nearest(d, j, 0.9)


def test_labelled_samples_are_nearest_to_their_node(graph, distances):
    prior = sampler.fit_displacement_prior(graph, WILD)
    raw_wrong = 0
    for sid in range(40):
        node, kappa = sampler.sample_parameters(graph, prior, WILD, sampler.sample_rng(1, sid))
        rec = reconstruct(graph, node, kappa)
        raw_wrong += not sampler.is_nearest(distances(rec.final, rec.faces, np.random.default_rng(sid)), node, 1.0)
        first = node
        node, kappa, rec = sampler.sample_labelled(graph, prior, WILD, sampler.sample_rng(1, sid), distances)
        assert node == first  # redraws keep c, so labels stay uniform over the nodes
        np.testing.assert_allclose(rec.final, reconstruct(graph, node, kappa).final)
        assert kappa[96:].sum() == pytest.approx(1.0) and kappa[96 + node] > 0
        # checked again on other surface samples, without the margin
        assert sampler.is_nearest(distances(rec.final, rec.faces, np.random.default_rng(100 + sid)), node, 1.0)
    assert raw_wrong > 0  # the check had something to do


def test_the_early_exit_decides_as_the_full_distances_do(graph, distances):
    # the same points drawn, the same decision, the generator left in the same state; WILD
    # draws and two margins give both answers
    prior = sampler.fit_displacement_prior(graph, WILD)
    answers = set()
    for sid in range(30):
        node, kappa = sampler.sample_parameters(graph, prior, WILD, sampler.sample_rng(4, sid))
        rec = reconstruct(graph, node, kappa)
        for margin in (0.6, 0.9, 1.0):
            a, b = np.random.default_rng(sid), np.random.default_rng(sid)
            full = sampler.is_nearest(distances(rec.final, rec.faces, a), node, margin)
            assert distances.is_nearest(rec.final, rec.faces, node, margin, b) == full
            assert a.random() == b.random()
            answers.add(full)
    assert answers == {True, False}
    for i, order in enumerate(distances.order):  # every other node, once
        assert sorted(order) == [j for j in range(graph.n_nodes) if j != i]


def test_the_lower_bounds_are_below_the_distances(graph, distances):
    def bound_and_exact(node, vertices, faces, sid):
        p = sample_points(vertices, faces, distances.points, np.random.default_rng(sid))
        to_c, nearest = distances.trees[node].query(p)
        bound = np.clip(distances.dense_to_node[node][nearest] - to_c[:, None], 0, None).mean(axis=0)
        return bound, np.array([t.query(p)[0].mean() for t in distances.trees])

    prior = sampler.fit_displacement_prior(graph, WILD)
    for sid in range(10):  # wild draws, far from their node: loose bounds, never above
        node, kappa = sampler.sample_parameters(graph, prior, WILD, sampler.sample_rng(5, sid))
        rec = reconstruct(graph, node, kappa)
        bound, exact = bound_and_exact(node, rec.final, rec.faces, sid)
        assert np.all(bound <= exact + 1e-9) and bound[node] == 0
    for j, n in enumerate(graph.nodes):  # a bare node: tight bounds on the others
        bound, exact = bound_and_exact(j, n.vertices, n.faces, j)
        others = np.arange(graph.n_nodes) != j
        assert np.all(bound <= exact + 1e-9) and np.all(bound[others] > 0.5 * exact[others])


def test_without_nearest_labels_the_first_draw_is_kept(graph, distances):
    off = replace(WILD, nearest_labels=False)
    prior = sampler.fit_displacement_prior(graph, off)
    for sid in range(5):
        node, kappa = sampler.sample_parameters(graph, prior, off, sampler.sample_rng(2, sid))
        node2, kappa2, _ = sampler.sample_labelled(graph, prior, off, sampler.sample_rng(2, sid), distances)
        assert node == node2 and np.array_equal(kappa, kappa2)
    assert "nearest" not in sampler.describe(off)["kind"] and "nearest" in sampler.describe(WILD)["kind"]


def test_two_identical_nodes_end_in_the_bare_node(graph):
    """No draw can be nearer to one twin than to the other by the margin: shrinking must stop."""
    a = graph.nodes[0]
    twin = Node(name="twin", vertices=a.vertices.copy(), faces=a.faces, lattice=a.lattice)
    n = len(a.vertices)
    same = CategoryGraph(category=graph.category, nodes=[a, twin], neighbors=[np.array([1]), np.array([0])],
                         correspondences=[a.vertices.reshape(1, n, 3).copy(), a.vertices.reshape(1, n, 3).copy()],
                         pairwise_dp=np.zeros((2, 2, 32, 3)), pairwise_error=np.zeros((2, 2)))
    prior = sampler.DisplacementPrior(np.ones(1), np.zeros((1, 96)), 0.05 * np.eye(96)[None], -np.ones(96),
                                      np.ones(96))
    settings = replace(WILD, label_margin=0.5)
    for sid in range(3):
        node, kappa, rec = sampler.sample_labelled(same, prior, settings, sampler.sample_rng(3, sid),
                                                   sampler.NodeDistances(same))
        bare = np.zeros(98)
        bare[96 + node] = 1.0
        np.testing.assert_array_equal(kappa, bare)
        np.testing.assert_allclose(rec.final, same.nodes[node].vertices, atol=1e-12)
