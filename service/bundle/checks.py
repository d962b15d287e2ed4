"""The checks of a bundle's files (DESIGN section 3), in order, each finding named:

1. ``manifest.json`` parses into ``BundleManifest`` (labels, input 220 x 220 x 1, graph K, metrics);
2. every file is listed with its sha256 and matches it, nothing unlisted is there;
3. ``onnx.checker`` passes on each network, whose input and output names, dtypes and shapes
   match the contract for the manifest's K (the batch axis dynamic);
4. ``graph.npz`` loads without pickle and has K nodes of the manifest's category.

``check_bundle`` runs them and raises ``InvalidBundle`` with every finding; a smoke inference
through the networks (``service.inference.smoke``) is the serving side's own last check
(``service.serving.validate_bundle`` runs both). Also: the shipped bundles of a models folder.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from service.bundle.digest import sha256_file
from service.bundle.manifest import (
    CLASSIFIER,
    DECODER,
    ENCODER,
    GRAPH,
    LATENT,
    MANIFEST,
    PHOTO_ENCODER,
    REGRESSOR,
    REQUIRED_FILES,
    SEGMENTER,
    BundleManifest,
    is_label,
    read_manifest,
)
from service.errors import GraphError, InvalidBundle
from service.geometry.blend import N_DP
from service.geometry.graph import load_graph
from service.imaging.preprocess import SIZE
from service.imaging.segment import INPUT_HEIGHT as SEGMENTER_HEIGHT
from service.imaging.segment import INPUT_WIDTH as SEGMENTER_WIDTH


def check_files(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems with the files: missing, sha256 differing from the manifest, unlisted ones."""
    problems = []
    for name, sha in manifest.files.items():
        p = folder / name
        if not p.is_file():
            problems.append(f"{name} is listed in the manifest but missing")
        elif sha256_file(p) != sha:
            problems.append(f"{name}: sha256 differs from the manifest")
    listed = set(manifest.files) | {MANIFEST}
    problems += [f"{p.name} is not listed in manifest.files" for p in sorted(folder.iterdir()) if p.name not in listed]
    return problems


def onnx_signatures(n_nodes: int) -> dict[str, tuple[tuple[str, tuple[int, ...]], tuple[str, tuple[int, ...]]]]:
    """file -> ((input name, shape without batch), (output name, shape without batch))."""
    return {
        ENCODER: (("image", (1, SIZE, SIZE)), ("latent", (LATENT,))),
        CLASSIFIER: (("latent", (LATENT,)), ("logits", (n_nodes,))),
        REGRESSOR: (("latent", (LATENT,)), ("kappa", (N_DP + n_nodes,))),
        DECODER: (("latent", (LATENT,)), ("reconstruction", (1, SIZE, SIZE))),
        PHOTO_ENCODER: (("image", (1, SIZE, SIZE)), ("latent", (LATENT,))),
        SEGMENTER: (("image", (3, SEGMENTER_HEIGHT, SEGMENTER_WIDTH)),
                    ("logits", (1, SEGMENTER_HEIGHT, SEGMENTER_WIDTH))),
    }


#: operator domains a bundle's ONNX files may use: the standard ones, no custom operators
ONNX_DOMAINS = frozenset({"", "ai.onnx"})


def _self_contained(file: str, model: Any) -> list[str]:
    """Problems of an ONNX model that would read outside its file or need custom operators."""
    import onnx

    problems = []
    graphs = [model.graph, *(a.g for n in model.graph.node for a in n.attribute if a.type == onnx.AttributeProto.GRAPH)]
    tensors = [t for g in graphs for t in g.initializer]
    tensors += [a.t for g in graphs for n in g.node for a in n.attribute if a.type == onnx.AttributeProto.TENSOR]
    if any(t.data_location == onnx.TensorProto.EXTERNAL or t.external_data for t in tensors):
        problems.append(f"{file}: refers to external data files; a bundle's networks carry their weights inside")
    domains = {o.domain for o in model.opset_import} | {n.domain for g in graphs for n in g.node}
    if domains - ONNX_DOMAINS:
        problems.append(f"{file}: uses operator domains {sorted(domains - ONNX_DOMAINS)}; only the standard ONNX "
                        "operators are served")
    return problems


def _value_info_problems(file: str, what: str, info: Any, want: tuple[int, ...]) -> list[str]:
    import onnx

    t = info.type.tensor_type
    problems = []
    if t.elem_type != onnx.TensorProto.FLOAT:
        problems.append(f"{file}: {what} {info.name!r} is {onnx.TensorProto.DataType.Name(t.elem_type)}, want FLOAT")
    dims = list(t.shape.dim)
    if len(dims) != 1 + len(want):
        return problems + [f"{file}: {what} {info.name!r} has rank {len(dims)}, want {1 + len(want)}"]
    if dims[0].HasField("dim_value"):
        problems.append(f"{file}: {what} {info.name!r} has a fixed batch axis {dims[0].dim_value}, want dynamic")
    for d, w in zip(dims[1:], want, strict=True):
        if d.HasField("dim_value") and d.dim_value != w:
            shape = [x.dim_value if x.HasField("dim_value") else x.dim_param or "?" for x in dims]
            problems.append(f"{file}: {what} {info.name!r} has shape {shape}, want [N, {', '.join(map(str, want))}]")
            break
    return problems


def check_onnx(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of ``onnx.checker`` and of the networks' names, dtypes and shapes."""
    import onnx

    problems = []
    for file, ((in_name, in_shape), (out_name, out_shape)) in onnx_signatures(manifest.n_nodes).items():
        if file not in REQUIRED_FILES and file not in manifest.files:
            continue  # an optional network the bundle does not carry
        try:
            model = onnx.load(str(folder / file), load_external_data=False)
        except Exception as e:  # onnx raises its own and protobuf errors on damaged files
            problems.append(f"{file}: not a valid ONNX model ({type(e).__name__}: {str(e)[:200]})")
            continue
        unsafe = _self_contained(file, model)
        if unsafe:
            problems += unsafe
            continue
        try:
            onnx.checker.check_model(model)
        except Exception as e:
            problems.append(f"{file}: not a valid ONNX model ({type(e).__name__}: {str(e)[:200]})")
            continue
        initialisers = {i.name for i in model.graph.initializer}
        inputs = {i.name: i for i in model.graph.input if i.name not in initialisers}
        outputs = {o.name: o for o in model.graph.output}
        if set(inputs) != {in_name}:
            problems.append(f"{file}: inputs are {sorted(inputs)}, want [{in_name!r}]")
        else:
            problems += _value_info_problems(file, "input", inputs[in_name], in_shape)
        if out_name not in outputs:
            problems.append(f"{file}: outputs are {sorted(outputs)}, want {out_name!r} among them")
        else:
            problems += _value_info_problems(file, "output", outputs[out_name], out_shape)
    return problems


def check_graph(folder: Path, manifest: BundleManifest) -> list[str]:
    """Problems of ``graph.npz``: not loadable without pickle, or disagreeing with the manifest."""
    try:
        graph = load_graph(folder / GRAPH)
    except GraphError as e:
        return [f"{GRAPH}: {str(e).removeprefix(str(folder / GRAPH) + ': ')}"]
    problems = []
    if graph.n_nodes != manifest.n_nodes:
        problems.append(f"{GRAPH} has {graph.n_nodes} nodes, the manifest says K = {manifest.n_nodes}")
    if graph.category != manifest.category:
        problems.append(f"{GRAPH} is of category {graph.category!r}, the manifest says {manifest.category!r}")
    return problems


def check_bundle(folder: Path, *, category: str | None = None) -> BundleManifest:
    """The manifest of the bundle in ``folder`` after the checks of its files (module docstring);
    ``InvalidBundle`` with every finding otherwise.

    ``category``: where given, the manifest's category must be this one.
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    if category is not None and manifest.category != category:
        raise InvalidBundle([f"the manifest's category is {manifest.category!r}, pushed to {category!r}"])
    problems = check_files(folder, manifest)
    if problems:
        raise InvalidBundle(problems)
    problems = check_onnx(folder, manifest) + check_graph(folder, manifest)
    if problems:
        raise InvalidBundle(problems)
    return manifest


def shipped_bundles(models_dir: Path, category: str | None = None) -> list[Path]:
    """The bundle folders ``models_dir/<category>/<version>/`` (those with a manifest), sorted."""
    if category is not None and not is_label(category):
        return []
    pattern = f"{category}/*" if category else "*/*"
    return sorted(p for p in Path(models_dir).glob(pattern) if (p / MANIFEST).is_file())


def newest_shipped(models_dir: Path, category: str) -> Path | None:
    """The shipped bundle of ``category`` with the newest manifest ``created_at`` (then label)."""
    found = []
    for folder in shipped_bundles(models_dir, category):
        try:
            m = read_manifest(folder)
        except InvalidBundle:
            continue
        found.append((m.created_at, m.version, folder))
    return max(found)[2] if found else None
