import json

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("onnxruntime")

import learning_support as S  # noqa: E402

from training.data.dataset import load_dataset  # noqa: E402
from training.data.write import DataSettings, settings_from_manifest  # noqa: E402
from training.evaluation.evaluate import EvalSettings  # noqa: E402
from training.learn.blend_gain import FIRST_ID, GAINS, calibrate  # noqa: E402
from training.learn.export import ExportError, export_bundle  # noqa: E402


def test_data_settings_come_back_from_the_manifest():
    manifest = json.loads((S.tiny_data() / "manifest.json").read_text())
    settings = settings_from_manifest(manifest)
    assert isinstance(settings, DataSettings) and settings.count == manifest["count"]
    assert settings.sampler.label_margin == manifest["settings"]["sampler"]["label_margin"]


def test_the_picked_gain_has_the_lowest_dist3d_on_fresh_samples():
    bundle = S.tiny_bundle()
    result = calibrate(bundle, S.tiny_data(), S.tiny_graph(), samples=6)
    assert result["gains"] == list(GAINS) and len(result["dist3d"]) == len(GAINS)
    assert result["gain"] in GAINS
    assert result["dist3d"][GAINS.index(result["gain"])] == pytest.approx(min(result["dist3d"]), abs=1e-7)
    assert FIRST_ID > len(load_dataset(S.tiny_data()))  # the draws are in neither split


def test_export_records_the_gain_and_the_evaluation_uses_it(tmp_path):
    settings = EvalSettings(n_points=1000, geometry_limit=4, calibration_samples=5)
    picked, ev = export_bundle(S.tiny_run(), tmp_path, version="picked", settings=settings, progress=False)
    blend = ev.manifest["blend"]
    assert blend["gain"] in GAINS and blend["calibration"]["samples"] == 5
    assert ev.metrics["blend_gain"] == blend["gain"]
    plain, ev0 = export_bundle(S.tiny_run(), tmp_path, version="ffd", settings=settings, progress=False,
                               blend_gain=0.0)
    assert ev0.manifest["blend"] == {"gain": 0.0, "calibration": None}
    # gain 0 is the FFD alone: the full method equals the template + FFD baseline, sample by sample
    m = ev0.samples["measured"]
    np.testing.assert_allclose(ev0.samples["dist3d_full"][m], ev0.samples["dist3d_template_ffd"][m], rtol=0.05)
    with pytest.raises(ExportError, match="blend gain"):
        export_bundle(S.tiny_run(), tmp_path, version="bad", settings=settings, progress=False, blend_gain=2.0)
