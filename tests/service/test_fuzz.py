"""schemathesis against a real server and openapi.yaml: every operation, every check (stateful
phase included), with the admin token given and withheld: no 5xx and no failed check."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.service.bundles import CATEGORIES
from tests.service.helpers import TOKEN, relabel
from tests.service.servers import ROOT, serving

CONFIG = Path(__file__).with_name("schemathesis.toml")


def schemathesis() -> str | None:
    return shutil.which("schemathesis", path=str(Path(sys.executable).parent)) or shutil.which("schemathesis")


@pytest.fixture(scope="module")
def server(tmp_path_factory, bundle_cache):
    root = tmp_path_factory.mktemp("fuzz")
    for c in CATEGORIES:
        relabel(bundle_cache(c, "1"), root / "models" / c / "1", "1")
    with serving(root, log_level="WARNING") as s:
        yield s


@pytest.mark.slow
@pytest.mark.parametrize("token", [True, False], ids=["admin-token", "no-token"])
def test_no_server_error_and_no_failed_check(server, token, tmp_path):
    exe = schemathesis()
    assert exe, "schemathesis is a dev dependency: make venv"
    cmd = [exe, "--config-file", str(CONFIG), "run", str(ROOT / "openapi.yaml"), "--url", server["url"],
           "--checks", "all", "--seed", "1", "--no-color"]
    if token:
        cmd += ["-H", f"Authorization: Bearer {TOKEN}"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    print(r.stdout[r.stdout.find("WARNINGS"):][:3000])  # what it could not reach, for the log
    assert "Tested: 13" in r.stdout and " passed" in r.stdout
    assert server["process"].poll() is None
