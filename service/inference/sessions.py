"""onnxruntime sessions: which providers, how many threads (one function, used everywhere)."""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import onnxruntime as ort

log = logging.getLogger(__name__)

CUDA = "CUDAExecutionProvider"
CPU = "CPUExecutionProvider"


@dataclass(frozen=True)
class SessionConfig:
    """How to build sessions: CUDA when asked for and present, thread counts (0: onnxruntime's)."""

    cuda: bool = False
    intra_op_threads: int = 1
    inter_op_threads: int = 1
    #: concurrent requests' heads in one run (``service.inference.batching``); per model version
    batching: bool = False


def providers(config: SessionConfig) -> list[str]:
    """The execution providers for ``config``: CUDA first where asked for and available, then CPU."""
    if config.cuda:
        if CUDA in ort.get_available_providers():
            return [CUDA, CPU]
        log.warning("the CUDA provider was asked for but this onnxruntime has none; using the CPU")
    return [CPU]


def create_session(path: Path, config: SessionConfig) -> ort.InferenceSession:
    """One InferenceSession of the ONNX file at ``path``; ``run`` is safe to call concurrently."""
    options = ort.SessionOptions()
    options.intra_op_num_threads = config.intra_op_threads
    options.inter_op_num_threads = config.inter_op_threads
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    options.log_severity_level = 3
    # int8 weights (DequantizeLinear of a constant, the bundles' ``quantize``) are turned into
    # float32 constants once, at load: otherwise onnxruntime keeps the QDQ pattern and dequantizes
    # every weight again at every run, 2-4x the heads' time at batch 1-2 (BENCHMARKS.md), while
    # its arena holds the float32 copies anyway.
    options.add_session_config_entry("session.disable_quant_qdq", "1")
    return ort.InferenceSession(str(path), sess_options=options, providers=providers(config))
