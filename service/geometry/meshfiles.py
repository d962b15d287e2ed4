"""The served mesh files, GLB, OBJ and JSON text, written in a fraction of a millisecond.

A served mesh always has the faces of its graph node, so everything that depends on the faces
alone (the GLB's index buffer, the OBJ's ``f`` lines, the JSON's ``faces`` array) is encoded once
per node (``MeshFaces``, kept by ``CategoryGraph.mesh_faces``) and each answer only writes its
vertices. Writing through trimesh took 0.9 ms (GLB), 23 ms (OBJ) and 10 ms (JSON) for a mesh of
2,000 vertices (BENCHMARKS.md); the files are the same meshes (tests/service/test_meshfiles.py
reads them back with trimesh and compares them with trimesh's own).

GLB: glTF 2.0 binary, one mesh of one triangle primitive, ``POSITION`` float32 with its min/max
and uint32 indices, in the canonical frame (+Y up, as glTF). OBJ: ``v`` lines with 8 decimals
(as trimesh writes them), 1-based ``f`` lines, no normals. JSON: ``{"vertices": [[x, y, z], ...],
"faces": [[a, b, c], ...]}`` with vertices to 6 decimals.
"""
from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from functools import cached_property

import numpy as np

_GLB_MAGIC, _GLB_VERSION = 0x46546C67, 2
_JSON_CHUNK, _BIN_CHUNK = 0x4E4F534A, 0x004E4942
_UNSIGNED_INT, _FLOAT = 5125, 5126
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


@dataclass(frozen=True)
class MeshFaces:
    """What the three files need of one faces array (f, 3), each encoded at its first use (a GLB
    answer never pays for the OBJ and JSON text)."""

    faces: np.ndarray  # (f, 3) int64
    n_vertices: int  # the vertex count the faces index (max index + 1)

    @classmethod
    def of(cls, faces: np.ndarray) -> MeshFaces:
        f = np.ascontiguousarray(faces, dtype=np.int64)
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0:
            raise ValueError(f"faces must be (f, 3) non-negative indices, got {f.shape}")
        return cls(faces=f, n_vertices=int(f.max()) + 1)

    @property
    def count(self) -> int:
        return len(self.faces)

    @cached_property
    def glb_indices(self) -> bytes:
        """uint32 little-endian, 3f of them."""
        return self.faces.astype("<u4").tobytes()

    @cached_property
    def obj_faces(self) -> str:
        """``f a b c`` lines, 1-based."""
        return ("f %d %d %d\n" * self.count) % tuple((self.faces + 1).ravel().tolist())

    @cached_property
    def json_faces(self) -> str:
        """``[[a,b,c],...]``."""
        return "[" + ",".join(["[%d,%d,%d]"] * self.count) % tuple(self.faces.ravel().tolist()) + "]"


def _vertices(vertices: np.ndarray, faces: MeshFaces) -> np.ndarray:
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < faces.n_vertices or not np.isfinite(v).all():
        raise ValueError(f"vertices must be ({faces.n_vertices}+, 3) finite numbers, got {v.shape}")
    return v


def glb(vertices: np.ndarray, faces: MeshFaces) -> bytes:
    """Binary glTF 2.0 of one mesh (vertex order kept)."""
    pos = np.ascontiguousarray(_vertices(vertices, faces), dtype="<f4")
    n_index = len(faces.glb_indices)
    doc = {
        "asset": {"version": "2.0", "generator": "image2mesh"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "mesh"}],
        "meshes": [{"name": "mesh", "primitives": [{"attributes": {"POSITION": 1}, "indices": 0, "mode": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": _UNSIGNED_INT, "count": 3 * faces.count, "type": "SCALAR",
             "min": [0], "max": [faces.n_vertices - 1]},
            {"bufferView": 1, "componentType": _FLOAT, "count": len(pos), "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": n_index, "target": _ELEMENT_ARRAY_BUFFER},
            {"buffer": 0, "byteOffset": n_index, "byteLength": pos.nbytes, "target": _ARRAY_BUFFER}],
        "buffers": [{"byteLength": n_index + pos.nbytes}],
    }
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary = faces.glb_indices + pos.tobytes()  # both multiples of 4 bytes
    total = 12 + 8 + len(text) + 8 + len(binary)
    return b"".join((struct.pack("<III", _GLB_MAGIC, _GLB_VERSION, total), struct.pack("<II", len(text), _JSON_CHUNK),
                     text, struct.pack("<II", len(binary), _BIN_CHUNK), binary))


def obj(vertices: np.ndarray, faces: MeshFaces) -> bytes:
    """Wavefront OBJ text of one mesh (vertex order kept, no normals)."""
    v = _vertices(vertices, faces)
    return (("v %.8f %.8f %.8f\n" * len(v)) % tuple(v.ravel().tolist()) + faces.obj_faces).encode()


def json_vertices(vertices: np.ndarray) -> str:
    """``[[x,y,z],...]`` to 6 decimals."""
    v = np.round(np.asarray(vertices, dtype=np.float64), 6) + 0.0  # + 0.0: no "-0.000000"
    return "[" + ",".join(["[%.6f,%.6f,%.6f]"] * len(v)) % tuple(v.ravel().tolist()) + "]"


def json_mesh(vertices: np.ndarray, faces: MeshFaces) -> str:
    """The JSON answer's ``{"vertices": ..., "faces": ...}`` object as text."""
    _vertices(vertices, faces)
    return '{"vertices":' + json_vertices(vertices) + ',"faces":' + faces.json_faces + "}"
