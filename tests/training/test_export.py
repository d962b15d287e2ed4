import hashlib
import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
ort = pytest.importorskip("onnxruntime")

import learning_support as S  # noqa: E402

from service.geometry.graph import load_graph  # noqa: E402
from training.evaluation.evaluate import EvalSettings  # noqa: E402
from training.learn.export import ExportError, export_bundle, novelty_section, write_onnx_files  # noqa: E402
from training.learn.nets.latent_norm import LatentStandardizer  # noqa: E402
from training.learn.train import load_weights  # noqa: E402

K = 3
#: file -> (input name, input shape, output name, output shape), batch as "N"
CONTRACT = {"encoder.onnx": ("image", ["N", 1, 220, 220], "latent", ["N", 2048]),
            "classifier.onnx": ("latent", ["N", 2048], "logits", ["N", K]),
            "regressor.onnx": ("latent", ["N", 2048], "kappa", ["N", 96 + K]),
            "decoder.onnx": ("latent", ["N", 2048], "reconstruction", ["N", 1, 220, 220])}


@pytest.fixture(scope="module")
def onnx_dir(tmp_path_factory):
    models, _ = load_weights(S.tiny_run())
    folder = tmp_path_factory.mktemp("onnx")
    write_onnx_files(models, folder)
    return folder, models


def _session(path):
    return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])


@pytest.mark.parametrize("name", list(CONTRACT))
def test_onnx_matches_torch_on_random_inputs(onnx_dir, name):
    folder, models = onnx_dir
    module = {"encoder.onnx": models["cae"].encoder, "classifier.onnx": models["classifier"],
              "regressor.onnx": models["regressor"], "decoder.onnx": models["cae"].decoder}[name]
    in_name, in_shape, out_name, out_shape = CONTRACT[name]
    s = _session(folder / name)
    (i,), (o,) = s.get_inputs(), s.get_outputs()
    assert (i.name, i.type, o.name, o.type) == (in_name, "tensor(float)", out_name, "tensor(float)")
    assert isinstance(i.shape[0], str) and i.shape[1:] == in_shape[1:] and o.shape[1:] == out_shape[1:]
    rng = np.random.default_rng(0)
    for n in (1, 5):  # the batch axis is dynamic
        if name == "encoder.onnx":
            x = rng.uniform(-1, 1, (n, 1, 220, 220)).astype(np.float32)
        elif isinstance(getattr(module, "norm", None), LatentStandardizer):  # latents like the fitted ones
            mean, std = module.norm.mean.numpy(), module.norm.std.numpy()
            x = np.maximum(mean + std * rng.uniform(-2, 2, (n, 2048)), 0).astype(np.float32)
        else:  # latents are ReLU outputs: non-negative
            x = rng.uniform(0, 3, (n, 2048)).astype(np.float32)
        got = s.run([out_name], {in_name: x})[0]
        with torch.no_grad():
            want = module(torch.from_numpy(x)).numpy()
        assert got.dtype == np.float32 and got.shape == tuple([n, *out_shape[1:]])
        assert np.abs(got - want).max() <= 1e-4


def test_bundle_follows_the_contract():
    bundle = S.tiny_bundle()
    assert bundle.parent.name == S.CATEGORY and bundle.name == "0.0.1-test"
    m = json.loads((bundle / "manifest.json").read_text())
    for name, sha in m["files"].items():
        assert hashlib.sha256((bundle / name).read_bytes()).hexdigest() == sha
    assert set(m["files"]) == {"encoder.onnx", "classifier.onnx", "regressor.onnx", "decoder.onnx", "graph.npz",
                               "training.json"}
    assert m["graph"] == {**m["graph"], "nodes": K, "ffd_grid": [4, 4, 4], "symmetric": True}
    assert m["input"] == {**m["input"], "height": 220, "width": 220, "channels": 1}
    assert m["training"]["preset"] == "fast" and m["training"]["seed"] == 0
    assert m["training"]["data_size"] == S.N_SAMPLES
    assert m["training"]["data_sampler"]["label_margin"] == 0.75 and "nearest" in m["training"]["data_sampler"]["kind"]
    assert {"torch", "onnxruntime", "numpy"} <= set(m["software"])
    for key in ("accuracy", "precision", "recall", "cae_mse", "kappa_mse", "dist3d", "iou"):
        assert isinstance(m["metrics"][key], float)
    assert set(m["metrics"]["baselines"]) == {"template", "template_ffd"}
    assert load_graph(bundle / "graph.npz").n_nodes == K
    assert m["inference"] == {"mirror": True} and m["metrics"]["mirror"] is True  # the default, as evaluated
    assert not [p for p in bundle.parent.iterdir() if p.name.startswith(".")]  # no staging left behind
    checker = S.check_bundle_module()
    if checker is None:
        pytest.skip("no shared/conformance/check_bundle.py in this checkout")
    assert checker.check(bundle) == []


def test_size_options_are_compared_with_the_unchanged_export(tmp_path):
    plain = S.tiny_bundle()
    bundle, evaluation = export_bundle(S.tiny_run(), tmp_path, version="small", quantize=True, graph_float16=True,
                                       settings=EvalSettings(n_points=1000, geometry_limit=4), progress=False)
    opts = evaluation.manifest["size_options"]
    assert opts["quantize"] and opts["graph_float16"] and isinstance(opts["within_tolerance"], bool)
    assert set(opts["reference_metrics"]) >= {"accuracy", "iou"} and "iou" in opts["relative_change"]
    for name in ("classifier.onnx", "regressor.onnx"):
        assert (bundle / name).stat().st_size < 0.35 * (plain / name).stat().st_size
    with np.load(bundle / "graph.npz") as z:
        assert z["correspondences"].dtype == np.float16 and z["lattice"].dtype == np.float64
    checker = S.check_bundle_module()
    if checker is not None:
        assert checker.check(bundle) == []


def test_an_unchanged_bundle_exports_again_with_size_options(tmp_path):
    plain = S.tiny_bundle()
    settings = EvalSettings(n_points=1000, geometry_limit=4)
    again, evaluation = export_bundle(plain, tmp_path, version="again", settings=settings, progress=False)
    for name in ("encoder.onnx", "classifier.onnx", "regressor.onnx", "decoder.onnx", "graph.npz"):
        assert (again / name).read_bytes() == (plain / name).read_bytes()
    source = evaluation.manifest["training"]["source"]
    assert source["kind"] == "bundle" and source["version"] == plain.name
    assert source["manifest_sha256"] == hashlib.sha256((plain / "manifest.json").read_bytes()).hexdigest()
    before = json.loads((plain / "manifest.json").read_text())
    assert evaluation.metrics["accuracy"] == before["metrics"]["accuracy"]  # same files, same data
    assert json.loads((again / "training.json").read_text()) == json.loads((plain / "training.json").read_text())

    small, evaluation = export_bundle(plain, tmp_path, version="small", quantize=True, settings=settings,
                                      progress=False)
    assert (small / "regressor.onnx").stat().st_size < 0.35 * (plain / "regressor.onnx").stat().st_size
    assert evaluation.manifest["size_options"]["reference_metrics"]["accuracy"] == before["metrics"]["accuracy"]
    with pytest.raises(ExportError, match="size options cannot be exported again"):
        export_bundle(small, tmp_path, version="twice", quantize=True, progress=False)
    assert not (tmp_path / S.CATEGORY / "twice").exists()


def test_int8_weights_round_only_the_weights(tmp_path):
    import onnx

    from training.learn.export import export_onnx, int8_weights
    from training.learn.nets import build_regressor

    torch.manual_seed(0)
    head = build_regressor(K).eval()
    path = tmp_path / "r.onnx"
    export_onnx(head, torch.zeros((2, 2048)), path, "latent", "kappa")
    model = int8_weights(onnx.load(path))
    weights = [i for i in model.graph.initializer if i.data_type == onnx.TensorProto.INT8 and len(i.dims) == 2]
    assert len(weights) == 2 and {n.op_type for n in model.graph.node} >= {"DequantizeLinear", "Gemm"}
    onnx.save(model, tmp_path / "q.onnx")
    assert (tmp_path / "q.onnx").stat().st_size < 0.3 * path.stat().st_size
    x = np.random.default_rng(2).normal(size=(16, 2048)).astype(np.float32)
    want = _session(path).run(["kappa"], {"latent": x})[0]
    got = _session(tmp_path / "q.onnx").run(["kappa"], {"latent": x})[0]
    # per-channel rounding of the weights: errors of a few tenths of a percent of the output spread
    assert 0 < np.abs(got - want).max() < 0.02 * want.std()


def test_latent_norm_heads_export_with_parity(tmp_path):
    from training.learn.export import export_onnx
    from training.learn.nets import build_classifier

    torch.manual_seed(0)
    head = build_classifier(K, latent_norm=True).eval()
    head.norm.fit(torch.rand((20, 2048)) * 30)
    export_onnx(head, torch.zeros((2, 2048)), tmp_path / "c.onnx", "latent", "logits")
    x = np.random.default_rng(1).uniform(0, 30, (4, 2048)).astype(np.float32)
    with torch.no_grad():
        want = head(torch.from_numpy(x)).numpy()
    assert np.abs(_session(tmp_path / "c.onnx").run(["logits"], {"latent": x})[0] - want).max() <= 1e-4


def test_an_existing_version_is_never_overwritten():
    bundle = S.tiny_bundle()
    stamp = (bundle / "manifest.json").read_bytes()
    with pytest.raises(ExportError, match="already exists"):
        export_bundle(S.tiny_run(), bundle.parents[1], version=bundle.name, progress=False)
    assert (bundle / "manifest.json").read_bytes() == stamp


def test_a_graph_other_than_the_datas_is_refused(tmp_path):
    other = tmp_path / "graph.npz"
    other.write_bytes(S.tiny_graph().read_bytes() + b"\0")
    with pytest.raises(ExportError, match="sha256"):
        export_bundle(S.tiny_run(), tmp_path / "models", graph=other, progress=False)


def test_the_services_own_validation_accepts_the_bundle():
    serving = pytest.importorskip("service.serving")
    manifest = serving.validate_bundle(S.tiny_bundle(), category=S.CATEGORY)
    assert manifest.n_nodes == K


def test_a_mirror_bundle_evaluates_the_mean_of_both_views(tmp_path):
    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import OnnxBundle

    mirror = S.tiny_bundle()
    single, evaluation = export_bundle(mirror, tmp_path, version="single", mirror=False,
                                       settings=EvalSettings(n_points=1000, geometry_limit=4), progress=False)
    assert evaluation.manifest["inference"] == {"mirror": False} and evaluation.metrics["mirror"] is False
    images = load_dataset(S.tiny_data()).test().images[:5]
    both, one = OnnxBundle(mirror).infer(images), OnnxBundle(single)
    plain, flipped = one.infer(images), one.infer(images[:, :, ::-1].copy())
    for key in ("logits", "kappa"):
        np.testing.assert_allclose(both[key], (plain[key] + flipped[key]) / 2, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(both["cae_se"], plain["cae_se"], rtol=1e-6)  # the CAE's error of the image itself


def test_quantize_can_keep_the_classifier_float32(tmp_path):
    plain = S.tiny_bundle()
    bundle, evaluation = export_bundle(plain, tmp_path, version="regressor-only", quantize=True,
                                       quantized_heads=("regressor",),
                                       settings=EvalSettings(n_points=1000, geometry_limit=4), progress=False)
    assert (bundle / "classifier.onnx").read_bytes() == (plain / "classifier.onnx").read_bytes()
    assert (bundle / "regressor.onnx").stat().st_size < 0.35 * (plain / "regressor.onnx").stat().st_size
    opts = evaluation.manifest["size_options"]
    assert opts["quantized_heads"] == ["regressor"] and opts["relative_change"]["accuracy"] == 0
    with pytest.raises(ExportError, match="quantized heads"):
        export_bundle(plain, tmp_path, version="none", quantize=True, quantized_heads=("decoder",), progress=False)


@pytest.mark.parametrize("target, photo, kind", [("clean", 0.25, "silhouette"), ("input", 0.25, None),
                                                 ("clean", 0, None)])
def test_novelty_by_silhouette_only_for_an_autoencoder_that_drew_clean_renders_of_photos(target, photo, kind):
    config = {"train": {"cae_target": target}, "data": {"photo": photo}}
    metrics = {"novelty": {"silhouette": {"mean": 0.05, "score_p99": 3.5}, "pixels": {"mean": 0.1, "score_p99": 2}}}
    section = novelty_section(config, metrics)
    assert (section and section["kind"]) == kind
    if kind:
        assert section["reference"] == 0.05
    assert novelty_section(config, {}) is None  # before the evaluation
