"""The evaluation report: ``write_report`` writes ``metrics.json``, ``per_sample.csv``,
``report.md`` (laid out like the paper's Table 1, the paper's numbers beside ours, then a section
per option the bundle carries: the test splits, node gains, blend gain, calibration, size options,
the bundles compared), ``curves.png`` and ``figure.png`` (``training.evaluation.figures``)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from training.evaluation.evaluate import METHODS, Evaluation, EvaluationError, evaluate_splits
from training.evaluation.figures import plot_curves, plot_figure
from training.files import write_json

#: the paper's Table 1 (synthetic test sets): CAE MSE, t; Acc, Prec, Rec (%), t; params MSE, t;
#: dist_3D, IoU. Times in minutes on a Tesla M40.
PAPER_TABLE1: dict[str, tuple[float, ...]] = {
    "car": (0.0012, 30, 92.13, 92.11, 93.33, 76, 0.0176, 197, 0.006, 0.664),
    "bicycle": (0.0068, 25, 92.07, 92.00, 92.18, 73, 0.0102, 208, 0.025, 0.795),
    "motorbike": (0.0045, 21, 97.80, 97.87, 97.72, 74, 0.0150, 322, 0.007, 0.679),
    "aeroplane": (0.0017, 24, 77.33, 76.90, 78.09, 96, 0.0108, 209, 0.023, 0.551),
    "bus": (0.0013, 35, 90.20, 90.05, 92.14, 74, 0.0329, 156, 0.003, 0.776),
    "chair": (0.0022, 21, 87.33, 86.97, 88.74, 75, 0.0090, 158, 0.034, 0.403),
    "diningtable": (0.0020, 22, 73.60, 73.60, 74.98, 75, 0.0119, 158, 0.165, 0.332),
    "sofa": (0.0013, 21, 76.20, 76.47, 77.69, 74, 0.0119, 156, 0.063, 0.402),
    "mean": (0.0024, 25, 85.86, 85.75, 86.86, 77, 0.0144, 195, 0.041, 0.575),
}


_HEADER = ("| | CAE MSE | ~t (min) | Acc (%) | Prec (%) | Rec (%) | ~t (min) | Params MSE | ~t (min) "
           "| dist_3D | IoU |\n|---|---|---|---|---|---|---|---|---|---|---|")
_FORMATS = ("{:.4f}", "{:.1f}", "{:.2f}", "{:.2f}", "{:.2f}", "{:.1f}", "{:.4f}", "{:.1f}", "{:.3f}", "{:.3f}")


def _row(name: str, values: tuple) -> str:
    cells = ["-" if v is None else f.format(v) for f, v in zip(_FORMATS, values, strict=True)]
    return f"| {name} | " + " | ".join(cells) + " |"


def _training(bundle: Path) -> dict[str, Any]:
    path = bundle / "training.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _minutes(log: dict[str, Any], stage: str) -> float | None:
    seconds = log.get("stages", {}).get(stage, {}).get("seconds")
    return None if seconds is None else seconds / 60


def _shrink_section(manifest: dict[str, Any]) -> list[str]:
    shrink = manifest.get("shrink") or {}
    gains, cal = shrink.get("node_gains"), shrink.get("calibration")
    if gains is None:
        return []
    text = ["## Node shrink gains", "",
            "Beyond the paper (`service.geometry.blend`): before the reconstruction, kappa moves towards the selected "
            "node's bare kappa (dP 0, alpha one-hot) by that node's gain s_c (1: the regressed kappa, 0: the template "
            "itself). Both the template + FFD and the full method above start from the shrunk kappa."]
    if cal:
        dp = cal.get("dp_mse", {})
        text[-1] += (f" Export fitted s_c by least squares on dP over {cal.get('samples')} fresh samples (ids from "
                     f"{cal.get('first_id')}, outside both splits; index accuracy on them "
                     f"{100 * cal.get('accuracy', float('nan')):.1f} %), on the draws of node c classified as c; a "
                     f"node with fewer than {cal.get('min_samples')} keeps 1. dP MSE on those draws: "
                     f"{dp.get('regressed', float('nan')):.3g} as regressed, {dp.get('shrunk', float('nan')):.3g} "
                     "shrunk. Table 1's Params MSE is that of the regressed kappa (the regressor's own error).")
    text += ["", "| c | " + " | ".join(str(c) for c in range(len(gains))) + " |",
             "|---|" + "---|" * len(gains), "| s_c | " + " | ".join(f"{g:.2f}" for g in gains) + " |", ""]
    return text


def _blend_section(manifest: dict[str, Any]) -> list[str]:
    blend = manifest.get("blend") or {}
    cal = blend.get("calibration")
    if not cal:
        return [f"Blend gain {blend.get('gain', 1.0):g} (`service.geometry.blend`; 1 is the paper's blend), set at "
                "export, not picked.", ""]
    head = " | ".join(f"{g:g}" for g in cal["gains"])
    row = " | ".join(f"**{d:.5f}**" if g == blend["gain"] else f"{d:.5f}" for g, d in zip(cal["gains"], cal["dist3d"],
                                                                                          strict=True))
    return ["## Blend gain", "",
            f"The final mesh blends the neighbours' correspondences with gain g (`service.geometry.blend`: 0 is the "
            f"FFD alone, 1 the paper's blend). Export picked **g = {blend['gain']:g}**: the lowest mean dist_3D over "
            f"{cal['samples']} fresh samples drawn like the data set's, outside both of its splits (ids from "
            f"{cal['first_id']}; index accuracy on them {100 * cal.get('accuracy', float('nan')):.1f} %).", "",
            f"| g | {head} |", "|---|" + "---|" * len(cal["gains"]), f"| dist_3D | {row} |", ""]


def calibration_section(manifest: dict[str, Any]) -> list[str]:
    """"## Confidence and the prior": the softmax temperature with ECE and NLL before and after, and
    the full method with and without the projection onto the prior (``training.learn.calibration``)."""
    cal = manifest.get("calibration") or {}
    if "ece" not in cal:
        return []
    pr = cal.get("projection") or {}
    text = ["## Confidence and the prior", "",
            f"The service's `template_confidence` is softmax(logits / T) with **T = {cal['temperature']:.3f}**, "
            f"fitted by NLL on {cal['samples'] - cal['held_out']} fresh samples drawn like the data set's (ids from "
            f"{cal['first_id']}, outside both splits) and checked on {cal['held_out']} more (index accuracy on them "
            f"{100 * cal['accuracy']:.1f} %; the temperature changes no arg max). Expected calibration error "
            f"({cal['bins']} bins) and NLL on those:", "",
            "| | before (T = 1) | after |", "|---|---|---|",
            f"| ECE | {cal['ece']['before']:.4f} | {cal['ece']['after']:.4f} |",
            f"| NLL | {cal['nll']['before']:.4f} | {cal['nll']['after']:.4f} |", ""]
    if pr:
        text += [f"The full method on {pr['samples']} of the same draws, without and with kappa projected onto the "
                 "prior (`service.geometry.blend.project_kappa`: dP clipped to the sampler's range, alpha on the "
                 "simplex over the node and its neighbours), which the service, `image2mesh evaluate` and the "
                 "figures apply:", "", "| | dist_3D | IoU |", "|---|---|---|",
                 f"| without | {pr['without']['dist3d']:.5f} | {pr['without']['iou']:.4f} |",
                 f"| with | {pr['with']['dist3d']:.5f} | {pr['with']['iou']:.4f} |", ""]
    return text


def _widened(cfg: dict[str, Any]) -> str:
    """", widened to C1 / C2 / 32 channels (...)" where the photo path's config widened it."""
    widths = cfg.get("encoder_channels")
    return f", widened to {widths[0]} / {widths[1]} / 32 channels (the same function to start with)" if widths else ""


def _margin(points: float) -> str:
    """" plus 1 point", " minus 2.5 points" or nothing (an index-weight fit's margin)."""
    if not points:
        return ""
    size = abs(points)
    return f" {'plus' if points > 0 else 'minus'} {size:g} point{'s' if size != 1 else ''}"


def photo_path_section(manifest: dict[str, Any]) -> list[str]:
    """"## Photo path": how the photo encoder was trained (``training.learn.photo_path``) and the
    photo path's calibration (``manifest.inference.photo``)."""
    record = manifest.get("training", {}).get("photo_path")
    photo = (manifest.get("inference") or {}).get("photo")
    if not record or not photo:
        return []
    cfg, log, seconds = record.get("config", {}), record.get("log", []), record.get("seconds", {})
    loss = manifest.get("training", {}).get("config", {}).get("classifier_loss", "multilabel_soft_margin")
    kept = next((e for e in log if e.get("kept")), log[-1] if log else {})
    fitted = photo.get("fitted_on", {})
    text = ["## Photo path", "",
            f"Pictures cut out from a background (GrabCut, a mask, a box) go through `photo_encoder.onnx`, the "
            f"others through `encoder.onnx`; every other file is version {record.get('from_version')}'s, byte for "
            f"byte. The photo encoder started from that encoder{_widened(cfg)} and learnt, through its frozen "
            f"heads (the "
            f"classifier's {loss} loss + {record.get('regressor_weight', 0):g} x the regressor's), on the "
            f"{record.get('train_size')} training pictures of `{record.get('data_path')}` "
            f"({record.get('data_size')} samples, photo-like fraction {record.get('photo')}), reading "
            f"{cfg.get('input', 'grey')} pictures; {cfg.get('epochs')} epochs, {seconds.get('train', 0):.0f} s of "
            f"training, {seconds.get('all', 0):.0f} s in all.", ""]
    if log:
        text += [f"On its {record.get('held_out_size')} held-out photo-like test pictures (outside the evaluation "
                 f"splits): index accuracy {100 * log[0]['held_out_accuracy']:.1f} % before, "
                 f"{100 * kept.get('held_out_accuracy', 0):.1f} % at the kept epoch {kept.get('epoch')} "
                 f"(loss {log[0]['held_out_loss']:.3f} -> {kept.get('held_out_loss', 0):.3f}).", ""]
    cut_by = "the learned cut-out kept" if "segmenter.onnx" in manifest.get("files", {}) else "GrabCut cut out"
    if fitted:
        n, held = fitted.get("samples"), record.get("held_out_size")
        which = (f"the {n} of them {cut_by} (as a request brings them)" if n and held and n < held
                 else "those pictures")
        text += [f"Its softmax temperature **T = {photo['temperature']:.3f}**, fitted by NLL on {which}: "
                 f"ECE {fitted['ece']['before']:.4f} -> {fitted['ece']['after']:.4f}, NLL "
                 f"{fitted['nll']['before']:.4f} -> {fitted['nll']['after']:.4f}.", ""]
    if photo.get("decision", "argmax") != "argmax":
        photo_split = manifest.get("metrics", {}).get("splits", {}).get("photo", {})
        rule = photo_split.get("decision", {})
        argmax = rule.get("argmax_accuracy")
        text += [f"It answers with the template of **least expected distance** to the truth "
                 f"(`inference.photo.decision = {photo['decision']}`, `service.inference.decision`), not the "
                 f"classifier's arg max"
                 + (f": on the photo-like split the served template is the true node for "
                    f"{100 * photo_split.get('accuracy', 0):.2f} % of the pictures, the arg max for "
                    f"{100 * argmax:.2f} %, and {100 * rule.get('changed', 0):.1f} % of the answers changed."
                    if argmax is not None else "."), ""]
        if weight := photo.get("decision_index_weight"):
            fit = (((manifest.get("training") or {}).get("source") or {}).get("decision") or {}).get("index_weight_fit")
            text += [f"A wrong index is priced at **w = {weight:g}** in the rule's loss, D[k, c] + w [k != c]"
                     + (f", fitted on {fit['samples']} held-out photo-like pictures that {cut_by}: the weight "
                        f"of least template distance whose index accuracy stays at least "
                        f"{100 * fit['floor']['accuracy']:.2f} % (that of {fit['floor']['of']})"
                        + _margin(fit["floor"]["margin_points"])
                        + "." if fit else "."), ""]
    return text


def _size_section(manifest: dict[str, Any]) -> list[str]:
    opts = manifest.get("size_options", {})
    if not opts.get("reference_metrics"):
        return ["No size options: the heads are float32 and the graph as built.", ""]
    ref, changes = opts["reference_metrics"], opts["relative_change"]
    kind = opts.get("quantize_kind", "dynamic int8 (MatMul/Gemm)")  # bundles before int8 weights: dynamic
    which = ", ".join(opts.get("quantized_heads", ["classifier", "regressor"]))
    heads = f"Heads quantised ({kind}): {which}" if opts.get("quantize") else "Heads quantised: no"
    lines = [f"{heads}; graph arrays "
             f"in float16: {'yes' if opts.get('graph_float16') else 'no'}. The unchanged export was evaluated on the "
             f"same samples first. **All metrics within {100 * opts['tolerance']:.0f} % of it: "
             f"{'yes' if opts['within_tolerance'] else 'NO'}.**", "",
             "| metric | unchanged | shipped | change | relative change |", "|---|---|---|---|---|"]
    shipped = manifest.get("metrics", {})
    for name, change in changes.items():
        def get(m: dict, key: str = name) -> Any:
            for part in key.split("."):
                m = m.get(part, {}) if isinstance(m, dict) else {}
            return m
        lines.append(f"| {name} | {get(ref):.5g} | {get(shipped):.5g} | {get(shipped) - get(ref):+.3g} | "
                     f"{100 * change:.2f} % |")
    return [*lines, ""]


def _options(manifest: dict[str, Any]) -> str:
    cfg = manifest.get("training", {}).get("config", {})
    opts = manifest.get("size_options", {})
    parts = [f"{cfg.get('preset')}", f"epochs {cfg.get('cae_epochs')}/{cfg.get('classifier_epochs')}/"
             f"{cfg.get('regressor_epochs')}", f"loss {cfg.get('classifier_loss')}"]
    setup = manifest.get("training", {}).get("setup", "final")
    if cfg.get("finetune_epochs"):
        parts.append("paper setup (before the joint stage)" if setup == "paper"
                     else f"joint fine-tuning {cfg['finetune_epochs']} epochs")
    if photo := manifest.get("training", {}).get("data_photo"):
        parts.append(f"photo-like data {photo:g}")
    channels = cfg.get("encoder_channels")
    if channels and list(channels) != [8, 16, 32]:
        parts.append("encoder " + "/".join(str(c) for c in channels))
    if cfg.get("heads_on", "all") != "all":
        parts.append(f"heads on {cfg['heads_on']} samples")
    if cfg.get("align_weight"):
        parts.append(f"latent alignment {cfg['align_weight']:g}")
    gain = (manifest.get("blend") or {}).get("gain", 1.0)
    if gain != 1.0:
        parts.append(f"blend gain {gain:g}")
    if (manifest.get("inference") or {}).get("mirror"):
        parts.append("mirror averaging")
    if photo_path := (manifest.get("inference") or {}).get("photo"):
        widths = ((manifest.get("training") or {}).get("photo_path") or {}).get("config", {}).get("encoder_channels")
        wide = f", {widths[0]} / {widths[1]} / 32 channels" if widths else ""
        rule = ""
        if photo_path.get("decision", "argmax") != "argmax":
            k, w = photo_path.get("decision_candidates"), photo_path.get("decision_index_weight")
            rule = (", expected-distance decision" + (f" among the top {k}" if k else "")
                    + (f", index weight {w:g}" if w else ""))
        parts.append(f"photo path ({photo_path.get('input', 'grey')}{wide}{rule})")
    parts += [name for name, on in (("latent-norm", cfg.get("latent_norm")), ("target-norm", cfg.get("target_norm")),
                                    ("mirror augmentation", cfg.get("mirror_augment")),
                                    ("clean-render CAE targets", cfg.get("cae_target") == "clean"
                                     and _photo_like(manifest)),
                                    ("int8 heads", opts.get("quantize")), ("float16 graph", opts.get("graph_float16")))
              if on]
    return ", ".join(parts)


def _photo_like(manifest: dict[str, Any]) -> bool:
    """Whether the bundle's training set had photo-like or cluttered samples (it recorded the fractions)."""
    training = manifest.get("training", {})
    return bool(training.get("data_photo") or training.get("data_backgrounds"))


def compared_metrics(evaluation: Evaluation, other: Path) -> tuple[dict[str, Any], dict[str, Any], bool]:
    """(manifest, metrics, on the same splits) of another bundle beside ``evaluation``: its own
    evaluation when that was made on the same data set, splits and settings, else the bundle
    evaluated again on this evaluation's splits (its manifest's metrics where it cannot be: a
    graph of another size)."""
    manifest = json.loads((Path(other) / "manifest.json").read_text())
    metrics = manifest.get("metrics", {})
    recorded = manifest.get("training", {}).get("data_path")
    same = (recorded is not None and Path(recorded).resolve() == evaluation.data_dir.resolve()
            and metrics.get("split", "test") == evaluation.split
            and set(metrics.get("splits", {})) == set(evaluation.others)
            and (metrics.get("n_geometry"), metrics.get("n_points")) == (evaluation.metrics["n_geometry"],
                                                                         evaluation.metrics["n_points"]))
    if same:
        return manifest, metrics, True
    try:
        again = evaluate_splits(other, evaluation.data_dir, gt_graph=evaluation.gt_graph, settings=evaluation.settings,
                                progress=False)
    except EvaluationError:
        return manifest, metrics, False
    return manifest, again.metrics, True


def compare_section(evaluation: Evaluation, others: list[Path]) -> list[str]:
    """A table of this bundle's metrics beside other bundles' on the same splits (``compared_metrics``):
    the way to compare options beyond the paper with the paper's own setup, and new bundles with old."""
    lines = ["| bundle | options | split | Acc (%) | Prec (%) | Rec (%) | Params MSE | dist_3D | IoU "
             "| IoU template / +FFD |", "|---|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for manifest, metrics, same in [(evaluation.manifest, evaluation.metrics, True)] + [
            compared_metrics(evaluation, o) for o in others]:
        for split, m in [(metrics.get("split", "test"), metrics), *metrics.get("splits", {}).items()]:
            b = m.get("baselines", {})
            lines.append(f"| {manifest.get('version')} | {_options(manifest)} | {SPLIT_NAMES.get(split, split)} | "
                         f"{100 * m['accuracy']:.2f} | {100 * m['precision']:.2f} | {100 * m['recall']:.2f} | "
                         f"{m['kappa_mse']:.4f} | {m['dist3d']:.4f} | {m['iou']:.3f} | {b['template']['iou']:.3f} / "
                         f"{b['template_ffd']['iou']:.3f} |")
        if not same:
            notes.append(f"- {manifest.get('version')}: its own evaluation, on another data set; not strictly "
                         "comparable.")
    return lines + [""] + notes + ([""] if notes else [])


def _finetune_note(cfg: dict[str, Any], log: dict[str, Any], setup: str) -> str:
    if not cfg.get("finetune_epochs"):
        return ""
    if setup == "paper":
        return "; these are the weights before the joint fine-tuning stage, the paper's own setup"
    minutes = _minutes(log, "finetune")
    return (f"; then {cfg['finetune_epochs']} epochs of joint fine-tuning (beyond the paper: encoder, decoder and "
            f"both heads on reconstruction + classifier + {cfg.get('finetune_weights', [1, 1, 10])[2]:g} x regressor "
            f"losses{'' if minutes is None else f', {minutes:.1f} min'}), not in the times above")


SPLIT_NAMES = {"test": "test", "clean": "clean", "photo": "photo-like"}
FIGURE_CLEAN = "figure-clean.png"


def _split_label(evaluation: Evaluation) -> str:
    return f", {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split" if evaluation.others else ""


def splits_section(evaluation: Evaluation) -> list[str]:
    """The bundle on each evaluation split side by side ([] for a set with its test split alone)."""
    if not evaluation.others:
        return []
    data = evaluation.test.manifest if evaluation.test is not None else {}
    cut = ("the learned cut-out of the bundle the set was written for (`segmenter.onnx`, sha256 "
           f"{data['segmenter_sha256'][:12]}), GrabCut where its mask is implausible,"
           if data.get("segmenter_sha256") else "the service's own GrabCut in colour")
    lines = ["## The test splits", "",
             f"The first {evaluation.metrics['n_test']} test samples, drawn again with the same shapes and viewpoints: "
             "`clean` as the paper's test images (grey Lambert, headlight, white background), `photo-like` with "
             "colour, texture, lights, shadows, camera, background, occluders and sensor at random "
             f"(`training.data.photo`), then cut out by {cut} and preprocessed as a request is.", "",
             "| split | Acc (%) | Prec (%) | Rec (%) | Params MSE | dist_3D | IoU | IoU template / +FFD "
             "| cut-outs lost | kept: Acc (%) / dist_3D / IoU |", "|---|---|---|---|---|---|---|---|---|---|"]
    for ev in (evaluation, *evaluation.others.values()):
        m, b = ev.metrics, ev.metrics["baselines"]
        lost = "-" if ev.test is None else f"{100 * np.mean(ev.test.background == 4):.1f} %"
        k = m.get("cutouts_kept")
        kept = "-" if not k else (f"{100 * k['accuracy']:.2f} / " + (
            "-" if k["dist3d"] is None else f"{k['dist3d']:.4f} / {k['iou']:.3f}"))
        lines.append(f"| {SPLIT_NAMES.get(ev.split, ev.split)} | {100 * m['accuracy']:.2f} | "
                     f"{100 * m['precision']:.2f} | {100 * m['recall']:.2f} | {m['kappa_mse']:.4f} | "
                     f"{m['dist3d']:.4f} | {m['iou']:.3f} | {b['template']['iou']:.3f} / "
                     f"{b['template_ffd']['iou']:.3f} | {lost} | {kept} |")
    return lines + ["", "Cut-outs lost: photo-like images whose cut-out mask overlaps the object's visible pixels by "
                    "less than half (IoU). They are evaluated as the service would serve them, lost cut-out and "
                    "all: these figures are the whole path's, background removal included; `kept`: the same on "
                    "the pictures whose cut-out was kept (what the path does when the background removal works).", ""]


def _render_size(evaluation: Evaluation) -> str:
    """", rendered at W x H" from the data set's manifest ("" where it is not at hand)."""
    render = (evaluation.test.manifest if evaluation.test is not None else {}).get("render") or {}
    if not render.get("width") or not render.get("height"):
        return ""
    return f" rendered at {render['width']} x {render['height']}"


def _data_size(evaluation: Evaluation, training: dict[str, Any]) -> Any:
    """The evaluated data set's sample count (its manifest's), else the one the bundle recorded."""
    return (evaluation.test.manifest if evaluation.test is not None else {}).get("count", training.get("data_size"))


def report_markdown(evaluation: Evaluation, curves: Path | None, figure: Path | None,
                    compare: list[Path] | None = None) -> str:
    """The text of report.md (``compare``: other bundles whose metrics to show beside these)."""
    m, man = evaluation.metrics, evaluation.manifest
    category, version = man.get("category", "?"), man.get("version", "?")
    log = _training(evaluation.bundle).get("log", {})
    tr = man.get("training", {})
    cfg = tr.get("config", {})
    ours = (m["cae_mse"], _minutes(log, "cae"), 100 * m["accuracy"], 100 * m["precision"], 100 * m["recall"],
            _minutes(log, "classifier"), m["kappa_mse"], _minutes(log, "regressor"), m["dist3d"], m["iou"])
    lines = [f"# Image2Mesh evaluation: {category}, bundle {version}", "",
             f"Bundle `{evaluation.bundle}`; preset `{tr.get('preset')}`, seed {tr.get('seed')}; data set "
             f"`{evaluation.data_dir}`: {_data_size(evaluation, tr)} samples{_render_size(evaluation)}, "
             f"{m['n_test']} in the {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split, "
             f"K = {man.get('graph', {}).get('nodes')} nodes. Evaluated through onnxruntime and "
             "`service.geometry.reconstruct` (the service's path); meshes measured on "
             f"{m['n_geometry']} of the {m['n_test']} samples of each split.", "",
             "## Table 1", "", _HEADER, _row(f"**{category} (ours{_split_label(evaluation)})**", ours)]
    for name, other in evaluation.others.items():
        o = other.metrics
        lines.append(_row(f"{category} (ours, {SPLIT_NAMES.get(name, name)} split)",
                          (o.get("cae_mse"), None, 100 * o["accuracy"], 100 * o["precision"], 100 * o["recall"], None,
                           o["kappa_mse"], None, o["dist3d"], o["iou"])))
    if category in PAPER_TABLE1:
        lines.append(_row(f"{category} (paper)", PAPER_TABLE1[category]))
    lines += [_row("mean of 8 (paper)", PAPER_TABLE1["mean"]), "",
              f"- CAE MSE: {m['cae_mse_source']}, the reconstruction of the test images on the network's [-1, 1] "
              "scale. Params MSE: all 96 + K values of kappa "
              f"(dP alone {m['dp_mse']:.5f}, alpha alone {m['alpha_mse']:.5f}).",
              f"- dist_3D (DESIGN section 6): mean distance of {m['n_points']:,} points on each surface to the other "
              "surface, both directions added, in the ground truth's canonical frame (bounding-box diagonal 1). "
              "The paper's dist_3D is normalised differently (anchor-based, squared vertex distances): its "
              "numbers are context, not a bar. IoU: solids on one 32^3 grid over [-0.5, 0.5]^3.",
              "- Times: wall clock of this run on CPU (paper: a Tesla M40 GPU) and "
              f"{cfg.get('cae_epochs')} / {cfg.get('classifier_epochs')} / {cfg.get('regressor_epochs')} epochs "
              "(paper: 100 / 1000 / 1000)" + _finetune_note(cfg, log, tr.get("setup", "final")) + ".", "",
              *splits_section(evaluation),
              "## Reconstruction against the baselines", "",
              "| method | dist_3D mean | dist_3D median | IoU mean | IoU median |", "|---|---|---|---|---|"]
    shrunk = ", node shrink gains" if (man.get("shrink") or {}).get("node_gains") is not None else ""
    names = {"template": "template only (node c undeformed)", "template_ffd": f"template + FFD (alpha one-hot{shrunk})",
             "full": f"**full method** (FFD + blend, gain {m.get('blend_gain', 1.0):g}{shrunk})"}
    for method in METHODS:
        mean = m["baselines"][method] if method != "full" else {"dist3d": m["dist3d"], "iou": m["iou"]}
        med = m["median"][method]
        lines.append(f"| {names[method]} | {mean['dist3d']:.4f} | {med['dist3d']:.4f} | {mean['iou']:.3f} | "
                     f"{med['iou']:.3f} |")
    beats = m["full_beats_baselines"]
    lines += ["", f"Full method better than both baselines on dist_3D: **{'yes' if beats['dist3d'] else 'no'}**, "
              f"on IoU: **{'yes' if beats['iou'] else 'no'}**. Index accuracy {100 * m['accuracy']:.2f} %.", "",
              *_shrink_section(man), *_blend_section(man), *calibration_section(man), *photo_path_section(man),
              "## Size options", "",
              *_size_section(man)]
    if compare:
        lines += ["## Options compared", "", "Each bundle on the same splits of the same data set (evaluated "
                  "again where its own evaluation was made on others) when the notes below say nothing.", "",
                  *compare_section(evaluation, compare)]
    lines += ["## Bundle files", "", "| file | size |", "|---|---|"]
    for name in sorted(man.get("files", {})):
        p = evaluation.bundle / name
        if p.is_file():
            lines.append(f"| {name} | {p.stat().st_size / 2**20:.2f} MiB |")
    if curves:
        lines += ["", "## Training curves", "", f"![training curves]({curves.name})"]
    if figure:
        drawn = _figure_evaluation(evaluation)
        lines += ["", "## Qualitative results (like the paper's Figure 3)", "",
                  f"Test samples of the {SPLIT_NAMES.get(drawn.split, drawn.split)} split. Columns: (a) input "
                  "image, (b) the selected node, (c) with the FFD, (d) the final blend, (e) the "
                  "ground truth, rendered from the input's viewpoint. Blue rows: successes spread over the range of "
                  "dist_3D; red rows: failures (the worst misclassified samples, else the worst reconstructions).",
                  "", f"![qualitative results]({figure.name})"]
        if drawn is not evaluation and (evaluation.bundle / "manifest.json").exists():
            lines += ["", f"The same on the {SPLIT_NAMES.get(evaluation.split, evaluation.split)} split: "
                      f"[{FIGURE_CLEAN}]({FIGURE_CLEAN})."]
    lines += ["", "## Setup", "", "| setting | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in cfg.items()]
    if sampler := tr.get("data_sampler"):
        lines.append(f"| data sampler | {sampler.get('kind')}, label margin {sampler.get('label_margin')} |")
    lines += [f"| software | {', '.join(f'{k} {v}' for k, v in man.get('software', {}).items())} |", ""]
    return "\n".join(lines)


def _per_sample_csv(evaluation: Evaluation, path: Path) -> Path:
    """The measured samples of one evaluation, one row each."""
    s = evaluation.samples
    columns = ["sample_id", "index", "predicted", *[f"{k}_{m}" for k in ("dist3d", "iou") for m in METHODS]]
    rows = [",".join(columns)] + [",".join(str(s[c][j]) if c in ("sample_id", "index", "predicted")
                                           else f"{s[c][j]:.6f}" for c in columns)
                                  for j in range(len(s["sample_id"])) if s["measured"][j]]
    path.write_text("\n".join(rows) + "\n")
    return path


def _figure_evaluation(evaluation: Evaluation) -> Evaluation:
    """The evaluation the report's figure is drawn from: the photo-like split's where there is one."""
    return evaluation.others.get("photo", evaluation)


def write_report(evaluation: Evaluation, out: Path, *, figure_rows: int = 6,
                 compare: list[Path] | None = None) -> dict[str, Path]:
    """metrics.json, per_sample.csv, report.md, curves.png and figure.png in ``out``; ``compare``:
    other bundles whose metrics the report shows beside these."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"metrics": write_json(out / "metrics.json", evaluation.metrics)}
    paths["per_sample"] = _per_sample_csv(evaluation, out / "per_sample.csv")
    for name, other in evaluation.others.items():
        paths[f"per_sample_{name}"] = _per_sample_csv(other, out / f"per_sample-{name}.csv")
    curves = plot_curves(_training(evaluation.bundle).get("log", {}), out / "curves.png")
    drawn = _figure_evaluation(evaluation)
    figure = plot_figure(drawn, out / "figure.png", figure_rows)
    if drawn is not evaluation and (clean := plot_figure(evaluation, out / FIGURE_CLEAN, figure_rows)):
        paths["figure_clean"] = clean
    paths |= {k: v for k, v in (("curves", curves), ("figure", figure)) if v is not None}
    paths["report"] = out / "report.md"
    paths["report"].write_text(report_markdown(evaluation, curves, figure, compare))
    return paths
