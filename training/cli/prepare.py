"""``image2mesh shapes | graph | data`` (DESIGN section 5): the built-in models, a category graph
and a synthetic training set; each parses its options and calls its stage."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from training.cli.options import LABEL_MARGIN, LABEL_MARGIN_HELP, label_margin, mesh_options, progress_bar


def cmd_shapes(args: argparse.Namespace) -> int:
    from training.shapes import write_shapes

    paths = write_shapes(args.category, args.out, count=args.count, seed=args.seed)
    print(f"{len(paths)} {args.category} models written to {args.out}")
    if args.sheet:
        from training.shapes import generate
        from training.shapes.sheet import contact_sheet

        sheet = contact_sheet([(s.name, s.mesh) for s in generate(args.category, args.count, args.seed)], args.sheet)
        print(f"contact sheet: {sheet}")
    return 0


def cmd_graph(args: argparse.Namespace) -> int:
    from training.graph.build import GraphSettings
    from training.graph.fit import FitSettings
    from training.graph.folder import graph_folder
    from training.graph.report import format_summary

    out: Path = args.out
    meshes_dir: Path = args.meshes
    if meshes_dir is None:
        from training.shapes import write_shapes

        meshes_dir = out / "meshes"
        write_shapes(args.category, meshes_dir, count=args.count, seed=args.seed)
        print(f"built-in {args.category} models written to {meshes_dir}", file=sys.stderr)
    fit_settings = FitSettings(iterations=args.iterations, n_source_samples=args.samples,
                               n_target_samples=args.samples, n_eval=args.samples, seed=args.seed)
    settings = GraphSettings(fit=fit_settings, edge_quantile=args.edge_quantile, min_degree=args.min_degree,
                             max_degree=args.max_degree)
    with progress_bar("fitting each model onto the others", 0) as bar:
        def advance(done: int, total: int) -> None:  # the total is known once the meshes are ingested
            bar.total = total
            bar.update(1)

        summary = graph_folder(args.category, meshes_dir, out, settings, up=args.up, front=args.front,
                               budget=args.vertices or 2500, skip_bad=args.skip_bad, workers=args.workers,
                               progress=advance, plot=not args.no_plot)
    print(format_summary(summary))
    print(f"graph written to {out / 'graph.npz'}")
    return 0


def _segmenter_of(bundle: Path | None) -> str | None:
    """The ``segmenter.onnx`` of ``--cutout-bundle`` (None without one); a bundle without one is a
    named error."""
    if bundle is None:
        return None
    from service.bundle import SEGMENTER
    from training.data.write import DatasetError

    if not (bundle / SEGMENTER).is_file():
        raise DatasetError(f"{bundle}: no {SEGMENTER} (make one with image2mesh segmenter)")
    return str(bundle / SEGMENTER)


def cmd_data(args: argparse.Namespace) -> int:
    from training.data.sampler import SamplerSettings
    from training.data.write import DataSettings, write_dataset

    graph_path = args.graph / "graph.npz" if args.graph.is_dir() else args.graph
    settings = DataSettings(count=args.count, seed=args.seed, shard_size=args.shard_size,
                            backgrounds=args.backgrounds, render_scale=args.render_scale, photo=args.photo,
                            photo_box=args.photo_box, lost_cutouts=args.lost_cutouts, eval_count=args.eval_count,
                            segmenter=_segmenter_of(args.cutout_bundle),
                            sampler=SamplerSettings(label_margin=args.label_margin))
    from tqdm import tqdm

    from training.data.write import eval_ids

    total = args.count + 2 * len(eval_ids(settings))
    with tqdm(total=total, desc="rendering", unit="img", file=sys.stderr, dynamic_ncols=True) as bar:
        manifest = write_dataset(graph_path, args.out, settings, workers=args.workers, progress=bar.update)
    if args.sheet:
        from training.data.sheet import sample_sheet

        print(f"contact sheet: {sample_sheet(args.out, args.out / 'samples.png')}")
    extra = f", evaluation splits clean and photo of {manifest['eval']['count']} each" if "eval" in manifest else ""
    print(f"{manifest['count']} samples ({manifest['split']['train']} train, {manifest['split']['test']} test{extra}) "
          f"in {len(manifest['shards'])} shards written to {args.out} in {manifest['seconds']} s")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add shapes, graph and data to the ``image2mesh`` sub-commands."""
    from training.categories import CATEGORIES

    s = sub.add_parser("shapes", help="write the built-in procedural CAD models of a category")
    s.add_argument("--category", required=True, choices=CATEGORIES)
    s.add_argument("--count", type=int, default=None,
                   help="default: the paper's graph size (30; bicycle 21, motorbike 27)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", type=Path, required=True)
    s.add_argument("--sheet", type=Path, default=None, metavar="PNG",
                   help="also render a contact sheet of the models (three-quarter view) to this PNG")
    s.set_defaults(func=cmd_shapes)

    g = sub.add_parser("graph", help="build a category graph (graph.npz, graph.json, graph.png)")
    g.add_argument("--category", required=True, help="category name (free text with --meshes)")
    g.add_argument("--meshes", type=Path, default=None,
                   help="folder of OBJ/OFF/PLY/STL/GLB models; default: the built-in models of the category")
    g.add_argument("--out", type=Path, required=True)
    mesh_options(g)
    g.add_argument("--count", type=int, default=None, help="number of built-in models (without --meshes)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    g.add_argument("--iterations", type=int, default=20, help="closest-point iterations per pair (default 20)")
    g.add_argument("--samples", type=int, default=3000, help="surface samples per mesh and direction (default 3000)")
    g.add_argument("--edge-quantile", type=float, default=0.3,
                   help="c -> i is an edge when its fit error is within this quantile of all pairs (default 0.3)")
    g.add_argument("--min-degree", type=int, default=3)
    g.add_argument("--max-degree", type=int, default=10)
    g.add_argument("--skip-bad", action="store_true", help="skip unusable mesh files with a warning")
    g.add_argument("--no-plot", action="store_true")
    g.set_defaults(func=cmd_graph)

    d = sub.add_parser("data", help="render a synthetic training set of a category graph")
    d.add_argument("--graph", type=Path, required=True, help="graph.npz or the folder holding it")
    d.add_argument("--count", type=int, default=5000)
    d.add_argument("--out", type=Path, required=True)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    d.add_argument("--shard-size", type=int, default=500)
    d.add_argument("--backgrounds", type=float, default=0.0,
                   help="fraction of samples put on random clutter and cut out by GrabCut (default 0)")
    d.add_argument("--photo", type=float, default=0.0,
                   help="fraction of samples rendered photo-like (colour, lights, background, camera, sensor at "
                        "random) and cut out by the service's GrabCut (default 0)")
    d.add_argument("--photo-box", type=float, default=None, metavar="J",
                   help="cut the photo-like samples out from a box as a client sends one: the object's bounding "
                        "box, each side moved out by up to J or in by up to J/2 of its size (default: no box)")
    d.add_argument("--lost-cutouts", choices=("mask", "served"), default="mask",
                   help="a photo-like training picture whose object GrabCut lost: cut out by the renderer's visible "
                        "mask (default) or kept as GrabCut cut it, as the service would see it (served)")
    d.add_argument("--cutout-bundle", type=Path, default=None, metavar="BUNDLE",
                   help="cut the photo-like pictures out as BUNDLE serves them: its learned cut-out "
                        "(segmenter.onnx) before GrabCut (default: GrabCut)")
    d.add_argument("--eval-count", type=int, default=0, metavar="N",
                   help="render the first N test samples again as two evaluation splits, clean (on white) and "
                        "photo-like, that image2mesh evaluate reports on (default 0: none; an existing set gains "
                        "them by running again with N)")
    d.add_argument("--render-scale", type=int, default=1,
                   help="render at this multiple of the paper's 256 x 192 before preprocessing (default 1)")
    d.add_argument("--label-margin", type=label_margin, default=LABEL_MARGIN, metavar="M", help=LABEL_MARGIN_HELP)
    d.add_argument("--sheet", action="store_true", help="also write a contact sheet of random samples")
    d.set_defaults(func=cmd_data)
