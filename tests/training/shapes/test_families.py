"""The built-in CAD families: counts, determinism, symmetry, closedness, budgets, variety."""
import itertools

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from training.shapes import CATEGORIES, DEFAULT_COUNTS, category_module, generate, write_shapes
from training.shapes.sheet import contact_sheet

MIN_VERTICES, MAX_VERTICES = 500, 8000
DISTINCT = 0.01  # symmetric chamfer distance (diagonal-1 frame) between any two models


@pytest.fixture(scope="module", params=CATEGORIES)
def family(request):
    return request.param, list(generate(request.param))


def surface_points(mesh, n=1500):
    pts, _ = trimesh.sample.sample_surface_even(mesh, n, seed=0)
    return np.asarray(pts)


def test_counts_names_and_variants(family):
    category, shapes = family
    assert len(shapes) == DEFAULT_COUNTS[category]
    assert DEFAULT_COUNTS["bicycle"] == 21 and DEFAULT_COUNTS["motorbike"] == 27
    assert len({s.name for s in shapes}) == len(shapes)
    variants = set(category_module(category).VARIANTS)
    assert len(variants) >= 4 and {s.variant for s in shapes} == variants


def test_canonical_frame_and_symmetry(family):
    _, shapes = family
    for s in shapes:
        lo, hi = s.mesh.bounds
        np.testing.assert_allclose((lo + hi) / 2, 0, atol=1e-9)
        assert np.linalg.norm(hi - lo) == pytest.approx(1.0, abs=1e-9)
        # every mirrored vertex lies on the surface
        _, d, _ = trimesh.proximity.closest_point(s.mesh, s.mesh.vertices * [-1, 1, 1])
        assert d.max() < 1e-4, s.name


def test_closed_oriented_and_within_budget(family):
    _, shapes = family
    for s in shapes:
        m = s.mesh
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0, s.name
        assert MIN_VERTICES <= len(m.vertices) <= MAX_VERTICES, (s.name, len(m.vertices))
        assert (m.area_faces > 1e-12).all(), s.name


def test_models_differ(family):
    _, shapes = family
    pts = [surface_points(s.mesh) for s in shapes]
    trees = [cKDTree(p) for p in pts]
    for i, j in itertools.combinations(range(len(shapes)), 2):
        d = trees[j].query(pts[i])[0].mean() + trees[i].query(pts[j])[0].mean()
        assert d > DISTINCT, (shapes[i].name, shapes[j].name, d)


@pytest.mark.parametrize("category", CATEGORIES)
def test_same_seed_same_bytes(category, tmp_path):
    a = write_shapes(category, tmp_path / "a", count=3, seed=11)
    b = write_shapes(category, tmp_path / "b", count=3, seed=11)
    c = write_shapes(category, tmp_path / "c", count=3, seed=12)
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]
    assert [p.read_bytes() for p in a] != [p.read_bytes() for p in c]
    # a model does not depend on how many were asked for
    assert a[0].read_bytes() == write_shapes(category, tmp_path / "d", count=1, seed=11)[0].read_bytes()


def test_contact_sheet_of_a_family(family, tmp_path):
    category, shapes = family
    path = contact_sheet([(s.name, s.mesh) for s in shapes], tmp_path / f"{category}.png", supersample=1)
    from PIL import Image

    with Image.open(path) as im:
        a = np.asarray(im)
    assert a.shape[1] == 6 * 256 and (a < 200).mean() > 0.02
