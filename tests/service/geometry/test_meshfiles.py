"""The served mesh files (``service.geometry.meshfiles``): the meshes trimesh reads back are the
ones written, and the same as trimesh's own files of them."""
from __future__ import annotations

import io
import json
import struct

import numpy as np
import pytest
import trimesh

from service.geometry import meshfiles
from service.geometry.meshfiles import MeshFaces


@pytest.fixture(scope="module")
def mesh() -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=3)
    rng = np.random.default_rng(0)
    return trimesh.Trimesh(m.vertices * rng.uniform(0.5, 1.5, 3) + rng.normal(0, 1e-3, m.vertices.shape),
                           m.faces, process=False)


def _load(body: bytes, file_type: str) -> trimesh.Trimesh:
    loaded = trimesh.load(io.BytesIO(body), file_type=file_type, process=False, force="mesh")
    assert isinstance(loaded, trimesh.Trimesh)
    return loaded


def test_glb_is_the_mesh_and_valid_gltf(mesh: trimesh.Trimesh) -> None:
    body = meshfiles.glb(mesh.vertices, MeshFaces.of(mesh.faces))
    back = _load(body, "glb")
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.vertices, mesh.vertices.astype(np.float32))
    magic, version, total = struct.unpack("<III", body[:12])
    assert (magic, version, total) == (0x46546C67, 2, len(body)) and len(body) % 4 == 0
    n = struct.unpack("<I", body[12:16])[0]
    doc = json.loads(body[20:20 + n])
    pos = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    assert pos["min"] == mesh.vertices.astype(np.float32).min(axis=0).tolist()  # glTF requires both
    assert pos["max"] == mesh.vertices.astype(np.float32).max(axis=0).tolist()
    # the same mesh as trimesh's own file of it
    theirs = _load(mesh.export(file_type="glb"), "glb")
    np.testing.assert_array_equal(theirs.vertices, back.vertices)
    np.testing.assert_array_equal(theirs.faces, back.faces)


def test_obj_is_the_mesh(mesh: trimesh.Trimesh) -> None:
    body = meshfiles.obj(mesh.vertices, MeshFaces.of(mesh.faces))
    back = _load(body, "obj")
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-8)
    assert body.decode().splitlines()[0].startswith("v ")
    theirs = _load(mesh.export(file_type="obj", include_normals=False, include_texture=False, header=None).encode(),
                   "obj")
    np.testing.assert_allclose(theirs.vertices, back.vertices, atol=1e-8)


def test_json_mesh_parses_to_the_rounded_mesh(mesh: trimesh.Trimesh) -> None:
    vertices = mesh.vertices.copy()
    vertices[0] = [-1e-9, 2.5e-7, -0.0]  # rounds to zeros: no "-0.000000"
    doc = json.loads(meshfiles.json_mesh(vertices, MeshFaces.of(mesh.faces)))
    assert doc["faces"] == mesh.faces.tolist()
    assert doc["vertices"] == np.round(vertices, 6).tolist()
    assert "-0.000000" not in meshfiles.json_mesh(vertices, MeshFaces.of(mesh.faces))


@pytest.mark.parametrize("write", [meshfiles.glb, meshfiles.obj, meshfiles.json_mesh])
def test_bad_vertices_are_refused(write, mesh: trimesh.Trimesh) -> None:
    faces = MeshFaces.of(mesh.faces)
    bad = mesh.vertices.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        write(bad, faces)
    with pytest.raises(ValueError):
        write(mesh.vertices[:10], faces)  # fewer vertices than the faces index


def test_bad_faces_are_refused() -> None:
    with pytest.raises(ValueError, match="faces"):
        MeshFaces.of(np.array([[0, 1]]))
    with pytest.raises(ValueError, match="faces"):
        MeshFaces.of(np.array([[0, -1, 2]]))
