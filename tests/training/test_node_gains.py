import json

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("onnxruntime")

import learning_support as S  # noqa: E402

from training.data.dataset import load_dataset  # noqa: E402
from training.evaluation.evaluate import EvalSettings, EvaluationError, OnnxBundle, evaluate_bundle  # noqa: E402
from training.learn.blend_gain import calibrate as calibrate_blend  # noqa: E402
from training.learn.export import export_bundle  # noqa: E402
from training.learn.node_gains import FIRST_ID, MIN_SAMPLES, fit_gains  # noqa: E402


def test_each_node_gets_the_least_squares_shrinkage_of_its_correct_draws():
    rng = np.random.default_rng(0)
    truth = np.repeat(np.arange(4), 10)
    predicted = truth.copy()
    predicted[30:37] = 0  # node 3: only 3 draws classified as 3, too few to fit
    dp_true = rng.normal(0, 1, (40, 96))
    dp_pred = dp_true.copy()
    dp_pred[:10] *= 2.0  # twice the truth: halve it
    dp_true[10:20] = 0.0  # bare samples: the template itself
    dp_pred[20:30] *= 0.5  # too little deformation: gains are clipped at 1
    gains, counts = fit_gains(predicted, truth, dp_pred, dp_true, 5)
    np.testing.assert_allclose(gains, [0.5, 0.0, 1.0, 1.0, 1.0], atol=1e-12)
    assert counts.tolist() == [10, 10, 10, 3, 0]


def test_export_fits_node_gains_and_the_evaluation_applies_them(tmp_path):
    settings = EvalSettings(n_points=1000, geometry_limit=6, calibration_samples=4, node_gain_draws=10)
    bundle, ev = export_bundle(S.tiny_run(), tmp_path, version="shrunk", settings=settings, progress=False)
    shrink = ev.manifest["shrink"]
    K = ev.manifest["graph"]["nodes"]
    gains, counts = np.array(shrink["node_gains"]), np.array(shrink["calibration"]["counts"])
    assert gains.shape == (K,) and np.all((gains >= 0) & (gains <= 1))
    assert shrink["calibration"]["samples"] == 10 * K and FIRST_ID >= 10 * len(load_dataset(S.tiny_data()))
    assert np.all(gains[counts < MIN_SAMPLES] == 1.0) and np.any(counts >= MIN_SAMPLES)  # some nodes fitted
    # the blend-gain calibration runs with the node gains: all 0, every blend gain gives the template
    manifest = json.loads((bundle / "manifest.json").read_text())
    manifest["shrink"]["node_gains"] = [0.0] * K
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    dist = calibrate_blend(bundle, S.tiny_data(), S.tiny_graph(), samples=3)["dist3d"]
    np.testing.assert_allclose(dist, dist[0], rtol=0.05)
    # all gains 0: both deforming stages are the template itself, sample by sample
    ev0 = evaluate_bundle(bundle, settings=settings, progress=False)
    m = ev0.samples["measured"]
    for method in ("template_ffd", "full"):
        np.testing.assert_allclose(ev0.samples[f"dist3d_{method}"][m], ev0.samples["dist3d_template"][m], rtol=0.05)
        np.testing.assert_array_equal(ev0.samples[f"iou_{method}"][m], ev0.samples["iou_template"][m])
    plain, ev1 = export_bundle(S.tiny_run(), tmp_path, version="plain", settings=settings, progress=False,
                               node_gains=False)
    assert ev1.manifest["shrink"] == {"node_gains": None, "calibration": None}
    manifest["shrink"]["node_gains"] = [0.5] * (K - 1)
    (bundle / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(EvaluationError, match="node_gains"):
        OnnxBundle(bundle)
