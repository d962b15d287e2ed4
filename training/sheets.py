"""Labelled sheets of pictures: grey images tiled row by row, each named underneath, written as one
PNG (a temporary file, then a rename). The contact sheets of models (``training.shapes.sheet``) and
of data-set samples (``training.data.sheet``) are both drawn with it."""
from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

LABEL_HEIGHT = 16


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

