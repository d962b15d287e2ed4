"""ONNX sessions of a loaded bundle and the reconstruct pipeline (image -> mesh)."""
