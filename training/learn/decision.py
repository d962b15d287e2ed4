"""``image2mesh decide``: a new version of a bundle whose photo path answers by another decision
rule (``service.inference.decision``), every file byte for byte, the manifest's
``inference.photo.decision`` set and its ``metrics`` measured again on a photo data set's
evaluation splits (the rule changes the node served, so the photo-like figures change; the clean
path keeps the arg max, so the clean figures do not). ``training.source`` names the bundle it
came from and the rule it had."""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from service.bundle import PHOTO_ENCODER, read_manifest
from service.errors import Image2MeshError
from service.inference.decision import DECISIONS
from training.files import new_version


class DecisionError(Image2MeshError):
    """A bundle or data set ``decide`` cannot make a new version from."""


def decide_bundle(bundle: Path, data: Path, out_root: Path, version: str, decision: str, *,
                  evaluate: Callable[[Path, Path], dict[str, Any]] | None = None) -> Path:
    """``out_root/<category>/<version>``: ``bundle`` whose photo path decides by ``decision``
    (module docstring); ``evaluate(bundle, data)`` gives its metrics (default:
    ``training.learn.distill.evaluate_metrics``)."""
    from service.serving import validate_bundle
    from training.learn.distill import evaluate_metrics

    if decision not in DECISIONS:
        raise DecisionError(f"decision must be one of {', '.join(DECISIONS)}, got {decision!r}")
    bundle = Path(bundle)
    previous = read_manifest(bundle)
    if PHOTO_ENCODER not in previous.files:
        raise DecisionError(f"{bundle}: no photo path ({PHOTO_ENCODER}) to decide for; "
                            "add one with image2mesh photo-path")
    if previous.inference.photo is not None and previous.inference.photo.decision == decision:
        raise DecisionError(f"{bundle}: its photo path already decides by {decision}")
    if not (Path(data) / "manifest.json").is_file():
        raise DecisionError(f"{data}: no data set (manifest.json) to measure the new version on")
    t0 = time.perf_counter()
    with new_version(bundle, out_root, version) as (staging, manifest):
        manifest["inference"]["photo"]["decision"] = decision
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest["training"]["source"] = {"kind": "decision", "from": manifest["training"].get("source"),
                                          "bundle_version": previous.version,
                                          "decision": {"before": previous.inference.photo.decision if
                                                       previous.inference.photo else "argmax", "after": decision}}
        if "size_options" in manifest:  # measured on the files, kept byte for byte
            manifest["size_options"].setdefault("measured_on_version", previous.version)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        manifest["metrics"] = (evaluate or evaluate_metrics)(staging, Path(data))
        manifest["training"]["source"]["seconds"] = round(time.perf_counter() - t0, 1)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    return Path(out_root) / manifest["category"] / version
