import io
import json
from dataclasses import replace

import numpy as np
import pytest
import trimesh
from PIL import Image

from service.errors import Image2MeshError
from service.geometry.graph import load_graph
from service.geometry.reconstruct import reconstruct
from service.imaging.background import remove_background
from service.imaging.decode import decode_image
from service.imaging.preprocess import preprocess
from training.data import sampler
from training.data.dataset import load_dataset
from training.data.photo import DEFAULT_PHOTO
from training.data.sheet import sample_sheet
from training.data.write import DatasetError, DataSettings, node_distances, render_sample, sample_view, write_dataset
from training.render import MeshRenderer, View

SMALL = DataSettings(count=24, seed=5, shard_size=10)


def draw(g, prior, sample_id):
    """(node, kappa, reconstruction, view) of one sample, drawn as the writer draws it."""
    rng = sampler.sample_rng(SMALL.seed, sample_id)
    node, kappa, rec = sampler.sample_labelled(g, prior, SMALL.sampler, rng, node_distances(g, SMALL))
    return node, kappa, rec, sample_view(g.category, rng)


@pytest.fixture(scope="module")
def dataset_dir(graph_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("data")
    write_dataset(graph_path, out, SMALL, workers=1)
    return out


def test_layout_split_and_manifest(dataset_dir, graph_path):
    d = load_dataset(dataset_dir)
    K = load_graph(graph_path).n_nodes
    assert len(d) == 24 and d.images.shape == (24, 220, 220) and d.images.dtype == np.uint8
    assert d.kappa.shape == (24, 96 + K) and d.index.dtype == np.int64 and d.view.shape == (24, 4)
    np.testing.assert_array_equal(d.sample_id, np.arange(24))
    assert (d.split == 1).sum() == 7 and len(d.train()) == 17
    m = json.loads((dataset_dir / "manifest.json").read_text())
    assert m["seed"] == 5 and len(m["shards"]) == 3 and m["split"] == {**m["split"], "train": 17, "test": 7}
    assert len(m["graph_sha256"]) == 64
    np.testing.assert_allclose(d.kappa[:, 96:].sum(axis=1), 1.0, atol=1e-5)
    for c, a in zip(d.index, d.kappa[:, 96:], strict=True):  # alphas live on Omega_c + {c}
        g = load_graph(graph_path)
        support = set(np.flatnonzero(a)) - {c}
        assert support <= set(g.neighbors[c].tolist())


def test_the_writer_s_labels_are_nearest_to_their_node(graph_path):
    # the writer's own NodeDistances, as its workers build it: finite distances, and every
    # written sample nearer to its label than to any other node by the margin
    g = load_graph(graph_path)
    distances = node_distances(g, SMALL)
    assert distances.dense > 1 and distances.points == SMALL.sampler.label_points
    prior = sampler.fit_displacement_prior(g, SMALL.sampler, seed=SMALL.seed)
    rng = np.random.default_rng(0)
    for sample_id in range(6):
        node, kappa, *_ = render_sample(g, prior, SMALL, sample_id, distances)
        rec = reconstruct(g, node, kappa)
        d = sampler.NodeDistances(g, seed=7)(rec.final, rec.faces, rng)  # an independent measurement
        assert np.all(np.isfinite(d))
        assert d[node] < np.delete(d, node).min()
    strict = DataSettings(count=24, seed=5, shard_size=10,
                          sampler=sampler.SamplerSettings(label_margin=0.5))
    drawn = [render_sample(g, prior, strict, i, node_distances(g, strict))[1] for i in range(6)]
    loose = [render_sample(g, prior, SMALL, i, distances)[1] for i in range(6)]
    assert any(not np.array_equal(a, b) for a, b in zip(drawn, loose, strict=True)), "the margin changed nothing"


def test_render_scale_draws_the_same_samples_sharper(graph_path):
    g = load_graph(graph_path)
    prior = sampler.fit_displacement_prior(g, SMALL.sampler)
    sharp = DataSettings(count=24, seed=5, shard_size=10, render_scale=2)
    assert sharp.render_size == (512, 384)
    a, b = render_sample(g, prior, SMALL, 3), render_sample(g, prior, sharp, 3)
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[3] == b[3]  # same draw, same view
    assert a[2].shape == b[2].shape == (220, 220) and not np.array_equal(a[2], b[2])
    # same silhouette, finer: the object masks agree on nearly every pixel
    assert ((a[2] < 255) == (b[2] < 255)).mean() > 0.95
    with pytest.raises(DatasetError, match="render_scale"):
        DataSettings(render_scale=0)


def test_same_seed_same_set_whatever_the_workers(dataset_dir, graph_path, tmp_path):
    write_dataset(graph_path, tmp_path, SMALL, workers=2)
    a, b = load_dataset(dataset_dir), load_dataset(tmp_path)
    np.testing.assert_array_equal(a.images, b.images)
    np.testing.assert_array_equal(a.kappa, b.kappa)
    np.testing.assert_array_equal(a.index, b.index)
    np.testing.assert_array_equal(a.split, b.split)


def test_sample_image_is_the_render_of_reconstruct(dataset_dir, graph_path):
    d = load_dataset(dataset_dir)
    g = load_graph(graph_path)
    for i in (0, 7, 19):
        rec = reconstruct(g, int(d.index[i]), d.kappa[i].astype(np.float64))
        view = View(*map(float, d.view[i]))
        image = MeshRenderer(trimesh.Trimesh(rec.final, rec.faces, process=False)).render(view)
        again = preprocess(image)
        # kappa is stored as float32: the re-rendered picture may differ in a few edge pixels
        assert np.mean(again != d.images[i]) < 0.01


def test_images_are_whole_lit_and_on_white(dataset_dir, graph_path):
    d = load_dataset(dataset_dir)
    g = load_graph(graph_path)
    prior = sampler.fit_displacement_prior(g, SMALL.sampler, seed=SMALL.seed)
    for img in d.images:
        assert (img < 250).mean() > 0.1  # not blank
        assert (img[0] == 255).all() and (img[-1] == 255).all() and (img[:, 0] == 255).all()
        assert len(np.unique(img[img < 250])) > 3  # shaded, not a flat silhouette
    for sid in range(5):  # the raw renders never touch the frame either
        _, _, rec, view = draw(g, prior, sid)
        _, mask = MeshRenderer(trimesh.Trimesh(rec.final, rec.faces, process=False)).render(view, return_mask=True)
        assert mask.any() and not (mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def test_preprocessing_of_the_png_equals_the_set(graph_path):
    g = load_graph(graph_path)
    prior = sampler.fit_displacement_prior(g, SMALL.sampler, seed=SMALL.seed)
    _, _, rec, view = draw(g, prior, 3)
    image = MeshRenderer(trimesh.Trimesh(rec.final, rec.faces, process=False)).render(view)
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    # the service's own decoder, then its background step for background=auto (a white border: none)
    decoded = decode_image(buf.getvalue(), max_bytes=1 << 24, max_pixels=1 << 24)
    cut = remove_background(decoded, "auto")
    assert cut.method == "white-border"
    served = preprocess(cut.image, cut.mask)
    _, _, stored, _, _ = render_sample(g, prior, SMALL, 3)
    np.testing.assert_array_equal(served, stored)


def test_resume_keeps_complete_shards_and_refuses_a_foreign_set(dataset_dir, graph_path, tmp_path):
    write_dataset(graph_path, tmp_path, SMALL, workers=1)
    before = json.loads((tmp_path / "manifest.json").read_text())["shards"]
    (tmp_path / "manifest.json").unlink()
    (tmp_path / "shard-00001.npz").unlink()
    (tmp_path / "shard-00002.npz").write_bytes(b"truncated")
    write_dataset(graph_path, tmp_path, SMALL, workers=1)
    assert json.loads((tmp_path / "manifest.json").read_text())["shards"] == before
    with pytest.raises(DatasetError, match="different data set"):
        write_dataset(graph_path, tmp_path, DataSettings(count=30, seed=5, shard_size=10), workers=1)


def test_contact_sheet_of_samples(dataset_dir, tmp_path):
    path = sample_sheet(dataset_dir, tmp_path / "samples.png", count=12)
    with Image.open(path) as im:
        assert im.size[0] == 6 * 220 and np.asarray(im).min() < 100


def test_random_backgrounds_are_cut_out_by_grabcut(graph_path, tmp_path):
    from dataclasses import replace

    write_dataset(graph_path, tmp_path / "clean", replace(SMALL, count=6, shard_size=6), workers=1)
    write_dataset(graph_path, tmp_path / "clutter", replace(SMALL, count=6, shard_size=6, backgrounds=1.0), workers=1)
    clean, clutter = load_dataset(tmp_path / "clean"), load_dataset(tmp_path / "clutter")
    assert clean.background.sum() == 0 and (clutter.background > 0).all()
    np.testing.assert_array_equal(clutter.kappa, clean.kappa)  # same shapes and views, other pictures
    ious = []
    for a, b in zip(clean.images, clutter.images, strict=True):
        assert (b[0] == 255).mean() > 0.9 and (b[:, 0] == 255).mean() > 0.9  # the clutter is gone
        fa, fb = a < 250, b < 250
        ious.append((fa & fb).sum() / (fa | fb).sum())
    assert np.mean(ious) > 0.5


def test_data_command_takes_a_label_margin(graph_path, tmp_path, capsys):
    from training.cli import build_parser, main
    from training.cli.options import LABEL_MARGIN

    assert LABEL_MARGIN == sampler.SamplerSettings().label_margin
    out = tmp_path / "set"
    assert main(["data", "--graph", str(graph_path), "--count", "4", "--out", str(out), "--workers", "1",
                 "--label-margin", "0.8"]) == 0
    assert json.loads((out / "manifest.json").read_text())["sampler"]["label_margin"] == 0.8
    parser = build_parser()
    assert parser.parse_args(["build", "car", "--label-margin", "1"]).label_margin == 1.0
    for bad in ("0", "1.5", "wide"):
        with pytest.raises(SystemExit) as e:
            parser.parse_args(["data", "--graph", "g", "--out", "o", "--label-margin", bad])
        assert e.value.code == 2
        assert "--label-margin" in capsys.readouterr().err
    with pytest.raises(ValueError, match="label_margin"):
        sampler.SamplerSettings(label_margin=0.0)


def test_evaluation_splits_draw_the_test_shapes_again_clean_and_photo_like(dataset_dir, graph_path, tmp_path):
    import shutil

    shutil.copytree(dataset_dir, tmp_path / "set")
    mixed = replace(SMALL, photo=0.5)
    with pytest.raises(Image2MeshError, match="no evaluation split 'photo'"):
        load_dataset(tmp_path / "set", "photo")
    # an existing set gains the splits by running again; its own shards are kept as they are
    write_dataset(graph_path, tmp_path / "set", replace(SMALL, eval_count=4), workers=1)
    main = load_dataset(tmp_path / "set")
    np.testing.assert_array_equal(main.images, load_dataset(dataset_dir).images)
    clean, photo = load_dataset(tmp_path / "set", "clean"), load_dataset(tmp_path / "set", "photo")
    test = main.test()
    assert len(clean) == len(photo) == 4 and (clean.split == 1).all()
    np.testing.assert_array_equal(clean.sample_id, test.sample_id[:4])
    for field_name in ("index", "kappa", "view"):  # the same shapes and viewpoints...
        np.testing.assert_array_equal(getattr(clean, field_name), getattr(test, field_name)[:4])
        np.testing.assert_array_equal(getattr(photo, field_name), getattr(clean, field_name))
    np.testing.assert_array_equal(clean.images, test.images[:4])  # ...the clean ones are the test images
    assert clean.background.sum() == 0 and set(photo.background) <= {3, 4}
    assert not np.array_equal(photo.images, clean.images)
    # a photo-like set's clean split is still on white, and its photo split what its own photo samples are
    write_dataset(graph_path, tmp_path / "mixed", replace(mixed, eval_count=3), workers=1)
    m = load_dataset(tmp_path / "mixed")
    mc, mp_ = load_dataset(tmp_path / "mixed", "clean"), load_dataset(tmp_path / "mixed", "photo")
    assert mc.background.sum() == 0
    np.testing.assert_array_equal(mc.images, clean.images[:3])
    rows = np.searchsorted(m.sample_id, mp_.sample_id)
    cut = (m.background[rows] == 3) & (mp_.background == 3)  # lost cut-outs: the photo split keeps GrabCut's
    np.testing.assert_array_equal(mp_.images[cut], m.images[rows][cut])
    manifest = json.loads((tmp_path / "mixed" / "manifest.json").read_text())
    assert manifest["eval"]["count"] == 3 and set(manifest["eval"]["splits"]) == {"clean", "photo"}
    assert manifest["photo"] == 0.5 and manifest["photo_settings"]["floor"] == DEFAULT_PHOTO.floor  # the ranges drawn


def test_photo_like_sets_store_each_sample_s_clean_render(dataset_dir, graph_path, tmp_path):
    clean = load_dataset(dataset_dir)
    assert clean.target is None and clean.clean is clean.images  # a set of clean renders draws itself
    settings = replace(SMALL, photo=0.5)
    write_dataset(graph_path, tmp_path / "photo", settings, workers=1)
    photo = load_dataset(tmp_path / "photo")
    on_white = photo.background == 0
    assert on_white.any() and (~on_white).any()
    np.testing.assert_array_equal(photo.target[on_white], photo.images[on_white])
    # a photo-like sample's target is the render it would have had on white (labels stored as float32)
    diff = np.abs(photo.target[~on_white].astype(int) - clean.images[~on_white]).mean(axis=(1, 2))
    assert diff.max() < 1.0
    assert np.abs(photo.images[~on_white].astype(int) - photo.target[~on_white]).mean() > 5
    # shards written before clean renders gain them, their pictures kept
    for shard in sorted((tmp_path / "photo").glob("shard-*.npz")):
        with np.load(shard) as z:
            arrays = {k: z[k] for k in z.files if k != "target"}
        np.savez_compressed(shard, **arrays)
    assert load_dataset(tmp_path / "photo").target is None
    write_dataset(graph_path, tmp_path / "photo", settings, workers=1)
    again = load_dataset(tmp_path / "photo")
    np.testing.assert_array_equal(again.images, photo.images)
    np.testing.assert_array_equal(again.target, photo.target)


def test_data_command_writes_the_evaluation_splits(graph_path, tmp_path, capsys):
    from training.cli import main

    out = tmp_path / "set"
    assert main(["data", "--graph", str(graph_path), "--count", "10", "--out", str(out), "--workers", "1",
                 "--photo", "0.5", "--eval-count", "2"]) == 0
    assert "evaluation splits clean and photo of 2 each" in capsys.readouterr().out
    assert len(load_dataset(out, "photo")) == 2 and load_dataset(out).target is not None
    assert main(["data", "--graph", str(graph_path), "--count", "10", "--out", str(out), "--eval-count", "-1"]) == 2
    assert "eval_count" in capsys.readouterr().err
    assert main(["data", "--graph", str(graph_path), "--count", "10", "--out", str(tmp_path / "box"),
                 "--photo", "1", "--photo-box", "0.9"]) == 2
    assert "photo_box" in capsys.readouterr().err
    assert main(["data", "--graph", str(graph_path), "--count", "4", "--out", str(tmp_path / "box"), "--workers", "1",
                 "--photo", "1", "--photo-box", "0.1"]) == 0
    assert json.loads((tmp_path / "box" / "manifest.json").read_text())["photo_box"] == 0.1
    assert main(["data", "--graph", str(graph_path), "--count", "4", "--out", str(tmp_path / "served"),
                 "--workers", "1", "--photo", "1", "--lost-cutouts", "served"]) == 0
    assert json.loads((tmp_path / "served" / "manifest.json").read_text())["lost_cutouts"] == "served"
