"""Cut-outs and their cost on photo-like images: how good each GrabCut initialisation is, how much
the bounded working size loses against full resolution, and what a phone photo costs end to end.

With the project installed with its training extras (``make venv``)::

    python benchmarks/bench_cutout.py [--photos DIR] [--composites 40] [--repeats 15]

1. Composites with a ground-truth mask: a built-in model of each category (a node of the shipped
   bundle's graph, rendered grey from a random view by the data writer's renderer) pasted onto a
   random crop of a real photo (``--photos``: a folder with ``images/`` and ``boxes.csv`` in the
   layout of the project's photo set; without one, procedural clutter). Mask IoU of each method:
   the fixed inset rectangle, the border-contrast rectangle (the default) and GrabCut from the
   true box grown by 5 % (what a client's box gives).
2. Real photos (``--photos``): the box of the automatic cut-out against the hand-drawn box of the
   object (box IoU; photos have no ground-truth masks), for each initialisation.
3. The working size: the mask at ``work_side`` (96 px) against GrabCut at 512 px, same init.
4. Cost end to end (``reconstruct_image`` + GLB export, the shipped car bundle, ``background=auto``)
   of JPEGs of 12 MP (3024 x 4032), 2 MP and 0.5 MP made from one photo: median and p90 in ms.

Figures are medians over this machine's noise; nothing here is a pass/fail test.
"""
from __future__ import annotations

import argparse
import csv
import io
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import trimesh
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from service.bundle import newest_shipped  # noqa: E402
from service.geometry.graph import load_graph  # noqa: E402
from service.imaging.background import DEFAULT_PARAMS, mask_box, remove_background  # noqa: E402
from service.imaging.decode import decode_photo  # noqa: E402
from service.inference.model import load_model  # noqa: E402
from service.inference.pipeline import ImageLimits, export_result, reconstruct_image  # noqa: E402
from service.inference.sessions import SessionConfig  # noqa: E402
from training.data.write import random_background, sample_view  # noqa: E402
from training.render import MeshRenderer  # noqa: E402

CATEGORIES = ("car", "bicycle", "motorbike", "aeroplane", "bus", "chair", "diningtable", "sofa")
INITS = ("inset", "contrast", "box")
BIG = 10**9


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else 1.0


def box_iou(a, b) -> float:
    if a is None or b is None:
        return 0.0
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    area = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / area if area else 0.0


def photo_files(photos: Path | None) -> list[Path]:
    if photos is None or not (photos / "images").is_dir():
        return []
    return sorted(p for p in (photos / "images").iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))


def composites(n: int, photos: Path | None, seed: int = 0):
    """(rgb (h, w, 3), gray, mask, box) of ``n`` rendered models on photo crops or clutter."""
    rng = np.random.default_rng(seed)
    backgrounds = [np.asarray(Image.open(p).convert("RGB")) for p in photo_files(photos)]
    graphs = {c: load_graph(newest_shipped(ROOT / "models", c) / "graph.npz") for c in CATEGORIES}
    out = []
    for i in range(n):
        c = CATEGORIES[i % len(CATEGORIES)]
        node = graphs[c].nodes[int(rng.integers(graphs[c].n_nodes))]
        mesh = trimesh.Trimesh(node.vertices, node.faces, process=False)
        h, w = 240, 320
        grey, mask = MeshRenderer(mesh, width=w, height=h).render(sample_view(c, rng), return_mask=True)
        tint = rng.uniform(0.5, 1.3, 3)  # a coloured object, as photos have
        obj = np.clip(grey[..., None] * tint[None, None], 0, 255)
        if backgrounds:
            bg = backgrounds[int(rng.integers(len(backgrounds)))]
            s = rng.uniform(0.3, 1.0) * min(bg.shape[0] / h, bg.shape[1] / w)
            ch, cw = int(h * s), int(w * s)
            y, x = int(rng.integers(0, bg.shape[0] - ch + 1)), int(rng.integers(0, bg.shape[1] - cw + 1))
            back = cv2.resize(bg[y:y + ch, x:x + cw], (w, h), interpolation=cv2.INTER_AREA).astype(np.float64)
        else:
            back = np.repeat(random_background(rng, h, w)[..., None], 3, axis=2).astype(np.float64)
        rgb = np.where(mask[..., None], obj, back).astype(np.uint8)
        gray = np.asarray(Image.fromarray(rgb).convert("L"))
        out.append((rgb, gray, mask, mask_box(mask)))
    return out


def cut(gray, rgb, init: str, truth_box=None, work_side: int = DEFAULT_PARAMS.work_side):
    if init == "box":
        x0, y0, x1, y1 = truth_box
        mx, my = round(0.05 * (x1 - x0)), round(0.05 * (y1 - y0))
        h, w = gray.shape
        box = (max(0, x0 - mx), max(0, y0 - my), min(w, x1 + mx), min(h, y1 + my))
        params = replace(DEFAULT_PARAMS, work_side=work_side)
        return remove_background(gray, "grabcut", params, colour=rgb, box=box)
    params = replace(DEFAULT_PARAMS, init=init, work_side=work_side)  # type: ignore[arg-type]
    return remove_background(gray, "grabcut", params, colour=rgb)


def timed(f, *args, **kw):
    t0 = time.perf_counter()
    out = f(*args, **kw)
    return out, (time.perf_counter() - t0) * 1e3


def table_composites(samples) -> None:
    print(f"\n## 1. Composites with a true mask ({len(samples)} images, 320 x 240)\n")
    print("| initialisation | mask IoU median | mean | IoU < 0.5 | warnings | ms median |")
    print("|---|---|---|---|---|---|")
    for init in INITS:
        ious, ms, warned = [], [], 0
        for rgb, gray, mask, box in samples:
            c, t = timed(cut, gray, rgb, init, box)
            ious.append(iou(c.mask, mask) if c.mask is not None else 0.0)
            warned += c.warning is not None
            ms.append(t)
        a = np.array(ious)
        print(f"| {init} | {np.median(a):.3f} | {a.mean():.3f} | {(a < 0.5).mean():.0%} | {warned} | "
              f"{statistics.median(ms):.1f} |")


def table_photos(photos: Path) -> None:
    rows = list(csv.DictReader((photos / "boxes.csv").open()))
    firsts: dict[str, dict] = {}
    for r in rows:  # one object an image: the largest box
        area = (int(r["x1"]) - int(r["x0"])) * (int(r["y1"]) - int(r["y0"]))
        if r["image"] not in firsts or area > firsts[r["image"]]["area"]:
            firsts[r["image"]] = r | {"area": area}
    print(f"\n## 2. Real photos: the automatic cut-out's box against the object's box ({len(firsts)} images)\n")
    print("| initialisation | box IoU median | mean | box IoU > 0.5 | warnings |")
    print("|---|---|---|---|---|")
    for init in ("inset", "contrast"):
        ious, warned = [], 0
        for name, r in firsts.items():
            photo = decode_photo((photos / "images" / name).read_bytes(), max_bytes=BIG, max_pixels=BIG)
            c = cut(photo.gray, photo.rgb, init)
            truth = tuple(round(int(r[k]) * photo.scale) for k in ("x0", "y0", "x1", "y1"))
            ious.append(box_iou(c.box if c.mask is not None else None, truth))
            warned += c.warning is not None
        a = np.array(ious)
        print(f"| {init} | {np.median(a):.3f} | {a.mean():.3f} | {(a > 0.5).mean():.0%} | {warned} |")


def table_work_size(samples) -> None:
    print("\n## 3. Working size: the mask at 96 px against GrabCut at 512 px (same initialisation)\n")
    print("| initialisation | IoU 96 vs 512, median | min | true-mask IoU at 96 | at 512 | ms at 96 | ms at 512 |")
    print("|---|---|---|---|---|---|---|")
    for init in ("inset", "contrast", "box"):
        ious, small_ms, big_ms, t_small, t_big = [], [], [], [], []
        for rgb, gray, mask, box in samples:
            truth = cv2.resize(mask.astype(np.uint8), (640, 480), interpolation=cv2.INTER_NEAREST).astype(bool)
            g2 = cv2.resize(gray, (640, 480), interpolation=cv2.INTER_LINEAR)
            c2 = cv2.resize(rgb, (640, 480), interpolation=cv2.INTER_LINEAR)
            b2 = tuple(2 * v for v in box)
            small, ts = timed(cut, g2, c2, init, b2, work_side=DEFAULT_PARAMS.work_side)
            full, tf = timed(cut, g2, c2, init, b2, work_side=512)
            if small.mask is not None and full.mask is not None:
                ious.append(iou(small.mask, full.mask))
            t_small.append(iou(small.mask, truth) if small.mask is not None else 0.0)
            t_big.append(iou(full.mask, truth) if full.mask is not None else 0.0)
            small_ms.append(ts)
            big_ms.append(tf)
        print(f"| {init} | {np.median(ious):.3f} | {min(ious):.3f} | {np.median(t_small):.3f} | "
              f"{np.median(t_big):.3f} | {statistics.median(small_ms):.1f} | {statistics.median(big_ms):.1f} |")


def jpeg_of(rgb: np.ndarray, width: int, height: int) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(rgb).resize((width, height), Image.Resampling.BICUBIC).save(buf, format="JPEG", quality=90)
    return buf.getvalue()


def table_cost(photos: Path | None, repeats: int) -> None:
    files = photo_files(photos)
    source = np.asarray(Image.open(files[0]).convert("RGB")) if files else \
        np.repeat(random_background(np.random.default_rng(0), 480, 640)[..., None], 3, axis=2)
    model = load_model(newest_shipped(ROOT / "models", "car"), SessionConfig())
    limits = ImageLimits(max_bytes=BIG, max_pixels=BIG)
    print(f"\n## 4. End to end, shipped car bundle, background=auto, GLB ({repeats} runs each)\n")
    print("| photo | bytes | decode ms | background ms | total ms median | total ms p90 |")
    print("|---|---|---|---|---|---|")
    for label, (w, h) in (("12 MP 3024 x 4032", (3024, 4032)), ("2 MP 1224 x 1632", (1224, 1632)),
                          ("0.5 MP 612 x 816", (612, 816))):
        data = jpeg_of(source if h >= w else source.transpose(1, 0, 2), w, h)
        totals, decodes, backs = [], [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = reconstruct_image(model, data, background="auto", limits=limits)
            export_result(result, "glb")
            totals.append((time.perf_counter() - t0) * 1e3)
            decodes.append(result.timings_ms["decode"])
            backs.append(result.timings_ms["background"])
        p90 = float(np.percentile(totals, 90))
        print(f"| {label} | {len(data):,} | {statistics.median(decodes):.1f} | {statistics.median(backs):.1f} | "
              f"{statistics.median(totals):.1f} | {p90:.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photos", type=Path, default=ROOT.parent / "shared" / "photos")
    ap.add_argument("--composites", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    photos = args.photos if args.photos.is_dir() else None
    print(f"# Cut-out benchmark ({'photos: ' + str(len(photo_files(photos))) if photos else 'no photos'})")
    samples = composites(args.composites, photos)
    table_composites(samples)
    if photos:
        table_photos(photos)
    table_work_size(samples[: max(8, len(samples) // 4)])
    table_cost(photos, args.repeats)


if __name__ == "__main__":
    main()
