"""Contact sheets of real photos through the service's pipeline, one JPEG per category: the photo with
its box | the network's input (the cut-out) | the mesh from two views | template, confidence,
novelty, warnings and time; with ``--before``, the same columns of an earlier run beside them.

With the project installed with its training extras (``make venv``)::

    python benchmarks/photo_sheet.py PHOTOS OUTDIR [--no-box] [--dump RUN.npz] [--before OLD.npz]
    python benchmarks/photo_sheet.py PHOTOS /tmp/sheets --overview docs/overview.png
    python benchmarks/photo_sheet.py PHOTOS /tmp/x --code-root OLD_CHECKOUT --no-box --dump OLD.npz

PHOTOS is a folder in the layout of the project's photo set (``images/`` and ``boxes.csv``:
``image,category,x0,y0,x1,y1,...``); one row per boxed object, reconstructed with the newest bundle
of its category in ``models/``, ``background=auto``, sending the object's box unless ``--no-box``.
``--code-root`` imports ``service`` from another checkout (an older commit: called without a box,
as the old API had none); ``--dump`` keeps a run's rows for a later ``--before``. Photos above
``--max-mp`` megapixels (default 50) are left out (the old code took minutes on large ones).
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[1]
THUMB_W, ROW_H = 180, 135


def run(photos: Path, code_root: Path, use_box: bool, max_mp: float, models_dir: Path | None = None,
        categories: list[str] | None = None) -> list[dict]:
    """One dict a boxed object: image, category, net (220, 220) uint8, vertices, faces, text."""
    sys.path.insert(0, str(code_root))
    sys.path.insert(1, str(ROOT))
    import service.inference.pipeline as pipeline
    from service.bundle import newest_shipped
    from service.imaging.preprocess import WHITE_LEVEL  # a cut-out with no pixel darker kept nothing
    from service.inference.model import load_model
    from service.inference.sessions import SessionConfig

    seen: list[np.ndarray] = []  # the network's input of the last request, as the pipeline made it
    preprocess = pipeline.preprocess
    pipeline.preprocess = lambda *a, **k: seen.append(preprocess(*a, **k)) or seen[-1]  # type: ignore[assignment]
    models: dict = {}
    limits = pipeline.ImageLimits(max_bytes=10**9, max_pixels=10**9)
    rows = []
    for r in csv.DictReader((photos / "boxes.csv").open()):
        path, cat = photos / "images" / r["image"], r["category"]
        if categories and cat not in categories:
            continue
        box = tuple(int(r[k]) for k in ("x0", "y0", "x1", "y1"))
        with Image.open(path) as im:
            mp = im.size[0] * im.size[1] / 1e6
        row = {"image": r["image"], "category": cat, "box": box}
        if mp > max_mp:
            rows.append(row | {"text": f"{mp:.1f} MP: left out (over {max_mp:g} MP)"})
            continue
        if cat not in models:
            models[cat] = load_model(newest_shipped(models_dir or ROOT / "models", cat), SessionConfig())
        model = models[cat]
        t0 = time.perf_counter()
        kw = {"box": box} if use_box else {}
        result = pipeline.reconstruct_image(model, path.read_bytes(), background="auto", limits=limits, **kw)
        ms = (time.perf_counter() - t0) * 1e3
        p = result.prediction
        novelty = getattr(result, "novelty", None)
        warnings = getattr(result, "warnings", [])
        encoder = getattr(result, "encoder", None)  # the bundle's clean or photo path (older code: none)
        text = (f"{model.graph.nodes[p.node].name}\np = {p.confidence:.2f}"
                + (f", novelty {novelty:.1f}" if novelty is not None else "")
                + f"\n{result.background}{f' ({encoder})' if encoder else ''}, {ms:.0f} ms"
                + "".join(f"\n! {w.split(':')[0]}" for w in warnings))
        answer = {"template": model.graph.nodes[p.node].name, "confidence": float(p.confidence), "ms": ms,
                  "novelty": None if novelty is None else float(novelty), "method": result.background,
                  "encoder": encoder, "warnings": len(warnings), "empty": bool(seen[-1].min() >= WHITE_LEVEL)}
        rows.append(row | answer | {"net": seen[-1], "vertices": result.mesh.final, "faces": result.mesh.faces,
                                    "text": text})
        print(f"{r['image']} {cat}: {text.replace(chr(10), ' | ')}", flush=True)
    return rows


def dump(rows: list[dict], path: Path) -> None:
    arrays = {}
    for i, r in enumerate(rows):
        for k in ("net", "vertices", "faces"):
            if k in r:
                arrays[f"{i}_{k}"] = r[k]
    meta = [{k: v for k, v in r.items() if k not in ("net", "vertices", "faces")} for r in rows]
    np.savez_compressed(path, meta=json.dumps(meta), **arrays)


def load(path: Path) -> list[dict]:
    z = np.load(path, allow_pickle=False)
    rows = json.loads(str(z["meta"]))
    for i, r in enumerate(rows):
        for k in ("net", "vertices", "faces"):
            if f"{i}_{k}" in z.files:
                r[k] = z[f"{i}_{k}"]
    return rows


def _views(r: dict) -> list[Image.Image]:
    import trimesh

    from training.render import MeshRenderer, View

    if "vertices" not in r:
        return []
    renderer = MeshRenderer(trimesh.Trimesh(r["vertices"], r["faces"], process=False), width=THUMB_W,
                            height=ROW_H - 10)
    return [Image.fromarray(renderer.render(View(azimuth=a, elevation=e))).convert("RGB")
            for a, e in ((35, 20), (90, 5))]


def _block(sheet: Image.Image, draw: ImageDraw.ImageDraw, r: dict, x: int, y: int) -> int:
    if "net" in r:
        sheet.paste(Image.fromarray(r["net"]).resize((ROW_H - 10, ROW_H - 10)).convert("RGB"), (x + 5, y + 5))
    x += ROW_H
    for v in _views(r):
        sheet.paste(v, (x, y + 5))
        x += THUMB_W
    if "vertices" not in r:
        x += 2 * THUMB_W
    draw.text((x + 4, y + 6), r["text"], fill=(0, 0, 0))
    return x + 170


def _sheet(photos: Path, items: list[tuple[dict, dict | None]], heads: list[str]) -> Image.Image:
    """Rows of photo with box | [before block] | block; ``items``: (row, its before row or None)."""
    with_before = any(b is not None for _, b in items)
    width = THUMB_W + (2 if with_before else 1) * (ROW_H + 2 * THUMB_W + 170)
    sheet = Image.new("RGB", (width, 24 + ROW_H * len(items)), "white")
    draw = ImageDraw.Draw(sheet)
    xs = [0, THUMB_W] + ([THUMB_W + ROW_H + 2 * THUMB_W + 170] if with_before else [])
    for x, h in zip(xs, heads, strict=True):
        draw.text((x + 4, 6), h, fill=(90, 90, 90))
    for k, (r, b) in enumerate(items):
        y = 24 + k * ROW_H
        with Image.open(photos / "images" / r["image"]) as im:
            thumb = im.convert("RGB")
            ImageDraw.Draw(thumb).rectangle(tuple(r["box"]), outline=(255, 40, 40), width=max(2, im.size[0] // 120))
            thumb.thumbnail((THUMB_W - 4, ROW_H - 6))
        sheet.paste(thumb, (2, y + 3))
        x = THUMB_W
        if b is not None:
            x = _block(sheet, draw, b, x, y)
        _block(sheet, draw, r, x, y)
        draw.line([(0, y + ROW_H - 1), (width, y + ROW_H - 1)], fill=(210, 210, 210))
    return sheet


def _save(image: Image.Image, path: Path, **kw) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    image.save(tmp, **kw)
    tmp.replace(path)
    return path


def compose(photos: Path, rows: list[dict], before: list[dict] | None, out_dir: Path) -> list[Path]:
    paths = []
    heads = ["photo and box"] + (["before: cut-out | mesh", "after"] if before else ["cut-out | mesh"])
    for cat in dict.fromkeys(r["category"] for r in rows):
        items = [(r, before[i] if before else None) for i, r in enumerate(rows) if r["category"] == cat]
        paths.append(_save(_sheet(photos, items, heads), out_dir / f"{cat}.jpg", quality=82))
    return paths


def overview(photos: Path, rows: list[dict], path: Path) -> Path:
    """One row per category: its first boxed object in ``boxes.csv`` (the first one, not a chosen
    one), as the service answers it."""
    firsts = {}
    for r in rows:
        firsts.setdefault(r["category"], r)
    items = [(r, None) for r in firsts.values()]
    return _save(_sheet(photos, items, ["photo and box", "cut-out | mesh (two views) | answer"]), path,
                 optimize=True)


def summary(rows: list[dict]) -> list[str]:
    """A markdown table a category: objects answered, empty cut-outs, median time, distinct
    templates (the most common), median confidence, novelty median (max), answers with warnings,
    answers through the bundle's photo path."""
    lines = ["| category | objects | empty cut-outs | ms median | distinct templates (most common) | confidence median "
             "| novelty median (max) | answers with warnings | photo path |", "|---|---|---|---|---|---|---|---|---|"]
    for cat in dict.fromkeys(r["category"] for r in rows):
        got = [r for r in rows if r["category"] == cat and "template" in r]
        if not got:
            continue
        names = [r["template"] for r in got]
        top = Counter(names).most_common(1)[0][0]
        novelty = [r["novelty"] for r in got if r["novelty"] is not None]
        nov = f"{np.median(novelty):.1f} ({max(novelty):.1f})" if novelty else "-"
        lines.append(f"| {cat} | {len(got)} | {sum(r['empty'] for r in got)} | {np.median([r['ms'] for r in got]):.0f} "
                     f"| {len(set(names))} ({top} x {names.count(top)}) | "
                     f"{np.median([r['confidence'] for r in got]):.2f} | {nov} | {sum(r['warnings'] > 0 for r in got)} "
                     f"| {sum(r['encoder'] == 'photo' for r in got)} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("photos", type=Path)
    ap.add_argument("out", type=Path, help="folder for <category>.jpg")
    ap.add_argument("--box", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--code-root", type=Path, default=ROOT)
    ap.add_argument("--max-mp", type=float, default=50.0)
    ap.add_argument("--models", type=Path, default=None, help="bundle root (default: the project's models/)")
    ap.add_argument("--categories", nargs="+", default=None, help="only these categories' photos")
    ap.add_argument("--dump", type=Path, default=None, help="keep this run's rows here (npz)")
    ap.add_argument("--before", type=Path, default=None, help="rows of an earlier run (--dump) to show beside")
    ap.add_argument("--overview", type=Path, default=None,
                    help="also one PNG of the first boxed object of each category (the README's picture)")
    args = ap.parse_args()
    rows = run(args.photos, args.code_root, args.box, args.max_mp, args.models, args.categories)
    if args.dump:
        dump(rows, args.dump)
    print("\n".join(summary(rows)))
    if args.code_root == ROOT:
        before = load(args.before) if args.before else None
        for p in compose(args.photos, rows, before, args.out):
            print(f"wrote {p}")
        if args.overview:
            print(f"wrote {overview(args.photos, rows, args.overview)}")


if __name__ == "__main__":
    main()
