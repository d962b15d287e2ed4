"""The bundle format, low in the house: what a bundle holds and how its manifest reads
(``manifest``), and the checks of its files (``checks``). The registry stores bundles, inference
loads them; both read them through this package and nothing else."""
from service.bundle.checks import check_bundle, check_files, check_graph, check_onnx, newest_shipped, shipped_bundles
from service.bundle.manifest import (
    CLASSIFIER,
    CLEAN_METHODS,
    DECODER,
    DEFAULT_NOVELTY_WARNING,
    ENCODER,
    GRAPH,
    LABEL_PATTERN,
    LATENT,
    MANIFEST,
    PHOTO_ENCODER,
    REGRESSOR,
    REQUIRED_FILES,
    SEGMENTER,
    BlendSpec,
    BundleManifest,
    CalibrationSpec,
    CutoutSpec,
    InferenceSpec,
    NoveltySpec,
    PhotoPathSpec,
    PriorSpec,
    ShrinkSpec,
    is_label,
    read_manifest,
)

__all__ = ["CLASSIFIER", "CLEAN_METHODS", "DECODER", "DEFAULT_NOVELTY_WARNING", "ENCODER", "GRAPH", "LABEL_PATTERN",
           "LATENT", "MANIFEST", "PHOTO_ENCODER", "REGRESSOR", "REQUIRED_FILES", "SEGMENTER", "BlendSpec",
           "BundleManifest", "CalibrationSpec", "CutoutSpec", "InferenceSpec", "NoveltySpec", "PhotoPathSpec",
           "PriorSpec", "ShrinkSpec", "check_bundle", "check_files", "check_graph", "check_onnx",
           "is_label", "newest_shipped", "read_manifest", "shipped_bundles"]
