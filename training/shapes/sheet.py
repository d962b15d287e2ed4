"""Contact sheets: every model of a list rendered from one view, tiled, each named underneath.

For looking at procedural families at a glance::

    from training.shapes import generate
    from training.shapes.sheet import contact_sheet
    contact_sheet([(s.name, s.mesh) for s in generate("car", 12)], "/tmp/cars.png")

Meshes are expected in the canonical frame (DESIGN section 2); the default camera then frames
every one of them without clipping (see ``training.render``).
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import trimesh

from training.render import THREE_QUARTER, MeshRenderer, View
from training.sheets import image_sheet

#: height in pixels of the strip under each tile that holds the model's name


def contact_sheet(meshes: Sequence[tuple[str, trimesh.Trimesh]], path: str | os.PathLike[str],
                  view: View = THREE_QUARTER, tile: tuple[int, int] = (256, 192), columns: int = 6,
                  supersample: int = 2) -> Path:
    """Render each mesh from ``view`` and write the tiles, row by row, as one PNG.

    Parameters
    ----------
    meshes : sequence of (name, trimesh.Trimesh)
        Names are printed under the tiles (cut to fit the tile width).
    path : path-like
        Where to write the PNG; written to a temporary file in the same folder and then renamed,
        so a reader never sees a half-written sheet. Parent folders are created.
    view : View
        One camera for every tile (default: three-quarter front view, azimuth 35, elevation 20).
    tile : (width, height)
        Size of each rendering in pixels.
    columns : int
        Tiles per row (fewer when there are fewer meshes).
    supersample : int
        Anti-aliasing factor passed to ``MeshRenderer``.

    Returns
    -------
    Path
        ``path``. The image is 8-bit grey, ``columns' * tile[0]`` wide and
        ``rows * (tile[1] + LABEL_HEIGHT)`` high, with ``columns' = min(columns, len(meshes))``.
    """
    if not meshes:
        raise ValueError("contact_sheet needs at least one mesh")
    width, height = tile
    tiles = [(str(name), MeshRenderer(mesh, width=width, height=height, supersample=supersample).render(view))
             for name, mesh in meshes]
    return image_sheet(tiles, path, columns=columns)
