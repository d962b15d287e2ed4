"""``training.learn.distill``: a student encoder, started from the bundle's own, learns to give
each photo-like picture the latent the teacher gives its clean render; the new version keeps
every other file, records what was done, and passes a push's checks."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import learning_support as S  # noqa: E402

from training.learn import distill  # noqa: E402


def test_the_student_starts_as_the_teacher():
    bundle = S.tiny_bundle()
    images = np.random.default_rng(0).integers(0, 256, (3, 220, 220)).astype(np.uint8)
    student = distill.student_from(bundle / "encoder.onnx")
    import torch

    from service.imaging.preprocess import to_network_input

    with torch.no_grad():
        mine = student(torch.from_numpy(to_network_input(images))).numpy()
    assert np.allclose(mine, distill.teacher_latents(bundle / "encoder.onnx", images), atol=1e-4)


def test_distilling_lowers_the_photo_latent_gap_and_writes_a_checked_version(tmp_path):
    bundle, data = S.tiny_bundle(), S.tiny_photo_data()
    from training.evaluation.evaluate import EvalSettings

    seen = []

    def evaluate(b, d):
        seen.append(d)
        return distill.evaluate_metrics(b, d, EvalSettings(n_points=2000, geometry_limit=3, workers=1))

    out = distill.distill_bundle(bundle, data, tmp_path / "models", "0.0.2-distilled",
                                 distill.DistillConfig(epochs=8, batch_size=8, lr=1e-3, threads=1),
                                 evaluate=evaluate, say=lambda _: None)
    assert out == tmp_path / "models" / S.CATEGORY / "0.0.2-distilled" and seen == [data]
    manifest = json.loads((out / "manifest.json").read_text())
    teacher = json.loads((bundle / "manifest.json").read_text())
    assert manifest["version"] == "0.0.2-distilled" and manifest["metrics"]["n_geometry"] == 3
    assert manifest["files"]["encoder.onnx"] != teacher["files"]["encoder.onnx"]
    for name in ("classifier.onnx", "regressor.onnx", "graph.npz"):
        assert manifest["files"][name] == teacher["files"][name]
        assert (out / name).read_bytes() == (bundle / name).read_bytes()
    source = manifest["training"]["source"]
    assert source["kind"] == "distilled" and source["teacher"]["version"] == teacher["version"]
    log = source["log"]
    assert log[-1]["train"] < log[1]["train"] * 1.5 and log[-1]["test_photo"] < log[0]["test_photo"]


def test_a_data_set_without_clean_targets_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no clean-render targets"):
        distill.distill_bundle(S.tiny_bundle(), S.tiny_data(), tmp_path, "x", distill.DistillConfig(epochs=1))
