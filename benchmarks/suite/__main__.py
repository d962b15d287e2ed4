"""The benchmark suite: ``python -m benchmarks.suite`` (``make bench``) measures the service on
this machine and writes BENCHMARKS.md, its plots and the raw figures.

    python -m benchmarks.suite [--out BENCHMARKS.md] [--figures docs/benchmarks] [--quick]
                               [--only inprocess http costs]

Sections: in process, per stage and per ONNX model (the compute floor of a request), onnxruntime
against torch eager, cost against mesh vertices / graph size K / megapixels; over HTTP on
loopback with wrk (concurrency 1, 8, 32; 1 and 2 workers); memory per worker and time to ready;
the pipeline's own costs and what mirror averaging buys. Nothing here passes or fails: the
targets table says met or missed, by the figures of this run. ``--quick`` runs everything
briefly (the suite's own test); its figures are not for quoting. Needs wrk (``make system``).
Takes about 25 minutes in full.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from benchmarks.suite import report
from benchmarks.suite.common import ROOT, Settings, machine, make_images


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.suite", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "BENCHMARKS.md")
    ap.add_argument("--figures", type=Path, default=ROOT / "docs" / "benchmarks",
                    help="the plots and results.json (the raw figures) go here")
    ap.add_argument("--quick", action="store_true", help="brief runs: checks the suite, figures not for quoting")
    ap.add_argument("--only", nargs="+", choices=("inprocess", "http", "costs"),
                    help="run these sections; the others are taken from the figures folder's results.json")
    ap.add_argument("--rewrite", action="store_true",
                    help="measure nothing: write BENCHMARKS.md and the plots again from results.json")
    args = ap.parse_args(argv)
    s = Settings(quick=args.quick)
    raw_path = args.figures / "results.json"
    keep = args.only or args.rewrite
    if args.rewrite and not raw_path.is_file():
        raise SystemExit(f"{raw_path}: no figures to rewrite from")
    results: dict = json.loads(raw_path.read_text()) if keep and raw_path.is_file() else {}
    sections = [] if args.rewrite else args.only or ["inprocess", "http", "costs"]
    t0 = time.perf_counter()
    if sections:
        results["machine"] = machine()
        results["quick"] = args.quick
    from training.categories import CATEGORIES

    images = make_images(list(CATEGORIES)) if sections else None
    for section in sections:
        assert images is not None
        t = time.perf_counter()
        print(f"{section}...", file=sys.stderr, flush=True)
        if section == "inprocess":
            from benchmarks.suite import inprocess
            results["inprocess"] = inprocess.measure(images, s)
        elif section == "http":
            from benchmarks.suite import http
            results["http"] = http.measure(images, s)
        else:
            from benchmarks.suite import costs
            results["costs"] = costs.measure(s)
        results.setdefault("seconds", {})[section] = time.perf_counter() - t
    missing = [k for k in ("inprocess", "http", "costs") if k not in results]
    if missing:
        raise SystemExit(f"no figures for {', '.join(missing)}: run them (without --only) first")
    args.figures.mkdir(parents=True, exist_ok=True)
    _write(raw_path, json.dumps(results, indent=1))
    plots = report.plots(results, args.figures)
    _write(args.out, report.markdown(results, {k: p.relative_to(args.out.parent) if p.is_relative_to(args.out.parent)
                                               else p for k, p in plots.items()}))
    print(f"wrote {args.out} and {args.figures} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


if __name__ == "__main__":
    raise SystemExit(main())
