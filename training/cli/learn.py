"""``image2mesh train | export | evaluate | recalibrate`` (DESIGN section 5): each parses its options,
calls its stage (``training.learn``, ``training.evaluation``) and prints one summary line."""
from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from training.build import recorded_limit
from training.cli.options import eval_options, eval_settings, export_options, train_config, training_options


def summary_train(log: dict[str, Any]) -> str:
    parts = []
    for stage, s in log["stages"].items():
        if s["epochs"]:
            last = s["epochs"][-1]
            extra = f", test accuracy {100 * last['test_accuracy']:.1f} %" if "test_accuracy" in last else ""
            parts.append(f"{stage} {len(s['epochs'])} epochs {s['seconds']:.0f} s "
                         f"(test loss {last['test_loss']:.4g}{extra})")
    return "; ".join(parts)


def summary_metrics(m: dict[str, Any]) -> str:
    b = m["baselines"]
    return (f"accuracy {100 * m['accuracy']:.1f} %, precision {100 * m['precision']:.1f} %, recall "
            f"{100 * m['recall']:.1f} %, cae_mse {m['cae_mse']:.4f}, kappa_mse {m['kappa_mse']:.4f}, dist3d "
            f"{m['dist3d']:.4f} (template {b['template']['dist3d']:.4f}, +FFD {b['template_ffd']['dist3d']:.4f}), "
            f"IoU {m['iou']:.3f} (template {b['template']['iou']:.3f}, +FFD {b['template_ffd']['iou']:.3f})"
            + (f" on the {m['split']} split" if m.get("splits") else "")
            + "".join(f"; {name} split: accuracy {100 * o['accuracy']:.1f} %, dist3d {o['dist3d']:.4f}, "
                      f"IoU {o['iou']:.3f}" for name, o in m.get("splits", {}).items()))


def cmd_train(args: argparse.Namespace) -> int:
    from training.learn.train import train

    t0 = time.perf_counter()
    log = train(args.data, args.out, train_config(args), graph=args.graph, restart=args.restart,
                progress=not args.no_progress)
    print(f"train: {summary_train(log)} -> {args.out} ({time.perf_counter() - t0:.0f} s)")
    return 0


def export_step(args: argparse.Namespace, run: Path, root: Path, data: Path | None, graph: Path | None,
            report: Path | None, default_limit: int | None = None, *, setup: str = "final",
            compare: list[Path] | None = None, version: str | None = None, size_options: bool = True,
            blend_gain: float | None = None, mirror: bool | None = None,
            node_gains: bool | None = None, confidence: int | None = None) -> Path:
    from training.evaluation.report import write_report
    from training.learn.export import export_bundle

    t0 = time.perf_counter()
    gain = blend_gain if blend_gain is not None else args.blend_gain
    bundle, evaluation = export_bundle(run, root, data=data, graph=graph, version=version or args.version,
                                       quantize=args.quantize and size_options,
                                       quantized_heads=tuple(args.quantize_heads),
                                       graph_float16=args.graph_float16 and size_options,
                                       settings=eval_settings(args, default_limit, confidence),
                                       progress=not args.no_progress,
                                       setup=setup, blend_gain=gain,
                                       mirror=args.mirror if mirror is None else mirror,
                                       node_gains=args.node_gains if node_gains is None else node_gains)
    print(f"export: {bundle} ({sum(p.stat().st_size for p in bundle.iterdir()) / 2**20:.1f} MiB, "
          f"{time.perf_counter() - t0:.0f} s); {summary_metrics(evaluation.metrics)}")
    opts = evaluation.manifest.get("size_options", {})
    if "within_tolerance" in opts:
        print(f"export: size options within {100 * opts['tolerance']:.0f} % of the unchanged export: "
              f"{'yes' if opts['within_tolerance'] else 'NO'}")
    if report is not None:
        paths = write_report(evaluation, report, figure_rows=args.figure_rows, compare=compare)
        print(f"evaluate: report {paths['report']}")
    return bundle


def cmd_export(args: argparse.Namespace) -> int:
    export_step(args, args.run, args.out, args.data, args.graph, args.report, recorded_limit(args.run),
            setup=args.setup, compare=args.compare)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from training.evaluation.evaluate import evaluate_splits
    from training.evaluation.report import write_report

    t0 = time.perf_counter()
    evaluation = evaluate_splits(args.bundle, args.data, gt_graph=args.graph,
                                 settings=eval_settings(args, recorded_limit(args.bundle)),
                                 progress=not args.no_progress)
    m = evaluation.manifest
    report = args.report or Path("report") / f"{m.get('category')}-{m.get('version')}"
    paths = write_report(evaluation, report, figure_rows=args.figure_rows, compare=args.compare)
    print(f"evaluate: {summary_metrics(evaluation.metrics)} ({time.perf_counter() - t0:.0f} s)")
    print(f"evaluate: {paths['report']}, {paths['metrics']}")
    return 0


def cmd_recalibrate(args: argparse.Namespace) -> int:
    from service.bundle import read_manifest
    from training.data.write import settings_from_manifest
    from training.learn.calibration import recalibrate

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


def _new_encoder_version(args: argparse.Namespace, command: str, make: Callable[..., Path], config: Any) -> int:
    """Run ``make(bundle, data, out, version, config, evaluate=...)`` (distill, photo-path) with the
    evaluation options of ``args``, and print the new version's metrics on every split; with
    ``--report``, the same evaluation also writes the report (``--compare``: bundles beside it)."""
    import dataclasses

    from training.evaluation.evaluate import EvalSettings, evaluate_splits
    from training.evaluation.report import write_report

    settings = EvalSettings(geometry_limit=args.geometry_limit or None, workers=args.workers or os.cpu_count() or 1)
    made = []

    def evaluate(bundle: Path, data: Path) -> dict[str, Any]:
        made.append(evaluate_splits(bundle, data, settings=settings, progress=False))
        return made[-1].metrics

    out = make(args.bundle, args.data, args.out, args.version, config, evaluate=evaluate)
    manifest = json.loads((out / "manifest.json").read_text())
    m = manifest["metrics"]
    print(f"{command}: {summary_metrics(m)}")
    for name, split in m.get("splits", {}).items():
        print(f"{command}: {name} split: {summary_metrics(split)}")
    if args.report:  # the evaluation was made on the staged files, now at ``out``
        staged = made[-1].bundle

        def moved(e: Any) -> Any:  # the ground truth's graph too, where it was the staged bundle's own
            gt = out / e.gt_graph.relative_to(staged) if e.gt_graph.is_relative_to(staged) else e.gt_graph
            return dataclasses.replace(e, bundle=out, manifest=manifest, gt_graph=gt)

        evaluation = dataclasses.replace(moved(made[-1]), others={k: moved(v) for k, v in made[-1].others.items()})
        paths = write_report(evaluation, args.report, compare=args.compare)
        print(f"{command}: {paths['report']}, {paths['metrics']}")
    return 0


def cmd_distill(args: argparse.Namespace) -> int:
    from training.learn.distill import DistillConfig, distill_bundle

    return _new_encoder_version(args, "distill", distill_bundle, DistillConfig(
        epochs=args.epochs, batch_size=args.batch_size, lr=args.lr, mirror=not args.no_mirror, seed=args.seed,
        threads=args.threads, clean_weight=args.clean_weight))


def cmd_photo_path(args: argparse.Namespace) -> int:
    from training.learn.photo_path import PhotoPathConfig, photo_bundle

    return _new_encoder_version(args, "photo-path", photo_bundle, PhotoPathConfig(
        epochs=args.epochs, batch_size=args.batch_size, lr=args.lr, mirror=not args.no_mirror, seed=args.seed,
        threads=args.threads, regressor_weight=args.regressor_weight, input=args.input, keep=args.keep,
        encoder_channels=tuple(args.encoder_channels) if args.encoder_channels else None))


def cmd_segmenter(args: argparse.Namespace) -> int:
    from training.learn.segmenter import SegmenterConfig, segmenter_bundle

    out = segmenter_bundle(args.bundle, args.out, args.version, SegmenterConfig(
        count=args.count, held_out=args.held_out, epochs=args.epochs, seed=args.seed, threads=args.threads,
        workers=args.workers))
    quality = json.loads((out / "manifest.json").read_text())["training"]["segmenter"]["held_out"]
    for name, q in quality.items():
        print(f"segmenter: held out, {name}: mask IoU {q['iou']:.3f} (median {q['median_iou']:.3f}), "
              f"lost {100 * q['lost']:.1f} %, {q['ms']:.0f} ms a picture")
    return 0


def cmd_decide(args: argparse.Namespace) -> int:
    from training.learn.decision import DecisionConfig, DecisionError, decide_bundle

    weight = None if args.index_weight == "fit" else args.index_weight
    if weight is not None and (args.accuracy_floor is not None or args.accuracy_margin):
        raise DecisionError("--accuracy-floor and --accuracy-margin go with --index-weight fit")
    return _new_encoder_version(args, "decide", decide_bundle, DecisionConfig(
        args.photo_decision, args.candidates, index_weight=weight, floor_bundle=args.accuracy_floor,
        margin=args.accuracy_margin, recalibrate=args.recalibrate))


def _index_weight(text: str) -> str | float:
    """``fit`` or a number >= 0 (``decide --index-weight``)."""
    if text == "fit":
        return text
    try:
        weight = float(text)
    except ValueError:
        weight = -1.0
    if not weight >= 0:
        raise argparse.ArgumentTypeError(f"a number >= 0 or fit, got {text!r}")
    return weight


def _report_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--report", type=Path, default=None,
                        help="also write the new version's evaluation report here (as image2mesh evaluate does)")
    parser.add_argument("--compare", type=Path, nargs="+", default=None, metavar="BUNDLE",
                        help="with --report: bundles whose metrics it shows beside (the bundle itself, say)")


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add train, export, evaluate and build to the ``image2mesh`` sub-commands."""

    t = sub.add_parser("train", help="train the autoencoder and both heads on a data set")
    t.add_argument("--data", type=Path, required=True, help="the data set folder (image2mesh data)")
    t.add_argument("--out", type=Path, required=True, help="the run folder (resumed when it holds a checkpoint)")
    t.add_argument("--graph", type=Path, default=None, help="the graph.npz of the data set (recorded for export)")
    t.add_argument("--restart", action="store_true", help="discard a checkpoint in --out and start again")
    t.add_argument("--no-progress", action="store_true")
    training_options(t)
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
    export_options(e)
    eval_options(e)
    e.set_defaults(func=cmd_export)

    v = sub.add_parser("evaluate", help="Table-1 metrics of a bundle on its test split: JSON, markdown, figure")
    v.add_argument("bundle", type=Path)
    v.add_argument("--data", type=Path, default=None, help="data set (default: the one in the bundle's manifest)")
    v.add_argument("--report", type=Path, default=None, help="report folder (default report/<category>-<version>)")
    v.add_argument("--graph", type=Path, default=None, help="the data set's graph.npz, if not found by itself")
    v.add_argument("--compare", type=Path, nargs="+", default=None, metavar="BUNDLE",
                   help="other bundles (e.g. with options beyond the paper) whose metrics the report shows beside")
    eval_options(v)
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

    d = sub.add_parser("distill", help="a new version of a bundle whose encoder learnt to give photo-like pictures "
                                       "the latent of their clean render (its heads, graph and decoder kept)")
    d.add_argument("bundle", type=Path, help="the teacher bundle")
    d.add_argument("--data", type=Path, required=True, help="a data set with photo-like samples (image2mesh data "
                                                            "--photo F), ideally with --eval-count splits")
    d.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    d.add_argument("--version", required=True, help="the new version's label")
    d.add_argument("--epochs", type=int, default=6)
    d.add_argument("--batch-size", type=int, default=64)
    d.add_argument("--lr", type=float, default=1e-4)
    d.add_argument("--no-mirror", action="store_true", help="no mirror images in training")
    d.add_argument("--clean-weight", type=float, default=1.0,
                   help="a clean picture's loss weight against a photo-like one's (default 1)")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    d.add_argument("--geometry-limit", type=int, default=300, help="meshes measured a split (0: all; default 300)")
    d.add_argument("--workers", type=int, default=None, help="processes for the mesh measures (default: all cores)")
    _report_options(d)
    d.set_defaults(func=cmd_distill)

    ph = sub.add_parser("photo-path", help="a new version of a bundle with a photo encoder, trained on photo-like "
                                           "pictures through its frozen heads, for the photos the service cuts out")
    ph.add_argument("bundle", type=Path, help="the bundle to add the photo path to (its files are kept)")
    ph.add_argument("--data", type=Path, required=True,
                    help="a data set of photo-like samples of the bundle's graph (image2mesh data --photo F), "
                         "ideally with --eval-count splits and a seed the bundle was not trained on")
    ph.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    ph.add_argument("--version", required=True, help="the new version's label")
    ph.add_argument("--epochs", type=int, default=8)
    ph.add_argument("--batch-size", type=int, default=64)
    ph.add_argument("--lr", type=float, default=3e-4)
    ph.add_argument("--regressor-weight", type=float, default=None,
                    help="the regressor loss's weight against the classifier's (default: the bundle's joint stage's)")
    ph.add_argument("--input", choices=("grey", "silhouette"), default="grey",
                    help="what the photo encoder reads: the cut-out in grey (default) or its silhouette alone")
    ph.add_argument("--keep", choices=("best", "last"), default="best",
                    help="keep the epoch of lowest held-out loss (default; before training included) or the last")
    ph.add_argument("--encoder-channels", type=int, nargs=2, default=None, metavar=("C1", "C2"),
                    help="widen the photo encoder's first two convolutions to these (from the bundle's encoder, "
                         "widened so that it starts as the same function; default: the bundle's widths)")
    ph.add_argument("--no-mirror", action="store_true", help="no mirror images in training")
    ph.add_argument("--seed", type=int, default=0)
    ph.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    ph.add_argument("--geometry-limit", type=int, default=300, help="meshes measured a split (0: all; default 300)")
    ph.add_argument("--workers", type=int, default=None, help="processes for the mesh measures (default: all cores)")
    _report_options(ph)
    ph.set_defaults(func=cmd_photo_path)

    sg = sub.add_parser("segmenter", help="a new version of a bundle with a learned cut-out (segmenter.onnx), trained "
                                          "on photo-like renders of its graph, asked before GrabCut")
    sg.add_argument("bundle", type=Path, help="the bundle to add the cut-out to (its files are kept)")
    sg.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    sg.add_argument("--version", required=True, help="the new version's label")
    sg.add_argument("--count", type=int, default=6000, help="photo-like pictures rendered (default 6000)")
    sg.add_argument("--held-out", type=int, default=200, help="of them, not learnt: measured (default 200)")
    sg.add_argument("--epochs", type=int, default=6)
    sg.add_argument("--seed", type=int, default=1016,
                    help="the pictures' seed (default 1016: not the seed of the photo data sets)")
    sg.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    sg.add_argument("--workers", type=int, default=None, help="rendering processes (default: all cores)")
    sg.set_defaults(func=cmd_segmenter)

    dc = sub.add_parser("decide", help="a new version of a bundle whose photo path answers by another decision rule "
                                       "(service.inference.decision), measured again on a photo data set")
    dc.add_argument("bundle", type=Path, help="a bundle with a photo path (its files are kept)")
    dc.add_argument("--photo-decision", choices=("argmax", "expected_distance"), required=True,
                    help="argmax: the classifier's most probable template; expected_distance: the template of least "
                         "expected distance to the truth under the calibrated probabilities")
    dc.add_argument("--candidates", type=int, default=None, metavar="K",
                    help="with expected_distance: choose among the classifier's K most probable templates only "
                         "(default: among all)")
    dc.add_argument("--index-weight", type=_index_weight, default=0.0, metavar="W|fit",
                    help="with expected_distance: the price W of a wrong index in the rule's loss D[k, c] + W [k != c] "
                         "(default 0, the distance alone), or fit: the W of least template distance on the data "
                         "set's held-out photo-like pictures whose index accuracy stays at the floor")
    dc.add_argument("--accuracy-floor", type=Path, default=None, metavar="BUNDLE",
                    help="with --index-weight fit: the floor is this bundle's index accuracy on the same pictures "
                         "(the one the new version replaces, say; default: the arg max's)")
    dc.add_argument("--accuracy-margin", type=float, default=0.0, metavar="POINTS",
                    help="with --index-weight fit: keep the index accuracy this many points above the floor")
    dc.add_argument("--recalibrate", action="store_true",
                    help="first fit the photo path's temperature (and novelty reference) again on the held-out "
                         "photo-like pictures GrabCut cut out, those a request can bring")
    dc.add_argument("--data", type=Path, required=True,
                    help="a data set of the bundle's graph with evaluation splits (image2mesh data --eval-count N)")
    dc.add_argument("--out", type=Path, default=Path("models"), help="bundle root: writes OUT/<category>/<version>")
    dc.add_argument("--version", required=True, help="the new version's label")
    dc.add_argument("--geometry-limit", type=int, default=300, help="meshes measured a split (0: all; default 300)")
    dc.add_argument("--workers", type=int, default=None, help="processes for the mesh measures (default: all cores)")
    _report_options(dc)
    dc.set_defaults(func=cmd_decide)
