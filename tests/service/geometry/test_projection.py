"""Projection of kappa onto the synthetic prior: what a wild regressor answer turns into."""
import numpy as np
import pytest

from service.geometry.blend import DEFAULT_DP_SCALE, N_DP, prior_dp_bounds, project_kappa
from service.geometry.reconstruct import reconstruct
from service.inference.model import load_model
from service.inference.sessions import SessionConfig

K = 6
NEIGHBOURS = np.array([1, 4])


def wild_kappa(rng: np.random.Generator) -> np.ndarray:
    """What the regressor answered for a car photo: dP up to 0.36, alphas from -2.5 to 11.4."""
    dP = rng.uniform(-0.36, 0.36, N_DP)
    alphas = rng.uniform(-2.5, 11.4, K)
    return np.concatenate([dP, alphas])


def test_dp_is_clipped_and_alpha_is_on_the_simplex_over_the_node_and_its_neighbours():
    rng = np.random.default_rng(0)
    low, high = np.full(N_DP, -0.02), np.full(N_DP, 0.03)
    for _ in range(50):
        kappa = wild_kappa(rng)
        out = project_kappa(kappa, 2, NEIGHBOURS, low, high)
        assert ((out[:N_DP] >= low) & (out[:N_DP] <= high)).all()
        alphas = out[N_DP:]
        assert (alphas >= 0).all() and alphas.sum() == pytest.approx(1.0)
        assert set(np.flatnonzero(alphas)) <= {2, 1, 4}
        inside = (kappa[:N_DP] >= low) & (kappa[:N_DP] <= high)
        np.testing.assert_array_equal(out[:N_DP][inside], kappa[:N_DP][inside])


def test_a_kappa_the_prior_could_draw_is_left_alone():
    low, high = np.full(N_DP, -0.05), np.full(N_DP, 0.05)
    kappa = np.zeros(N_DP + K)
    kappa[:N_DP] = np.linspace(-0.04, 0.04, N_DP)
    kappa[N_DP + 2], kappa[N_DP + 4] = 0.7, 0.3
    np.testing.assert_allclose(project_kappa(kappa, 2, NEIGHBOURS, low, high), kappa, atol=1e-15)


def test_alphas_that_vanish_on_the_support_fall_back_to_the_node():
    kappa = np.zeros(N_DP + K)
    kappa[N_DP + 0] = 5.0  # all weight on a node that is not a neighbour of 2
    kappa[N_DP + 1] = -1.0
    out = project_kappa(kappa, 2, NEIGHBOURS, np.full(N_DP, -1.0), np.full(N_DP, 1.0))
    np.testing.assert_array_equal(out[N_DP:], np.eye(K)[2])


def test_bounds_from_the_pairwise_dps_hold_zero_and_scale():
    rng = np.random.default_rng(1)
    pairwise = rng.normal(0.0, 0.05, (4, 4, 32, 3)) + 0.2  # all positive: zero must still be inside
    low, high = prior_dp_bounds(pairwise)
    off = pairwise[~np.eye(4, dtype=bool)].reshape(-1, N_DP)
    np.testing.assert_allclose(high, off.max(axis=0) * DEFAULT_DP_SCALE)
    assert (low <= 0).all() and (high >= 0).all()


def test_the_service_reconstruction_of_a_wild_kappa_stays_near_the_template(bundle_cache):
    """Without the projection the mesh leaves the template's box by far; with it, it cannot."""
    model = load_model(bundle_cache("car", "1"), SessionConfig())
    graph = model.graph
    rng = np.random.default_rng(2)
    kappa = np.concatenate([rng.uniform(-0.36, 0.36, N_DP), rng.uniform(-2.5, 11.4, graph.n_nodes)])
    wild = reconstruct(graph, 0, kappa)
    tame = reconstruct(graph, 0, kappa, dp_bounds=model.dp_bounds)
    template = graph.nodes[0].vertices
    reach = np.abs(model.dp_bounds[0]).max() + np.abs(model.dp_bounds[1]).max()
    assert np.abs(wild.ffd - template).max() > 5 * reach
    assert np.abs(tame.ffd - template).max() <= reach + 1e-9  # B rows sum to 1: a vertex moves <= max |dP|
