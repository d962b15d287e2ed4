"""BENCHMARKS.md and its plots from the suite's figures (``results.json``)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TARGETS = {"p50": 6.0, "rps": 300.0, "ratio": 2.0, "rss": 400.0, "ready": 3.0}


def _fig(path: Path, xs: list, series: dict[str, list], xlabel: str, ylabel: str, title: str,
         logx: bool = False) -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=110)
    for name, ys in series.items():
        ax.plot(xs, ys, marker="o", label=name)
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plots(r: dict, folder: Path) -> dict[str, Path]:
    sc = r["inprocess"]["scaling"]
    v = sc["vertices"]
    out = {"vertices": _fig(folder / "vertices.png", [x["vertices"] for x in v],
                            {"whole request": [x["request"] for x in v], "geometry": [x["geometry"] for x in v],
                             "export (GLB)": [x["export"] for x in v]},
                            "mesh vertices per node", "ms (median)", "Request compute against mesh size", logx=True)}
    k = sc["nodes"]
    out["nodes"] = _fig(folder / "nodes.png", [x["K"] for x in k],
                        {"whole request": [x["request"] for x in k], "classifier": [x["classifier"] for x in k],
                         "regressor": [x["regressor"] for x in k], "geometry": [x["geometry"] for x in k]},
                        "graph nodes K", "ms (median)", "Request compute against graph size")
    mp = sc["megapixels"]
    out["megapixels"] = _fig(folder / "megapixels.png", [x["megapixels"] for x in mp],
                             {"background none": [x["none"] for x in mp],
                              "GrabCut": [x["grabcut"] for x in mp]},
                             "image megapixels", "ms (median)", "Request compute against image size", logx=True)
    cats = r["http"]["memory"]["categories"]
    out["memory"] = _fig(folder / "memory.png", [x["categories"] for x in cats],
                         {"resident memory at ready": [x["rss_mb"] for x in cats]},
                         "categories loaded", "MB", "One worker's memory against loaded categories")
    runs = r["http"]["load"]["runs"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), dpi=110)
    for w in (1, 2):
        rr = [x for x in runs if x["workers"] == w]
        axes[0].plot([x["connections"] for x in rr], [x["rps"] for x in rr], marker="o", label=f"{w} worker(s)")
        axes[1].plot([x["connections"] for x in rr], [x["p50"] for x in rr], marker="o", label=f"{w} worker(s) p50")
        axes[1].plot([x["connections"] for x in rr], [x["p99"] for x in rr], marker="x", ls="--",
                     label=f"{w} worker(s) p99")
    axes[0].axhline(TARGETS["rps"], color="grey", ls=":", label="target")
    for ax, label in zip(axes, ("requests / s", "latency ms"), strict=True):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("concurrent connections")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_ylim(bottom=0)
    fig.suptitle("HTTP on loopback (wrk), GLB, background none", fontsize=10)
    fig.tight_layout()
    out["load"] = folder / "load.png"
    fig.savefig(out["load"])
    plt.close(fig)
    return out


def _table(header: list[str], rows: list[list]) -> str:
    def cell(x: object) -> str:
        if isinstance(x, float):
            return f"{x:.3f}" if abs(x) < 10 else f"{x:.1f}" if abs(x) < 1000 else f"{x:,.0f}"
        return str(x)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def targets(r: dict) -> list[list]:
    runs = r["http"]["load"]["runs"]
    c1 = next(x for x in runs if x["workers"] == 1 and x["connections"] == 1)
    c32 = max((x for x in runs if x["connections"] == 32), key=lambda x: x["rps"])
    floor = r["inprocess"]["stages"]["request"]["glb, mirror on"]
    mem = r["http"]["memory"]
    rss = max(max(mem[f"workers_{w}"]["at_start_mb"] + mem[f"workers_{w}"]["after_mb"]) for w in (1, 2))
    errors = sum(x["errors"] for x in runs)

    def verdict(ok: bool) -> str:
        return "met" if ok else "**missed**"
    return [
        ["p50 at concurrency 1 (1 worker)", "<= 6 ms", f"{c1['p50']:.2f} ms", verdict(c1["p50"] <= TARGETS["p50"])],
        ["requests/s at concurrency 32 (best of 1 or 2 workers)", ">= 300",
         f"{c32['rps']:.0f} ({c32['workers']} worker(s))", verdict(c32["rps"] >= TARGETS["rps"])],
        ["HTTP p50 over the in-process request (c = 1)", "<= 2x", f"{c1['p50'] / floor:.2f}x "
         f"({c1['p50']:.2f} / {floor:.2f} ms)", verdict(c1["p50"] / floor <= TARGETS["ratio"])],
        ["resident memory per worker, 8 categories (the most, at start or after the mixed load)", "<= 400 MB",
         f"{rss:.0f} MB", verdict(rss <= TARGETS["rss"])],
        ["start to a 200 on /readyz (registry filled)", "<= 3 s", f"{mem['ready_s']:.2f} s",
         verdict(mem["ready_s"] <= TARGETS["ready"])],
        ["errors in every load run", "0", str(errors), verdict(errors == 0)],
    ]


def _reading(r: dict) -> str:
    """Where the time and the memory go, from this run's figures."""
    st, runs = r["inprocess"]["stages"], r["http"]["load"]["runs"]
    floor = st["request"]["glb, mirror on"]
    lap = st["in_request"]
    heads = lap.get("classifier", 0.0) + lap.get("regressor", 0.0)
    c1 = next(x for x in runs if x["workers"] == 1 and x["connections"] == 1)
    c32 = max((x for x in runs if x["connections"] == 32), key=lambda x: x["rps"])
    cores = int(r["machine"].get("cores", "2") or 2)
    cats = r["http"]["memory"]["categories"]
    slope = (cats[-1]["rss_mb"] - cats[0]["rss_mb"]) / max(1, cats[-1]["categories"] - cats[0]["categories"])
    onnx = r["inprocess"]["onnx"]
    return (f"Reading them: a request's compute is {floor:.2f} ms in process, of which the two heads take "
            f"{heads:.2f} ms (classifier and regressor laps); HTTP adds {c1['p50'] - floor:.2f} ms at one client. "
            f"At 32 clients the cores are full: {cores} x 1000 / {c32['rps']:.0f} = {cores * 1000 / c32['rps']:.1f} ms "
            f"of CPU a request, the load generator's share included. A worker's memory grows by {slope:.0f} MB a "
            f"loaded category (the table under Memory); the heads' float32 weights are "
            f"{4 * (onnx['classifier']['MB'] + onnx['regressor']['MB']):.0f} MB of it (their int8 files, 4x).")


def markdown(r: dict, plots: dict[str, Path]) -> str:
    m, ip, h, c = r["machine"], r["inprocess"], r["http"], r["costs"]
    st = ip["stages"]
    parts = ["# Benchmarks", "",
             "Measured by `python -m benchmarks.suite` (`make bench`), all in one run on the machine below; "
             "medians unless named. Regenerate rather than edit: the figures are in "
             "[docs/benchmarks/results.json](docs/benchmarks/results.json).", ""]
    if r.get("quick"):
        parts += ["**A `--quick` run: brief measurements to check the suite, not figures to quote.**", ""]
    parts += ["## Machine", "", _table(["", ""], [[k, v] for k, v in m.items()]), "",
              "## Targets", "", "Background `none`, GLB, the shipped bundles (eight categories).", "",
              _table(["target", "wanted", "measured", ""], targets(r)), "", _reading(r), ""]
    parts += ["## In process: the stages of one request", "",
              f"Bundle {ip['bundle']} (int8 heads, mirror averaging), a 256 x 192 grey render on white "
              f"({st['vertices']} mesh vertices). *Alone*: the stage repeated by itself (warm caches). "
              "*In a request*: the same stage's lap within whole requests run one after another (what "
              "`Server-Timing` reports).", ""]
    rows = [[f"decode {k}", v, ""] for k, v in st["decode"].items()]
    rows += [[f"background {k}", v, ""] for k, v in st["background"].items()]
    rows += [["preprocess (crop, resize, mirror)", st["preprocess"], ""], ["geometry", st["geometry"], ""],
             ["novelty (decoder and error)", st["novelty"], ""]]
    rows += [[f"export {k}", v, ""] for k, v in st["export"].items()]
    lap = st["in_request"]
    rows += [[f"lap: {k}", "", v] for k, v in lap.items()]
    rows += [["**sum of the laps**", "", sum(lap.values())]]
    parts += [_table(["stage", "alone ms", "in a request ms"], rows), "",
              "Whole requests in process (decode to encoded body), the floor an HTTP request is held against:",
              "", _table(["request", "ms"], [[k, v] for k, v in st["request"].items()]), ""]
    parts += ["## In process: each ONNX model", "",
              "*As stored*: the session as the service made it before, which keeps the int8 weights' "
              "DequantizeLinear and dequantizes every weight at every run; *folded*: "
              "`session.disable_quant_qdq`, the weights become float32 constants at load (served now). "
              "Batch 2 is one request with mirror averaging.", ""]
    cols = ["as stored, batch 1", "as stored, batch 2", "folded, batch 1", "folded, batch 2"]
    parts += [_table(["model", "weights", "file MB", *[f"{x} ms" for x in cols]],
                     [[k, v["weights"], v["MB"], *[v[x] for x in cols]] for k, v in ip["onnx"].items()]), ""]
    tcols = ["onnxruntime", "torch, 1 thread", "torch, 2 threads"]
    parts += ["## onnxruntime against torch eager, same weights", "",
              "Batch 2, each model run op by op by torch (`benchmarks/suite/inprocess.py` `TorchGraph`).", "",
              _table(["model", *[f"{x} ms" for x in tcols], "max abs difference"],
                     [[k, *[v[x] for x in tcols], f"{v['max |difference|']:.1e}"] for k, v in ip["torch"].items()]),
              ""]
    tot = {x: sum(v[x] for v in ip["torch"].values()) for x in tcols}
    parts += [f"All four: onnxruntime {tot['onnxruntime']:.2f} ms, torch {tot['torch, 1 thread']:.2f} ms "
              f"(1 thread), {tot['torch, 2 threads']:.2f} ms (2 threads).", ""]
    runs = h["load"]["runs"]
    parts += ["## HTTP on loopback", "",
              "`image2mesh serve` in its own process as deployed, `IMAGE2MESH_MAX_QUEUE=64`, loaded by wrk "
              "(`benchmarks/load/multipart.lua`) for a fixed time that stops by itself, on the same two cores. "
              "Errors count socket errors and every answer other than 2xx.", "",
              _table(["workers", "concurrency", "requests", "req/s", "p50 ms", "p95 ms", "p99 ms", "errors"],
                     [[x["workers"], x["connections"], x["requests"], x["rps"], x["p50"], x["p95"], x["p99"],
                       x["errors"]] for x in runs]), "", f"![load]({plots['load']})", "",
              "Dynamic batching (`IMAGE2MESH_DYNAMIC_BATCHING`, 8 in flight) against each request's heads run "
              "alone with 2 in flight (the settings before it), concurrency 32:", "",
              _table(["workers", "batching", "req/s", "p50 ms", "p99 ms", "errors"],
                     [[x["workers"], b, x["rps"], x["p50"], x["p99"], x["errors"]]
                      for b, rr in (("on", [y for y in runs if y["connections"] == 32]),
                                    ("off", h["load"].get("unbatched", []))) for x in rr]), ""]
    mem = h["memory"]
    mrows = [[f"{w} worker(s)", ", ".join(f"{x:.0f}" for x in mem[f"workers_{w}"]["at_start_mb"]),
              ", ".join(f"{x:.0f}" for x in mem[f"workers_{w}"]["after_mb"]), mem[f"workers_{w}"]["requests"],
              mem[f"workers_{w}"]["not_200"]] for w in (1, 2)]
    parts += ["## Memory and start", "",
              f"Start to a 200 on `/readyz`: **{mem['ready_s']:.2f} s** with the registry filled (median of "
              f"restarts), {mem['ready_empty_registry_s']:.2f} s on an empty registry (seeding the eight "
              "shipped bundles first).", "",
              "Resident memory of each worker with the eight categories loaded, at start and after a mixed "
              "load (every category, GLB / OBJ / JSON, renders and JPEG photos of 0.5, 2 and 12 MP with a box, "
              "`background=auto`, 4 clients):", "",
              _table(["", "at start MB", "after MB", "requests", "not 200"], mrows), "",
              _table(["categories loaded", "resident MB", "ready s"],
                     [[x["categories"], x["rss_mb"], x["ready_s"]] for x in mem["categories"]]), "",
              f"![memory]({plots['memory']})", ""]
    sc = ip["scaling"]
    parts += ["## How cost grows", "",
              "Whole requests in process (GLB, background none) on bundles of the paper's network sizes with "
              "random weights (`benchmarks/bench_service.py` `paper_bundle`), graph nodes icospheres:", "",
              _table(["mesh vertices", "request ms", "geometry ms", "export ms"],
                     [[x["vertices"], x["request"], x["geometry"], x["export"]] for x in sc["vertices"]]), "",
              f"![vertices]({plots['vertices']})", "",
              _table(["K", "request ms", "classifier ms", "regressor ms", "geometry ms"],
                     [[x["K"], x["request"], x["classifier"], x["regressor"], x["geometry"]] for x in sc["nodes"]]),
              "", f"![nodes]({plots['nodes']})", "",
              "The shipped car bundle on the photo at each size (a JPEG is decoded at a reduced scale and "
              "worked on at most 768 pixels a side, GrabCut on 96):", "",
              _table(["image", "background none ms", "GrabCut ms"],
                     [[x["label"], x["none"], x["grabcut"]] for x in sc["megapixels"]]), "",
              f"![megapixels]({plots['megapixels']})", ""]
    d = c["data"]
    mir = d["mirror"]
    mrows = [[kind, mode, v[mode]["accuracy"], v[mode]["iou"], v[mode]["dist3d"], v[mode]["n"],
              v[mode]["n_geometry"]] for kind, v in mir.items() for mode in ("on", "off")]
    on_ms, off_ms = st["request"]["glb, mirror on"], st["request"]["glb, mirror off"]
    parts += ["## Mirror averaging: what it buys", "",
              f"The shipped {d['bundle']} on fresh test splits (data seed 21, {d['count']} samples, the test "
              f"split 3/7 of them; meshes measured on {d['geometry']}), as shipped (on) and with "
              f"`inference.mirror` false (off). Cost: {on_ms:.2f} ms a request on, {off_ms:.2f} ms off.", "",
              _table(["test split", "mirror", "accuracy", "IoU", "dist_3D", "test samples", "meshes"], mrows), ""]
    g = c["graph"]
    parts += ["## The pipeline's own costs", "",
              _table(["", "figure"],
                     [[f"graph build, {x['preset']} preset ({x['category']}, K = {x['K']})",
                       f"{x['seconds']:.0f} s ({x['pairs_per_s']:.1f} pair fits/s)"] for x in g]
                     + [[f"data generation, {k} (2 processes)", f"{v:.1f} images/s"] for k, v in d["rates"].items()]
                     + [[f"evaluation on the {k} split ({d['geometry']} meshes)", f"{v:.0f} s"]
                        for k, v in d["evaluation_s"].items()]), "",
              "Training of each shipped bundle, seconds as its build recorded them (`manifest.json` "
              "`training.seconds`):", "",
              _table(["category", "preset", "data set", "autoencoder s", "classifier s", "regressor s",
                      "fine-tune s", "total min"],
                     [[x["category"], x["preset"], x["samples"], x.get("cae", ""), x.get("classifier", ""),
                       x.get("regressor", ""), x.get("finetune", ""),
                       sum(x.get(k, 0) for k in ("cae", "classifier", "regressor", "finetune")) / 60]
                      for x in c["training"]]), ""]
    secs = r.get("seconds", {})
    parts += [f"Suite run time: {', '.join(f'{k} {v:.0f} s' for k, v in secs.items())}.", ""]
    return "\n".join(parts)
