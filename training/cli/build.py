"""``image2mesh build CATEGORY`` (DESIGN section 5): shapes or meshes -> graph -> data -> train ->
export -> evaluate in one work folder (``training.build`` says what each step keeps and how large
it is); this module parses the options and runs the stages in order."""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from training.build import BUILD_PRESETS, BuildError, graph_step
from training.cli.learn import export_step, summary_train
from training.cli.options import (
    LABEL_MARGIN,
    LABEL_MARGIN_HELP,
    eval_options,
    export_options,
    label_margin,
    mesh_options,
    train_config,
    training_options,
)


def cmd_build(args: argparse.Namespace) -> int:
    from training.data.sampler import SamplerSettings
    from training.data.write import DataSettings, write_dataset
    from training.learn.train import train
    from training.shapes import CATEGORIES

    if args.meshes is None and args.category not in CATEGORIES:
        raise BuildError(f"no built-in models of {args.category!r} (built-in: {', '.join(CATEGORIES)}); "
                         "pass --meshes DIR")
    p = BUILD_PRESETS[args.preset]
    out: Path = args.out or Path("build") / args.category
    t_all = time.perf_counter()
    graph = graph_step(args.category, p, out / "graph", meshes=args.meshes, seed=args.seed, workers=args.workers,
                       skip_bad=args.skip_bad, up=args.up, front=args.front, vertices=args.vertices)
    t0 = time.perf_counter()
    count = args.count or p.data_count
    settings = DataSettings(count=count, seed=args.seed, render_scale=args.render_scale or 1,
                            photo=p.photo if args.photo is None else args.photo,
                            eval_count=p.eval_count if args.eval_count is None else args.eval_count,
                            sampler=SamplerSettings(label_margin=args.label_margin))
    manifest = write_dataset(graph, out / "data", settings, workers=args.workers)
    print(f"data: {manifest['count']} samples ({manifest['split']['train']} train, {manifest['split']['test']} test) "
          f"-> {out / 'data'} ({time.perf_counter() - t0:.0f} s)")
    t0 = time.perf_counter()
    log = train(out / "data", out / "run", train_config(args), graph=graph, restart=args.restart,
                progress=not args.no_progress)
    print(f"train: {summary_train(log)} -> {out / 'run'} ({time.perf_counter() - t0:.0f} s)")
    compare = None
    if log["stages"].get("finetune", {}).get("epochs"):  # the paper's own setup, for the report to compare
        from training.learn.export import default_version

        paper = export_step(args, out / "run", out / "paper_models", out / "data", graph, None, p.geometry_limit,
                        setup="paper", version=f"{args.version or default_version()}-paper",
                        size_options=False, blend_gain=1.0, mirror=False,
                        node_gains=False, confidence=p.confidence_samples)  # the paper's path; never shipped
        compare = [paper]
    bundle = export_step(args, out / "run", out / "models", out / "data", graph, out / "report", p.geometry_limit,
                     compare=compare, confidence=p.confidence_samples)
    summary = {"category": args.category, "preset": args.preset, "bundle": str(bundle),
               "seconds": round(time.perf_counter() - t_all, 1)}
    print(f"build: {json.dumps(summary)}")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add build to the ``image2mesh`` sub-commands."""
    from training.categories import CATEGORIES

    b = sub.add_parser("build", help="shapes/meshes -> graph -> data -> train -> export -> evaluate")
    b.add_argument("category", help=f"one of {', '.join(CATEGORIES)} (any name with --meshes)")
    b.add_argument("--meshes", type=Path, default=None, help="folder of meshes (default: the built-in models)")
    b.add_argument("--out", type=Path, default=None, help="work folder (default build/<category>)")
    mesh_options(b, vertices="the preset's")
    b.add_argument("--count", type=int, default=None, help="data set size (default: the preset's)")
    b.add_argument("--render-scale", type=int, default=None,
                   help="render the data at this multiple of the paper's 256 x 192 (default 1)")
    b.add_argument("--label-margin", type=label_margin, default=LABEL_MARGIN, metavar="M", help=LABEL_MARGIN_HELP)
    b.add_argument("--photo", type=float, default=None, metavar="F",
                   help="fraction of the data rendered photo-like and cut out by the service's GrabCut "
                        "(default: the preset's)")
    b.add_argument("--eval-count", type=int, default=None, metavar="N",
                   help="test samples drawn again into the clean and photo-like evaluation splits (0: none; "
                        "default: the preset's, 2000 for standard, 40 for fast)")
    b.add_argument("--skip-bad", action="store_true", help="skip unusable mesh files with a warning")
    b.add_argument("--restart", action="store_true", help="discard the training checkpoint in OUT/run")
    training_options(b)
    export_options(b)
    eval_options(b)
    b.set_defaults(func=cmd_build)

