import numpy as np
import pytest
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector

from training.render import (
    DEFAULT_HEIGHT,
    DEFAULT_WIDTH,
    THREE_QUARTER,
    MeshRenderer,
    View,
    camera_rays,
    embree_intersector,
    render,
)


def canonical(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    lo, hi = mesh.bounds
    mesh = mesh.copy()
    mesh.apply_translation(-(lo + hi) / 2)
    mesh.apply_scale(1 / np.linalg.norm(hi - lo))
    return mesh


@pytest.fixture(scope="module")
def cube() -> trimesh.Trimesh:
    # a cube reaches the bounding sphere of a canonical mesh: the hardest case for clipping
    return canonical(trimesh.creation.box((1, 1, 1)))


@pytest.fixture(scope="module")
def car() -> trimesh.Trimesh:
    body = trimesh.creation.box((1.6, 0.6, 4.0))
    cabin = trimesh.creation.box((1.4, 0.6, 1.8))
    cabin.apply_translation((0, 0.6, 0.6))
    return canonical(trimesh.util.concatenate([body, cabin]))


def test_uses_embree(cube):
    assert isinstance(embree_intersector(cube), RayMeshIntersector)


def test_image_size_dtype_and_not_blank(cube):
    image, mask = MeshRenderer(cube).render(THREE_QUARTER, return_mask=True)
    assert image.shape == mask.shape == (DEFAULT_HEIGHT, DEFAULT_WIDTH) == (192, 256)
    assert image.dtype == np.uint8 and mask.dtype == bool
    assert 0.1 < mask.mean() < 0.9
    assert image.min() < 200


def test_background_white_and_mask_matches_non_white_pixels(car):
    image, mask = MeshRenderer(car).render(View(azimuth=20, elevation=30), return_mask=True)
    assert np.all(image[~mask] == 255)
    np.testing.assert_array_equal(mask, image < 255)


@pytest.mark.parametrize("azimuth", [0, 45, 90, 135, 180, -120, -35])
@pytest.mark.parametrize("elevation", [-10, 0, 35, 60])
def test_canonical_mesh_is_not_clipped(cube, car, azimuth, elevation):
    renderer_cube, renderer_car = MeshRenderer(cube), MeshRenderer(car)
    view = View(azimuth=azimuth, elevation=elevation)
    for renderer in (renderer_cube, renderer_car):
        mask = renderer.render(view, return_mask=True)[1]
        border = np.concatenate([mask[0], mask[-1], mask[:, 0], mask[:, -1]])
        assert not border.any()
        assert mask.mean() > 0.05


def test_cube_fills_most_of_the_height(cube):
    mask = MeshRenderer(cube).render(View(azimuth=45, elevation=35), return_mask=True)[1]
    rows = np.flatnonzero(mask.any(axis=1))
    assert (rows[-1] - rows[0] + 1) / mask.shape[0] > 0.75


def test_shading_varies_across_faces(cube):
    image, mask = MeshRenderer(cube).render(THREE_QUARTER, return_mask=True)
    levels = np.unique(image[mask])
    assert len(levels) >= 3  # three visible faces, each lit differently
    assert levels.max() - levels.min() > 40


def test_face_square_to_the_camera_gets_the_albedo(cube):
    renderer = MeshRenderer(cube, ambient=0.15, albedo=0.8)
    image, mask = renderer.render(View(azimuth=0, elevation=0), return_mask=True)
    np.testing.assert_allclose(image[mask], 0.8 * 255, atol=1)


def test_two_sided_inverted_faces_render_like_the_original(car):
    inverted = trimesh.Trimesh(car.vertices, car.faces[:, ::-1], process=False)
    for view in (THREE_QUARTER, View(azimuth=160, elevation=-5)):
        a = MeshRenderer(car).render(view)
        b = MeshRenderer(inverted).render(view)
        np.testing.assert_allclose(b.astype(float), a.astype(float), rtol=0, atol=1)


def test_deterministic_and_pure_function_matches_renderer(car):
    view = View(azimuth=-70, elevation=15)
    renderer = MeshRenderer(car)
    first = renderer.render(view)
    renderer.render(View(azimuth=10, elevation=50))
    np.testing.assert_array_equal(renderer.render(view), first)
    image, mask = render(car.vertices, car.faces, view, return_mask=True)
    np.testing.assert_array_equal(image, first)
    np.testing.assert_array_equal(mask, first < 255)


def test_up_is_up_and_front_faces_azimuth_zero():
    # a small block above the origin, on the object's right (+X) and front (-Z)
    block = trimesh.creation.box((0.2, 0.2, 0.2))
    block.apply_translation((0.2, 0.2, -0.2))
    renderer = MeshRenderer(block)

    def centre(view):
        rows, cols = np.nonzero(renderer.render(view, return_mask=True)[1])
        return rows.mean() / renderer.height, cols.mean() / renderer.width

    row, col = centre(View(azimuth=0, elevation=0))
    assert row < 0.5  # +Y is up in the image
    assert col < 0.5  # facing the front, the object's right-hand side is on the viewer's left
    row, col = centre(View(azimuth=90, elevation=0))
    assert col > 0.5  # from the +X side, the front (-Z) is on the right
    row, col = centre(View(azimuth=180, elevation=0))
    assert col > 0.5  # from behind, the object's right is on the right


def test_camera_rays_are_unit_and_centred():
    view = View(azimuth=30, elevation=20)
    rays = camera_rays(view, 4, 2)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(rays.mean(axis=0) / np.linalg.norm(rays.mean(axis=0)),
                               -view.eye() / view.distance, atol=1e-12)


def test_straight_down_view_has_a_basis():
    basis = View(azimuth=0, elevation=90).basis()
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)


def test_supersampling_antialiases_edges(cube):
    view = View(azimuth=30, elevation=25)
    sharp, sharp_mask = MeshRenderer(cube).render(view, return_mask=True)
    smooth, smooth_mask = MeshRenderer(cube, supersample=3).render(view, return_mask=True)
    assert smooth.shape == sharp.shape
    assert np.mean(smooth_mask != sharp_mask) < 0.01
    # edge pixels blend object and background: levels above any object face's
    assert np.any((smooth > sharp[sharp_mask].max()) & (smooth < 255))


def test_render_views_stacks(cube):
    views = [View(azimuth=a) for a in (0, 90, 180)]
    images = MeshRenderer(cube, width=64, height=48).render_views(views)
    assert images.shape == (3, 48, 64) and images.dtype == np.uint8


@pytest.mark.parametrize("kwargs", [{"distance": 0}, {"fov": 0}, {"fov": 180}])
def test_view_rejects_bad_values(kwargs):
    with pytest.raises(ValueError):
        View(**kwargs)


def test_renderer_rejects_empty_mesh():
    with pytest.raises(ValueError):
        MeshRenderer(trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)))
