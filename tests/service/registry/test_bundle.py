import json
import shutil
import sys

import numpy as np
import pytest
from onnx import TensorProto, helper

from service.bundle import is_label, newest_shipped, shipped_bundles
from service.errors import InvalidBundle
from service.serving import validate_bundle
from tests.service.bundles import write_head, write_manifest
from tests.service.helpers import SHARED, rehash, relabel


@pytest.fixture
def bundle(tmp_path, bundle_cache):
    return relabel(bundle_cache("car", "1"), tmp_path / "b", "1")


def problems(folder, **kw) -> str:
    with pytest.raises(InvalidBundle) as e:
        validate_bundle(folder, **kw)
    return "\n".join(e.value.problems)


def edit_manifest(folder, **changes):
    m = json.loads((folder / "manifest.json").read_text())
    for key, value in changes.items():
        m[key] = value
    (folder / "manifest.json").write_text(json.dumps(m))


def test_the_fixture_bundle_passes_every_check(bundle):
    m = validate_bundle(bundle, category="car")
    assert (m.category, m.version, m.n_nodes) == ("car", "1", 3)
    assert m.metrics.baselines.template_ffd.iou == pytest.approx(0.45)


@pytest.mark.skipif(not (SHARED / "conformance" / "check_bundle.py").is_file(), reason="no shared/ beside the repo")
def test_the_fixture_bundle_passes_the_outside_check(bundle):
    sys.path.insert(0, str(SHARED / "conformance"))
    try:
        import check_bundle
    finally:
        sys.path.pop(0)
    assert check_bundle.check(bundle) == []


def test_labels():
    assert is_label("2026.12.14-1") and is_label("a" * 64)
    assert not any(is_label(x) for x in ("", ".", "..", "a/b", "a b", "a" * 65, "é"))


def test_no_manifest_or_not_json(bundle):
    (bundle / "manifest.json").write_text("{not json")
    assert "not JSON" in problems(bundle)
    (bundle / "manifest.json").unlink()
    assert "no manifest.json" in problems(bundle)


@pytest.mark.parametrize("field, value, says", [
    ("version", "..", "version"),
    ("version", "a/b", "version"),
    ("input", {"height": 256, "width": 220, "channels": 1}, "input.height"),
    ("graph", {"nodes": 1, "ffd_grid": [4, 4, 4], "symmetric": True}, "graph.nodes"),
    ("metrics", {"accuracy": 0.5}, "metrics.precision"),
    ("files", {}, "files"),
    ("created_at", "yesterday", "created_at"),
    ("blend", {"gain": 1.5}, "blend.gain"),
    ("shrink", {"node_gains": [1.0, 0.5, 1.2]}, "shrink.node_gains"),
    ("shrink", {"node_gains": [1.0, 0.5]}, "2 values for 3 graph nodes"),
])
def test_manifest_fields_are_checked(bundle, field, value, says):
    edit_manifest(bundle, **{field: value})
    assert says in problems(bundle)


def test_a_missing_field(bundle):
    m = json.loads((bundle / "manifest.json").read_text())
    del m["software"]
    (bundle / "manifest.json").write_text(json.dumps(m))
    assert "software" in problems(bundle)


def test_sha256_missing_and_unlisted_files(bundle):
    (bundle / "graph.npz").write_bytes((bundle / "graph.npz").read_bytes() + b"x")
    assert "graph.npz: sha256 differs" in problems(bundle)
    rehash(bundle)
    (bundle / "notes.txt").write_text("hello")
    assert "notes.txt is not listed" in problems(bundle)
    (bundle / "notes.txt").unlink()
    (bundle / "regressor.onnx").unlink()
    assert "regressor.onnx is listed in the manifest but missing" in problems(bundle)


def test_category_must_match_where_pushed(bundle):
    assert "pushed to 'chair'" in problems(bundle, category="chair")


def test_damaged_onnx_fails_the_checker(bundle):
    (bundle / "encoder.onnx").write_bytes((bundle / "encoder.onnx").read_bytes()[:2000])
    rehash(bundle)
    assert "encoder.onnx: not a valid ONNX model" in problems(bundle)


def test_wrong_input_name(bundle):
    w = helper.make_tensor("w", TensorProto.FLOAT, [2048, 3], np.zeros(2048 * 3, np.float32))
    graph = helper.make_graph([helper.make_node("MatMul", ["z", "w"], ["logits"])], "c",
                              [helper.make_tensor_value_info("z", TensorProto.FLOAT, ["N", 2048])],
                              [helper.make_tensor_value_info("logits", TensorProto.FLOAT, ["N", 3])], [w])
    import onnx

    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8),
              str(bundle / "classifier.onnx"))
    rehash(bundle)
    assert "classifier.onnx: inputs are ['z'], want ['latent']" in problems(bundle)


def test_outputs_must_agree_with_k(bundle):
    edit_manifest(bundle, graph={"nodes": 4, "ffd_grid": [4, 4, 4], "symmetric": True})
    found = problems(bundle)
    assert "classifier.onnx: output 'logits' has shape ['N', 3], want [N, 4]" in found
    assert "regressor.onnx: output 'kappa' has shape ['N', 99], want [N, 100]" in found
    assert "graph.npz has 3 nodes, the manifest says K = 4" in found


def test_a_fixed_batch_axis_is_refused(bundle, tmp_path):
    rng = np.random.default_rng(0)
    write_head(bundle / "classifier.onnx", rng, "logits", rng.normal(0, 1, (2048, 3)), np.zeros(3))
    import onnx

    m = onnx.load(str(bundle / "classifier.onnx"))
    for vi in (m.graph.input[0], m.graph.output[0]):
        vi.type.tensor_type.shape.dim[0].dim_value = 1
    onnx.save(m, str(bundle / "classifier.onnx"))
    rehash(bundle)
    assert "fixed batch axis 1, want dynamic" in problems(bundle)


def test_graph_npz_with_pickles_is_refused(bundle):
    np.savez(bundle / "graph.npz", names=np.array([{"a": 1}], dtype=object))
    rehash(bundle)
    assert "graph.npz:" in problems(bundle)


def test_graph_of_another_category(bundle, bundle_cache):
    shutil.copy(bundle_cache("chair", "1") / "graph.npz", bundle / "graph.npz")
    rehash(bundle)
    assert "graph.npz is of category 'chair'" in problems(bundle)


def test_smoke_inference_must_be_finite(bundle):
    rng = np.random.default_rng(0)
    write_head(bundle / "regressor.onnx", rng, "kappa", np.zeros((2048, 99)), np.full(99, np.nan))
    rehash(bundle)
    assert "smoke inference: kappa is not finite" in problems(bundle)


def test_shipped_bundles_and_the_newest(tmp_path, bundle_cache):
    models = tmp_path / "models"
    for version, day in (("a", "2026-01-02"), ("b", "2026-01-01")):
        relabel(bundle_cache("car", "1"), models / "car" / version, version)
        write_manifest(models / "car" / version, "car", version, 3, created_at=f"{day}T00:00:00+00:00")
    (models / "car" / "empty").mkdir()
    assert [p.name for p in shipped_bundles(models)] == ["a", "b"]
    assert newest_shipped(models, "car") == models / "car" / "a"
    assert newest_shipped(models, "chair") is None and shipped_bundles(models, "../x") == []
