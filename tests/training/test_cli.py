import json
import subprocess
import sys

import numpy as np
import trimesh

from service.geometry.graph import load_graph
from training.cli import main

FAST = ["--workers", "1", "--iterations", "4", "--samples", "400", "--min-degree", "1", "--max-degree", "2"]


def write_family(folder, k=3):
    folder.mkdir()
    rng = np.random.default_rng(0)
    for i in range(k):
        m = [trimesh.creation.icosphere(2), trimesh.creation.box().subdivide(),
             trimesh.creation.capsule(count=[10, 10])][i]
        m.apply_scale(rng.uniform(0.5, 2.0, 3))
        m.export(folder / f"model_{i}.obj")
    return folder


def test_graph_command_writes_graph_summary_and_picture(tmp_path, capsys):
    meshes = write_family(tmp_path / "in")
    out = tmp_path / "out"
    assert main(["graph", "--category", "thing", "--meshes", str(meshes), "--out", str(out), *FAST]) == 0
    g = load_graph(out / "graph.npz")
    assert g.n_nodes == 3 and [n.name for n in g.nodes] == ["model_0", "model_1", "model_2"]
    summary = json.loads((out / "graph.json").read_text())
    assert summary["nodes"] == 3 and summary["edges"] == g.n_edges
    assert (out / "graph.png").stat().st_size > 10_000
    assert "3 nodes" in capsys.readouterr().out


def test_bad_mesh_is_named_and_nothing_is_written(tmp_path, capsys):
    meshes = write_family(tmp_path / "in")
    (meshes / "broken.obj").write_text("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "out"
    assert main(["graph", "--category", "thing", "--meshes", str(meshes), "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err
    assert "broken.obj" in err and "Traceback" not in err
    assert not (out / "graph.npz").exists()


def test_skip_bad_goes_on_without_the_bad_file(tmp_path, caplog):
    meshes = write_family(tmp_path / "in")
    cloud = trimesh.PointCloud(np.random.default_rng(0).random((50, 3)))
    (meshes / "cloud.ply").write_bytes(cloud.export(file_type="ply"))
    out = tmp_path / "out"
    argv = ["graph", "--category", "thing", "--meshes", str(meshes), "--out", str(out), "--skip-bad", "--no-plot"]
    assert main([*argv, *FAST]) == 0
    assert load_graph(out / "graph.npz").n_nodes == 3
    assert "cloud.ply" in caplog.text


def test_bad_axis_is_a_usage_error(tmp_path, capsys):
    try:
        main(["graph", "--category", "x", "--out", str(tmp_path), "--up", "sideways"])
    except SystemExit as e:
        assert e.code == 2
    assert "sideways" in capsys.readouterr().err


def test_console_script_is_installed():
    r = subprocess.run([sys.executable, "-m", "training.cli", "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "graph" in r.stdout and "shapes" in r.stdout
