"""The input-novelty score: the bundle's decoder reconstructs the network input; the error over the
synthetic test set's mean is the score, in the JSON answer, a header and, when large, a warning."""
import hashlib
import json
import shutil

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from service.imaging.preprocess import preprocess, to_network_input
from service.inference.model import load_model
from service.inference.pipeline import NOVELTY_WARNING, ImageLimits, reconstruct_image, result_json
from service.inference.sessions import SessionConfig
from tests.service.helpers import drawn_gray, encode

LIMITS = ImageLimits(max_bytes=1 << 26, max_pixels=1 << 26)


def with_decoder(src, dst):
    """A copy of bundle ``src`` with a tiny decoder: latent[:, :121] as an 11 x 11 image, upsampled 20x."""
    shutil.copytree(src, dst)
    nodes = [
        helper.make_node("Slice", ["latent", "starts", "ends", "axes"], ["head"]),
        helper.make_node("Reshape", ["head", "shape"], ["small"]),
        helper.make_node("Resize", ["small", "", "scales"], ["reconstruction"], mode="nearest"),
    ]
    inits = [helper.make_tensor("starts", TensorProto.INT64, [1], [0]),
             helper.make_tensor("ends", TensorProto.INT64, [1], [121]),
             helper.make_tensor("axes", TensorProto.INT64, [1], [1]),
             helper.make_tensor("shape", TensorProto.INT64, [4], [-1, 1, 11, 11]),
             helper.make_tensor("scales", TensorProto.FLOAT, [4], [1, 1, 20, 20])]
    latent = helper.make_tensor_value_info("latent", TensorProto.FLOAT, ["N", 2048])
    graph = helper.make_graph(nodes, "decoder", [latent],
                              [helper.make_tensor_value_info("reconstruction", TensorProto.FLOAT, ["N", 1, 220, 220])],
                              inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
    onnx.save(model, dst / "decoder.onnx")
    manifest = json.loads((dst / "manifest.json").read_text())
    manifest["files"]["decoder.onnx"] = hashlib.sha256((dst / "decoder.onnx").read_bytes()).hexdigest()
    (dst / "manifest.json").write_text(json.dumps(manifest))
    return dst


@pytest.fixture(scope="module")
def model(bundle_cache, tmp_path_factory):
    folder = with_decoder(bundle_cache("car", "1"), tmp_path_factory.mktemp("novelty") / "car")
    return load_model(folder, SessionConfig())


def test_novelty_is_the_decoder_error_over_the_test_mean(model):
    gray = drawn_gray()
    result = reconstruct_image(model, encode(gray), background="none", limits=LIMITS)
    x = to_network_input(preprocess(gray))
    z = model.encoder.run(None, {"image": x})[0]
    rec = model.decoder.run(None, {"latent": z})[0]
    want = float(np.mean((rec.astype(np.float64) - x) ** 2) / model.manifest.metrics.cae_mse)
    assert result.novelty == pytest.approx(want, rel=1e-5)
    doc = result_json(result, stages=False)
    assert doc["novelty"] == pytest.approx(want, abs=1e-4)
    assert (want > NOVELTY_WARNING) == any(w.startswith("novelty:") for w in doc["warnings"])


def test_a_bundle_without_a_decoder_has_no_novelty(bundle_cache):
    plain = load_model(bundle_cache("car", "1"), SessionConfig())
    result = reconstruct_image(plain, encode(drawn_gray()), background="none", limits=LIMITS)
    assert plain.decoder is None and result.novelty is None


def test_the_api_sends_the_novelty_header(client_for, settings, model, tmp_path):
    # serve the decoder bundle as the only shipped model
    shutil.copytree(model.path, tmp_path / "decoder-models" / "car" / "1")
    s = settings.model_copy(update={"models_dir": tmp_path / "decoder-models", "data_dir": tmp_path / "decoder-var"})
    c = client_for(s)
    r = c.post("/reconstruct", data={"category": "car", "format": "json", "background": "none"},
               files={"image": ("x.png", encode(drawn_gray()), "image/png")})
    assert r.status_code == 200, r.text
    assert float(r.headers["x-input-novelty"]) == pytest.approx(r.json()["novelty"], abs=1e-4)
