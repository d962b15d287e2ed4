"""``training.learn.photo_path``: a photo encoder trained through the bundle's frozen heads; the
new version keeps every other file, routes by the cut-out method in the service and in the
evaluation, and its clean path answers exactly as the bundle it came from."""
import io
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import learning_support as S  # noqa: E402

from training.learn import photo_path  # noqa: E402


@pytest.fixture(scope="module")
def with_photo_path(tmp_path_factory):
    from training.evaluation.evaluate import EvalSettings
    from training.learn.distill import evaluate_metrics

    seen = []

    def evaluate(b, d):
        seen.append(d)
        return evaluate_metrics(b, d, EvalSettings(n_points=2000, geometry_limit=3, workers=1))

    out = photo_path.photo_bundle(S.tiny_bundle(), S.tiny_photo_data(), tmp_path_factory.mktemp("models"),
                                  "0.0.2-photo", photo_path.PhotoPathConfig(epochs=6, batch_size=8, lr=1e-3, threads=1,
                                                                             keep="last"),
                                  evaluate=evaluate, say=lambda _: None)
    assert seen == [S.tiny_photo_data()]
    return out


def _onnx_heads(folder: Path, latent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    import onnxruntime as ort

    run = {n: ort.InferenceSession(str(folder / f"{n}.onnx"), providers=["CPUExecutionProvider"])
           for n in ("classifier", "regressor")}
    return (run["classifier"].run(["logits"], {"latent": latent})[0],
            run["regressor"].run(["kappa"], {"latent": latent})[0])


@pytest.mark.parametrize("quantized", [False, True])
def test_the_torch_heads_answer_as_the_onnx_files_do(tmp_path, quantized):
    import torch

    from training.learn.export import quantize_heads

    folder = tmp_path / "b"
    shutil.copytree(S.tiny_bundle(), folder)
    if quantized:
        quantize_heads(folder)
    latent = np.random.default_rng(1).gamma(2.0, 5.0, (4, 2048)).astype(np.float32)
    classifier, regressor = photo_path.heads_from(folder)
    with torch.no_grad():
        logits, kappa = classifier(torch.from_numpy(latent)).numpy(), regressor(torch.from_numpy(latent)).numpy()
    want_logits, want_kappa = _onnx_heads(folder, latent)
    assert np.allclose(logits, want_logits, atol=1e-3, rtol=1e-4)
    assert np.allclose(kappa, want_kappa, atol=1e-3, rtol=1e-4)
    assert not any(p.requires_grad for p in [*classifier.parameters(), *regressor.parameters()])


def test_the_new_version_keeps_every_file_and_records_the_photo_path(with_photo_path):
    out, base = with_photo_path, S.tiny_bundle()
    manifest = json.loads((out / "manifest.json").read_text())
    before = json.loads((base / "manifest.json").read_text())
    assert manifest["version"] == "0.0.2-photo" and manifest["category"] == S.CATEGORY
    for name, sha in before["files"].items():
        assert manifest["files"][name] == sha and (out / name).read_bytes() == (base / name).read_bytes()
    assert "photo_encoder.onnx" in manifest["files"] and (out / "photo_encoder.onnx").is_file()
    photo = manifest["inference"]["photo"]
    assert 0 < photo["temperature"] <= 1000 and photo["fitted_on"]["samples"] > 0
    # fitted on the held-out pictures a request can bring: those GrabCut cut out
    from training.data.dataset import load_dataset

    held = photo_path.held_out_split(load_dataset(S.tiny_photo_data()))
    assert photo["fitted_on"]["samples"] == len(photo_path.as_served(held)) > 0
    assert photo["novelty"]["kind"] == "silhouette" and photo["novelty"]["reference"] > 0
    record = manifest["training"]["photo_path"]
    assert record["from_version"] == before["version"] and record["train_size"] > 0
    log = record["log"]
    assert log[0]["epoch"] == 0 and len(log) == 7 and [e.get("kept", False) for e in log] == [False] * 6 + [True]
    assert log[-1]["train_loss"] < log[1]["train_loss"]  # it learns (the tiny held-out set is too noisy to say)
    assert manifest["metrics"]["n_geometry"] == 3
    if "size_options" in before:  # the shared files' record, measured on the version they came from
        assert manifest["size_options"] == before["size_options"] | {"measured_on_version": before["version"]}


def test_as_served_keeps_the_pictures_grabcut_cut_out():
    from dataclasses import replace

    from training.data.dataset import load_dataset

    held = photo_path.held_out_split(load_dataset(S.tiny_photo_data()))
    codes = np.resize(np.array([1, 2, 3, 4], np.uint8), len(held))  # clutter kept / lost, photo-like kept / lost
    mixed = photo_path.as_served(replace(held, background=codes))
    assert len(mixed) == int(np.isin(codes, (1, 3)).sum()) and set(mixed.background) <= {1, 3}
    np.testing.assert_array_equal(mixed.sample_id, held.sample_id[np.isin(codes, (1, 3))])
    lost = replace(held, background=np.full(len(held), 4, np.uint8))
    assert len(photo_path.as_served(lost)) == len(held)  # none kept: all of them rather than none


def test_only_pictures_cut_out_from_a_background_take_the_photo_path(with_photo_path):
    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import OnnxBundle

    test = load_dataset(S.tiny_photo_data()).test()
    new, old = OnnxBundle(with_photo_path), OnnxBundle(S.tiny_bundle())
    photo = test.background != 0
    assert photo.any() and (~photo).any()
    routed = new.infer(test.images, batch_size=3, photo=photo)
    clean_only, as_before = new.infer(test.images), old.infer(test.images)
    # the clean pictures: exactly the old bundle's answers; the photo-like ones: the photo encoder's
    assert np.array_equal(routed["logits"][~photo], as_before["logits"][~photo])
    assert np.array_equal(clean_only["kappa"], as_before["kappa"])
    alone = new.infer(test.images[photo], photo=np.ones(int(photo.sum()), bool))
    assert np.allclose(routed["logits"][photo], alone["logits"], atol=1e-5)
    assert not np.allclose(routed["logits"][photo], as_before["logits"][photo], atol=1e-3)
    assert np.array_equal(old.infer(test.images, photo=photo)["logits"], as_before["logits"])  # no photo path


def _png(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def test_the_service_routes_by_the_cut_out_method(with_photo_path):
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image
    from service.inference.sessions import SessionConfig
    from training.data.dataset import load_dataset

    config = SessionConfig(intra_op_threads=1, batching=False)
    new, old = load_model(with_photo_path, config), load_model(S.tiny_bundle(), config)
    assert new.photo_encoder is not None and old.photo_encoder is None
    test = load_dataset(S.tiny_photo_data()).test()
    clean = _png(test.images[int(np.flatnonzero(test.background == 0)[0])])
    limits = ImageLimits(max_bytes=1 << 24, max_pixels=1 << 24)
    a, b = (reconstruct_image(m, clean, background="auto", limits=limits) for m in (new, old))
    assert a.background == "white-border" and a.encoder == b.encoder == "clean"
    assert np.array_equal(a.prediction.logits, b.prediction.logits)
    assert a.prediction.confidence == b.prediction.confidence
    rng = np.random.default_rng(3)
    photo = np.clip(test.images[0].astype(int) * 0 + rng.integers(0, 120, (220, 220)), 0, 255).astype(np.uint8)
    photo[60:160, 50:170] = 230  # a bright object on dark clutter: GrabCut, so the photo encoder
    c, d = (reconstruct_image(m, _png(photo), background="auto", limits=limits) for m in (new, old))
    assert c.background != "white-border" and c.encoder == "photo" and d.encoder == "clean"
    assert c.prediction.temperature == json.loads((with_photo_path / "manifest.json").read_text())[
        "inference"]["photo"]["temperature"]
    assert not np.allclose(c.prediction.logits, d.prediction.logits, atol=1e-4)
    none = reconstruct_image(new, _png(photo), background="none", limits=limits)
    assert none.encoder == "clean"


@pytest.mark.parametrize("drop", ["file", "section"])
def test_the_photo_encoder_and_its_section_go_together(with_photo_path, tmp_path, drop):
    from service.bundle import read_manifest
    from service.errors import InvalidBundle

    folder = tmp_path / "b"
    shutil.copytree(with_photo_path, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    if drop == "file":
        del manifest["files"]["photo_encoder.onnx"]
    else:
        del manifest["inference"]["photo"]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InvalidBundle, match="inference.photo and photo_encoder.onnx"):
        read_manifest(folder)


def test_a_bundle_that_has_a_photo_path_or_a_set_without_photos_is_refused(with_photo_path, tmp_path):
    with pytest.raises(ValueError, match="has a photo path already"):
        photo_path.photo_bundle(with_photo_path, S.tiny_photo_data(), tmp_path, "x",
                                photo_path.PhotoPathConfig(epochs=1))
    with pytest.raises(ValueError, match="no photo-like pictures"):
        photo_path.photo_bundle(S.tiny_bundle(), S.tiny_data(), tmp_path, "y", photo_path.PhotoPathConfig(epochs=1))
    assert not any((tmp_path / S.CATEGORY).iterdir())  # nothing left behind


def test_a_silhouette_photo_path_reads_the_outline_alone(tmp_path):
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image
    from service.inference.sessions import SessionConfig
    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import OnnxBundle

    out = photo_path.photo_bundle(S.tiny_bundle(), S.tiny_photo_data(), tmp_path, "0.0.3-outline",
                                  photo_path.PhotoPathConfig(epochs=1, batch_size=8, threads=1, input="silhouette"),
                                  evaluate=lambda b, d: json.loads((b / "manifest.json").read_text())["metrics"],
                                  say=lambda _: None)
    assert json.loads((out / "manifest.json").read_text())["inference"]["photo"]["input"] == "silhouette"
    test = load_dataset(S.tiny_photo_data()).test()
    photo = test.background != 0
    model = OnnxBundle(out)
    from service.imaging.preprocess import silhouette

    routed = model.infer(test.images, photo=photo)
    outline = model.infer(silhouette(test.images[photo]), photo=np.ones(int(photo.sum()), bool))
    assert np.allclose(routed["logits"][photo], outline["logits"], atol=1e-5)  # silhouette of a silhouette
    served = load_model(out, SessionConfig(intra_op_threads=1, batching=False))
    rng = np.random.default_rng(3)
    picture = rng.integers(0, 120, (220, 220)).astype(np.uint8)
    picture[60:160, 50:170] = 230
    limits = ImageLimits(max_bytes=1 << 24, max_pixels=1 << 24)
    got = reconstruct_image(served, _png(picture), background="auto", limits=limits)
    assert got.encoder == "photo" and set(np.unique(got.network_input)) <= {128, 255}
    clean = reconstruct_image(served, _png(test.images[int(np.flatnonzero(~photo)[0])]), background="auto",
                              limits=limits)
    assert clean.encoder == "clean" and len(np.unique(clean.network_input)) > 2
    with pytest.raises(ValueError, match="input must be one of"):
        photo_path.photo_bundle(S.tiny_bundle(), S.tiny_photo_data(), tmp_path, "z",
                                photo_path.PhotoPathConfig(epochs=1, input="mask"))
    with pytest.raises(ValueError, match="keep must be one of"):
        photo_path.photo_bundle(S.tiny_bundle(), S.tiny_photo_data(), tmp_path, "z",
                                photo_path.PhotoPathConfig(epochs=1, keep="first"))


def test_a_wider_photo_encoder_starts_as_the_bundles_own_and_is_served_wide(tmp_path):
    import onnx

    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import OnnxBundle

    config = photo_path.PhotoPathConfig(epochs=0, threads=1, encoder_channels=(16, 24))
    out = photo_path.photo_bundle(S.tiny_bundle(), S.tiny_photo_data(), tmp_path, "0.0.4-wide", config,
                                  evaluate=lambda b, d: json.loads((b / "manifest.json").read_text())["metrics"],
                                  say=lambda _: None)
    widths = [i.dims[0] for i in onnx.load(str(out / "photo_encoder.onnx")).graph.initializer
              if i.name.endswith(".weight")]
    assert widths == [16, 24, 32]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["training"]["photo_path"]["config"]["encoder_channels"] == [16, 24]
    from training.evaluation.report import photo_path_section

    assert "started from that encoder, widened to 16 / 24 / 32 channels" in "\n".join(photo_path_section(manifest))
    # no epoch trained: the widened photo encoder answers as the bundle's own encoder does
    test = load_dataset(S.tiny_photo_data()).test()
    photo = np.ones(len(test), bool)
    wide, narrow = OnnxBundle(out).infer(test.images, photo=photo), OnnxBundle(S.tiny_bundle()).infer(test.images)
    assert np.allclose(wide["kappa"], narrow["kappa"], atol=1e-4)
    assert np.allclose(wide["logits"], narrow["logits"], atol=1e-4)


def test_the_report_finds_the_ground_truth_in_the_new_version_when_the_sets_graph_is_gone(tmp_path):
    """The data set's recorded graph file was removed (its bundle version retired): the evaluation
    takes the staged bundle's own graph, and the report must read it where the version now is."""
    from training.cli import main

    data = tmp_path / "data"
    shutil.copytree(S.tiny_photo_data(), data)
    manifest = json.loads((data / "manifest.json").read_text())
    manifest["graph_path"] = str(tmp_path / "retired" / "graph.npz")
    (data / "manifest.json").write_text(json.dumps(manifest))
    shutil.copytree(S.tiny_bundle(), tmp_path / "base")
    report = tmp_path / "report"
    assert main(["photo-path", str(tmp_path / "base"), "--data", str(data), "--out", str(tmp_path / "models"),
                 "--version", "0.0.5-moved", "--epochs", "0", "--threads", "1", "--geometry-limit", "2",
                 "--workers", "1", "--report", str(report)]) == 0
    assert (report / "figure.png").is_file() and (report / "report.md").is_file()
    assert not any(p.name.startswith(".") for p in (tmp_path / "models" / S.CATEGORY).iterdir())


def test_the_command_writes_the_new_version_and_its_report_from_one_evaluation(tmp_path, capsys):
    from training.cli import main

    report = tmp_path / "report"
    assert main(["photo-path", str(S.tiny_bundle()), "--data", str(S.tiny_photo_data()), "--out", str(tmp_path),
                 "--version", "0.0.4-cli", "--epochs", "1", "--batch-size", "8", "--threads", "1",
                 "--keep", "last", "--geometry-limit", "3", "--workers", "1", "--report", str(report),
                 "--compare", str(S.tiny_bundle())]) == 0
    out = tmp_path / S.CATEGORY / "0.0.4-cli"
    manifest = json.loads((out / "manifest.json").read_text())
    # the report's metrics are the manifest's, and its table holds both versions (the tiny set has
    # its test split alone, photo-like and clean pictures mixed)
    assert json.loads((report / "metrics.json").read_text()) == manifest["metrics"]
    text = (report / "report.md").read_text()
    old = json.loads((S.tiny_bundle() / "manifest.json").read_text())["version"]
    rows = [r for r in text.splitlines() if r.startswith(("| 0.0.4-cli |", f"| {old} |"))]
    assert [r.split("|")[1].strip() for r in rows] == ["0.0.4-cli", old]
    assert rows[0].split("|")[5:] != rows[1].split("|")[5:]  # the old bundle evaluated again, without the path
    assert (report / "figure.png").is_file() and str(out) in text
    assert "## Photo path" in text and "at the kept epoch 1 " in text and "reading grey pictures" in text
    count = json.loads((S.tiny_photo_data() / "manifest.json").read_text())["count"]
    assert f"`{S.tiny_photo_data()}`: {count} samples" in text  # the evaluated set's own size
    assert f"photo-path: {report / 'report.md'}" in capsys.readouterr().out


def test_decide_makes_a_version_whose_photo_path_answers_by_expected_distance(with_photo_path, tmp_path, capsys):
    from service.bundle import read_manifest
    from service.errors import InvalidBundle
    from service.inference.decision import choose, distance_matrix
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image, result_json
    from service.inference.sessions import SessionConfig
    from training.cli import main
    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import EvalSettings, OnnxBundle, evaluate_bundle

    assert main(["decide", str(with_photo_path), "--photo-decision", "expected_distance", "--candidates", "3", "--data",
                 str(S.tiny_photo_data()), "--out", str(tmp_path), "--version", "0.0.5-ed", "--geometry-limit", "3",
                 "--workers", "1", "--report", str(tmp_path / "report"), "--compare", str(with_photo_path)]) == 0
    out = tmp_path / S.CATEGORY / "0.0.5-ed"
    report = (tmp_path / "report" / "report.md").read_text()
    assert "least expected distance" in report and "expected-distance decision among the top 3" in report
    manifest, before = (json.loads((b / "manifest.json").read_text()) for b in (out, with_photo_path))
    for name, sha in before["files"].items():  # every file byte for byte
        assert manifest["files"][name] == sha and (out / name).read_bytes() == (with_photo_path / name).read_bytes()
    assert manifest["inference"]["photo"]["decision"] == "expected_distance"
    assert manifest["inference"]["photo"]["decision_candidates"] == 3
    assert manifest["inference"]["photo"]["temperature"] == before["inference"]["photo"]["temperature"]
    assert manifest["training"]["source"]["kind"] == "decision"
    assert manifest["training"]["source"]["bundle_version"] == before["version"]
    assert "decide:" in capsys.readouterr().out
    # the evaluation serves the photo-like pictures by the rule, the clean ones by the arg max
    test = load_dataset(S.tiny_photo_data()).test()
    photo = test.background != 0
    logits = OnnxBundle(out).infer(test.images, photo=photo)["logits"]
    graph = OnnxBundle(out).graph
    want = logits.argmax(axis=1)
    want[photo] = choose(logits[photo], manifest["inference"]["photo"]["temperature"], distance_matrix(graph), 3)
    ev = evaluate_bundle(out, S.tiny_photo_data(), settings=EvalSettings(n_points=2000, geometry_limit=3, workers=1),
                         progress=False)
    np.testing.assert_array_equal(ev.samples["predicted"], want)
    assert ev.metrics["accuracy"] == pytest.approx(float(np.mean(want == test.index)))
    assert ev.metrics["decision"]["argmax_accuracy"] == pytest.approx(float(np.mean(logits.argmax(1) == test.index)))
    # the service: the photo path answers by the rule and says what the arg max was
    config = SessionConfig(intra_op_threads=1, batching=False)
    model = load_model(out, config)
    rng = np.random.default_rng(3)
    picture = rng.integers(0, 120, (220, 220)).astype(np.uint8)
    picture[60:160, 50:170] = 230
    limits = ImageLimits(max_bytes=1 << 24, max_pixels=1 << 24)
    answer = reconstruct_image(model, _png(picture), background="auto", limits=limits)
    assert answer.encoder == "photo" and answer.prediction.distances is not None
    body = result_json(answer)
    assert body["decision"]["rule"] == "expected_distance"
    assert body["template_index"] == int(choose(answer.prediction.logits, answer.prediction.temperature,
                                                distance_matrix(graph), 3))
    assert body["template_index"] in np.argsort(-answer.prediction.logits)[:3] and body["decision"]["candidates"] == 3
    assert body["decision"]["argmax_index"] == int(np.argmax(answer.prediction.logits))
    clean = reconstruct_image(model, _png(test.images[int(np.flatnonzero(~photo)[0])]), background="auto",
                              limits=limits)
    assert clean.encoder == "clean" and clean.prediction.distances is None  # the clean path keeps the arg max
    # refused: the same rule again, a bundle without a photo path, a bad rule
    assert main(["decide", str(out), "--photo-decision", "expected_distance", "--candidates", "3", "--data",
                 str(S.tiny_photo_data()), "--out", str(tmp_path), "--version", "0.0.6"]) == 2
    assert "already decides by expected_distance among 3" in capsys.readouterr().err
    assert main(["decide", str(out), "--photo-decision", "argmax", "--candidates", "3", "--data",
                 str(S.tiny_photo_data()), "--out", str(tmp_path), "--version", "0.0.6"]) == 2
    assert "candidates goes with expected_distance" in capsys.readouterr().err
    assert main(["decide", str(S.tiny_bundle()), "--photo-decision", "expected_distance", "--data",
                 str(S.tiny_photo_data()), "--out", str(tmp_path), "--version", "0.0.7"]) == 2
    assert "no photo path" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / S.CATEGORY).iterdir()) == ["0.0.5-ed"]  # nothing else left behind
    broken = json.loads((out / "manifest.json").read_text())
    broken["inference"]["photo"]["decision"] = "median"
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "manifest.json").write_text(json.dumps(broken))
    with pytest.raises(InvalidBundle, match="decision"):
        read_manifest(tmp_path / "broken")


def test_decide_prices_a_wrong_index_given_or_fitted_against_a_floor(with_photo_path, tmp_path, capsys):
    from service.inference.decision import choose, distance_matrix
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image, result_json
    from service.inference.sessions import SessionConfig
    from training.cli import main
    from training.data.dataset import load_dataset
    from training.evaluation.evaluate import EvalSettings, OnnxBundle, evaluate_bundle
    from training.learn.decision import INDEX_WEIGHTS

    data = S.tiny_photo_data()
    common = ["--data", str(data), "--out", str(tmp_path), "--geometry-limit", "3", "--workers", "1"]
    # fitted: the floor is the bundle the photo path came from, on the held-out pictures GrabCut kept
    # (here the tiny photo path is less accurate on them than the clean bundle: a floor it cannot
    # keep is refused, a margin below it is not)
    fitting = ["decide", str(with_photo_path), "--photo-decision", "expected_distance", "--candidates", "3",
               "--index-weight", "fit", "--accuracy-floor", str(S.tiny_bundle())]
    assert main([*fitting, "--version", "0.0.8-fit", *common]) == 2
    assert "keeps the index accuracy at" in capsys.readouterr().err
    assert main([*fitting, "--accuracy-margin", "-50", "--version", "0.0.8-fit", *common,
                 "--report", str(tmp_path / "report")]) == 0
    out = tmp_path / S.CATEGORY / "0.0.8-fit"
    manifest = json.loads((out / "manifest.json").read_text())
    fit = manifest["training"]["source"]["decision"]["index_weight_fit"]
    weight = fit["index_weight"]
    assert weight in INDEX_WEIGHTS and manifest["training"]["source"]["decision"]["index_weight"] == weight
    assert manifest["inference"]["photo"].get("decision_index_weight", 0.0) == weight
    held = photo_path.held_out_split(load_dataset(data))
    held = held.subset(held.background == 3)
    assert fit["samples"] == len(held) > 0
    old = OnnxBundle(S.tiny_bundle())
    photo = np.ones(len(held), bool)
    floor = float(np.mean(old.choose(old.infer(held.images, photo=photo)["logits"], photo) == held.index))
    assert fit["floor"] == {"of": old.manifest["version"], "accuracy": pytest.approx(floor), "margin_points": -50.0}
    new = OnnxBundle(out)
    logits = new.infer(held.images, photo=photo)["logits"]
    distances = distance_matrix(new.graph)
    for row in fit["table"]:  # each weight as the rule serves it
        chosen = choose(logits, new.photo_temperature, distances, 3, row["index_weight"])
        assert row["accuracy"] == pytest.approx(np.mean(chosen == held.index))
        assert row["distance"] == pytest.approx(np.mean(distances[held.index, chosen]))
    passing = [row for row in fit["table"] if row["accuracy"] >= floor - 0.5 - 1e-12]
    assert weight == min(passing, key=lambda row: (row["distance"], -row["index_weight"]))["index_weight"]
    report = (tmp_path / "report" / "report.md").read_text()
    if weight:  # (the tiny bundle's fit gives 50: as accurate as the arg max, on 6 pictures)
        assert f"A wrong index is priced at **w = {weight:g}**" in report and "minus 50 points" in report
    # given: the evaluation and the service choose with it, and the answer says so
    assert main(["decide", str(with_photo_path), "--photo-decision", "expected_distance", "--candidates", "3",
                 "--index-weight", "0.5", "--version", "0.0.9-w", *common]) == 0
    out = tmp_path / S.CATEGORY / "0.0.9-w"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["inference"]["photo"]["decision_index_weight"] == 0.5
    assert "index_weight_fit" not in manifest["training"]["source"]["decision"]
    test = load_dataset(data).test()
    is_photo = test.background != 0
    logits = OnnxBundle(out).infer(test.images, photo=is_photo)["logits"]
    want = logits.argmax(axis=1)
    want[is_photo] = choose(logits[is_photo], manifest["inference"]["photo"]["temperature"], distances, 3, 0.5)
    ev = evaluate_bundle(out, data, settings=EvalSettings(n_points=2000, geometry_limit=3, workers=1), progress=False)
    np.testing.assert_array_equal(ev.samples["predicted"], want)
    assert ev.metrics["decision"]["index_weight"] == 0.5
    rng = np.random.default_rng(3)
    picture = rng.integers(0, 120, (220, 220)).astype(np.uint8)
    picture[60:160, 50:170] = 230
    answer = reconstruct_image(load_model(out, SessionConfig(intra_op_threads=1, batching=False)), _png(picture),
                               background="auto", limits=ImageLimits(max_bytes=1 << 24, max_pixels=1 << 24))
    body = result_json(answer)
    assert answer.encoder == "photo" and body["decision"]["index_weight"] == 0.5
    assert body["template_index"] == int(choose(answer.prediction.logits, answer.prediction.temperature, distances,
                                                3, 0.5))
    # recalibrated: the temperature fitted again on the held-out pictures GrabCut cut out, then
    # the rule as given; the same rule again is no refusal then
    from training.learn.calibration import fit_temperature

    assert main(["decide", str(out), "--photo-decision", "expected_distance", "--candidates", "3",
                 "--index-weight", "0.5", "--recalibrate", "--version", "0.0.9-wr", *common]) == 0
    again = json.loads((tmp_path / S.CATEGORY / "0.0.9-wr" / "manifest.json").read_text())
    logits = OnnxBundle(out).infer(held.images, photo=photo)["logits"]
    assert again["inference"]["photo"]["temperature"] == pytest.approx(fit_temperature(logits, held.index))
    assert again["inference"]["photo"]["fitted_on"]["samples"] == len(held)
    assert again["inference"]["photo"]["decision_index_weight"] == 0.5
    assert again["training"]["source"]["decision"]["recalibrated"] == {
        "temperature": {"before": manifest["inference"]["photo"]["temperature"],
                        "after": again["inference"]["photo"]["temperature"]}, "samples": len(held)}
    capsys.readouterr()
    # refused, each with its reason, nothing left behind
    for extra, reason in ((["--index-weight", "0.5", "--accuracy-floor", str(S.tiny_bundle())],
                           "go with --index-weight fit"),
                          (["--index-weight", "0.5"],
                           "already decides by expected_distance among 3, index weight 0.5")):
        assert main(["decide", str(out), "--photo-decision", "expected_distance", "--candidates", "3", *extra,
                     "--version", "0.1.0", *common]) == 2
        assert reason in capsys.readouterr().err
    assert main(["decide", str(out), "--photo-decision", "argmax", "--index-weight", "1", "--version", "0.1.0",
                 *common]) == 2
    assert "an index weight goes with expected_distance" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["decide", str(out), "--photo-decision", "expected_distance", "--index-weight", "-1", "--version",
              "0.1.0", *common])
    assert "a number >= 0 or fit" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / S.CATEGORY).iterdir()) == ["0.0.8-fit", "0.0.9-w", "0.0.9-wr"]
