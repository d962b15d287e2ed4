"""A contact sheet of random samples of a data set, each labelled with its id and node index."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from training.sheets import image_sheet

from .dataset import load_dataset


def sample_sheet(folder: Path, path: Path, count: int = 24, seed: int = 0, columns: int = 6) -> Path:
    """Write ``count`` random samples of the set in ``folder`` as a PNG at ``path``."""
    data = load_dataset(folder)
    pick = np.sort(np.random.default_rng(seed).choice(len(data), size=min(count, len(data)), replace=False))
    split = ("train", "test")
    tiles = [(f"#{data.sample_id[i]} c={data.index[i]} {split[data.split[i]]}", data.images[i]) for i in pick]
    return image_sheet(tiles, path, columns=columns)
