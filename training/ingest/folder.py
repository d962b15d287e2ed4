"""The four steps of ingestion in order: ``ingest_mesh`` for one file, ``ingest_folder`` for a
folder of them."""
from __future__ import annotations

import logging
import time
from pathlib import Path

import trimesh

from service.errors import MeshError
from service.geometry.frame import axis_rotation, parse_axis
from training.ingest.clean import clean_mesh
from training.ingest.decimate import reduce_mesh
from training.ingest.frame import canonicalise, snap_mirror_pairs, symmetry_error
from training.ingest.load import load_mesh
from training.ingest.tolerances import (
    COMPANION_EXTENSIONS,
    DEFAULT_MAX_BYTES,
    SUPPORTED_EXTENSIONS,
    TOLERANCES,
    IngestedMesh,
    IngestTolerances,
)

log = logging.getLogger("image2mesh.ingest")

def ingest_mesh(path: Path | str, *, up: str = "+y", front: str = "-z", budget: int = 2500,
                max_bytes: int = DEFAULT_MAX_BYTES, snap: bool = True,
                tolerances: IngestTolerances = TOLERANCES) -> IngestedMesh:
    """Load, clean, canonicalise and reduce one file (module docstring).

    ``snap``: when the canonical mesh is symmetric (``symmetry_error < symmetric_below``), make
    near mirror pairs of vertices exact pairs first (``snap_mirror_pairs``).

    Raises ``MeshError`` for a file that cannot be used, ``ValueError`` for bad ``up``/``front``.
    """
    path = Path(path)
    _check_axes(up, front)
    start = time.perf_counter()
    raw = load_mesh(path, max_bytes=max_bytes)
    try:
        clean, report = clean_mesh(raw, tolerances=tolerances)
        canonical, front_used, scale = canonicalise(clean, up=up, front=front, tolerances=tolerances)
        error = symmetry_error(canonical, axis=0, centre=0.0, tolerances=tolerances)
        symmetric = error < tolerances.symmetric_below
        if symmetric and snap:
            vertices = snap_mirror_pairs(canonical.vertices, distance=tolerances.snap_distance)
            canonical = trimesh.Trimesh(vertices=vertices, faces=canonical.faces, process=False)
        reduced = reduce_mesh(canonical, budget, symmetric=symmetric, tolerances=tolerances)
    except ValueError as exc:
        raise MeshError(path, str(exc)) from exc
    log.info("%s: %d -> %d vertices, %d parts (%d dropped), symmetry error %.2e, %.2f s",
             path.name, len(raw.vertices), len(reduced.vertices), report.parts, report.dropped_parts,
             error, time.perf_counter() - start)
    return IngestedMesh(name=path.stem, source=path, mesh=reduced, symmetry_error=error, symmetric=symmetric,
                        original_vertices=len(raw.vertices), original_faces=len(raw.faces), up=up,
                        front=front_used, scale=scale, parts=report.parts - report.dropped_parts,
                        dropped_parts=report.dropped_parts)


def ingest_folder(folder: Path | str, *, up: str = "+y", front: str = "-z", budget: int = 2500,
                  skip_bad: bool = False, max_bytes: int = DEFAULT_MAX_BYTES, snap: bool = True,
                  tolerances: IngestTolerances = TOLERANCES) -> list[IngestedMesh]:
    """Ingest every mesh file directly inside ``folder`` (not its sub-folders), sorted by name.

    Every regular, non-hidden file is a candidate except companions (``COMPANION_EXTENSIONS``:
    materials, textures, glTF buffers, notes), which are passed over. A candidate that cannot be
    used (including an unsupported extension, or a second file with the same stem) raises its
    ``MeshError``; with ``skip_bad=True`` it is logged as a warning on ``image2mesh.ingest``,
    naming the file and the reason, and skipped.

    Returns
    -------
    list of IngestedMesh, sorted by ``name`` (the file stem). Raises ``MeshError`` on the folder
    when it is not a folder, holds no candidate, or no candidate could be used.
    """
    folder = Path(folder)
    _check_axes(up, front)
    if not folder.is_dir():
        raise MeshError(folder, "not a folder")
    candidates = sorted(p for p in folder.iterdir()
                        if p.is_file() and not p.name.startswith(".")
                        and p.suffix.lower() not in COMPANION_EXTENSIONS)
    if not candidates:
        raise MeshError(folder, f"no mesh files in the folder ({', '.join(SUPPORTED_EXTENSIONS)})")
    meshes: dict[str, IngestedMesh] = {}
    for path in candidates:
        try:
            if path.stem in meshes:
                raise MeshError(path, f"same name as {meshes[path.stem].source.name}")
            meshes[path.stem] = ingest_mesh(path, up=up, front=front, budget=budget, max_bytes=max_bytes,
                                            snap=snap, tolerances=tolerances)
        except MeshError as exc:
            if not skip_bad:
                raise
            log.warning("skipping %s: %s", exc.path, exc.reason)
    if not meshes:
        raise MeshError(folder, f"no usable mesh (all {len(candidates)} files refused)")
    return [meshes[name] for name in sorted(meshes)]


def _check_axes(up: str, front: str) -> None:
    if up == "auto":
        raise ValueError("up must be given (+x, -x, +y, -y, +z, -z); only front can be 'auto'")
    axis_rotation(up, front if front != "auto" else ("-z" if parse_axis(up)[2] == 0 else "-y"))
