"""The ``image2mesh`` console script (DESIGN section 5).

Sub-commands import what they need when they run, so ``--help`` is instant and the service side
never pulls in the training stack.
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from service.errors import GraphError, Image2MeshError

log = logging.getLogger("image2mesh")


def _progress_bar(desc: str, total: int):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="node", file=sys.stderr, dynamic_ncols=True)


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
    from service.geometry.graph import save_graph
    from training.graph.build import GraphSettings, InputMesh, build_graph
    from training.graph.fit import FitSettings
    from training.graph.report import format_summary, graph_summary, plot_graph
    from training.ingest import ingest_folder

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    meshes_dir: Path = args.meshes
    if meshes_dir is None:
        from training.shapes import write_shapes

        meshes_dir = out / "meshes"
        write_shapes(args.category, meshes_dir, count=args.count, seed=args.seed)
        print(f"built-in {args.category} models written to {meshes_dir}", file=sys.stderr)
    ingested = ingest_folder(meshes_dir, up=args.up, front=args.front, budget=args.vertices,
                             skip_bad=args.skip_bad)
    meshes = [InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in ingested]
    fit_settings = FitSettings(iterations=args.iterations, n_source_samples=args.samples,
                               n_target_samples=args.samples, n_eval=args.samples, seed=args.seed)
    settings = GraphSettings(fit=fit_settings, edge_quantile=args.edge_quantile, min_degree=args.min_degree,
                             max_degree=args.max_degree)
    with _progress_bar(f"fitting {len(meshes)} x {len(meshes) - 1} pairs", len(meshes)) as bar:
        graph = build_graph(args.category, meshes, settings, workers=args.workers,
                            progress=lambda done, total: bar.update(1))
    save_graph(graph, out / "graph.npz")
    summary = graph_summary(graph)
    tmp = out / ".graph.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "graph.json")
    if not args.no_plot:
        plot_graph(graph, out / "graph.png")
    print(format_summary(summary))
    print(f"graph written to {out / 'graph.npz'}")
    return 0


def cmd_data(args: argparse.Namespace) -> int:
    from training.data.sampler import SamplerSettings
    from training.data.write import DataSettings, write_dataset

    graph_path = args.graph / "graph.npz" if args.graph.is_dir() else args.graph
    settings = DataSettings(count=args.count, seed=args.seed, shard_size=args.shard_size,
                            backgrounds=args.backgrounds, render_scale=args.render_scale, photo=args.photo,
                            eval_count=args.eval_count, sampler=SamplerSettings(label_margin=args.label_margin))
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


#: the sampler's default, named here so that --help does not import the sampler (a test checks it)
LABEL_MARGIN = 0.75
LABEL_MARGIN_HELP = ("keep a draw only if its mesh is nearer to its node than M times the distance to any other node "
                     "(default %(default)s; 1: nearest only)")


def _label_margin(text: str) -> float:
    """argparse type of ``--label-margin``: a float in (0, 1], as ``SamplerSettings`` checks it."""
    from training.data.sampler import SamplerSettings

    try:
        return SamplerSettings(label_margin=float(text)).label_margin
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).replace("label_margin", "the label margin")) from None


def _axis(text: str) -> str:
    from service.geometry.frame import parse_axis

    if text != "auto":
        try:
            parse_axis(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return text


def build_parser() -> argparse.ArgumentParser:
    from training.shapes import CATEGORIES

    p = argparse.ArgumentParser(prog="image2mesh", description="Single-image 3D mesh reconstruction (Image2Mesh).")
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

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
    g.add_argument("--up", type=_axis, default="+y", help="the input's up axis: +x, -x, +y, -y, +z or -z (default +y)")
    g.add_argument("--front", type=_axis, default="-z",
                   help="the axis the input's objects face, or 'auto' to detect the mirror plane (default -z)")
    g.add_argument("--vertices", type=int, default=2500, help="vertex budget per node (default 2500)")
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
    d.add_argument("--eval-count", type=int, default=0, metavar="N",
                   help="render the first N test samples again as two evaluation splits, clean (on white) and "
                        "photo-like, that image2mesh evaluate reports on (default 0: none; an existing set gains "
                        "them by running again with N)")
    d.add_argument("--render-scale", type=int, default=1,
                   help="render at this multiple of the paper's 256 x 192 before preprocessing (default 1)")
    d.add_argument("--label-margin", type=_label_margin, default=LABEL_MARGIN, metavar="M", help=LABEL_MARGIN_HELP)
    d.add_argument("--sheet", action="store_true", help="also write a contact sheet of random samples")
    d.set_defaults(func=cmd_data)

    from training.learn_cli import add_commands
    from training.summary import add_command as add_summary

    add_commands(sub)
    add_summary(sub)
    from service.cli import add_commands as add_service_commands  # serve, reconstruct, push, openapi

    add_service_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except (Image2MeshError, GraphError) as e:
        print(f"image2mesh {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
