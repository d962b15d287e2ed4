"""In-process figures: each stage of a request, each ONNX model, onnxruntime against torch eager,
and how the cost grows with mesh vertices, graph size K and image megapixels. No HTTP here: the
sum of a request's stages is the compute floor that the HTTP figures are held against."""
from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
from onnx import numpy_helper

from benchmarks.suite.common import MODELS, PHOTO_SIZES, Images, Settings, median_ms
from service.geometry import meshfiles
from service.geometry.blend import project_kappa
from service.geometry.reconstruct import reconstruct
from service.imaging.background import DEFAULT_PARAMS
from service.imaging.decode import decode_photo
from service.imaging.preprocess import preprocess, to_network_input
from service.inference.model import LoadedModel, load_model, with_mirrors
from service.inference.pipeline import ImageLimits, cut_out, export_result, reconstruct_image
from service.inference.sessions import SessionConfig

LIMITS = ImageLimits(max_bytes=20 * 2**20, max_pixels=40_000_000)
HEADS = ("encoder", "decoder", "classifier", "regressor")


def shipped(category: str) -> Path:
    return sorted((MODELS / category).iterdir())[-1]


def without_mirror(model: LoadedModel) -> LoadedModel:
    inference = model.manifest.inference.model_copy(update={"mirror": False})
    return dataclasses.replace(model, manifest=model.manifest.model_copy(update={"inference": inference}))


def request_ms(model: LoadedModel, data: bytes, s: Settings, fmt: str = "glb", background: str = "none",
               box: tuple[int, int, int, int] | None = None, repeats: int | None = None) -> float:
    """A whole request's compute in process: decode to export, as the route runs it."""
    def run() -> None:
        export_result(reconstruct_image(model, data, background=background, limits=LIMITS, box=box), fmt)
    return median_ms(run, repeats or s.repeats)


def stages(model: LoadedModel, images: Images, s: Settings) -> dict:
    """Milliseconds of each stage, alone (hot, repeated) and within whole requests."""
    n = s.repeats
    out: dict = {"decode": {}, "background": {}}
    out["decode"]["PNG 256 x 192"] = median_ms(lambda: decode_photo(images.render, max_bytes=LIMITS.max_bytes,
                                                                    max_pixels=LIMITS.max_pixels), n)
    for name, data in images.photos.items():
        out["decode"][f"JPEG {name}"] = median_ms(
            lambda d=data: decode_photo(d, max_bytes=LIMITS.max_bytes, max_pixels=LIMITS.max_pixels),
            max(5, n // 10))
    photo = decode_photo(images.render, max_bytes=LIMITS.max_bytes, max_pixels=LIMITS.max_pixels)
    out["background"]["none"] = median_ms(lambda: cut_out(photo, "none", DEFAULT_PARAMS), n)
    for name, data in images.photos.items():
        p = decode_photo(data, max_bytes=LIMITS.max_bytes, max_pixels=LIMITS.max_pixels)
        out["background"][f"GrabCut, {name}"] = median_ms(lambda p=p: cut_out(p, "grabcut", DEFAULT_PARAMS),
                                                          max(5, n // 10))
    cut = cut_out(photo, "none", DEFAULT_PARAMS)
    out["preprocess"] = median_ms(lambda: with_mirrors(to_network_input(preprocess(cut.image, cut.mask))), n)
    x = with_mirrors(to_network_input(preprocess(cut.image, cut.mask)))
    z = model.encode(x)
    kappa = model.regress(z)[0]
    node = int(np.argmax(model.classify(z)[0]))

    def geometry() -> None:
        k = project_kappa(kappa, node, model.graph.neighbors[node], *model.dp_bounds)
        reconstruct(model.graph, node, k, model.manifest.blend.gain, model.manifest.shrink.gain(node))
    out["geometry"] = median_ms(geometry, n)
    out["novelty"] = median_ms(lambda: model.novelty(x, z), n)
    mesh = reconstruct(model.graph, node, kappa, model.manifest.blend.gain)
    faces = model.graph.mesh_faces(node)
    result = reconstruct_image(model, images.render, background="none", limits=LIMITS)
    out["export"] = {"GLB": median_ms(lambda: meshfiles.glb(mesh.final, faces), n),
                     "OBJ": median_ms(lambda: meshfiles.obj(mesh.final, faces), n),
                     "JSON": median_ms(lambda: export_result(result, "json"), n)}
    out["vertices"] = len(mesh.final)
    # whole requests, and their own per-stage times (what Server-Timing reports)
    laps: dict[str, list[float]] = {}
    for _ in range(n):
        r = reconstruct_image(model, images.render, background="none", limits=LIMITS)
        export_result(r, "glb")
        for k, v in r.timings_ms.items():
            laps.setdefault(k, []).append(v)
    out["in_request"] = {k: float(np.median(v)) for k, v in laps.items()}
    out["request"] = {f"{fmt}, mirror {'on' if m.mirror else 'off'}": request_ms(m, images.render, s, fmt)
                      for m in (model, without_mirror(model)) for fmt in ("glb", "obj", "json")}
    out["request"]["glb, mirror on, photo 2 MP, grabcut"] = request_ms(model, images.photos["2 MP"], s,
                                                                       background="grabcut",
                                                                       repeats=max(5, n // 10))
    return out


def _session(path: Path, fold: bool) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    options.log_severity_level = 3
    if fold:
        options.add_session_config_entry("session.disable_quant_qdq", "1")
    return ort.InferenceSession(str(path), sess_options=options, providers=["CPUExecutionProvider"])


def onnx_models(bundle: Path, s: Settings) -> dict:
    """ms of each model at batch 1 and 2 (mirror averaging), its int8 weights dequantized at every
    run (onnxruntime's QDQ handling, as served before) and folded to float32 at load (served now)."""
    rng = np.random.default_rng(0)
    out: dict = {}
    for name in HEADS:
        path = bundle / f"{name}.onnx"
        stored = onnx.load(str(path))
        int8 = any(n.op_type == "DequantizeLinear" for n in stored.graph.node)
        row = {"weights": "int8" if int8 else "float32", "MB": path.stat().st_size / 1e6}
        for fold in (False, True):
            session = _session(path, fold)
            inp = session.get_inputs()[0]
            for batch in (1, 2):
                shape = [batch, *[d for d in inp.shape[1:]]]
                x = rng.normal(0, 1, shape).astype(np.float32)
                row[f"{'folded' if fold else 'as stored'}, batch {batch}"] = median_ms(
                    lambda se=session, i=inp.name, x=x: se.run(None, {i: x}), s.repeats)
        out[name] = row
    return out


class TorchGraph:
    """The ONNX graph of a bundle's model run by torch eager, op by op, on the same weights (int8
    weights dequantized once): Conv, ConvTranspose, Relu, Tanh, Sigmoid, Flatten, Reshape, Gemm,
    MatMul and the elementwise ops the project's exports use."""

    def __init__(self, path: Path) -> None:
        import torch

        self.torch = torch
        model = onnx.load(str(path))
        self.values = {i.name: torch.from_numpy(numpy_helper.to_array(i).copy()) for i in model.graph.initializer}
        self.nodes = []
        for n in model.graph.node:
            attrs = {a.name: onnx.helper.get_attribute_value(a) for a in n.attribute}
            if n.op_type == "DequantizeLinear" and all(i in self.values for i in n.input if i):
                q, scale = self.values[n.input[0]].float(), self.values[n.input[1]]
                zero = self.values[n.input[2]].float() if len(n.input) > 2 and n.input[2] else 0.0
                axis = attrs.get("axis", 1)
                shape = [1] * q.dim()
                shape[axis] = -1
                zero = zero.reshape(shape) if isinstance(zero, torch.Tensor) else zero
                self.values[n.output[0]] = (q - zero) * scale.reshape(shape)
            elif n.op_type == "Constant":
                self.values[n.output[0]] = torch.from_numpy(numpy_helper.to_array(attrs["value"]).copy())
            else:
                self.nodes.append((n.op_type, list(n.input), list(n.output), attrs))
        self.input = model.graph.input[0].name
        self.output = model.graph.output[0].name

    def __call__(self, x: np.ndarray) -> np.ndarray:
        torch, F = self.torch, self.torch.nn.functional
        v = dict(self.values)
        v[self.input] = torch.from_numpy(x)
        with torch.inference_mode():
            for op, ins, outs, a in self.nodes:
                args = [v[i] if i else None for i in ins]
                if op in ("Conv", "ConvTranspose"):
                    pads = a.get("pads", [0, 0, 0, 0])
                    if pads[:2] != pads[2:]:
                        raise NotImplementedError("asymmetric padding")
                    kw = dict(stride=a.get("strides", 1), padding=tuple(pads[:2]), dilation=a.get("dilations", 1),
                              groups=a.get("group", 1))
                    if op == "Conv":
                        y = F.conv2d(args[0], args[1], args[2] if len(args) > 2 else None, **kw)
                    else:
                        y = F.conv_transpose2d(args[0], args[1], args[2] if len(args) > 2 else None,
                                               output_padding=tuple(a.get("output_padding", [0, 0])), **kw)
                elif op == "Gemm":
                    b = args[1].T if a.get("transB", 0) else args[1]
                    y = a.get("alpha", 1.0) * (args[0] @ b)
                    if len(args) > 2 and args[2] is not None:
                        y = y + a.get("beta", 1.0) * args[2]
                elif op == "MatMul":
                    y = args[0] @ args[1]
                elif op in ("Add", "Sub", "Mul", "Div"):
                    y = {"Add": torch.add, "Sub": torch.sub, "Mul": torch.mul, "Div": torch.div}[op](*args[:2])
                elif op in ("Relu", "Tanh", "Sigmoid"):
                    y = {"Relu": torch.relu, "Tanh": torch.tanh, "Sigmoid": torch.sigmoid}[op](args[0])
                elif op == "Flatten":
                    y = torch.flatten(args[0], a.get("axis", 1))
                elif op == "Reshape":
                    y = args[0].reshape([int(d) for d in args[1].tolist()])
                else:
                    raise NotImplementedError(f"op {op}")
                v[outs[0]] = y
        return v[self.output].numpy()


def torch_against_ort(bundle: Path, s: Settings) -> dict:
    """ms per model at batch 2 (one request with mirror averaging): onnxruntime as served, torch
    eager with one thread and with two; and the largest difference of their answers."""
    import torch

    rng = np.random.default_rng(1)
    out: dict = {}
    threads = torch.get_num_threads()
    try:
        for name in HEADS:
            session = _session(bundle / f"{name}.onnx", fold=True)
            inp = session.get_inputs()[0]
            x = rng.normal(0, 1, [2, *inp.shape[1:]]).astype(np.float32)
            graph = TorchGraph(bundle / f"{name}.onnx")
            row = {"onnxruntime": median_ms(lambda se=session, i=inp.name, x=x: se.run(None, {i: x}), s.repeats)}
            for t in (1, 2):
                torch.set_num_threads(t)
                row[f"torch, {t} thread{'s' if t > 1 else ''}"] = median_ms(lambda g=graph, x=x: g(x), s.repeats)
            row["max |difference|"] = float(np.abs(session.run(None, {inp.name: x})[0] - graph(x)).max())
            out[name] = row
    finally:
        torch.set_num_threads(threads)
    return out


def scaling(images: Images, s: Settings) -> dict:
    """Whole-request ms (GLB, background none) against mesh vertices and graph size K on bundles
    of the paper's network sizes with random weights, and against the photo's megapixels (GrabCut)
    on the shipped car bundle."""
    from benchmarks.bench_service import paper_bundle

    config = SessionConfig()
    out: dict = {"vertices": [], "nodes": [], "megapixels": []}
    reps = max(10, s.repeats // 3)
    with tempfile.TemporaryDirectory() as tmp:
        for sub in ((3, 4) if s.quick else (3, 4, 5, 6)):
            model = load_model(paper_bundle(Path(tmp) / f"v{sub}", subdivisions=sub), config)
            r = reconstruct_image(model, images.render, background="none", limits=LIMITS)
            laps = _laps(model, images.render, reps)
            out["vertices"].append({"vertices": len(r.mesh.final), "request": request_ms(model, images.render, s,
                                                                                         repeats=reps), **laps})
        for k in ((8, 30) if s.quick else (8, 30, 100)):
            model = load_model(paper_bundle(Path(tmp) / f"k{k}", nodes=k), config)
            out["nodes"].append({"K": k, "request": request_ms(model, images.render, s, repeats=reps),
                                 **_laps(model, images.render, reps)})
    car = load_model(shipped("car"), config)
    sizes = {"0.05 MP (PNG)": images.render, **{f"{k} (JPEG)": v for k, v in images.photos.items()}}
    for name, data in sizes.items():
        mp = float(name.split()[0])
        out["megapixels"].append({"megapixels": mp, "label": name,
                                  "none": request_ms(car, data, s, background="none", repeats=max(5, reps // 3)),
                                  "grabcut": request_ms(car, data, s, background="grabcut", repeats=max(5, reps // 3))})
    return out


def _laps(model: LoadedModel, data: bytes, n: int) -> dict[str, float]:
    laps: dict[str, list[float]] = {}
    for _ in range(n):
        r = reconstruct_image(model, data, background="none", limits=LIMITS)
        export_result(r, "glb")
        for k in ("classifier", "regressor", "geometry", "export"):
            laps.setdefault(k, []).append(r.timings_ms[k])
    return {k: float(np.median(v)) for k, v in laps.items()}


def measure(images: Images, s: Settings) -> dict:
    car = shipped("car")
    model = load_model(car, SessionConfig())
    return {"bundle": f"car/{car.name}", "stages": stages(model, images, s), "onnx": onnx_models(car, s),
            "torch": torch_against_ort(car, s), "scaling": scaling(images, s), "photo_sizes": list(PHOTO_SIZES)}
