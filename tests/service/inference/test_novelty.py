"""The input-novelty score: the bundle's decoder reconstructs the network input; the error over the
synthetic test set's mean is the score, in the JSON answer, a header and, when large, a warning."""
import hashlib
import json
import shutil

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from service.bundle import read_manifest
from service.errors import InvalidBundle
from service.imaging.preprocess import preprocess, to_network_input
from service.inference.model import load_model
from service.inference.novelty import raw_errors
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
    doc = result_json(result)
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


def test_raw_errors_of_each_kind():
    white = np.ones((1, 1, 4, 4))
    x = white.copy()
    x[0, 0, :2] = -1.0  # the top half black: 8 object pixels
    r = white.copy()
    r[0, 0, 1:3] = 0.5  # a grey band half over it: 4 shared, 12 in the union
    assert raw_errors("pixels", x, r)[0] == pytest.approx(((2 ** 2) * 4 + (1.5 ** 2) * 4 + 0.5 ** 2 * 4) / 16)
    assert raw_errors("silhouette", x, r)[0] == pytest.approx(1 - 4 / 12)
    assert raw_errors("silhouette", white, white)[0] == 0.0  # no object in either: nothing disagrees
    with pytest.raises(ValueError, match="unknown novelty kind"):
        raw_errors("colour", x, r)


def with_novelty(src, dst, section):
    """A copy of bundle ``src`` whose manifest carries ``section`` as its novelty spec."""
    shutil.copytree(src, dst)
    manifest = json.loads((dst / "manifest.json").read_text())
    manifest["novelty"] = section
    (dst / "manifest.json").write_text(json.dumps(manifest))
    return dst


def test_a_silhouette_bundle_scores_the_silhouettes_and_warns_at_its_own_threshold(model, tmp_path):
    gray = drawn_gray()
    x = to_network_input(preprocess(gray))
    rec = model.decoder.run(None, {"latent": model.encoder.run(None, {"image": x})[0]})[0]
    raw = raw_errors("silhouette", x, rec)[0]
    assert 0 < raw <= 1
    for warning, warned in ((raw / 0.01 * 0.5, True), (raw / 0.01 * 2, False)):
        folder = with_novelty(model.path, tmp_path / f"w{warning:.0f}", {"kind": "silhouette", "reference": 0.01,
                                                                          "warning": warning})
        m = load_model(folder, SessionConfig())
        result = reconstruct_image(m, encode(gray), background="none", limits=LIMITS)
        assert result.novelty == pytest.approx(raw / 0.01, rel=1e-5)
        assert any(w.startswith("novelty:") for w in result.warnings) == warned


@pytest.mark.parametrize("section, message", [({"kind": "silhouette"}, "needs a reference"),
                                              ({"kind": "colour", "reference": 1.0}, "kind"),
                                              ({"reference": -1.0}, "reference"),
                                              ({"warning": 0}, "warning")])
def test_a_wrong_novelty_section_is_refused(model, tmp_path, section, message):
    folder = with_novelty(model.path, tmp_path / "bad", section)
    with pytest.raises(InvalidBundle, match=message):
        read_manifest(folder)
