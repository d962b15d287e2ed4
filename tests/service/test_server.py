"""Against a real ``image2mesh serve`` (uvicorn) on a loopback port, seeded with fixture bundles of
all eight categories: the outside conformance check, concurrent requests during hot swaps, the
push command, the structured logs."""
from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

from tests.service.bundles import CATEGORIES
from tests.service.helpers import SHARED, TOKEN, drawn_gray, encode, relabel, zip_folder
from tests.service.servers import serving

ROOT = Path(__file__).resolve().parents[2]
ADMIN = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def server(tmp_path_factory, bundle_cache):
    root = tmp_path_factory.mktemp("server")
    for c in CATEGORIES:
        relabel(bundle_cache(c, "1"), root / "models" / c / "1", "1")
    with serving(root) as s:
        yield s


def reconstruct(client: httpx.Client, url: str, **fields: str) -> httpx.Response:
    return client.post(f"{url}/reconstruct", files={"image": ("x.png", encode(drawn_gray()), "image/png")},
                       data={"category": "car", "background": "none", **fields})


def test_serve_seeded_all_eight_shipped_categories(server):
    doc = httpx.get(f"{server['url']}/models").json()
    assert sorted(c["name"] for c in doc["categories"]) == sorted(CATEGORIES)
    assert all(c["active_version"] == "1" for c in doc["categories"])


@pytest.mark.skipif(not (SHARED / "conformance" / "check_api.py").is_file(), reason="no shared/ beside the repo")
def test_the_outside_conformance_check(server, bundle_cache):
    r = subprocess.run([sys.executable, str(SHARED / "conformance" / "check_api.py"), "--url", server["url"],
                        "--category", "car", "--token", TOKEN, "--bundle", str(bundle_cache("car", "1"))],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "api (read-only + registry): follows the contract" in r.stdout


def test_concurrent_reconstructs_during_swaps_all_succeed_and_the_audit_says_so(server, bundle_cache, tmp_path):
    """Push + activate, rollback, activate, rollback, delete, under a bounded load of 6 clients:
    zero failed reconstructs, each answer names the version that produced it (header and JSON
    agree), and the audit trail holds exactly what was done, in order."""
    url = server["url"]
    answers: list[tuple[int, str | None, str | None]] = []
    stop = threading.Event()
    seen_events = len(httpx.get(f"{url}/models/car/audit", headers=ADMIN).json()["events"])

    def client_loop() -> None:
        with httpx.Client(timeout=60) as c:
            while not stop.is_set():
                r = reconstruct(c, url, format="json")
                body_version = r.json().get("model_version") if r.status_code == 200 else None
                answers.append((r.status_code, r.headers.get("x-model-version"), body_version))

    def wait_for(n: int) -> None:
        target = len(answers) + n
        deadline = time.monotonic() + 60
        while len(answers) < target and time.monotonic() < deadline:
            time.sleep(0.01)

    threads = [threading.Thread(target=client_loop) for _ in range(6)]
    for t in threads:
        t.start()
    try:
        wait_for(10)
        body = zip_folder(relabel(bundle_cache("car", "conc"), tmp_path / "conc", "conc"))
        r = httpx.post(f"{url}/models/car/versions", files={"bundle": ("b.zip", body)},
                       data={"activate": "true"}, headers=ADMIN, timeout=60)
        assert r.status_code == 201
        wait_for(10)
        assert httpx.post(f"{url}/models/car/rollback", headers=ADMIN, timeout=60).status_code == 200
        wait_for(10)
        assert httpx.post(f"{url}/models/car/versions/conc/activate", headers=ADMIN, timeout=60).status_code == 200
        wait_for(10)
        assert httpx.post(f"{url}/models/car/rollback", headers=ADMIN, timeout=60).status_code == 200
        wait_for(10)
        assert httpx.delete(f"{url}/models/car/versions/conc", headers=ADMIN, timeout=60).status_code == 204
        wait_for(10)
    finally:
        stop.set()
        for t in threads:
            t.join()
    assert len(answers) >= 60
    assert {s for s, _, _ in answers} == {200}
    assert all(h == b for _, h, b in answers)
    assert {h for _, h, _ in answers} == {"1", "conc"}
    events = httpx.get(f"{url}/models/car/audit", headers=ADMIN).json()["events"]  # newest first
    done = [(e["action"], e["version"]) for e in reversed(events)][seen_events:]
    assert done == [("push", "conc"), ("activate", "conc"), ("rollback", "1"), ("activate", "conc"),
                    ("rollback", "1"), ("delete", "conc")], done


def test_the_push_command(server, bundle_cache, tmp_path, capsys):
    from training.cli import main

    folder = relabel(bundle_cache("chair", "cli"), tmp_path / "cli", "cli")
    assert main(["push", str(folder), "--url", server["url"], "--token", TOKEN, "--activate"]) == 0
    assert "chair/cli stored (active)" in capsys.readouterr().out
    with httpx.Client() as c:
        assert reconstruct(c, server["url"], category="chair").headers["x-model-version"] == "cli"
    assert main(["push", str(folder), "--url", server["url"], "--token", TOKEN]) == 2
    assert "409" in capsys.readouterr().err
    assert main(["push", str(folder), "--url", server["url"], "--token", "wrong"]) == 2
    assert httpx.post(f"{server['url']}/models/chair/rollback", headers=ADMIN).status_code == 200
    assert httpx.delete(f"{server['url']}/models/chair/versions/cli", headers=ADMIN).status_code == 204


def test_request_logs_are_json_lines_with_the_request_id(server):
    with httpx.Client() as c:
        r = reconstruct(c, server["url"], category="sofa")
    rid = r.headers["x-request-id"]
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        lines = [json.loads(x) for x in server["log"].read_text().splitlines() if x.startswith("{")]
        hits = [x for x in lines if x.get("request_id") == rid]
        if hits:
            break
        time.sleep(0.1)
    assert hits and hits[0]["logger"] == "image2mesh.access" and hits[0]["status"] == 200
    assert hits[0]["category"] == "sofa" and hits[0]["model_version"] == "1" and hits[0]["duration_ms"] > 0
