"""``image2mesh train | export | evaluate | build`` (DESIGN section 5); hooked in by ``training.cli``.

``build CATEGORY`` runs the whole pipeline in one work folder (default ``build/<category>``)::

    OUT/graph/      meshes/ (built-in models, without --meshes), graph.npz, graph.json, graph.png
    OUT/data/       the synthetic set (training.data.write)
    OUT/run/        config.json, log.json, checkpoint.pt, weights.pt (training.train)
    OUT/models/<category>/<version>/   the bundle (training.export)
    OUT/paper_models/<category>/<version>-paper/   with a joint fine-tuning stage: the weights
                    before it (the paper's own setup), which the report compares
    OUT/report/     report.md, metrics.json, per_sample.csv, curves.png, figure.png

Every step keeps what a previous run of the same command finished (the graph, complete data
shards, the training checkpoint), so an interrupted build resumes. ``BUILD_PRESETS`` sizes each
step; ``fast`` is for tests and CI, ``standard`` for shipped bundles, ``paper`` the paper's.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from service.errors import Image2MeshError


class BuildError(Image2MeshError):
    """A build that cannot start."""


@dataclass(frozen=True)
class BuildPreset:
    """Sizes of the non-training steps of ``build`` (training: ``training.train.PRESETS``)."""

    models: int | None  # built-in models (None: the paper's graph size)
    vertices: int
    iterations: int
    samples: int
    min_degree: int
    max_degree: int
    data_count: int
    geometry_limit: int | None  # test samples whose meshes are measured (None: all)
    confidence_samples: int = 400  # fresh draws of the softmax temperature's fit and check
    photo: float = 0.0  # fraction of the data rendered photo-like (training.data.photo)
    eval_count: int = 0  # test samples drawn again into the clean and photo evaluation splits


BUILD_PRESETS: dict[str, BuildPreset] = {
    "fast": BuildPreset(models=6, vertices=600, iterations=5, samples=600, min_degree=2, max_degree=3,
                        data_count=400, geometry_limit=40, confidence_samples=60, eval_count=40),
    "standard": BuildPreset(models=None, vertices=2500, iterations=20, samples=3000, min_degree=3, max_degree=10,
                            data_count=20000, geometry_limit=300, eval_count=2000),
    "paper": BuildPreset(models=None, vertices=2500, iterations=20, samples=3000, min_degree=3, max_degree=10,
                         data_count=5000, geometry_limit=None),
}


def _eval_settings(args: argparse.Namespace, default_limit: int | None = None, confidence: int | None = None):
    from training.evaluate import EvalSettings

    limit = args.geometry_limit if args.geometry_limit is not None else default_limit
    return EvalSettings(geometry_limit=None if limit == 0 else limit, workers=args.workers or os.cpu_count() or 1,
                        confidence_samples=confidence)


def _train_config(args: argparse.Namespace):
    from training.train import preset

    return preset(args.preset, seed=args.seed, cae_epochs=args.cae_epochs, classifier_epochs=args.classifier_epochs,
                  regressor_epochs=args.regressor_epochs, cae_batch_size=args.cae_batch_size,
                  head_batch_size=args.head_batch_size, classifier_loss=args.classifier_loss,
                  latent_norm=args.latent_norm, finetune_epochs=args.finetune_epochs,
                  encoder_channels=tuple(args.encoder_channels) if args.encoder_channels else None,
                  cae_target=args.cae_target, threads=args.threads)


def _summary_train(log: dict[str, Any]) -> str:
    parts = []
    for stage, s in log["stages"].items():
        if s["epochs"]:
            last = s["epochs"][-1]
            extra = f", test accuracy {100 * last['test_accuracy']:.1f} %" if "test_accuracy" in last else ""
            parts.append(f"{stage} {len(s['epochs'])} epochs {s['seconds']:.0f} s "
                         f"(test loss {last['test_loss']:.4g}{extra})")
    return "; ".join(parts)


def _summary_metrics(m: dict[str, Any]) -> str:
    b = m["baselines"]
    return (f"accuracy {100 * m['accuracy']:.1f} %, precision {100 * m['precision']:.1f} %, recall "
            f"{100 * m['recall']:.1f} %, cae_mse {m['cae_mse']:.4f}, kappa_mse {m['kappa_mse']:.4f}, dist3d "
            f"{m['dist3d']:.4f} (template {b['template']['dist3d']:.4f}, +FFD {b['template_ffd']['dist3d']:.4f}), "
            f"IoU {m['iou']:.3f} (template {b['template']['iou']:.3f}, +FFD {b['template_ffd']['iou']:.3f})"
            + (f" on the {m['split']} split" if m.get("splits") else "")
            + "".join(f"; {name} split: accuracy {100 * o['accuracy']:.1f} %, dist3d {o['dist3d']:.4f}, "
                      f"IoU {o['iou']:.3f}" for name, o in m.get("splits", {}).items()))


def cmd_train(args: argparse.Namespace) -> int:
    from training.train import train

    t0 = time.perf_counter()
    log = train(args.data, args.out, _train_config(args), graph=args.graph, restart=args.restart,
                progress=not args.no_progress)
    print(f"train: {_summary_train(log)} -> {args.out} ({time.perf_counter() - t0:.0f} s)")
    return 0


def _export(args: argparse.Namespace, run: Path, root: Path, data: Path | None, graph: Path | None,
            report: Path | None, default_limit: int | None = None, *, setup: str = "final",
            compare: list[Path] | None = None, version: str | None = None, size_options: bool = True,
            blend_gain: float | None = None, mirror: bool | None = None,
            node_gains: bool | None = None, confidence: int | None = None) -> Path:
    from training.evaluate import write_report
    from training.export import export_bundle

    t0 = time.perf_counter()
    gain = blend_gain if blend_gain is not None else args.blend_gain
    bundle, evaluation = export_bundle(run, root, data=data, graph=graph, version=version or args.version,
                                       quantize=args.quantize and size_options,
                                       quantized_heads=tuple(args.quantize_heads),
                                       graph_float16=args.graph_float16 and size_options,
                                       settings=_eval_settings(args, default_limit, confidence),
                                       progress=not args.no_progress,
                                       setup=setup, blend_gain=gain,
                                       mirror=args.mirror if mirror is None else mirror,
                                       node_gains=args.node_gains if node_gains is None else node_gains)
    print(f"export: {bundle} ({sum(p.stat().st_size for p in bundle.iterdir()) / 2**20:.1f} MiB, "
          f"{time.perf_counter() - t0:.0f} s); {_summary_metrics(evaluation.metrics)}")
    opts = evaluation.manifest.get("size_options", {})
    if "within_tolerance" in opts:
        print(f"export: size options within {100 * opts['tolerance']:.0f} % of the unchanged export: "
              f"{'yes' if opts['within_tolerance'] else 'NO'}")
    if report is not None:
        paths = write_report(evaluation, report, figure_rows=args.figure_rows, compare=compare)
        print(f"evaluate: report {paths['report']}")
    return bundle


def _recorded_limit(source: Path) -> int | None:
    """The geometry limit of the build preset named like the training preset a run (config.json)
    or bundle (manifest.json) was made with, so that exporting or evaluating it again measures as
    many meshes as ``image2mesh build`` with that preset does; None (all) when there is none."""
    try:
        if (Path(source) / "config.json").is_file():
            preset = json.loads((Path(source) / "config.json").read_text())["train"]["preset"]
        else:
            preset = json.loads((Path(source) / "manifest.json").read_text())["training"]["preset"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    known = BUILD_PRESETS.get(preset)
    return known.geometry_limit if known else None


def cmd_export(args: argparse.Namespace) -> int:
    _export(args, args.run, args.out, args.data, args.graph, args.report, _recorded_limit(args.run),
            setup=args.setup, compare=args.compare)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from training.evaluate import evaluate_splits, write_report

    t0 = time.perf_counter()
    evaluation = evaluate_splits(args.bundle, args.data, gt_graph=args.graph,
                                 settings=_eval_settings(args, _recorded_limit(args.bundle)),
                                 progress=not args.no_progress)
    m = evaluation.manifest
    report = args.report or Path("report") / f"{m.get('category')}-{m.get('version')}"
    paths = write_report(evaluation, report, figure_rows=args.figure_rows, compare=args.compare)
    print(f"evaluate: {_summary_metrics(evaluation.metrics)} ({time.perf_counter() - t0:.0f} s)")
    print(f"evaluate: {paths['report']}, {paths['metrics']}")
    return 0


def cmd_recalibrate(args: argparse.Namespace) -> int:
    from service.registry.bundle import read_manifest
    from training.calibration import recalibrate
    from training.data.write import settings_from_manifest

    t0 = time.perf_counter()
    training = read_manifest(args.bundle).training
    # the data set's settings as its manifest would hold them (what the bundle recorded of them)
    settings = settings_from_manifest({"settings": {"seed": int(training.get("seed", 0)),
                                                    "sampler": training.get("data_sampler") or {},
                                                    "render_scale": args.render_scale}})
    out = recalibrate(args.bundle, args.out, args.version, settings, samples=args.samples)
    c = json.loads((out / "manifest.json").read_text())["calibration"]
    pr = c.get("projection", {})
    print(f"recalibrate: {out}: temperature {c.get('temperature')}, ECE {c.get('ece', {}).get('before')} -> "
          f"{c.get('ece', {}).get('after')}, NLL {c.get('nll', {}).get('before')} -> {c.get('nll', {}).get('after')}; "
          f"projection: dist3d {pr.get('without', {}).get('dist3d')} -> {pr.get('with', {}).get('dist3d')}, "
          f"IoU {pr.get('without', {}).get('iou')} -> {pr.get('with', {}).get('iou')} "
          f"({time.perf_counter() - t0:.0f} s)")
    return 0


def _graph_step(args: argparse.Namespace, p: BuildPreset, folder: Path) -> Path:
    from service.geometry.graph import save_graph
    from training.graph.build import GraphSettings, InputMesh, build_graph
    from training.graph.fit import FitSettings
    from training.graph.report import format_summary, graph_summary, plot_graph
    from training.ingest import ingest_folder
    from training.shapes import write_shapes
    from training.train import write_json

    path = folder / "graph.npz"
    if path.exists():
        print(f"graph: kept {path}")
        return path
    t0 = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    meshes_dir = args.meshes
    if meshes_dir is None:
        meshes_dir = folder / "meshes"
        write_shapes(args.category, meshes_dir, count=p.models, seed=args.seed)
    ingested = ingest_folder(meshes_dir, budget=p.vertices, skip_bad=args.skip_bad)
    meshes = [InputMesh(m.name, m.mesh.vertices, m.mesh.faces) for m in ingested]
    fit = FitSettings(iterations=p.iterations, n_source_samples=p.samples, n_target_samples=p.samples,
                      n_eval=p.samples, seed=args.seed)
    graph = build_graph(args.category, meshes, GraphSettings(fit=fit, min_degree=p.min_degree,
                                                             max_degree=p.max_degree), workers=args.workers)
    save_graph(graph, path)
    summary = graph_summary(graph)
    write_json(folder / "graph.json", summary)
    plot_graph(graph, folder / "graph.png")
    print(f"graph: {format_summary(summary)} -> {path} ({time.perf_counter() - t0:.0f} s)")
    return path


def cmd_build(args: argparse.Namespace) -> int:
    from training.data.sampler import SamplerSettings
    from training.data.write import DataSettings, write_dataset
    from training.shapes import CATEGORIES
    from training.train import train

    if args.meshes is None and args.category not in CATEGORIES:
        raise BuildError(f"no built-in models of {args.category!r} (built-in: {', '.join(CATEGORIES)}); "
                         "pass --meshes DIR")
    p = BUILD_PRESETS[args.preset]
    out: Path = args.out or Path("build") / args.category
    t_all = time.perf_counter()
    graph = _graph_step(args, p, out / "graph")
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
    log = train(out / "data", out / "run", _train_config(args), graph=graph, restart=args.restart,
                progress=not args.no_progress)
    print(f"train: {_summary_train(log)} -> {out / 'run'} ({time.perf_counter() - t0:.0f} s)")
    compare = None
    if log["stages"].get("finetune", {}).get("epochs"):  # the paper's own setup, for the report to compare
        from training.export import default_version

        paper = _export(args, out / "run", out / "paper_models", out / "data", graph, None, p.geometry_limit,
                        setup="paper", version=f"{args.version or default_version()}-paper",
                        size_options=False, blend_gain=1.0, mirror=False,
                        node_gains=False, confidence=p.confidence_samples)  # the paper's path; never shipped
        compare = [paper]
    bundle = _export(args, out / "run", out / "models", out / "data", graph, out / "report", p.geometry_limit,
                     compare=compare, confidence=p.confidence_samples)
    summary = {"category": args.category, "preset": args.preset, "bundle": str(bundle),
               "seconds": round(time.perf_counter() - t_all, 1)}
    print(f"build: {json.dumps(summary)}")
    return 0


#: the training presets and classifier losses, named here so that --help does not import torch
#: (a test checks them against ``training.train.PRESETS`` and ``training.nets.classifier.LOSSES``)
PRESET_NAMES = ("fast", "standard", "paper")
CLASSIFIER_LOSSES = ("multilabel_soft_margin", "cross_entropy")
CAE_TARGETS = ("input", "clean")


def _training_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", choices=PRESET_NAMES, default="standard",
                   help="fast: tests and CI; standard: shipped bundles; paper: the paper's epochs (default standard)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cae-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--classifier-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--regressor-epochs", type=int, default=None, help="override the preset")
    p.add_argument("--cae-batch-size", type=int, default=None)
    p.add_argument("--head-batch-size", type=int, default=None)
    p.add_argument("--classifier-loss", choices=CLASSIFIER_LOSSES, default=None,
                   help="multilabel_soft_margin (the paper's, default) or cross_entropy (an option to compare)")
    p.add_argument("--latent-norm", action=argparse.BooleanOptionalAction, default=None,
                   help="standardise the latent at the heads' input (beyond the paper; default: the preset's, "
                        "on in fast and standard)")
    p.add_argument("--finetune-epochs", type=int, default=None,
                   help="epochs of the joint fine-tuning stage after the paper's (beyond the paper; 0: off; "
                        "standard's default 4)")
    p.add_argument("--encoder-channels", type=int, nargs=3, default=None, metavar=("C1", "C2", "C3"),
                   help="widths of the encoder's convolutions (beyond the paper when wider; default the paper's "
                        "8 16 32; C3 must stay 32, the latent's)")
    p.add_argument("--cae-target", choices=CAE_TARGETS, default=None,
                   help="what the autoencoder draws: input (the image, the paper's) or clean (the sample's clean "
                        "render, where the data set has photo-like samples; default: the preset's, clean in fast and "
                        "standard)")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default 1)")


def _export_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--version", default=None, help="bundle version label (default: UTC date and time)")
    p.add_argument("--quantize", action="store_true",
                   help="store the heads' Gemm/MatMul weights as int8 (one scale per output channel)")
    p.add_argument("--quantize-heads", nargs="+", choices=("classifier", "regressor"),
                   default=["classifier", "regressor"],
                   help="the heads --quantize stores as int8 (default both; a float32 classifier keeps every "
                        "predicted node)")
    p.add_argument("--graph-float16", action="store_true", help="store the graph's float arrays as float16")
    p.add_argument("--blend-gain", type=float, default=None,
                   help="the bundle's blend gain in [0, 1] (1: the paper's blend; default: picked on fresh samples)")
    p.add_argument("--no-mirror", dest="mirror", action="store_false",
                   help="serve each image in one pass, as the paper does (default: average its answers with its "
                        "left-right mirror image's)")
    p.add_argument("--no-node-gains", dest="node_gains", action="store_false",
                   help="serve the regressed kappa as it is, as the paper does (default: shrink it towards the "
                        "selected node by a gain fitted per node on fresh samples)")


def _eval_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--geometry-limit", type=int, default=None,
                   help="measure meshes on at most this many test samples (0: all; the other metrics use all; "
                        "default: that of the build preset named like the training preset, 300 for standard, "
                        "40 for fast)")
    p.add_argument("--workers", type=int, default=None, help="processes for the mesh measures (default: all cores)")
    p.add_argument("--figure-rows", type=int, default=6, help="test samples in the report's figure")
    p.add_argument("--no-progress", action="store_true")


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add train, export, evaluate and build to the ``image2mesh`` sub-commands."""
    from training.cli import LABEL_MARGIN, LABEL_MARGIN_HELP, _label_margin
    from training.shapes import CATEGORIES

    t = sub.add_parser("train", help="train the autoencoder and both heads on a data set")
    t.add_argument("--data", type=Path, required=True, help="the data set folder (image2mesh data)")
    t.add_argument("--out", type=Path, required=True, help="the run folder (resumed when it holds a checkpoint)")
    t.add_argument("--graph", type=Path, default=None, help="the graph.npz of the data set (recorded for export)")
    t.add_argument("--restart", action="store_true", help="discard a checkpoint in --out and start again")
    t.add_argument("--no-progress", action="store_true")
    _training_options(t)
    t.set_defaults(func=cmd_train)

    e = sub.add_parser("export", help="export a trained run as a bundle (evaluated on its test split)")
    e.add_argument("run", type=Path, help="the run folder of image2mesh train, or a bundle exported without size "
                                          "options (evaluated again with today's code, e.g. to --quantize it)")
    e.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    e.add_argument("--data", type=Path, default=None, help="data set to evaluate on (default: the run's)")
    e.add_argument("--graph", type=Path, default=None, help="graph.npz (default: the one the run recorded)")
    e.add_argument("--report", type=Path, default=None, help="also write the evaluation report here")
    e.add_argument("--setup", choices=("final", "paper"), default="final",
                   help="final: the run's last weights; paper: those before its joint fine-tuning stage")
    e.add_argument("--compare", type=Path, nargs="+", default=None, metavar="BUNDLE",
                   help="other bundles whose metrics the report (--report) shows beside this one's")
    _export_options(e)
    _eval_options(e)
    e.set_defaults(func=cmd_export)

    v = sub.add_parser("evaluate", help="Table-1 metrics of a bundle on its test split: JSON, markdown, figure")
    v.add_argument("bundle", type=Path)
    v.add_argument("--data", type=Path, default=None, help="data set (default: the one in the bundle's manifest)")
    v.add_argument("--report", type=Path, default=None, help="report folder (default report/<category>-<version>)")
    v.add_argument("--graph", type=Path, default=None, help="the data set's graph.npz, if not found by itself")
    v.add_argument("--compare", type=Path, nargs="+", default=None, metavar="BUNDLE",
                   help="other bundles (e.g. with options beyond the paper) whose metrics the report shows beside")
    _eval_options(v)
    v.set_defaults(func=cmd_evaluate)

    c = sub.add_parser("recalibrate", help="a new version of a bundle with its confidence calibrated (softmax "
                                           "temperature) and its prior's bounds, on fresh synthetic samples")
    c.add_argument("bundle", type=Path)
    c.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    c.add_argument("--version", required=True, help="the new version's label")
    c.add_argument("--samples", type=int, default=600, help="fresh draws (half fit the temperature; default 600)")
    c.add_argument("--render-scale", type=int, default=1,
                   help="the data set's render scale (the bundle's report says: 256 x 192 is 1)")
    c.set_defaults(func=cmd_recalibrate)

    b = sub.add_parser("build", help="shapes/meshes -> graph -> data -> train -> export -> evaluate")
    b.add_argument("category", help=f"one of {', '.join(CATEGORIES)} (any name with --meshes)")
    b.add_argument("--meshes", type=Path, default=None, help="folder of meshes (default: the built-in models)")
    b.add_argument("--out", type=Path, default=None, help="work folder (default build/<category>)")
    b.add_argument("--count", type=int, default=None, help="data set size (default: the preset's)")
    b.add_argument("--render-scale", type=int, default=None,
                   help="render the data at this multiple of the paper's 256 x 192 (default 1)")
    b.add_argument("--label-margin", type=_label_margin, default=LABEL_MARGIN, metavar="M", help=LABEL_MARGIN_HELP)
    b.add_argument("--photo", type=float, default=None, metavar="F",
                   help="fraction of the data rendered photo-like and cut out by the service's GrabCut "
                        "(default: the preset's)")
    b.add_argument("--eval-count", type=int, default=None, metavar="N",
                   help="test samples drawn again into the clean and photo-like evaluation splits (0: none; "
                        "default: the preset's, 2000 for standard, 40 for fast)")
    b.add_argument("--skip-bad", action="store_true", help="skip unusable mesh files with a warning")
    b.add_argument("--restart", action="store_true", help="discard the training checkpoint in OUT/run")
    _training_options(b)
    _export_options(b)
    _eval_options(b)
    b.set_defaults(func=cmd_build)


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use the image2mesh console script")
