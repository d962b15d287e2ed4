"""``training.page_examples``: the page's example pictures and the README's picture set are the
project's own renders, made again by the script (to JPEG's and the ray caster's rounding: the
pixels, not the bytes, are compared, as another processor may round its last bits otherwise)."""
import csv

import numpy as np
from PIL import Image

from training.page_examples import OUT, write_examples, write_photo_set
from training.shapes import CATEGORIES


def test_the_shipped_examples_are_what_the_script_makes(tmp_path):
    for path in write_examples(tmp_path):
        made = np.asarray(Image.open(path).convert("RGB"), float)
        shipped = np.asarray(Image.open(OUT / path.name).convert("RGB"), float)
        assert made.shape == shipped.shape and np.abs(made - shipped).mean() < 2.0, path.name


def test_the_photo_set_has_a_boxed_picture_of_each_category(tmp_path):
    out = write_photo_set(tmp_path / "set")
    rows = list(csv.DictReader((out / "boxes.csv").open()))
    assert [r["category"] for r in rows] == list(CATEGORIES)
    for r in rows:
        with Image.open(out / "images" / r["image"]) as im:
            w, h = im.size
        x0, y0, x1, y1 = (int(r[k]) for k in ("x0", "y0", "x1", "y1"))
        assert 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h and (x1 - x0) * (y1 - y0) > 0.02 * w * h
