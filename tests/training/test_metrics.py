import numpy as np
import pytest
import trimesh

from training.evaluation import metrics as M


def box(size, shift=(0.0, 0.0, 0.0)):
    m = trimesh.creation.box([size] * 3)
    m.apply_translation(shift)
    return m.vertices, m.faces


def test_a_mesh_against_itself():
    s = trimesh.creation.icosphere(3, radius=0.4)
    assert M.mesh_dist3d(s.vertices, s.faces, s.vertices, s.faces) == pytest.approx(0, abs=1e-9)
    assert M.mesh_iou(s.vertices, s.faces, s.vertices, s.faces) == 1.0


def test_a_closed_sphere_is_filled():
    s = trimesh.creation.icosphere(4, radius=0.4)
    solid = M.occupancy(s.vertices, s.faces)
    volume = 4 / 3 * np.pi * 0.4**3 * 32**3  # cells inside the sphere
    assert solid.shape == (32, 32, 32) and solid.sum() > volume
    assert solid.sum() > 2 * M.surface_voxels(s.vertices, s.faces).sum()
    assert solid[16, 16, 16] and not solid[0, 0, 0]


def test_concentric_spheres_distance_is_twice_the_gap():
    a, b = trimesh.creation.icosphere(4, radius=0.4), trimesh.creation.icosphere(4, radius=0.45)
    np.testing.assert_allclose(M.mesh_dist3d(a.vertices, a.faces, b.vertices, b.faces), 0.1, atol=2e-3)


def test_shifted_cube_has_the_known_iou():
    # side 0.52: cells 7..24 along each axis (18); shifted by 4 cells: 11..28; overlap 14 of 22
    assert M.mesh_iou(*box(0.52), *box(0.52, (0.125, 0, 0))) == pytest.approx(14 / 22)


def test_open_mesh_does_not_crash():
    v, f = box(0.52)
    open_box = (v, f[2:])  # one side missing
    value = M.mesh_iou(*open_box, v, f)
    assert 0 < value < 1
    assert np.isfinite(M.mesh_dist3d(*open_box, v, f))
    triangle = (np.array([[0.0, 0, 0], [0.3, 0, 0], [0, 0.3, 0]]), np.array([[0, 1, 2]]))
    assert 0 < M.mesh_iou(*triangle, v, f) < 1
    outside = (v + 5.0, f)  # nothing on the grid
    assert M.mesh_iou(*outside, v, f) == 0.0
    assert M.iou(np.zeros((2, 2, 2), bool), np.zeros((2, 2, 2), bool)) == 1.0


def test_degenerate_mesh_samples_its_vertices():
    v = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]])
    pts = M.sample_surface(v, np.array([[0, 1, 2]]), 50)
    assert pts.shape == (50, 3) and np.isin(pts[:, 0], v[:, 0]).all()


def test_prepared_target_gives_the_same_numbers():
    a, b = trimesh.creation.icosphere(3, radius=0.4), trimesh.creation.box([0.6] * 3)
    target = M.prepare_target(b.vertices, b.faces, n_points=4000, rng=np.random.default_rng(1))
    d, i = M.compare(a.vertices, a.faces, target, rng=np.random.default_rng(2))
    assert i == pytest.approx(M.mesh_iou(a.vertices, a.faces, b.vertices, b.faces))
    assert d == pytest.approx(M.mesh_dist3d(a.vertices, a.faces, b.vertices, b.faces), rel=0.05)


def test_classification_metrics():
    m = M.classification_metrics(np.array([0, 1, 2, 2]), np.array([0, 1, 1, 2]))
    assert m["accuracy"] == 0.75
    assert m["precision"] == pytest.approx((1 + 0.5 + 1) / 3) and m["recall"] == pytest.approx((1 + 1 + 0.5) / 3)
    with pytest.raises(ValueError):
        M.classification_metrics(np.array([0]), np.array([0, 1]))
