"""The page's example pictures (``service/api/static/examples/``): photo-like renders of built-in
models, made by the same renderer as the photo-like training data, so the project ships no third-
party photo. ``python -m training.page_examples [OUT]`` writes them again, the same bytes each time
(seeded)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

#: (category, which built-in model, azimuth, elevation, seed)
EXAMPLES = (("car", 0, 35.0, 12.0, 3), ("chair", 1, 30.0, 20.0, 5), ("aeroplane", 0, 140.0, 18.0, 2))
OUT = Path(__file__).resolve().parents[1] / "service" / "api" / "static" / "examples"


def write_examples(out: Path = OUT, width: int = 480, height: int = 360) -> list[Path]:
    from training.data.photo import render_photo
    from training.render import View
    from training.shapes import generate

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for category, index, azimuth, elevation, seed in EXAMPLES:
        shape = list(generate(category, index + 1, seed=0))[index]
        rgb, _ = render_photo(shape.mesh, View(azimuth=azimuth, elevation=elevation), np.random.default_rng(seed),
                              width=width, height=height)
        path = out / f"{category}.jpg"
        tmp = path.with_suffix(".tmp.jpg")
        Image.fromarray(rgb).save(tmp, quality=85)
        tmp.replace(path)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in write_examples(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT):
        print(f"wrote {p} ({p.stat().st_size // 1024} KB)")


def write_photo_set(out: Path, seed: int = 3, width: int = 480, height: int = 360) -> Path:
    """A folder in the layout of the project's photo set (``images/``, ``boxes.csv``) with one
    photo-like render per category, of a built-in model drawn with ``seed`` (not the shipped
    graphs' seed 0), boxed by its visible pixels: for ``benchmarks/photo_sheet.py --overview``."""
    from training.data.photo import render_photo
    from training.render import View
    from training.shapes import CATEGORIES, generate

    (out / "images").mkdir(parents=True, exist_ok=True)
    rows = ["image,category,x0,y0,x1,y1,occluded,notes"]
    rng = np.random.default_rng(seed)
    for category in CATEGORIES:
        shape = next(iter(generate(category, 1, seed=seed)))
        view = View(azimuth=float(rng.uniform(20, 160)), elevation=float(rng.uniform(8, 25)))
        rgb, mask = render_photo(shape.mesh, view, rng, width=width, height=height)
        ys, xs = np.nonzero(mask)
        name = f"{category}.jpg"
        Image.fromarray(rgb).save(out / "images" / name, quality=90)
        rows.append(f"{name},{category},{xs.min()},{ys.min()},{xs.max() + 1},{ys.max() + 1},no,{shape.name}")
    (out / "boxes.csv").write_text("\n".join(rows) + "\n")
    return out
