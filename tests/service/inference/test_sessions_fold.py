"""``create_session`` turns int8 weights (DequantizeLinear of a constant) into float32 constants
once, at load, instead of dequantizing them at every run; the answers stay the same."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper

from service.inference.sessions import SessionConfig, create_session


def _int8_gemm(path: Path) -> np.ndarray:
    rng = np.random.default_rng(0)
    w = rng.integers(-127, 128, (64, 256)).astype(np.int8)
    scale = rng.uniform(1e-3, 1e-2, 64).astype(np.float32)
    inits = [numpy_helper.from_array(w, "w_int8"), numpy_helper.from_array(scale, "w_scale"),
             numpy_helper.from_array(np.zeros(64, np.int8), "w_zero"),
             numpy_helper.from_array(rng.normal(0, 1, 64).astype(np.float32), "b")]
    nodes = [helper.make_node("DequantizeLinear", ["w_int8", "w_scale", "w_zero"], ["w"], axis=0),
             helper.make_node("Gemm", ["x", "w", "b"], ["y"], transB=1)]
    graph = helper.make_graph(nodes, "g", [helper.make_tensor_value_info("x", TensorProto.FLOAT, ["N", 256])],
                              [helper.make_tensor_value_info("y", TensorProto.FLOAT, ["N", 64])], inits)
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8), str(path))
    return (w.astype(np.float32) * scale[:, None]).T


def test_int8_weights_are_folded_at_load(tmp_path: Path) -> None:
    weights = _int8_gemm(tmp_path / "head.onnx")
    session = create_session(tmp_path / "head.onnx", SessionConfig())
    x = np.random.default_rng(1).normal(0, 1, (2, 256)).astype(np.float32)
    plain = ort.InferenceSession(str(tmp_path / "head.onnx"), providers=["CPUExecutionProvider"])
    np.testing.assert_allclose(session.run(None, {"x": x})[0], plain.run(None, {"x": x})[0], rtol=1e-5, atol=1e-5)
    b = numpy_helper.to_array(onnx.load(str(tmp_path / "head.onnx")).graph.initializer[3])
    np.testing.assert_allclose(session.run(None, {"x": x})[0], x @ weights + b, rtol=1e-4, atol=1e-4)
    # what the session runs: no DequantizeLinear left, the weight a float32 constant
    assert session.get_session_options().get_session_config_entry("session.disable_quant_qdq") == "1"
    options = ort.SessionOptions()
    options.optimized_model_filepath = str(tmp_path / "optimized.onnx")
    options.add_session_config_entry("session.disable_quant_qdq", "1")
    ort.InferenceSession(str(tmp_path / "head.onnx"), sess_options=options, providers=["CPUExecutionProvider"])
    optimized = onnx.load(str(tmp_path / "optimized.onnx"))
    assert "DequantizeLinear" not in {n.op_type for n in optimized.graph.node}
    kept = onnx.load(str(tmp_path / "head.onnx"))
    assert "DequantizeLinear" in {n.op_type for n in kept.graph.node}  # the file itself stays int8
