"""Step 1 of ingestion, loading: ``load_mesh`` reads one OBJ / OFF / PLY / STL / GLB / glTF file
into a single triangle mesh as parsed, or refuses it with a ``MeshError`` naming the file and the
reason (see the package docstring)."""
from __future__ import annotations

import json
import urllib.parse
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from service.errors import MeshError
from training.ingest.tolerances import DEFAULT_MAX_BYTES, SUPPORTED_EXTENSIONS, TOLERANCES


def load_mesh(path: Path | str, *, max_bytes: int = DEFAULT_MAX_BYTES) -> trimesh.Trimesh:
    """Read one mesh file into a single triangle mesh, as parsed (no welding, no cleaning).

    Parameters
    ----------
    path : path of an OBJ, OFF, PLY, STL, GLB or glTF file (by its extension, any case)
    max_bytes : files larger than this are refused without being read (for glTF, the JSON and
        the local buffers and images it names, together)

    Returns
    -------
    trimesh.Trimesh, built with ``process=False``: ``vertices`` (n, 3) float64, ``faces`` (m, 3)
    int64, every scene node's geometry moved by its transform and concatenated.

    Raises
    ------
    MeshError
        naming the file and what is wrong with it.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if not path.exists():
        raise MeshError(path, "file not found")
    if not path.is_file():
        raise MeshError(path, "not a regular file")
    if ext not in SUPPORTED_EXTENSIONS:
        raise MeshError(path, f"unsupported extension {ext or '(none)'!r} "
                              f"(supported: {', '.join(SUPPORTED_EXTENSIONS)})")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(path, "empty file (0 bytes)")
    if size > max_bytes:
        raise MeshError(path, f"file is {_mib(size)}, larger than the {_mib(max_bytes)} limit")
    if ext == ".gltf":
        _check_gltf_size(path, size, max_bytes)

    kwargs: dict[str, Any] = {"skip_materials": True} if ext == ".obj" else {}
    try:
        scene = trimesh.load_scene(path, file_type=ext[1:], process=False, **kwargs)
    except OSError as exc:
        raise MeshError(path, f"cannot be read ({exc.strerror or exc})") from exc
    except Exception as exc:  # noqa: BLE001 -- every parser failure becomes a MeshError
        raise MeshError(path, f"cannot be parsed as {ext[1:].upper()}: {_parse_reason(exc)}") from exc

    vertices, faces, points = _merge_scene(scene)
    if len(faces) == 0:
        if len(vertices) + points == 0:
            raise MeshError(path, f"parses to nothing as {ext[1:].upper()} (no vertices, no faces)")
        raise MeshError(path, f"point cloud, no faces ({len(vertices) + points} points)")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(path, "faces refer to vertices that do not exist")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        count = int(bad.sum())
        raise MeshError(path, f"{count} {'vertex' if count == 1 else 'vertices'} with NaN or inf coordinates")
    used = vertices[np.unique(faces)]
    extents = used.max(axis=0) - used.min(axis=0)
    diagonal = float(np.linalg.norm(extents))
    if not np.isfinite(diagonal) or diagonal <= 0 or (extents > TOLERANCES.min_extent * diagonal).sum() < 2:
        raise MeshError(path, f"degenerate bounding box (extents {np.array2string(extents, precision=3)})")
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def _parse_reason(exc: Exception) -> str:
    # trimesh asks charset_normalizer to guess the encoding of a text format it cannot decode
    if isinstance(exc, (UnicodeDecodeError, ModuleNotFoundError)):
        return "not text in a known encoding (binary data in a text format?)"
    if isinstance(exc, KeyError):
        return f"missing element or property {exc.args[0]!r}" if exc.args else "missing element or property"
    text = str(exc).strip() or type(exc).__name__
    return text if len(text) <= 200 else text[:200] + "..."


def _check_gltf_size(path: Path, size: int, max_bytes: int) -> None:
    """Refuse a glTF whose local buffers and images together exceed ``max_bytes``."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MeshError(path, f"cannot be parsed as GLTF: not valid JSON ({exc})") from exc
    if not isinstance(doc, dict):
        raise MeshError(path, "cannot be parsed as GLTF: the JSON is not an object")
    total = size
    for entry in [*doc.get("buffers", []), *doc.get("images", [])]:
        uri = entry.get("uri", "") if isinstance(entry, dict) else ""
        if not uri or uri.startswith("data:"):
            continue
        if "://" in uri:
            raise MeshError(path, f"refers to a remote resource {uri!r} (nothing is downloaded)")
        part = path.parent / urllib.parse.unquote(uri)
        total += part.stat().st_size if part.is_file() else 0
    if total > max_bytes:
        raise MeshError(path, f"file and its buffers are {_mib(total)}, "
                              f"larger than the {_mib(max_bytes)} limit")


def _merge_scene(scene: trimesh.Scene) -> tuple[np.ndarray, np.ndarray, int]:
    """(vertices (n, 3) float64, faces (m, 3) int64, count of points without faces) of a scene."""
    vertices, faces, points, offset = [], [], 0, 0
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            points += len(getattr(geometry, "vertices", ()))
            continue
        v = trimesh.transform_points(np.asarray(geometry.vertices, dtype=np.float64), transform)
        f = np.asarray(geometry.faces, dtype=np.int64)
        if np.linalg.det(transform[:3, :3]) < 0:  # a reflection turns the surface inside out
            f = f[:, ::-1]
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    if not faces:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), points
    return np.concatenate(vertices), np.concatenate(faces), points


