"""The benchmark suite runs end to end (``--quick``) and writes BENCHMARKS.md, its plots and its
figures: every section, every target, a load with no errors. Its figures are not checked against
any threshold (benchmarks are not timed tests)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SECTIONS = ("## Machine", "## Targets", "## In process: the stages of one request", "## In process: each ONNX model",
            "## onnxruntime against torch eager", "## HTTP on loopback", "## Memory and start", "## How cost grows",
            "## Mirror averaging", "## The pipeline's own costs")


@pytest.fixture(scope="module")
def suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("wrk") is None:
        if os.environ.get("CI"):
            pytest.fail("wrk is not installed (make system)")
        pytest.skip("wrk is not installed (make system)")
    out = tmp_path_factory.mktemp("bench")
    done = subprocess.run([sys.executable, "-m", "benchmarks.suite", "--quick", "--out", str(out / "BENCHMARKS.md"),
                           "--figures", str(out / "figures")], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def test_every_section_and_target_is_written(suite: Path) -> None:
    text = (suite / "BENCHMARKS.md").read_text()
    for heading in SECTIONS:
        assert heading in text, heading
    assert "A `--quick` run" in text
    for target in ("p50 at concurrency 1", "requests/s at concurrency 32", "HTTP p50 over the in-process",
                   "resident memory per worker", "start to a 200 on /readyz", "errors in every load run"):
        line = next(x for x in text.splitlines() if target in x)
        assert line.rstrip(" |").endswith(("met", "**missed**")), line


def test_plots_are_pictures(suite: Path) -> None:
    text = (suite / "BENCHMARKS.md").read_text()
    for name in ("load", "memory", "vertices", "nodes", "megapixels"):
        png = suite / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"(figures/{name}.png)" in text


def test_the_load_runs_were_answered(suite: Path) -> None:
    r = json.loads((suite / "figures" / "results.json").read_text())
    runs = r["http"]["load"]["runs"]
    assert {(x["workers"], x["connections"]) for x in runs} == {(w, c) for w in (1, 2) for c in (1, 8, 32)}
    assert all(x["requests"] > 0 and x["errors"] == 0 for x in runs), runs
    mem = r["http"]["memory"]
    assert mem["workers_1"]["not_200"] == 0 and mem["workers_2"]["not_200"] == 0
    assert len(mem["workers_2"]["at_start_mb"]) == 2  # both workers found and measured
    assert r["inprocess"]["torch"]["classifier"]["max |difference|"] < 1e-2  # the same weights
