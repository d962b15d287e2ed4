"""Photo-like renders: deterministic by seed, the visible mask is the truth, colour and background
vary, and the writer sends them through the service's cut-out and preprocessing."""
from dataclasses import replace

import cv2
import numpy as np
import pytest
import trimesh

from training.data.dataset import load_dataset
from training.data.photo import DEFAULT_PHOTO, PhotoSettings, region_of_faces, render_photo
from training.data.write import DatasetError, DataSettings, jittered_box, write_dataset
from training.render import MeshRenderer, View

VIEW = View(azimuth=35.0, elevation=20.0)
QUIET = PhotoSettings(roll=0.0, fov=(30.0, 30.0), truncate=0.0, occlude=0.0, blur=(0.0, 0.0), noise=(0.0, 0.0),
                      jpeg=(95, 95), floor=0.0)


@pytest.fixture(scope="module")
def mesh():
    return trimesh.creation.capsule(0.6, 0.25, count=[16, 16])


def test_the_same_generator_draws_the_same_photo(mesh):
    a, ma = render_photo(mesh, VIEW, np.random.default_rng(1), width=128, height=96)
    b, mb = render_photo(mesh, VIEW, np.random.default_rng(1), width=128, height=96)
    c, _ = render_photo(mesh, VIEW, np.random.default_rng(2), width=128, height=96)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ma, mb)
    assert a.shape == (96, 128, 3) and a.dtype == np.uint8 and np.abs(a.astype(int) - c).mean() > 10


def test_without_camera_changes_the_mask_is_the_clean_render_s(mesh):
    _, clean = MeshRenderer(mesh, width=128, height=96).render(VIEW, return_mask=True)
    _, mask = render_photo(mesh, VIEW, np.random.default_rng(3), width=128, height=96, settings=QUIET)
    np.testing.assert_array_equal(mask, clean)


def test_backgrounds_and_objects_are_in_colour_and_not_white(mesh):
    rgb, mask = render_photo(mesh, VIEW, np.random.default_rng(4), width=128, height=96, settings=QUIET)
    assert (rgb[~mask] < 250).any(axis=1).mean() > 0.9  # not the renders' white
    spread = [rgb[mask].astype(int).std(axis=0).mean() for rgb, mask in
              (render_photo(mesh, VIEW, np.random.default_rng(s), width=128, height=96) for s in range(8))]
    assert np.median(spread) > 3  # shading, texture and highlights vary over the object


def test_a_floor_lies_under_the_object_and_takes_its_shadows():
    box = trimesh.creation.box((0.8, 0.3, 0.5))
    view = View(azimuth=30.0, elevation=25.0)
    _, clean = MeshRenderer(box, width=128, height=96).render(view, return_mask=True)
    lit = replace(QUIET, floor=1.0, shadow=0.0, floor_shadow=(0.8, 0.8), lights=(1, 1), gamma=(1.0, 1.0),
                  contrast=(1.0, 1.0))
    rgb, mask = render_photo(box, view, np.random.default_rng(7), width=128, height=96, settings=lit)
    np.testing.assert_array_equal(mask, clean)  # the floor is scene, not object
    bare, _ = render_photo(box, view, np.random.default_rng(7), width=128, height=96,
                           settings=replace(lit, floor_shadow=(0.0, 0.0)))
    ring = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool) & ~mask
    ring[: int(np.flatnonzero(mask.any(axis=1)).mean())] = False  # the floor round the object's lower half
    darker = rgb.astype(int).sum(axis=2) < 0.9 * bare.astype(int).sum(axis=2)
    assert ring.sum() > 20 and darker[ring].mean() > 0.5  # the contact shadow darkens the floor by the object
    assert not darker[:10].any()  # the top of the frame is background, above the horizon


def test_colour_regions_are_mirror_symmetric(mesh):
    box = trimesh.creation.box((0.8, 0.4, 0.3)).subdivide().subdivide()
    mirror = trimesh.Trimesh(box.vertices * [-1, 1, 1], box.faces, process=False)  # face i mirrors face i
    regions = region_of_faces(box, np.random.default_rng(5), 4)
    np.testing.assert_array_equal(regions, region_of_faces(mirror, np.random.default_rng(5), 4))
    assert len(set(regions)) > 1


def test_truncation_and_occluders_cut_the_visible_mask(mesh):
    _, full = MeshRenderer(mesh, width=128, height=96).render(VIEW, return_mask=True)
    settings = replace(QUIET, truncate=1.0, occlude=1.0)
    smaller = [render_photo(mesh, VIEW, np.random.default_rng(s), width=128, height=96, settings=settings)[1].sum()
               for s in range(5)]
    assert all(n < full.sum() for n in smaller)


def test_the_writer_cuts_photo_like_samples_out_like_the_service(graph_path, tmp_path):
    small = DataSettings(count=6, seed=5, shard_size=6)
    write_dataset(graph_path, tmp_path / "clean", small, workers=1)
    write_dataset(graph_path, tmp_path / "photo", replace(small, photo=1.0), workers=1)
    clean, photo = load_dataset(tmp_path / "clean"), load_dataset(tmp_path / "photo")
    assert clean.background.sum() == 0 and set(photo.background) <= {3, 4}
    np.testing.assert_array_equal(photo.kappa, clean.kappa)  # the same shapes, other pictures
    assert not np.array_equal(photo.images, clean.images)
    for img in photo.images:  # what reaches the networks is a cut-out on white, as in the service
        assert (img[0] == 255).mean() > 0.5 and (img < 250).mean() > 0.02


def test_default_settings_are_recorded_ranges():
    assert DEFAULT_PHOTO.fov[0] < DEFAULT_PHOTO.fov[1] and 0 <= DEFAULT_PHOTO.truncate <= 1


def test_a_client_like_box_is_the_visible_object_s_box_moved_by_its_jitter():
    visible = np.zeros((60, 80), bool)
    visible[10:30, 20:60] = True  # the box (20, 10, 60, 30): 40 x 20
    assert jittered_box(visible, 0.0, np.random.default_rng(0)) == (20, 10, 60, 30)
    boxes = np.array([jittered_box(visible, 0.2, np.random.default_rng(s)) for s in range(200)])
    # each side moves out by up to 0.2 of the box's size, in by up to 0.1
    assert boxes[:, 0].min() >= 20 - 8 and boxes[:, 0].max() <= 20 + 4
    assert boxes[:, 3].min() >= 30 - 2 and boxes[:, 3].max() <= 30 + 4
    assert len({tuple(b) for b in boxes}) > 50 and (boxes[:, 0] < 20).mean() > 0.5  # mostly loose
    edge = np.zeros((60, 80), bool)
    edge[0:60, 0:80] = True  # a truncated object: the box stays inside the picture
    x0, y0, x1, y1 = jittered_box(edge, 0.5, np.random.default_rng(1))
    assert 0 <= x0 < x1 <= 80 and 0 <= y0 < y1 <= 60
    assert jittered_box(np.zeros((60, 80), bool), 0.2, np.random.default_rng(0)) is None


def test_photo_box_cuts_the_same_photos_out_from_a_box(graph_path, tmp_path):
    small = DataSettings(count=6, seed=5, shard_size=6, photo=1.0)
    write_dataset(graph_path, tmp_path / "whole", small, workers=1)
    boxed = replace(small, photo_box=0.1)
    manifest = write_dataset(graph_path, tmp_path / "box", boxed, workers=1)
    whole, box = load_dataset(tmp_path / "whole"), load_dataset(tmp_path / "box")
    np.testing.assert_array_equal(box.kappa, whole.kappa)  # the same shapes and views...
    np.testing.assert_array_equal(box.view, whole.view)
    assert not np.array_equal(box.images, whole.images)  # ...cut out another way
    assert manifest["photo_box"] == 0.1 and manifest["settings"]["photo_box"] == 0.1
    with pytest.raises(DatasetError, match="different data set"):  # a box set is another set
        write_dataset(graph_path, tmp_path / "whole", boxed, workers=1)
    with pytest.raises(DatasetError, match="photo_box"):
        replace(small, photo_box=-0.1)



def test_lost_cutouts_served_keeps_what_grabcut_cut_where_it_lost_the_object(graph_path, tmp_path):
    small = DataSettings(count=12, seed=5, shard_size=12, photo=1.0)
    write_dataset(graph_path, tmp_path / "mask", small, workers=1)
    served = replace(small, lost_cutouts="served")
    manifest = write_dataset(graph_path, tmp_path / "served", served, workers=1)
    masked, kept = load_dataset(tmp_path / "mask"), load_dataset(tmp_path / "served")
    np.testing.assert_array_equal(kept.kappa, masked.kappa)  # the same shapes, views and cut-outs...
    np.testing.assert_array_equal(kept.background, masked.background)
    lost = kept.background == 4
    assert lost.any() and not lost.all(), kept.background  # (this set has both kinds)
    np.testing.assert_array_equal(kept.images[~lost], masked.images[~lost])
    for j in np.flatnonzero(lost):  # ...but a lost one is what GrabCut made of it, as a request gets it
        assert not np.array_equal(kept.images[j], masked.images[j])
        np.testing.assert_array_equal(kept.images[j], render_sample_as_served(graph_path, small, j))
    assert manifest["lost_cutouts"] == "served" and manifest["settings"]["lost_cutouts"] == "served"
    assert "lost_cutouts" not in load_manifest(tmp_path / "mask")  # today's sets keep their identity
    with pytest.raises(DatasetError, match="different data set"):
        write_dataset(graph_path, tmp_path / "mask", served, workers=1)
    with pytest.raises(DatasetError, match="lost_cutouts"):
        replace(small, lost_cutouts="drop")


def render_sample_as_served(graph_path, settings, sample_id):
    from service.geometry.graph import load_graph
    from training.data import sampler
    from training.data.write import render_sample

    graph = load_graph(graph_path)
    prior = sampler.fit_displacement_prior(graph, settings.sampler, seed=settings.seed)
    return render_sample(graph, prior, settings, int(sample_id), as_served=True)[2]


def load_manifest(folder):
    import json

    return json.loads((folder / "manifest.json").read_text())
