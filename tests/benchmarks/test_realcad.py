"""benchmarks/realcad.py on a yardstick folder of its own: one built-in chair, written turned and
rescaled as a real file would be, measured against the family as the code makes it (``--family
--fit-only``). The figures are real fits; the test checks they are what a fit must give."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from training.shapes import generate

ROOT = Path(__file__).resolve().parents[2]


def _yardstick(folder: Path) -> str:
    """``chair/one.obj``: family member 3 with +Z up and +X front, scaled by 40 (as a file in
    centimetres), and a SOURCES.md row that says so."""
    shape = list(generate("chair", 4))[3]
    mesh = shape.mesh.copy()
    # canonical (+Y up, -Z front) -> file axes: up +Z, front +X
    to_file = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # front -Z -> +X
    to_file = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]) @ to_file  # up +Y -> +Z
    mesh.vertices = 40.0 * mesh.vertices @ to_file.T
    (folder / "chair").mkdir(parents=True)
    mesh.export(folder / "chair" / "one.obj")
    (folder / "SOURCES.md").write_text(
        "| file | what | repository | commit | path | licence | up | front |\n|---|---|---|---|---|---|---|---|\n"
        "| `chair/one.obj` | a built-in chair | - | - | - | generated | +Z | +X |\n")
    return shape.name


def test_coverage_of_a_family_member_on_the_family_itself(tmp_path: Path) -> None:
    name = _yardstick(tmp_path / "realcad")
    out, raw = tmp_path / "cov.md", tmp_path / "cov.json"
    done = subprocess.run([sys.executable, "benchmarks/realcad.py", str(tmp_path / "realcad"), "--out", str(out),
                           "--json", str(raw), "--categories", "chair", "--family", "--fit-only", "--workers", "1"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    row, = json.loads(raw.read_text())["rows"]
    assert row["bundles"] == {}  # --fit-only: no renders, no bundles
    fit = row["fit"]
    # the file is a family member: its nearest node is itself, found in the right frame and scale
    assert fit["node"] == name
    # (the fit of a mesh onto itself starts at zero and may drift a little: both stay far below any other node's)
    assert fit["before"] < 0.002 and fit["after"] < 0.005
    text = out.read_text()
    assert "coverage alone (no renders, no bundles)" in text and "the built-in families as the code makes them" in text
    assert f"| chair | `one.obj` | +x | {name} |" in text


def test_options_that_exclude_each_other(tmp_path: Path) -> None:
    for flags in (["--no-fit", "--fit-only"], ["--family", "--graphs", str(tmp_path)]):
        done = subprocess.run([sys.executable, "benchmarks/realcad.py", str(tmp_path), "--out", str(tmp_path / "x.md"),
                               *flags], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and "exclude each other" in done.stderr


def test_coverage_against_a_baseline_run() -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import realcad

    def row(category: str, file: str, node: str, before: float, after: float) -> dict:
        return {"category": category, "file": file, "fit": {"node": node, "before": before, "after": after}}

    baseline = [row("sofa", "a.obj", "sofa_01", 0.06, 0.02), row("sofa", "b.obj", "sofa_02", 0.05, 0.01),
                row("car", "c.obj", "car_01", 0.04, 0.03)]
    now = [row("sofa", "a.obj", "sofa_31", 0.05, 0.01), row("sofa", "b.obj", "sofa_02", 0.05, 0.012),
           row("bus", "d.obj", "bus_01", 0.02, 0.01)]  # car not measured now, bus not in the baseline
    text = realcad.coverage_change(now, baseline, "`old.json`")
    assert "## Coverage against `old.json`" in text
    assert "| sofa | 2 | 0.0150 (0.0550) | 0.0110 (0.0500) | -27 % | 1 of 2 |" in text
    assert "| sofa | `a.obj` | sofa_01, 0.0600 -> 0.0200 | sofa_31, 0.0500 -> 0.0100 |" in text
    assert "car" not in text and "bus" not in text
