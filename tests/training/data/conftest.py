import numpy as np
import pytest
import trimesh

from service.geometry.frame import to_canonical
from service.geometry.graph import save_graph
from training.graph import fit
from training.graph.build import GraphSettings, InputMesh, build_graph


@pytest.fixture(scope="module")
def graph_path(tmp_path_factory):
    rng = np.random.default_rng(3)
    meshes = []
    for i in range(4):
        base = [trimesh.creation.icosphere(2), trimesh.creation.box().subdivide().subdivide(),
                trimesh.creation.capsule(1.0, 0.4, count=[12, 12]), trimesh.creation.cylinder(0.5, 1.5, sections=24)][i]
        v = to_canonical(base.vertices * rng.uniform(0.5, 1.5, 3))
        meshes.append(InputMesh(f"m{i}", v, np.asarray(base.faces)))
    settings = GraphSettings(fit=fit.FitSettings(iterations=5, n_source_samples=500, n_target_samples=500, n_eval=500),
                             min_degree=2, max_degree=3)
    g = build_graph("car", meshes, settings, workers=1)
    return save_graph(g, tmp_path_factory.mktemp("graph") / "graph.npz")
