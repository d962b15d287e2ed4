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
