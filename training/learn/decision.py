"""``image2mesh decide``: a new version of a bundle whose photo path answers by another decision
rule (``service.inference.decision``), every file byte for byte, the manifest's
``inference.photo.decision`` set and its ``metrics`` measured again on a photo data set's
evaluation splits (the rule changes the node served, so the photo-like figures change; the clean
path keeps the arg max, so the clean figures do not). ``training.source`` names the bundle it
came from and the rule it had.

The rule's price of a wrong index (``index_weight``) is given, or fitted (``fit_index_weight``)
on the data set's held-out photo-like pictures that GrabCut cut out (those the service would see;
outside the evaluation splits): the weight of least mean template distance to the truth among
those whose index accuracy is at least a floor, the accuracy of another bundle on the same
pictures (the one it replaces, say) plus a margin, or the arg max's own."""
from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from service.bundle import PHOTO_ENCODER, read_manifest
from service.errors import Image2MeshError
from service.inference.decision import DECISIONS, choose, distance_matrix
from training.files import new_version

#: the index weights ``fit_index_weight`` tries (0: the distance alone)
INDEX_WEIGHTS: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0,
                                    20.0, 30.0, 50.0)


class DecisionError(Image2MeshError):
    """A bundle or data set ``decide`` cannot make a new version from."""


@dataclass(frozen=True)
class DecisionConfig:
    """The photo path's rule (``service.inference.decision.DECISIONS``) and, for
    ``expected_distance``, how many of the most probable nodes it chooses among (None: all)."""

    rule: str = "expected_distance"
    candidates: int | None = None
    #: the price of a wrong index (``service.inference.decision.choose``); None: fitted
    #: (``fit_index_weight``) against ``floor_bundle`` (None: the arg max's own accuracy)
    index_weight: float | None = 0.0
    floor_bundle: Path | None = None
    #: points of index accuracy the fit keeps above the floor
    margin: float = 0.0
    #: fit the photo path's temperature (and novelty reference) again on the held-out pictures
    #: GrabCut cut out (``photo_path.as_served``), before the index weight
    recalibrate: bool = False


def fit_index_weight(logits: np.ndarray, labels: np.ndarray, temperature: float, distances: np.ndarray,
                     candidates: int | None, floor: float,
                     weights: tuple[float, ...] = INDEX_WEIGHTS) -> tuple[float, list[dict[str, float]]]:
    """(w, table): of ``weights``, the one whose choices (``choose``) on ``logits`` (N, K) have
    the least mean distance D[label, chosen] among those whose accuracy is at least ``floor`` (a
    fraction), and each weight's accuracy and mean distance; ``DecisionError`` where none is."""
    labels = np.asarray(labels, np.int64)
    table = []
    for w in weights:
        chosen = choose(logits, temperature, distances, candidates, w)
        table.append({"index_weight": float(w), "accuracy": float(np.mean(chosen == labels)),
                      "distance": float(np.mean(distances[labels, chosen]))})
    passing = [row for row in table if row["accuracy"] >= floor - 1e-12]
    if not passing:
        best = max(row["accuracy"] for row in table)
        raise DecisionError(f"no index weight up to {max(weights):g} keeps the index accuracy at "
                            f"{100 * floor:.2f} % (at most {100 * best:.2f} %); keep the arg max")
    return min(passing, key=lambda row: (row["distance"], -row["index_weight"]))["index_weight"], table


def _served_held_out(data: Path) -> Any:
    """The held-out photo-like pictures of ``data`` that GrabCut cut out (``photo_path.cut_out``):
    those a request can bring, to calibrate on and to fit the index weight on."""
    from training.data.dataset import load_dataset
    from training.learn.photo_path import cut_out, held_out_split

    held = cut_out(held_out_split(load_dataset(data)))
    if len(held) == 0:
        raise DecisionError(f"{data}: no held-out photo-like pictures GrabCut cut out to calibrate on or fit "
                            "the index weight on")
    return held


def _recalibrate(staging: Path, held: Any, photo: dict[str, Any]) -> dict[str, Any]:
    """Refit ``photo`` (the staged manifest's ``inference.photo``, its rule already set) on the
    pictures ``held`` (``photo_path.photo_calibration``): the temperatures before and after."""
    from training.learn.photo_path import photo_calibration

    before = photo.get("temperature")
    photo.pop("novelty", None)
    photo.update(photo_calibration(staging, held))
    return {"temperature": {"before": before, "after": photo["temperature"]}, "samples": len(held)}


def _fit(staging: Path, held: Any, config: DecisionConfig) -> dict[str, Any]:
    """``config``'s index weight fitted on the pictures ``held`` (``_served_held_out``), through
    the staged bundle (module docstring): its record for the manifest."""
    from training.evaluation.evaluate import OnnxBundle

    photo = np.ones(len(held), bool)
    model = OnnxBundle(staging)
    logits = model.infer(held.images, photo=photo)["logits"]
    argmax_accuracy = float(np.mean(logits.argmax(1) == held.index))
    if config.floor_bundle is None:
        floor_of, floor_accuracy = "argmax", argmax_accuracy
    else:
        other = OnnxBundle(Path(config.floor_bundle))
        if other.graph.n_nodes != model.graph.n_nodes:
            raise DecisionError(f"{config.floor_bundle}: {other.graph.n_nodes} nodes, the bundle "
                                f"{model.graph.n_nodes}")
        floor_of = str(other.manifest.get("version"))
        floor_accuracy = float(np.mean(other.choose(other.infer(held.images, photo=photo)["logits"], photo)
                                       == held.index))
    floor = floor_accuracy + config.margin / 100
    weight, table = fit_index_weight(logits, held.index, model.photo_temperature, distance_matrix(model.graph),
                                     config.candidates, floor)
    return {"index_weight": weight, "samples": len(held), "floor": {"of": floor_of, "accuracy": floor_accuracy,
                                                                    "margin_points": config.margin},
            "argmax": {"accuracy": argmax_accuracy}, "table": table}


def decide_bundle(bundle: Path, data: Path, out_root: Path, version: str, config: DecisionConfig, *,
                  evaluate: Callable[[Path, Path], dict[str, Any]] | None = None) -> Path:
    """``out_root/<category>/<version>``: ``bundle`` whose photo path decides by ``config``
    (module docstring); ``evaluate(bundle, data)`` gives its metrics (default:
    ``training.learn.distill.evaluate_metrics``)."""
    from service.serving import validate_bundle
    from training.learn.distill import evaluate_metrics

    decision, candidates, weight = config.rule, config.candidates, config.index_weight
    if decision not in DECISIONS:
        raise DecisionError(f"decision must be one of {', '.join(DECISIONS)}, got {decision!r}")
    if candidates is not None and (decision != "expected_distance" or candidates < 1):
        raise DecisionError(f"candidates goes with expected_distance and is at least 1, got {candidates}")
    if (weight is None or weight) and decision != "expected_distance":
        raise DecisionError("an index weight goes with expected_distance")
    if weight is not None and not weight >= 0:
        raise DecisionError(f"the index weight is at least 0, got {weight}")
    bundle = Path(bundle)
    previous = read_manifest(bundle)
    if PHOTO_ENCODER not in previous.files:
        raise DecisionError(f"{bundle}: no photo path ({PHOTO_ENCODER}) to decide for; "
                            "add one with image2mesh photo-path")
    before = previous.inference.photo

    def same_rule(w: float) -> None:
        if before is not None and (before.decision, before.decision_candidates, before.decision_index_weight) == (
                decision, candidates, w):
            raise DecisionError(f"{bundle}: its photo path already decides by {decision}"
                                + (f" among {candidates}" if candidates else "")
                                + (f", index weight {w:g}" if w else ""))

    if weight is not None and not config.recalibrate:
        same_rule(weight)
    if not (Path(data) / "manifest.json").is_file():
        raise DecisionError(f"{data}: no data set (manifest.json) to measure the new version on")
    from training.learn.photo_path import check_cutouts

    try:
        check_cutouts(previous.files, json.loads((Path(data) / "manifest.json").read_text()), Path(data))
    except ValueError as e:
        raise DecisionError(str(e)) from e
    t0 = time.perf_counter()
    with new_version(bundle, out_root, version) as (staging, manifest):
        photo = manifest["inference"]["photo"]
        photo["decision"] = decision
        for key in ("decision_candidates", "decision_index_weight"):
            photo.pop(key, None)
        if candidates is not None:
            photo["decision_candidates"] = candidates
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        recalibrated = fit = None
        held = _served_held_out(Path(data)) if config.recalibrate or weight is None else None
        if config.recalibrate:
            recalibrated = _recalibrate(staging, held, photo)
            (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        if weight is None:
            fit = _fit(staging, held, config)
            weight = fit["index_weight"]
        if not config.recalibrate:
            same_rule(weight)
        if weight:
            photo["decision_index_weight"] = weight
        manifest.update(version=version, created_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        manifest["training"]["source"] = {"kind": "decision", "from": manifest["training"].get("source"),
                                          "bundle_version": previous.version,
                                          "decision": {"before": before.decision if before else "argmax",
                                                       "after": decision, "candidates": candidates,
                                                       "index_weight": weight,
                                                       **({"index_weight_fit": fit} if fit else {}),
                                                       **({"recalibrated": recalibrated} if recalibrated else {})}}
        if "size_options" in manifest:  # measured on the files, kept byte for byte
            manifest["size_options"].setdefault("measured_on_version", previous.version)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        manifest["metrics"] = (evaluate or evaluate_metrics)(staging, Path(data))
        manifest["training"]["source"]["seconds"] = round(time.perf_counter() - t0, 1)
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        validate_bundle(staging, category=manifest["category"])
    return Path(out_root) / manifest["category"] / version
