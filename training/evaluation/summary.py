"""The quality bar of issue 5 over a folder of bundles: one row a category, the mean, the verdict.

``image2mesh summary [ROOT] [--out FILE]`` reads ``ROOT/<category>/<version>/manifest.json`` (the
newest version of each category by ``created_at``; ROOT defaults to ``models/``) and prints a
markdown table: index accuracy, macro precision and recall, kappa MSE, dist_3D and IoU of the full
method and both baselines, the paper's accuracy and IoU beside ours, and whether the bar holds:
mean accuracy at least 90 %, mean IoU at least 0.60, and in every category the full method better
than both baselines on dist_3D and on IoU. Only manifests are read (no data set, no ONNX).
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from service.errors import Image2MeshError

MIN_ACCURACY, MIN_IOU = 0.90, 0.60
PAPER_CATEGORIES = ("car", "bicycle", "motorbike", "aeroplane", "bus", "chair", "diningtable", "sofa")


class SummaryError(Image2MeshError):
    """A models folder without evaluated bundles."""


def latest_manifests(root: Path) -> dict[str, dict[str, Any]]:
    """{category: manifest} of the newest evaluated bundle of each category under ``root``."""
    out: dict[str, dict[str, Any]] = {}
    for path in sorted(Path(root).glob("*/*/manifest.json")):
        try:
            m = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise SummaryError(f"{path}: unreadable manifest ({exc})") from exc
        if not m.get("metrics"):
            continue
        m["_path"] = str(path.parent)
        cat = m.get("category", path.parent.parent.name)
        if cat not in out or m.get("created_at", "") > out[cat].get("created_at", ""):
            out[cat] = m
    if not out:
        raise SummaryError(f"{root}: no evaluated bundle (ROOT/<category>/<version>/manifest.json with metrics)")
    return out


def beats(metrics: dict[str, Any]) -> tuple[bool, bool]:
    """(full better than both baselines on dist_3D, on IoU): the evaluation's own verdict."""
    verdict = metrics["full_beats_baselines"]
    return bool(verdict["dist3d"]), bool(verdict["iou"])


def _met(ok: bool) -> str:
    return "met" if ok else "not met"


def summary_markdown(manifests: dict[str, dict[str, Any]]) -> str:
    from training.evaluation.report import (
        PAPER_TABLE1,  # (CAE MSE, t, Acc %, Prec, Rec, t, Params MSE, t, dist_3D, IoU)
    )

    order = [c for c in PAPER_CATEGORIES if c in manifests] + sorted(set(manifests) - set(PAPER_CATEGORIES))
    lines = ["| category | version | Acc (%) | Prec (%) | Rec (%) | Params MSE | dist_3D full / template / +FFD "
             "| IoU full / template / +FFD | beats both (dist_3D, IoU) | paper Acc (%) | paper IoU |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    acc, iou, all_beat = [], [], True
    for cat in order:
        m = manifests[cat]["metrics"]
        b = m["baselines"]
        d_ok, i_ok = beats(m)
        all_beat &= d_ok and i_ok
        acc.append(m["accuracy"])
        iou.append(m["iou"])
        paper = (PAPER_TABLE1[cat][2], PAPER_TABLE1[cat][9]) if cat in PAPER_TABLE1 else None
        lines.append(f"| {cat} | {manifests[cat].get('version')} | {100 * m['accuracy']:.1f} | "
                     f"{100 * m['precision']:.1f} | {100 * m['recall']:.1f} | {m['kappa_mse']:.4f} | "
                     f"{m['dist3d']:.4f} / {b['template']['dist3d']:.4f} / {b['template_ffd']['dist3d']:.4f} | "
                     f"{m['iou']:.3f} / {b['template']['iou']:.3f} / {b['template_ffd']['iou']:.3f} | "
                     f"{'yes' if d_ok else 'no'}, {'yes' if i_ok else 'no'} | "
                     f"{paper[0] if paper else '-'} | {paper[1] if paper else '-'} |")
    mean_acc, mean_iou = sum(acc) / len(acc), sum(iou) / len(iou)
    mean = PAPER_TABLE1["mean"]
    lines.append(f"| **mean of {len(order)}** | | {100 * mean_acc:.1f} | | | | | {mean_iou:.3f} | | "
                 f"{mean[2]} | {mean[9]} |")
    missing = sorted(set(PAPER_CATEGORIES) - set(manifests))
    verdict = [f"- mean index accuracy {100 * mean_acc:.1f} % (bar 90 %): **{_met(mean_acc >= MIN_ACCURACY)}**",
               f"- mean IoU {mean_iou:.3f} (bar 0.60): **{_met(mean_iou >= MIN_IOU)}**",
               f"- full method better than both baselines on dist_3D and IoU in every category: "
               f"**{'yes' if all_beat else 'no'}**"]
    if missing:
        verdict.append(f"- categories without a bundle: {', '.join(missing)} (the bar needs all eight)")
    return "\n".join(lines + [""] + verdict) + "\n"


def cmd_summary(args: argparse.Namespace) -> int:
    text = summary_markdown(latest_manifests(args.root))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}-", dir=out.parent)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, out)
    print(text, end="")
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("summary", help="the quality-bar table of the newest bundle of each category")
    s.add_argument("root", type=Path, nargs="?", default=Path("models"), help="bundle root (default models/)")
    s.add_argument("--out", type=Path, default=None, help="also write the table to this markdown file")
    s.set_defaults(func=cmd_summary)
