import json

import pytest

pytest.importorskip("torch")

import learning_support as S  # noqa: E402

from training import build  # noqa: E402
from training.cli import build as build_cli  # noqa: E402
from training.cli import build_parser, learn, main, options  # noqa: E402

TINY_TRAINING = ["--cae-epochs", "2", "--classifier-epochs", "4", "--regressor-epochs", "4", "--cae-batch-size", "8",
                 "--head-batch-size", "8", "--finetune-epochs", "2", "--threads", "1", "--no-progress"]


def test_names_match_the_training_side():
    from training.learn.nets.classifier import LOSSES
    from training.learn.train import CAE_TARGETS, HEADS_ON, PRESETS

    assert tuple(PRESETS) == options.PRESET_NAMES == tuple(build.BUILD_PRESETS)
    assert LOSSES == options.CLASSIFIER_LOSSES
    assert (CAE_TARGETS, HEADS_ON) == (options.CAE_TARGETS, options.HEADS_ON)


def test_commands_are_registered():
    parser = build_parser()
    args = parser.parse_args(["build", "car", "--preset", "fast"])
    assert args.func is build_cli.cmd_build and args.category == "car"
    assert parser.parse_args(["evaluate", "b"]).func is learn.cmd_evaluate
    assert parser.parse_args(["export", "r"]).func is learn.cmd_export
    assert parser.parse_args(["train", "--data", "d", "--out", "o"]).func is learn.cmd_train


def test_train_export_evaluate_commands(tmp_path, capsys):
    run, models, report = tmp_path / "run", tmp_path / "models", tmp_path / "report"
    assert main(["train", "--data", str(S.tiny_data()), "--out", str(run), "--preset", "fast", *TINY_TRAINING]) == 0
    assert "train: cae 2 epochs" in capsys.readouterr().out
    assert main(["export", str(run), "--out", str(models), "--version", "v1", "--no-progress"]) == 0
    bundle = models / S.CATEGORY / "v1"
    assert (bundle / "manifest.json").is_file()
    argv = ["export", str(run), "--out", str(models), "--version", "v1p", "--setup", "paper", "--no-progress"]
    assert main(argv) == 0
    final, paper = (json.loads((models / S.CATEGORY / v / "manifest.json").read_text()) for v in ("v1", "v1p"))
    assert (final["training"]["setup"], paper["training"]["setup"]) == ("final", "paper")
    assert final["files"]["encoder.onnx"] != paper["files"]["encoder.onnx"]  # the joint stage moved the encoder
    assert final["files"]["graph.npz"] == paper["files"]["graph.npz"]
    assert main(["evaluate", str(bundle), "--report", str(report), "--geometry-limit", "3", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "evaluate: accuracy" in out and (report / "report.md").is_file() and (report / "figure.png").is_file()
    assert json.loads((report / "metrics.json").read_text())["n_geometry"] == 3


def test_build_runs_the_whole_pipeline(tmp_path, capsys):
    meshes = S.write_meshes(tmp_path / "meshes")
    out = tmp_path / "work"
    argv = ["build", "car", "--meshes", str(meshes), "--preset", "fast", "--out", str(out), "--count", "30",
            "--photo", "0.2", "--workers", "1", "--figure-rows", "2", "--version", "b1", *TINY_TRAINING]
    assert main(argv) == 0
    names = ["graph", "data", "train", "export", "export", "evaluate", "build"]  # the paper's setup, then ours
    steps = [line.split(":")[0] for line in capsys.readouterr().out.splitlines()]
    assert [s for s in steps if s in names] == names
    bundle = out / "models" / "car" / "b1"
    assert (bundle / "manifest.json").is_file() and (out / "report" / "report.md").is_file()
    paper = json.loads((out / "paper_models" / "car" / "b1-paper" / "manifest.json").read_text())
    assert paper["training"]["setup"] == "paper"
    report = (out / "report" / "report.md").read_text()
    assert "## Options compared" in report and "b1-paper" in report and "paper setup" in report
    assert "joint fine-tuning 2 epochs" in report
    # photo-like samples in the data, and both evaluation splits (fast: 40, here all 9 test samples)
    data = json.loads((out / "data" / "manifest.json").read_text())
    assert data["photo"] == 0.2 and data["eval"]["count"] == 9
    assert "## The test splits" in report and report.count("| photo-like |") == 3  # ours, then two bundles
    manifest = json.loads((bundle / "manifest.json").read_text())
    assert manifest["metrics"]["splits"]["photo"]["n_test"] == 9
    # the autoencoder drew clean renders (fast's cae_target): novelty by silhouette, over its test mean
    assert manifest["novelty"]["kind"] == "silhouette"
    assert manifest["novelty"]["reference"] == manifest["metrics"]["novelty"]["silhouette"]["mean"] > 0
    checker = S.check_bundle_module()
    if checker is not None:
        assert checker.check(bundle) == []
    # a second build keeps the graph, the data and the trained run
    assert main([*argv[:-len(TINY_TRAINING) - 2], "--version", "b2", *TINY_TRAINING]) == 0
    assert "graph: kept" in capsys.readouterr().out


def test_build_of_an_unknown_category_without_meshes(tmp_path, capsys):
    assert main(["build", "spaceship", "--out", str(tmp_path)]) == 2
    assert "--meshes" in capsys.readouterr().err


def test_export_and_evaluate_measure_as_many_meshes_as_the_build_preset(tmp_path):
    fast = build.BUILD_PRESETS["fast"].geometry_limit
    assert build.recorded_limit(S.tiny_run()) == fast  # a run's config.json
    assert build.recorded_limit(S.tiny_bundle()) == fast  # a bundle's manifest.json
    assert build.recorded_limit(tmp_path) is None  # neither: all of them
    (tmp_path / "manifest.json").write_text(json.dumps({"training": {"preset": "unknown"}}))
    assert build.recorded_limit(tmp_path) is None


def test_build_reads_meshes_in_their_own_axes(tmp_path):
    """``build --up +z --front +y``: meshes stored Z-up and facing +Y give the graph the same
    meshes stored in the canonical frame give (the axes reach the graph step)."""
    import numpy as np
    import trimesh

    from service.geometry.graph import load_graph

    canonical = S.write_meshes(tmp_path / "canonical")
    rotated = tmp_path / "rotated"
    rotated.mkdir()
    to_z_up = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # (x, y, z) -> (x, -z, y): +Y -> +Z, -Z -> +Y
    for f in sorted(canonical.iterdir()):
        m = trimesh.load(f, process=False)
        trimesh.Trimesh(m.vertices @ to_z_up.T, m.faces, process=False).export(rotated / f.name)
    parser = build_parser()
    graphs = []
    for folder, axes in ((canonical, []), (rotated, ["--up", "+z", "--front", "+y"])):
        args = parser.parse_args(["build", "thing", "--meshes", str(folder), "--preset", "fast", *axes,
                                  "--vertices", "300"])
        out = build.graph_step(args.category, build.BUILD_PRESETS["fast"], tmp_path / folder.name / "graph",
                               meshes=args.meshes, up=args.up, front=args.front, vertices=args.vertices, workers=1)
        graphs.append(load_graph(out))
    a, b = graphs
    assert len(a.nodes) == len(b.nodes)
    for na, nb in zip(a.nodes, b.nodes, strict=True):
        assert np.allclose(na.vertices, nb.vertices, atol=1e-5)
