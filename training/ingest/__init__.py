"""Mesh ingestion (this package): a folder of users' CAD files -> clean canonical meshes for the category graph.

One file goes through four steps, each a function of its own in a module of its own (``load``,
``clean``, ``frame``, ``decimate``; ``folder`` runs them in order, ``tolerances`` holds every
tolerance and the records they return):

1. ``load_mesh`` reads OBJ / OFF / PLY / STL / GLB / glTF and merges a scene into one mesh
   (every node's transform applied, reflections keep their outward side). It refuses, with a
   ``MeshError`` naming the file and the reason, what cannot be used: a missing, unreadable,
   empty or too large file (the size is checked before anything is read), an unsupported
   extension, a parser failure, a file with no faces ("point cloud, no faces"), NaN or inf
   coordinates, a degenerate bounding box.
2. ``clean_mesh`` repairs what real CAD exports get wrong: vertices duplicated by polygon-soup
   exports are welded (within ``weld_distance`` of the bounding-box diagonal); degenerate faces
   (repeated corners, height under ``degenerate_height``), duplicate faces (the same three corners
   in either winding: two-sided sheets keep one side) and unreferenced vertices are removed; tiny
   debris parts may be dropped (see ``IngestTolerances.debris_area``); every other disconnected
   part is kept, because together they are the object. Winding is made consistent across every
   manifold edge of a part and each part is then turned so that its signed volume about its own
   area centroid is positive: for a closed part that is exactly "normals point out"; for an open
   part (a box without its top, a single sheet) it is a best effort, "normals point away from the
   part's centre", and a flat sheet keeps whichever side it had. Open surfaces are accepted.
3. ``canonicalise`` rotates into the canonical frame of DESIGN section 2 (+Y up, front towards
   -Z) from explicit ``up`` / ``front`` axis names, or with ``front="auto"`` (see
   ``auto_front``), then centres the bounding box and scales its diagonal to 1, so a model in
   metres and the same model in tens of units end identical.
4. ``reduce_mesh`` brings the mesh to a vertex budget by quadric decimation without losing its
   mirror symmetry: a symmetric mesh is cut at X = 0, its x >= 0 half decimated, the seam put
   back on X = 0 exactly, the half mirrored and welded to itself along the seam, so that the
   result's vertex set is exactly mirror-symmetric.

``ingest_folder`` runs the four over a folder and returns ``IngestedMesh`` records sorted by name.

Units: after step 3 every length, and every tolerance below, is in bounding-box-diagonal units.
Tolerances of steps 1-2 are relative to the input's own diagonal, so they do not depend on the
file's unit either. Every tolerance lives in ``IngestTolerances``.

Not thread-safe: fast-simplification keeps its mesh in module state, so run ingestion in
separate processes, never in threads of one process.
"""
from training.ingest.clean import clean_mesh
from training.ingest.decimate import reduce_mesh
from training.ingest.folder import ingest_folder, ingest_mesh
from training.ingest.frame import auto_front, canonicalise, snap_mirror_pairs, symmetry_error
from training.ingest.load import load_mesh
from training.ingest.tolerances import (
    COMPANION_EXTENSIONS,
    DEFAULT_MAX_BYTES,
    SUPPORTED_EXTENSIONS,
    TOLERANCES,
    CleanReport,
    IngestedMesh,
    IngestTolerances,
)

__all__ = ["COMPANION_EXTENSIONS", "DEFAULT_MAX_BYTES", "SUPPORTED_EXTENSIONS", "TOLERANCES", "CleanReport",
           "IngestTolerances", "IngestedMesh", "auto_front", "canonicalise", "clean_mesh", "ingest_folder",
           "ingest_mesh", "load_mesh", "reduce_mesh", "snap_mirror_pairs", "symmetry_error"]
