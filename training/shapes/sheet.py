"""Contact sheets: every model of a list rendered from one view, tiled, each named underneath.

For looking at procedural families at a glance::

    from training.shapes import generate
    from training.shapes.sheet import contact_sheet
    contact_sheet([(s.name, s.mesh) for s in generate("car", 12)], "/tmp/cars.png")

Meshes are expected in the canonical frame (DESIGN section 2); the default camera then frames
every one of them without clipping (see ``training.data.render``).
"""
from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image, ImageDraw, ImageFont

from training.data.render import THREE_QUARTER, MeshRenderer, View

#: height in pixels of the strip under each tile that holds the model's name
LABEL_HEIGHT = 16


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


def image_sheet(tiles: Sequence[tuple[str, np.ndarray]], path: str | os.PathLike[str], columns: int = 6) -> Path:
    """Write labelled grey images (each (h, w) uint8, all the same size) row by row as one PNG,
    each label under its tile; written to a temporary file, then renamed."""
    if not tiles:
        raise ValueError("a sheet needs at least one tile")
    if columns < 1:
        raise ValueError(f"columns must be at least 1, got {columns}")
    height, width = tiles[0][1].shape
    cols = min(columns, len(tiles))
    rows = math.ceil(len(tiles) / cols)
    cell_h = height + LABEL_HEIGHT
    sheet = Image.new("L", (cols * width, rows * cell_h), 255)
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for i, (name, image) in enumerate(tiles):
        x, y = (i % cols) * width, (i // cols) * cell_h
        sheet.paste(Image.fromarray(np.asarray(image, np.uint8)), (x, y))
        label = _fit(draw, font, name, width - 4)
        text_w = draw.textlength(label, font=font)
        draw.text((x + (width - text_w) / 2, y + height + 2), label, fill=0, font=font)
        if i % cols:  # thin separator between neighbouring tiles
            draw.line([(x, y), (x, y + cell_h - 1)], fill=200)
        if i >= cols:
            draw.line([(x, y), (x + width - 1, y)], fill=200)
    return _write_png(sheet, Path(path))


def _fit(draw: ImageDraw.ImageDraw, font, text: str, max_width: float) -> str:
    """``text``, shortened with an ellipsis until it is at most ``max_width`` pixels wide."""
    if draw.textlength(text, font=font) <= max_width:
        return text
    while text and draw.textlength(text + "...", font=font) > max_width:
        text = text[:-1]
    return text + "..."


def _write_png(image: Image.Image, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            image.save(fh, format="PNG")
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a sheet is for everyone to look at
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path

