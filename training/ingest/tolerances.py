"""What ingestion tolerates and what it reports: ``IngestTolerances`` (every tolerance of the
four steps, in bounding-box-diagonal units), the file kinds it reads, and the records it returns
(``CleanReport``, ``IngestedMesh``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import trimesh

#: file extensions ``load_mesh`` reads (lower case, with the dot)
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".glb", ".gltf", ".obj", ".off", ".ply", ".stl")

#: files larger than this are refused before they are read
DEFAULT_MAX_BYTES = 256 * 2**20

#: files a folder of meshes usually holds beside them (materials, textures, glTF buffers, notes);
#: ``ingest_folder`` passes over them silently
COMPANION_EXTENSIONS: frozenset[str] = frozenset({
    ".mtl", ".bin", ".png", ".jpg", ".jpeg", ".tga", ".bmp", ".tif", ".tiff", ".webp", ".ktx2",
    ".txt", ".md", ".json", ".csv", ".yaml", ".yml", ".log",
})


@dataclass(frozen=True)
class IngestTolerances:
    """Every tolerance of ingestion. Lengths are fractions of the bounding-box diagonal."""

    #: vertices closer than this are one vertex (polygon soups, per-face-corner exports)
    weld_distance: float = 1e-6
    #: a face whose height (2 * area / longest edge) is under this is degenerate
    degenerate_height: float = 1e-9
    #: at least two bounding-box extents must exceed this, or the box is degenerate
    min_extent: float = 1e-9
    #: a vertex-connected part with less than this fraction of the total area is debris ...
    debris_area: float = 1e-4
    #: ... and debris is dropped, smallest first, until this fraction of the area is gone; so a
    #: mesh made of many small fragments (a soup that did not weld) loses at most this much
    debris_total: float = 1e-3
    #: surface points sampled to measure mirror symmetry, and their seed (deterministic)
    symmetry_samples: int = 4096
    symmetry_seed: int = 0
    #: symmetry_error under this: the mesh is treated as mirror-symmetric (snapped, reduced by halves)
    symmetric_below: float = 1e-2
    #: ``front="auto"`` leaves the given convention unless the other axis is better by this much
    auto_margin: float = 1e-4
    #: vertices whose mirror image has a partner this close are snapped to exact mirror pairs
    snap_distance: float = 1e-4
    #: |x| at or under this puts a vertex on the seam X = 0 (cut vertices land within ~1e-16)
    seam_distance: float = 1e-7
    #: a border vertex of the decimated half this close to X = 0 but off it has left the seam:
    #: the half is decimated again with its borders locked
    seam_drift: float = 1e-3
    #: decimation rounds tried to land under the vertex budget
    decimation_rounds: int = 6


TOLERANCES = IngestTolerances()


@dataclass(frozen=True)
class CleanReport:
    """What ``clean_mesh`` changed; counts of the input and of the result."""

    vertices_in: int
    faces_in: int
    vertices: int
    faces: int
    degenerate_faces: int
    duplicate_faces: int
    parts: int
    dropped_parts: int
    flipped_faces: int


@dataclass(frozen=True, eq=False)
class IngestedMesh:
    """One ingested file: a clean mesh in the canonical frame, within the vertex budget.

    ``symmetry_error`` is the mean distance of the mirrored surface (across X = 0) to the surface,
    diagonal-1 units, measured on the canonical mesh before snapping and reduction. ``symmetric``
    says the mesh was treated as symmetric (``symmetry_error < symmetric_below``): its vertex set
    is then exactly mirror-symmetric whenever it was reduced. ``up`` / ``front`` are the input
    axes used (``front`` resolved when ``"auto"`` was asked for); ``scale`` is the factor from the
    file's units to diagonal 1.
    """

    name: str
    source: Path
    mesh: trimesh.Trimesh
    symmetry_error: float
    symmetric: bool
    original_vertices: int
    original_faces: int
    up: str
    front: str
    scale: float
    parts: int
    dropped_parts: int


