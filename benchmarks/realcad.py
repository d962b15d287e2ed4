"""How close the built-in shape families come to real objects, and how the bundles do on pictures of them.

A yardstick, not training data: a folder of real CAD meshes in the layout of the project's reference
set (``<category>/<file>`` and a ``SOURCES.md`` whose table gives each file's ``up`` and ``front``
axes) is read from where it lies and never copied. Per category, for each real mesh (ingested as
the graph builder ingests: cleaned, canonical frame, 2,500 vertices):

- coverage: the graph builder's own symmetric-FFD fit (``training.graph.fit``, the standard
  preset's settings) of every node of the bundle's graph onto the real mesh; the two-sided surface
  distance before and after the fit of the nearest node. For scale, ``family`` is the same figure
  of the family's own members: each node's nearest other node in the graph's fit errors;
- reconstruction: the bundle on ``--views`` renders of the real mesh from the category's viewpoint
  range, clean (grey Lambert on white, the paper's test images) and photo-like
  (``training.data.photo``, cut out by the service's GrabCut in colour, as served), through
  onnxruntime and ``service.geometry.reconstruct`` as ``image2mesh evaluate`` does; dist_3D and
  IoU against the real mesh (DESIGN section 6).

With the training extras installed (``make venv``)::

    python benchmarks/realcad.py REALCAD --out COVERAGE.md [--models models] [--compare OLD_MODELS]
        [--graphs BUILD | --family] [--categories car bus] [--views 6] [--workers 2] [--json RESULTS.json]
        [--no-fit | --fit-only] [--baseline EARLIER.json]

``--models`` and ``--compare`` are bundle roots (``<root>/<category>/<version>``); the newest bundle
of each category is used; coverage is measured on ``--models``' graphs, or with ``--graphs ROOT``
on ``ROOT/<category>/graph/graph.npz`` (a ``build`` folder: a family not trained yet), or with
``--family`` on the built-in family as the code makes it now (``training.shapes``, ingested as the
graph builder ingests it; no graph needed, so no ``family`` column). The markdown goes to
``--out`` (per category and per mesh, then a summary), the raw figures to ``--json``; ``--no-fit``
skips the coverage fits (the slow part) and measures the bundles alone; ``--fit-only`` measures
the coverage alone (no renders, no bundles); ``--baseline`` adds this run's coverage against an
earlier run's ``--json`` (a family before and after a change, say).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import re
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from service.bundle import newest_shipped  # noqa: E402
from service.geometry.graph import load_graph  # noqa: E402
from service.geometry.reconstruct import reconstruct  # noqa: E402
from service.imaging.preprocess import preprocess  # noqa: E402
from training.evaluation import metrics as M  # noqa: E402
from training.graph import fit  # noqa: E402

CATEGORIES = ("aeroplane", "bicycle", "bus", "car", "chair", "diningtable", "motorbike", "sofa")
FIT = fit.FitSettings(iterations=20, n_source_samples=3000, n_target_samples=3000, n_eval=3000)
N_POINTS = 10_000


@dataclass(frozen=True)
class RealMesh:
    category: str
    path: Path
    up: str
    front: str
    turn: float = 0.0  # degrees about +Y that bring a front between two axes onto ``front`` (up +Y only)


def _axis(text: str) -> str | None:
    """'+Z' -> '+z'; None for anything else (a rotated or missing front)."""
    m = re.fullmatch(r"\s*([+-])([XYZ])\s*", text)
    return f"{m.group(1)}{m.group(2).lower()}" if m else None


def read_sources(folder: Path, categories: tuple[str, ...]) -> list[RealMesh]:
    """The meshes of ``SOURCES.md``'s table with their axes. Tables have no front: their long axis
    is put along X (as the built-in tables have theirs), round and square ones face -Z as they are;
    a front that is no axis (rotated about up) is found by the mirror plane (``auto``)."""
    rows = []
    for line in (folder / "SOURCES.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 8 or not cells[0].startswith("`"):
            continue
        rel = cells[0].strip("`")
        category = rel.split("/")[0]
        if category not in categories or not (folder / rel).is_file():
            continue
        up, front_text = _axis(cells[6]), cells[7]
        if up is None:
            raise SystemExit(f"{folder / 'SOURCES.md'}: {rel}: no up axis in {cells[6]!r}")
        if front_text.startswith("none"):
            long_axis = re.search(r"long axis ([XYZ])", front_text)
            front = "-z" if not long_axis or long_axis.group(1) == "X" else "-x"
        else:
            front = _axis(front_text) or "auto"
        turn = 0.0
        diagonal = re.match(r"\(([+-]?)X([+-])Z\)/sqrt2", front_text)
        if diagonal and up == "+y":  # a front between X and Z: turn it onto +X first
            dx, dz = float(f"{diagonal.group(1) or '+'}1"), float(f"{diagonal.group(2)}1")
            turn, front = float(np.degrees(np.arctan2(dz, dx))), "+x"
        rows.append(RealMesh(category, folder / rel, up, front, turn))
    return rows


# Set in the parent before the workers fork; read-only in the workers.
_STATE: dict = {}


def _bundle(root: Path | None, category: str):
    from training.evaluation.evaluate import OnnxBundle

    key = (str(root), category)
    if key not in _STATE.setdefault("bundles", {}):
        folder = newest_shipped(root, category) if root else None
        _STATE["bundles"][key] = OnnxBundle(folder, threads=1) if folder else None
    return _STATE["bundles"][key]


def _reconstruct_all(model, images: np.ndarray, photo: bool) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """The meshes of ``images``; ``photo``: cut out from a background (GrabCut), so served through
    the bundle's photo path where it has one, and answered by its decision rule as served."""
    rows = np.full(len(images), photo)
    out = model.infer(images, photo=rows)
    result = []
    for c, kappa in zip(model.choose(out["logits"], rows), out["kappa"], strict=True):
        c = int(c)
        rec = reconstruct(model.graph, c, kappa, model.blend_gain, model.shrink(c), model.dp_bounds)
        result.append((rec.final, rec.faces, c))
    return result


def _turned(real: RealMesh) -> Path:
    """The mesh file, or a temporary copy turned about +Y by ``real.turn`` degrees."""
    if not real.turn:
        return real.path
    import tempfile

    from training.ingest import load_mesh

    mesh = load_mesh(real.path)
    a = np.radians(real.turn)  # rotate the direction (cos a, 0, sin a) onto +X
    rot = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    mesh.vertices = mesh.vertices @ rot.T
    out = Path(tempfile.mkdtemp(prefix="realcad-")) / f"{real.path.stem}.ply"
    mesh.export(out)
    return out


def measure(job: tuple[int, RealMesh]) -> dict:
    """Coverage and reconstruction figures of one real mesh."""
    import trimesh
    from threadpoolctl import threadpool_limits

    from service.bundle import SEGMENTER
    from training.data.write import photo_input, sample_view, segment_fn
    from training.ingest import ingest_mesh
    from training.render import MeshRenderer

    k, real = job
    views, roots = _STATE["views"], _STATE["roots"]
    t0 = time.perf_counter()
    with threadpool_limits(1):
        source = _turned(real)
        try:
            ingested = ingest_mesh(source, up=real.up, front=real.front, budget=2500)
        finally:
            if source != real.path:  # the turned copy's temporary folder
                shutil.rmtree(source.parent, ignore_errors=True)
        mesh = ingested.mesh
        row: dict = {"category": real.category, "file": real.path.name, "front": ingested.front,
                     "vertices": len(mesh.vertices)}
        graph = _coverage_graph(real.category)
        row["fit"] = _nearest_fit(graph, mesh, k) if _STATE.get("fit", True) else None
        row["bundles"] = {}
        if not views:  # --fit-only
            row["seconds"] = round(time.perf_counter() - t0, 1)
            return row
        # pictures: the same viewpoints and photo draws for every bundle
        target = M.prepare_target(mesh.vertices, mesh.faces, n_points=N_POINTS, rng=np.random.default_rng([7, k]))
        renderer = MeshRenderer(trimesh.Trimesh(mesh.vertices, mesh.faces, process=False))
        clean, photos = [], {}
        for v in range(views):
            view = sample_view(real.category, np.random.default_rng([11, k, v]))
            clean.append(preprocess(renderer.render(view)))

        def photo(segmenter: Path | None) -> list[np.ndarray]:
            """The photo-like pictures cut out as a bundle serves them (its learned cut-out, or
            GrabCut): the same views and photo draws whatever the cut-out."""
            if segmenter not in photos:
                photos[segmenter] = []
                for v in range(views):
                    vrng = np.random.default_rng([11, k, v])
                    view = sample_view(real.category, vrng)
                    photos[segmenter].append(photo_input(renderer, view, vrng, as_served=True,
                                                         segmenter=segment_fn(segmenter))[0])
            return photos[segmenter]

        for root in roots:
            model = _bundle(root, real.category)
            if model is None:
                continue
            scores = {}
            cut = model.folder / SEGMENTER if (model.folder / SEGMENTER).is_file() else None
            for split, images in (("clean", clean), ("photo", photo(cut))):
                recs = _reconstruct_all(model, np.stack(images), split == "photo")
                pairs = [M.compare(vv, ff, target, rng=np.random.default_rng([13, k, j]))
                         for j, (vv, ff, _) in enumerate(recs)]
                scores[split] = {"dist3d": float(np.mean([d for d, _ in pairs])),
                                 "iou": float(np.mean([i for _, i in pairs])),
                                 "nodes": [model.graph.nodes[c].name for _, _, c in recs]}
            row["bundles"][str(root)] = scores | {"version": model.manifest.get("version")}
    row["seconds"] = round(time.perf_counter() - t0, 1)
    return row


def _nearest_fit(graph, mesh, k: int) -> dict:
    """The graph builder's symmetric-FFD fit of every node onto ``mesh``: the nearest node's
    surface distance before and after."""
    dst = fit.prepare(mesh.vertices, mesh.faces, FIT)
    rng = np.random.default_rng([FIT.seed, k])
    fits = []
    for node in graph.nodes:
        src = fit.prepare(node.vertices, node.faces, FIT)
        before = fit.surface_distance(src.vertices, src.faces, dst, rng, FIT.n_eval)
        dp = fit.fit_pair(src, dst, FIT)
        after = fit.surface_distance(fit.deformed_vertices(src, dp), src.faces, dst, rng, FIT.n_eval)
        fits.append((after, before, node.name))
    after, before, name = min(fits)
    return {"after": after, "before": before, "node": name}


@dataclass(frozen=True)
class _Family:
    """The built-in family as the code makes it now, ingested as ``image2mesh graph`` ingests it:
    its members as the graph builder takes them (``InputMesh``: name, vertices, faces)."""

    nodes: list


def built_in_family(category: str) -> _Family:
    import tempfile

    from training.graph.build import InputMesh
    from training.ingest import ingest_folder
    from training.shapes import write_shapes

    with tempfile.TemporaryDirectory(prefix="realcad-family-") as tmp:
        write_shapes(category, Path(tmp))
        ingested = ingest_folder(Path(tmp), budget=2500)
    return _Family([InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in ingested])


def _coverage_graph(category: str):
    """What the coverage is measured on: the built-in family (``--family``, made in the parent
    before the workers fork) or a graph file."""
    if "families" in _STATE:
        return _STATE["families"][category]
    return load_graph(graph_path(category))


def graph_path(category: str) -> Path:
    """The graph the coverage is measured on: ``--graphs``' or the first bundle root's."""
    if _STATE.get("graphs"):
        return _STATE["graphs"] / category / "graph" / "graph.npz"
    return newest_shipped(_STATE["roots"][0], category) / "graph.npz"


def family_spread(category: str) -> float:
    """Median over the graph's nodes of the fit error onto its nearest other node (after the FFD);
    NaN for ``--family`` (no pairwise fits without a graph)."""
    if "families" in _STATE:
        return float("nan")
    g = load_graph(graph_path(category))
    err = np.array(g.pairwise_error, np.float64)
    np.fill_diagonal(err, np.inf)
    return float(np.median(err.min(axis=1)))


def markdown(rows: list[dict], roots: list[Path], spreads: dict[str, float], views: int,
             graphs: Path | None = None, family: bool = False) -> str:
    names = [str(r) for r in roots]

    def label(root: str) -> str:
        versions = {r["bundles"][root]["version"] for r in rows if root in r["bundles"]}
        shown = Path(root).resolve()
        shown = shown.relative_to(ROOT) if shown.is_relative_to(ROOT) else Path(shown.name)
        return f"`{shown}` ({', '.join(sorted(v for v in versions if v))})"

    lines = ["# The built-in families against real objects", "",
             f"Measured by `benchmarks/realcad.py` on {len(rows)} real CAD meshes; "
             + (f"{views} views each; bundles: " + "; ".join(label(n) for n in names) if names
                else "coverage alone (no renders, no bundles)") + "; coverage on "
             + ("the built-in families as the code makes them now" if family
                else "the first bundles' graphs" if graphs is None else f"the graphs under `{graphs.name}/`")
             + ".", "",
             "Fit: the graph builder's symmetric-FFD fit of the nearest family member (two-sided surface distance, "
             "bounding-box diagonal 1), before -> after the fit; family: the same figure among the family's own "
             "members (median). dist_3D and IoU: the bundle's reconstruction from renders of the real mesh against "
             "the real mesh, clean and photo-like.", "",
             "## Summary", "",
             "| category | meshes | fit before (mean) | fit after (mean) | family | ratio |" + "".join(
                 f" {tag} dist_3D clean / photo | {tag} IoU clean / photo |" for tag in ("new", "old")[:len(names)]),
             "|---|---|---|---|---|---|" + "---|---|" * len(names)]
    order = sorted({r["category"] for r in rows})
    for cat in [*order, "mean"]:
        sel = [r for r in rows if cat == "mean" or r["category"] == cat]
        spread = float(np.mean([spreads[c] for c in order])) if cat == "mean" else spreads[cat]
        cells = [f"**{cat}**" if cat == "mean" else cat, str(len(sel))]
        if all(r["fit"] for r in sel):
            fit_after = float(np.mean([r["fit"]["after"] for r in sel]))
            fit_before = float(np.mean([r["fit"]["before"] for r in sel]))
            known = np.isfinite(spread)
            cells += [f"{fit_before:.4f}", f"{fit_after:.4f}", f"{spread:.4f}" if known else "-",
                      f"{fit_after / spread:.1f}" if known else "-"]
        else:  # --no-fit
            cells += ["-", "-", f"{spread:.4f}", "-"]
        for n in names:
            got = [r["bundles"][n] for r in sel if n in r["bundles"]]
            if not got:
                cells += ["-", "-"]
                continue
            mean = {k: {s: float(np.mean([g[s][k] for g in got])) for s in ("clean", "photo")}
                    for k in ("dist3d", "iou")}
            cells += [f"{mean['dist3d']['clean']:.4f} / {mean['dist3d']['photo']:.4f}",
                      f"{mean['iou']['clean']:.3f} / {mean['iou']['photo']:.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Per mesh", "",
              "| category | file | front | nearest node | fit before -> after |" + "".join(
                  f" {tag} dist_3D clean / photo | {tag} IoU clean / photo |" for tag in ("new", "old")[:len(names)]),
              "|---|---|---|---|---|" + "---|---|" * len(names)]
    for r in sorted(rows, key=lambda r: (r["category"], -(r["fit"] or {"after": 0})["after"], r["file"])):
        f = r["fit"]
        cells = [r["category"], f"`{r['file']}`", r["front"], f["node"] if f else "-",
                 f"{f['before']:.4f} -> {f['after']:.4f}" if f else "-"]
        for n in names:
            b = r["bundles"].get(n)
            cells += ["-", "-"] if b is None else [f"{b['clean']['dist3d']:.4f} / {b['photo']['dist3d']:.4f}",
                                                    f"{b['clean']['iou']:.3f} / {b['photo']['iou']:.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def coverage_change(rows: list[dict], baseline: list[dict], label: str) -> str:
    """Markdown: the nearest-member fit of each real mesh in ``baseline`` (an earlier run's
    ``--json`` rows, e.g. on the shipped graphs) against ``rows`` (this run's), per category and
    per mesh. Only meshes fitted in both runs."""
    before = {(r["category"], r["file"]): r["fit"] for r in baseline if r.get("fit")}
    pairs = [(r, before[(r["category"], r["file"])]) for r in rows if r.get("fit") and (r["category"], r["file"])
             in before]
    lines = [f"## Coverage against {label}", "",
             "Mean fit of the nearest member after the FFD (before it in brackets); better: meshes this run "
             "covers closer than the baseline did.", "",
             "| category | meshes | baseline | this run | change | better |", "|---|---|---|---|---|---|"]
    for cat in [*sorted({r["category"] for r, _ in pairs}), "mean"]:
        sel = [(r["fit"], b) for r, b in pairs if cat == "mean" or r["category"] == cat]
        a, b = (float(np.mean([f["after"] for f in side])) for side in zip(*sel, strict=True))
        ab, bb = (float(np.mean([f["before"] for f in side])) for side in zip(*sel, strict=True))
        better = sum(f["after"] < g["after"] for f, g in sel)
        name = f"**{cat}**" if cat == "mean" else cat
        lines.append(f"| {name} | {len(sel)} | {b:.4f} ({bb:.4f}) | {a:.4f} ({ab:.4f}) | {100 * (a / b - 1):+.0f} % "
                     f"| {better} of {len(sel)} |")
    lines += ["", "| category | file | baseline: nearest, fit | this run: nearest, fit |", "|---|---|---|---|"]
    for r, b in sorted(pairs, key=lambda rb: (rb[0]["category"], -rb[1]["after"])):
        f = r["fit"]
        lines.append(f"| {r['category']} | `{r['file']}` | {b['node']}, {b['before']:.4f} -> {b['after']:.4f} "
                     f"| {f['node']}, {f['before']:.4f} -> {f['after']:.4f} |")
    return "\n".join(lines) + "\n"


def rewrite(json_path: Path, out: Path, views: int, graphs: Path | None) -> None:
    """The markdown again from a run's ``--json`` figures."""
    raw = json.loads(json_path.read_text())
    roots = sorted({Path(k) for r in raw["rows"] for k in r["bundles"]}, key=str)
    out.write_text(markdown(raw["rows"], roots, raw["family"], views, graphs))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("realcad", type=Path, help="folder of real meshes: <category>/<file> and SOURCES.md")
    p.add_argument("--out", type=Path, required=True, help="the markdown report")
    p.add_argument("--json", type=Path, default=None, help="also the raw figures")
    p.add_argument("--models", type=Path, default=ROOT / "models", help="bundle root (default models/)")
    p.add_argument("--compare", type=Path, default=None, help="a second bundle root, e.g. an older checkout's")
    p.add_argument("--graphs", type=Path, default=None,
                   help="measure coverage on ROOT/<category>/graph/graph.npz instead of the bundles' graphs")
    p.add_argument("--family", action="store_true",
                   help="measure coverage on the built-in families as the code makes them now (no graph)")
    p.add_argument("--categories", nargs="+", default=list(CATEGORIES), choices=CATEGORIES)
    p.add_argument("--views", type=int, default=6, help="renders per mesh, clean and photo-like each (default 6)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--no-fit", action="store_true",
                   help="skip the coverage fits (the slow part): the bundles' reconstructions alone")
    p.add_argument("--fit-only", action="store_true", help="the coverage fits alone: no renders, no bundles")
    p.add_argument("--baseline", type=Path, default=None, metavar="JSON",
                   help="an earlier run's --json: the markdown ends with this run's coverage against it")
    args = p.parse_args()
    if args.no_fit and args.fit_only:
        p.error("--no-fit and --fit-only exclude each other")
    if args.family and args.graphs:
        p.error("--family and --graphs exclude each other")
    meshes = read_sources(args.realcad, tuple(args.categories))
    if not meshes:
        raise SystemExit(f"{args.realcad}: no meshes of {', '.join(args.categories)} in SOURCES.md")
    roots = [args.models] + ([args.compare] if args.compare else [])
    t0 = time.perf_counter()
    # views 0 (--fit-only): no pictures, so no bundle runs; the roots still name the bundles' graphs
    _STATE.update(views=0 if args.fit_only else args.views, roots=roots, graphs=args.graphs, fit=not args.no_fit)
    if args.family:
        _STATE["families"] = {c: built_in_family(c) for c in sorted({m.category for m in meshes})}
    jobs = list(enumerate(meshes))
    rows = []
    with mp.get_context("fork").Pool(args.workers) as pool:
        for row in pool.imap_unordered(measure, jobs):
            rows.append(row)
            fitted = f"fit {row['fit']['after']:.4f}" if row["fit"] else "no fit"
            print(f"{row['category']:12s} {row['file']:40s} {fitted} ({row['seconds']} s)", file=sys.stderr)
    spreads = {c: family_spread(c) for c in sorted({r["category"] for r in rows})}
    shown = [] if args.fit_only else roots
    text = markdown(rows, shown, spreads, 0 if args.fit_only else args.views, args.graphs, args.family)
    if args.baseline and not args.no_fit:
        text += "\n" + coverage_change(rows, json.loads(args.baseline.read_text())["rows"], f"`{args.baseline.name}`")
    args.out.write_text(text)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "family": spreads}, indent=1) + "\n")
    print(f"{len(rows)} meshes in {time.perf_counter() - t0:.0f} s -> {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
