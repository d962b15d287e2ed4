"""Which template to answer with (a bundle's ``inference.photo.decision``).

- ``argmax``: the classifier's most probable node, the paper's rule (and the clean path's).
- ``expected_distance``: the node c of least expected distance to the truth, sum_k p_k D[k, c],
  with p the calibrated softmax (the path's temperature) and D the graph's distances between its
  models (``distance_matrix``). Where the classifier is sure it is the arg max; where it hesitates
  between far-apart nodes (a photo's cut-out lost its legs: a bar stool or a club chair?) it is
  the node that stays close to all of them, and where it spreads its belief over the whole graph
  the graph's most central model. A wrong but central template deforms into a plausible object;
  a wrong and outlying one does not. With ``candidates`` k, the choice is among the classifier's
  k most probable nodes only, so that the answer still follows the picture (over all K nodes a
  hesitant classifier's answers gather on a few central models). It trades index accuracy for
  mesh distance (docs/photo-training.md, "Deciding by expected distance"); an ``index_weight``
  w > 0 prices that trade: the loss of answering c for the truth k is D[k, c] + w [k != c], so the
  risk is sum_k p_k D[k, c] + w (1 - p_c): w = 0 is the plain rule, and as w grows the choice
  returns to the arg max (``training.learn.decision.fit_index_weight`` picks w on held-out
  pictures so that index accuracy stays above a floor).
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from service.geometry.graph import CategoryGraph

Decision = Literal["argmax", "expected_distance"]
DECISIONS: tuple[Decision, ...] = ("argmax", "expected_distance")


def distance_matrix(graph: CategoryGraph) -> np.ndarray:
    """(K, K) float64, symmetric, zero diagonal: the two-sided surface distance between the
    graph's models as they are (``pairwise_error_initial``; after the FFD fit, ``pairwise_error``,
    for a graph without it), the mean of the two directions."""
    d = graph.pairwise_error_initial if graph.pairwise_error_initial is not None else graph.pairwise_error
    d = np.asarray(d, np.float64)
    d = 0.5 * (d + d.T)
    np.fill_diagonal(d, 0.0)
    return d


def softmax(logits: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """softmax(logits / temperature) over the last axis, float64."""
    z = np.asarray(logits, np.float64) / temperature
    z = z - z.max(axis=-1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=-1, keepdims=True)


def choose(logits: np.ndarray, temperature: float = 1.0, distances: np.ndarray | None = None,
           candidates: int | None = None, index_weight: float = 0.0) -> np.ndarray:
    """The chosen node of each row of ``logits`` (..., K), int64 (...): the arg max without
    ``distances``, else the node of least expected loss D[k, c] + ``index_weight`` [k != c],
    among the ``candidates`` most probable nodes where given (module docstring)."""
    logits = np.asarray(logits)
    if distances is None:
        return np.argmax(logits, axis=-1).astype(np.int64)
    if not index_weight >= 0:
        raise ValueError(f"index_weight must be >= 0, got {index_weight}")
    p = softmax(logits, temperature)
    risk = p @ distances
    if index_weight:
        risk = risk + index_weight * (1.0 - p)
    if candidates is not None and candidates < p.shape[-1]:
        # ranks by probability, ties to the lower index as argmax breaks them
        order = np.argsort(-p, axis=-1, kind="stable")
        outside = np.ones(p.shape, bool)
        np.put_along_axis(outside, order[..., :candidates], False, axis=-1)
        risk = np.where(outside, np.inf, risk)
    return np.argmin(risk, axis=-1).astype(np.int64)
