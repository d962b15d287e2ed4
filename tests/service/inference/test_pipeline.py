import io
import json

import numpy as np
import pytest
import trimesh

from service.geometry.reconstruct import reconstruct
from service.imaging.preprocess import preprocess, to_network_input
from service.inference.model import Prediction, load_model, merge_mirrors, with_mirrors
from service.inference.pipeline import (
    ImageLimits,
    export_result,
    reconstruct_image,
    result_json,
    server_timing,
)
from service.inference.sessions import CPU, SessionConfig, providers
from tests.service.bundles import write_manifest
from tests.service.helpers import drawn_gray, encode

LIMITS = ImageLimits(max_bytes=10**8, max_pixels=10**8)


@pytest.fixture(scope="module")
def model(bundle_cache):
    return load_model(bundle_cache("car", "1"), SessionConfig())


def test_the_pipeline_is_the_networks_then_the_geometry(model):
    gray = drawn_gray()
    result = reconstruct_image(model, encode(gray), background="none", limits=LIMITS)
    x = to_network_input(preprocess(gray))
    z = model.encoder.run(None, {"image": x})[0]
    logits, kappa = model.classifier.run(None, {"latent": z})[0][0], model.regressor.run(None, {"latent": z})[0][0]
    assert result.prediction.node == int(np.argmax(logits))
    np.testing.assert_allclose(result.prediction.kappa, kappa, rtol=1e-6, atol=1e-7)
    expected = reconstruct(model.graph, int(np.argmax(logits)), kappa, dp_bounds=model.dp_bounds)
    np.testing.assert_allclose(result.mesh.final, expected.final, atol=1e-9)
    assert list(result.timings_ms) == ["decode", "background", "preprocess", "encoder", "novelty", "classifier",
                                       "regressor", "geometry"]


def _single_pass(model, x):
    z = model.encoder.run(None, {"image": x})[0]
    return model.classifier.run(None, {"latent": z})[0][0], model.regressor.run(None, {"latent": z})[0][0]


def test_a_mirror_bundle_averages_the_answers_for_the_image_and_its_mirror_image(bundle_cache, tmp_path):
    import shutil

    folder = shutil.copytree(bundle_cache("car", "1"), tmp_path / "mirror")
    write_manifest(folder, "car", "1", 3, inference={"mirror": True})
    mirror = load_model(folder, SessionConfig())
    assert mirror.mirror and not load_model(bundle_cache("car", "1"), SessionConfig()).mirror
    gray = drawn_gray()  # one leg, on the left: its mirror image is another image
    x = to_network_input(preprocess(gray))
    (la, ka), (lb, kb) = _single_pass(mirror, x), _single_pass(mirror, x[..., ::-1].copy())
    assert not np.allclose(ka, kb)
    result = reconstruct_image(mirror, encode(gray), background="none", limits=LIMITS)
    np.testing.assert_allclose(result.prediction.logits, (la + lb) / 2, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(result.prediction.kappa, (ka + kb) / 2, rtol=1e-5, atol=1e-7)
    assert result_json(result)["mirror"] is True


def test_mirror_helpers_batch_then_average():
    x = np.arange(2 * 1 * 2 * 3, dtype=np.float32).reshape(2, 1, 2, 3)
    batch = with_mirrors(x)
    assert batch.shape == (4, 1, 2, 3)
    np.testing.assert_array_equal(batch[2:], x[..., ::-1])
    out = np.array([[1.0], [2.0], [3.0], [6.0]], np.float32)
    np.testing.assert_array_equal(merge_mirrors(out, True), [[2.0], [4.0]])
    assert merge_mirrors(out, False) is out


def test_different_images_give_different_answers(model):
    a = reconstruct_image(model, encode(drawn_gray()), background="none", limits=LIMITS)
    b = reconstruct_image(model, encode(drawn_gray(100, 300)), background="none", limits=LIMITS)
    assert not np.allclose(a.prediction.kappa, b.prediction.kappa)


def test_glb_and_obj_carry_the_final_mesh(model):
    result = reconstruct_image(model, encode(drawn_gray()), background="none", limits=LIMITS)
    for fmt in ("glb", "obj"):
        out = export_result(result, fmt)
        mesh = trimesh.load(io.BytesIO(out.body), file_type=fmt, force="mesh", process=False)
        np.testing.assert_allclose(mesh.vertices, result.mesh.final, atol=1e-5)
        np.testing.assert_array_equal(mesh.faces, result.mesh.faces)
    assert export_result(result, "glb").media_type == "model/gltf-binary"
    assert "export" in result.timings_ms


def test_json_with_stages(model):
    result = reconstruct_image(model, encode(drawn_gray()), background="auto", limits=LIMITS)
    doc = json.loads(export_result(result, "json", stages=True).body)
    assert doc["category"] == "car" and doc["model_version"] == "1" and doc["background"] == "white-border"
    assert np.asarray(doc["ffd_displacements"]).shape == (32, 3) and len(doc["alphas"]) == 3
    np.testing.assert_allclose(doc["stages"]["template"]["vertices"], result.mesh.template, atol=1e-6)
    np.testing.assert_allclose(doc["stages"]["ffd"]["vertices"], result.mesh.ffd, atol=1e-6)
    assert doc["stages"]["final"] == doc["mesh"]
    template = np.asarray(doc["stages"]["template"]["vertices"])
    lo, hi = template.min(0), template.max(0)
    np.testing.assert_allclose(np.linalg.norm(hi - lo), 1.0, atol=1e-5)  # the canonical frame: diagonal 1,
    np.testing.assert_allclose((lo + hi) / 2, 0.0, atol=1e-5)  # centred
    assert set(doc["timings_ms"]) >= {"decode", "encoder", "geometry", "export"}
    assert "stages" not in json.loads(export_result(result, "json").body)


def test_confidence_is_the_softmax_of_the_selected_node():
    p = Prediction(logits=np.array([0.0, np.log(3.0)], np.float32), kappa=np.zeros(98, np.float32))
    assert p.node == 1 and p.confidence == pytest.approx(0.75)


def test_server_timing_header():
    assert server_timing({"decode": 0.5, "export": 1.25}) == "decode;dur=0.500, export;dur=1.250, total;dur=1.750"


def test_cuda_falls_back_to_the_cpu_where_there_is_none(bundle_cache):
    import onnxruntime as ort

    if "CUDAExecutionProvider" in ort.get_available_providers():
        pytest.skip("this machine has CUDA")
    assert providers(SessionConfig(cuda=True)) == [CPU]
    assert load_model(bundle_cache("car", "1"), SessionConfig(cuda=True)).providers == [CPU]


def test_node_shrink_gains_are_applied_to_the_selected_node(bundle_cache, tmp_path):
    import shutil

    folder = shutil.copytree(bundle_cache("car", "1"), tmp_path / "shrink")
    plain = load_model(bundle_cache("car", "1"), SessionConfig())
    base = reconstruct_image(plain, encode(drawn_gray()), background="none", limits=LIMITS)
    c = base.prediction.node
    assert not np.allclose(base.mesh.final, base.mesh.template)
    gains = [1.0, 1.0, 1.0]
    gains[c] = 0.0
    write_manifest(folder, "car", "1", 3, shrink={"node_gains": gains})
    shrunk = reconstruct_image(load_model(folder, SessionConfig()), encode(drawn_gray()), background="none",
                               limits=LIMITS)
    np.testing.assert_allclose(shrunk.prediction.kappa, base.prediction.kappa)  # the regressed kappa, reported
    np.testing.assert_allclose(shrunk.mesh.final, base.mesh.template, atol=1e-9)  # gain 0: the template itself
    assert result_json(shrunk)["node_gain"] == 0.0
    assert result_json(base)["node_gain"] == 1.0


def test_the_confidence_is_the_softmax_at_the_bundles_temperature():
    logits = np.array([0.0, np.log(3.0)], np.float32)
    assert Prediction(logits=logits, kappa=np.zeros(98, np.float32)).confidence == pytest.approx(0.75)
    # T = 2: softmax(logits / 2) = (1, sqrt 3) / (1 + sqrt 3)
    hot = Prediction(logits=logits, kappa=np.zeros(98, np.float32), temperature=2.0)
    assert hot.confidence == pytest.approx(np.sqrt(3) / (1 + np.sqrt(3)), rel=1e-6) and hot.node == 1
