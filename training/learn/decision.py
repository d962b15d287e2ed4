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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from service.bundle import PHOTO_ENCODER, read_manifest
from service.errors import Image2MeshError
from service.inference.decision import DECISIONS
from training.files import new_version


class DecisionError(Image2MeshError):
    """A bundle or data set ``decide`` cannot make a new version from."""


@dataclass(frozen=True)
class DecisionConfig:
    """The photo path's rule (``service.inference.decision.DECISIONS``) and, for
    ``expected_distance``, how many of the most probable nodes it chooses among (None: all)."""

    rule: str = "expected_distance"
    candidates: int | None = None


def decide_bundle(bundle: Path, data: Path, out_root: Path, version: str, config: DecisionConfig, *,
                  evaluate: Callable[[Path, Path], dict[str, Any]] | None = None) -> Path:
    """``out_root/<category>/<version>``: ``bundle`` whose photo path decides by ``config``
    (module docstring); ``evaluate(bundle, data)`` gives its metrics (default:
    ``training.learn.distill.evaluate_metrics``)."""
    from service.serving import validate_bundle
    from training.learn.distill import evaluate_metrics

    decision, candidates = config.rule, config.candidates
    if decision not in DECISIONS:
        raise DecisionError(f"decision must be one of {', '.join(DECISIONS)}, got {decision!r}")
    if candidates is not None and (decision != "expected_distance" or candidates < 1):
        raise DecisionError(f"candidates goes with expected_distance and is at least 1, got {candidates}")
    bundle = Path(bundle)
    previous = read_manifest(bundle)
    if PHOTO_ENCODER not in previous.files:
        raise DecisionError(f"{bundle}: no photo path ({PHOTO_ENCODER}) to decide for; "
                            "add one with image2mesh photo-path")
    before = previous.inference.photo
    if before is not None and (before.decision, before.decision_candidates) == (decision, candidates):
        raise DecisionError(f"{bundle}: its photo path already decides by {decision}"
                            + (f" among {candidates}" if candidates else ""))
    if not (Path(data) / "manifest.json").is_file():
        raise DecisionError(f"{data}: no data set (manifest.json) to measure the new version on")
    t0 = time.perf_counter()
    with new_version(bundle, out_root, version) as (staging, manifest):
        manifest["inference"]["photo"]["decision"] = decision
        manifest["inference"]["photo"].pop("decision_candidates", None)
        if candidates is not None:
            manifest["inference"]["photo"]["decision_candidates"] = candidates
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest["training"]["source"] = {"kind": "decision", "from": manifest["training"].get("source"),
                                          "bundle_version": previous.version,
                                          "decision": {"before": before.decision if before else "argmax",
                                                       "after": decision, "candidates": candidates}}
        if "size_options" in manifest:  # measured on the files, kept byte for byte
            manifest["size_options"].setdefault("measured_on_version", previous.version)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        manifest["metrics"] = (evaluate or evaluate_metrics)(staging, Path(data))
        manifest["training"]["source"]["seconds"] = round(time.perf_counter() - t0, 1)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    return Path(out_root) / manifest["category"] / version
