"""A contact sheet of real photos through the service's pipeline: photo with its box | the network's
input (the cut-out) | the mesh from two views | template, confidence, novelty, warnings, time.

With the project installed with its training extras (``make venv``)::

    python benchmarks/photo_sheet.py PHOTOS OUT.png [--box | --no-box] [--code-root DIR] [--max-mp 10]

PHOTOS is a folder in the layout of the project's photo set (``images/`` and ``boxes.csv``:
``image,category,x0,y0,x1,y1,...``); one row of the sheet per boxed object, reconstructed with the
newest shipped bundle of its category, ``background=auto``. ``--box`` sends the object's box (the
``box`` field of ``POST /reconstruct``); ``--code-root`` imports ``service`` from another checkout
(an older commit, for a before/after pair: it is called without a box there, as the old API had
none). Photos above ``--max-mp`` megapixels are left out (the old code took minutes on them).
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[1]
THUMB = 200


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("photos", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--box", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--code-root", type=Path, default=ROOT)
    ap.add_argument("--max-mp", type=float, default=10.0)
    ap.add_argument("--limit", type=int, default=None, help="first N boxed objects only")
    args = ap.parse_args()
    sys.path.insert(0, str(args.code_root))
    sys.path.insert(1, str(ROOT))
    import service.inference.pipeline as pipeline
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, reconstruct_image
    from service.inference.sessions import SessionConfig
    from service.registry.bundle import newest_shipped
    from training.data.render import MeshRenderer, View

    seen: list[np.ndarray] = []  # the network's input of the last request, as the pipeline made it
    preprocess = pipeline.preprocess
    pipeline.preprocess = lambda *a, **k: seen.append(preprocess(*a, **k)) or seen[-1]  # type: ignore[assignment]
    rows = list(csv.DictReader((args.photos / "boxes.csv").open()))[: args.limit]
    models: dict = {}
    limits = ImageLimits(max_bytes=10**9, max_pixels=10**9)
    tiles = []
    for r in rows:
        path = args.photos / "images" / r["image"]
        with Image.open(path) as im:
            size = im.size
            photo = im.convert("RGB")
        box = tuple(int(r[k]) for k in ("x0", "y0", "x1", "y1"))
        cat = r["category"]
        if cat not in models:
            models[cat] = load_model(newest_shipped(ROOT / "models", cat), SessionConfig())
        model = models[cat]
        thumb = photo.copy()
        ImageDraw.Draw(thumb).rectangle(box, outline=(255, 40, 40), width=max(2, size[0] // 150))
        thumb.thumbnail((THUMB, THUMB))
        if size[0] * size[1] > args.max_mp * 1e6:
            tiles.append((thumb, None, None, f"{cat}: {size[0]} x {size[1]}, left out (over {args.max_mp:g} MP)"))
            continue
        data = path.read_bytes()
        t0 = time.perf_counter()
        kw = {"box": box} if args.box else {}
        result = reconstruct_image(model, data, background="auto", limits=limits, **kw)
        ms = (time.perf_counter() - t0) * 1e3
        net = Image.fromarray(seen[-1])
        mesh = trimesh.Trimesh(result.mesh.final, result.mesh.faces, process=False)
        renderer = MeshRenderer(mesh, width=THUMB, height=THUMB * 3 // 4)
        views = [Image.fromarray(renderer.render(View(azimuth=a, elevation=e))) for a, e in ((35, 20), (90, 5))]
        p = result.prediction
        novelty = getattr(result, "novelty", None)
        warnings = getattr(result, "warnings", [])
        text = (f"{cat}: {model.graph.nodes[p.node].name}\np = {p.confidence:.2f}"
                + (f", novelty {novelty:.1f}" if novelty is not None else "")
                + f"\n{result.background}, {ms:.0f} ms"
                + "".join(f"\n! {w.split(';')[0][:40]}" for w in warnings))
        tiles.append((thumb, net, views, text))
        print(f"{r['image']} {cat}: {text.replace(chr(10), ' | ')}", flush=True)
    _sheet(tiles, args.out)
    print(f"wrote {args.out} ({len(tiles)} rows)")


def _sheet(tiles, out: Path) -> None:
    cols = [THUMB, 150, THUMB, THUMB, 260]
    row_h = THUMB * 3 // 4 + 10
    sheet = Image.new("RGB", (sum(cols), row_h * len(tiles)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (thumb, net, views, text) in enumerate(tiles):
        y = i * row_h
        sheet.paste(thumb, (0, y))
        x = cols[0]
        if net is not None:
            sheet.paste(net.resize((140, 140)).convert("RGB"), (x + 5, y + 5))
        x += cols[1]
        for v in views or []:
            sheet.paste(v.convert("RGB"), (x, y))
            x += THUMB
        draw.text((sum(cols[:4]) + 5, y + 5), text, fill=(0, 0, 0))
        draw.line([(0, y + row_h - 1), (sheet.width, y + row_h - 1)], fill=(200, 200, 200))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.png")
    sheet.save(tmp)
    tmp.replace(out)


if __name__ == "__main__":
    main()
