"""``training.learn.segmenter``: a bundle's learned cut-out, trained on photo-like renders of its
graph; the new version keeps every other file, the service asks it before GrabCut, and a data set
written with it is cut out as the bundle serves."""
import io
import json
import shutil
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import learning_support as S  # noqa: E402

from training.learn import segmenter  # noqa: E402

CONFIG = segmenter.SegmenterConfig(count=24, held_out=6, epochs=2, batch_size=6, threads=1, workers=1)


@pytest.fixture(scope="module")
def with_segmenter(tmp_path_factory):
    return segmenter.segmenter_bundle(S.tiny_bundle(), tmp_path_factory.mktemp("models"), "0.0.2-cut", CONFIG,
                                      say=lambda _: None)


def test_the_new_version_keeps_every_file_and_records_the_cut_out(with_segmenter):
    old = json.loads((S.tiny_bundle() / "manifest.json").read_text())
    new = json.loads((with_segmenter / "manifest.json").read_text())
    assert set(new["files"]) == set(old["files"]) | {"segmenter.onnx"}
    for name in old["files"]:
        assert (with_segmenter / name).read_bytes() == (S.tiny_bundle() / name).read_bytes()
    assert new["inference"]["cutout"] == {"kind": "segmenter"} and new["version"] == "0.0.2-cut"
    record = new["training"]["segmenter"]
    assert record["from_version"] == old["version"] and len(record["log"]) == CONFIG.epochs
    for kind in ("grabcut", "segmenter"):
        q = record["held_out"][kind]
        assert q["pictures"] == CONFIG.held_out and 0 <= q["iou"] <= 1 and 0 <= q["lost"] <= 1
    assert new["metrics"] == old["metrics"]


def test_the_pictures_are_regions_as_served_with_their_soft_masks():
    pictures = segmenter.render_pictures(S.tiny_graph(), replace(CONFIG, box_fraction=0.0), np.arange(3))
    boxed = segmenter.render_pictures(S.tiny_graph(), replace(CONFIG, box_fraction=1.0), np.arange(3))
    again = segmenter.render_pictures(S.tiny_graph(), replace(CONFIG, box_fraction=0.0), np.arange(3))
    for (x, m), (_, bm), (ax, _) in zip(pictures, boxed, again, strict=True):
        assert x.shape == (3, 96, 128) and m.shape == (96, 128) and m.dtype == np.uint8
        np.testing.assert_array_equal(x, ax)  # a sample's own generator: the same picture again
        assert 0 < (m > 127).mean() < (bm > 127).mean()  # the box's region: the object fills more of it
    full = segmenter.render_pictures(S.tiny_graph(), CONFIG, np.arange(2), full=True)
    assert full[0][0].shape[2] == 3 and full[0][1].dtype == bool and full[0][1].any()


def test_the_service_asks_the_learned_cut_out_before_grabcut(with_segmenter):
    from PIL import Image

    from service.imaging.background import remove_background
    from service.imaging.decode import decode_photo
    from service.imaging.segment import Segmenter
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image
    from service.inference.sessions import SessionConfig

    config = SessionConfig(intra_op_threads=1, batching=False)
    model, old = load_model(with_segmenter, config), load_model(S.tiny_bundle(), config)
    assert model.segmenter is not None and old.segmenter is None
    rgb, _ = segmenter.render_pictures(S.tiny_graph(), CONFIG, np.arange(1), full=True)[0]
    alone = Segmenter.load(with_segmenter / "segmenter.onnx")
    np.testing.assert_array_equal(model.segmenter.mask(rgb), alone.mask(rgb))
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    limits = ImageLimits(max_bytes=1 << 24, max_pixels=1 << 24)
    result = reconstruct_image(model, buf.getvalue(), background="grabcut", limits=limits)
    photo = decode_photo(buf.getvalue(), max_bytes=1 << 24, max_pixels=1 << 24)
    expected = remove_background(photo.gray, "grabcut", colour=photo.rgb, segmenter=model.segmenter.mask)
    assert result.background == expected.method and result.cutout["method"] == expected.method
    assert reconstruct_image(old, buf.getvalue(), background="grabcut", limits=limits).background != "segmenter"


@pytest.mark.parametrize("drop", ["file", "section"])
def test_the_segmenter_and_its_section_go_together(with_segmenter, tmp_path, drop):
    from service.bundle import read_manifest
    from service.errors import InvalidBundle

    folder = tmp_path / "b"
    shutil.copytree(with_segmenter, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    if drop == "file":
        del manifest["files"]["segmenter.onnx"]
    else:
        del manifest["inference"]["cutout"]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InvalidBundle, match="inference.cutout and segmenter.onnx"):
        read_manifest(folder)


def test_a_bundle_with_a_cut_out_already_or_too_few_pictures_is_refused(with_segmenter, tmp_path):
    with pytest.raises(ValueError, match="has a learned cut-out already"):
        segmenter.segmenter_bundle(with_segmenter, tmp_path, "x", CONFIG, say=lambda _: None)
    with pytest.raises(ValueError, match="must exceed held_out"):
        segmenter.segmenter_bundle(S.tiny_bundle(), tmp_path, "y", replace(CONFIG, count=6), say=lambda _: None)
    assert not (tmp_path / S.CATEGORY).exists() or not any((tmp_path / S.CATEGORY).iterdir())


def test_a_data_set_cut_out_by_the_bundle_s_segmenter_is_another_set(with_segmenter, tmp_path):
    from service.bundle.digest import sha256_file
    from training.cli import main
    from training.data.write import DatasetError, DataSettings, write_dataset

    small = DataSettings(count=4, seed=2, shard_size=4, photo=1.0)
    write_dataset(S.tiny_graph(), tmp_path / "grabcut", small, workers=1)
    cut = replace(small, segmenter=str(with_segmenter / "segmenter.onnx"))
    manifest = write_dataset(S.tiny_graph(), tmp_path / "learned", cut, workers=1)
    assert manifest["segmenter_sha256"] == sha256_file(with_segmenter / "segmenter.onnx")
    with pytest.raises(DatasetError, match="different data set"):
        write_dataset(S.tiny_graph(), tmp_path / "grabcut", cut, workers=1)
    assert main(["data", "--graph", str(S.tiny_graph()), "--count", "4", "--out", str(tmp_path / "cli"),
                 "--photo", "1", "--cutout-bundle", str(S.tiny_bundle())]) == 2  # no segmenter.onnx: named


def test_a_photo_path_learns_and_is_decided_on_the_cut_outs_it_is_served(with_segmenter, tmp_path):
    from training.learn import photo_path
    from training.learn.decision import DecisionConfig, DecisionError, decide_bundle

    grabcut = S.tiny_photo_data()  # cut out by GrabCut: not what this bundle serves
    with pytest.raises(ValueError, match="cut out by GrabCut, but the bundle serves photos through its learned"):
        photo_path.photo_bundle(with_segmenter, grabcut, tmp_path, "p", photo_path.PhotoPathConfig(epochs=1))
    with_photo = tmp_path / "with-photo"  # a photo path: the segmenter bundle's encoder, as a stand-in
    shutil.copytree(with_segmenter, with_photo)
    shutil.copyfile(with_photo / "encoder.onnx", with_photo / "photo_encoder.onnx")
    manifest = json.loads((with_photo / "manifest.json").read_text())
    manifest["files"]["photo_encoder.onnx"] = manifest["files"]["encoder.onnx"]
    manifest["inference"]["photo"] = {"temperature": 1.0, "input": "grey"}
    (with_photo / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DecisionError, match="cut out by GrabCut"):
        decide_bundle(with_photo, grabcut, tmp_path / "out", "d", DecisionConfig(candidates=2))
    assert not (tmp_path / "out").exists()
    photo_path.check_cutouts({}, {}, grabcut)  # GrabCut both ways
    with pytest.raises(ValueError, match="cut out by a learned cut-out, but the bundle serves photos through GrabCut"):
        photo_path.check_cutouts({}, {"segmenter_sha256": "0" * 64}, grabcut)
    with pytest.raises(ValueError, match="another learned cut-out"):
        photo_path.check_cutouts({"segmenter.onnx": "1" * 64}, {"segmenter_sha256": "0" * 64}, grabcut)
