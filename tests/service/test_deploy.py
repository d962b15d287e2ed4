"""docker/compose.yaml, docker/nginx.conf and docker/kubernetes/: valid against their schemas
(the Compose specification; Kubernetes at a pinned version), naming only settings that exist,
and the proxy's configuration run for real with nginx in front of two replicas. No Docker engine
or cluster runs here: what needs one is replayed with the same parts on loopback."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
import yaml

from service.settings import Settings
from tests.service.helpers import ADMIN, drawn_gray, encode, relabel, zip_folder
from tests.service.servers import free_port, serving_together

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"
COMPOSE = DOCKER / "compose.yaml"
KUBERNETES = sorted((DOCKER / "kubernetes").glob("*.yaml"))
KUBERNETES_VERSION = "1.34.0"
BIN = Path(sys.executable).parent


def tool(name: str) -> str:
    return str(BIN / name) if (BIN / name).exists() else name


def docs(path: Path) -> list[dict]:
    return [d for d in yaml.safe_load_all(path.read_text()) if d]


def kubernetes() -> dict[str, dict]:
    return {d["kind"]: d for p in KUBERNETES for d in docs(p)}


def test_compose_follows_the_compose_specification():
    r = subprocess.run([tool("check-jsonschema"), "--builtin-schema", "vendor.compose-spec", str(COMPOSE)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_schema_check_would_say_so(tmp_path):
    bad = tmp_path / "compose.yaml"
    bad.write_text("services:\n  x:\n    image: a\n    helthcheck:\n      test: [CMD, \"true\"]\n")
    r = subprocess.run([tool("check-jsonschema"), "--builtin-schema", "vendor.compose-spec", str(bad)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0


def test_compose_runs_postgresql_two_replicas_on_one_store_and_a_proxy():
    doc = yaml.safe_load(COMPOSE.read_text())
    db, app, proxy = (doc["services"][k] for k in ("db", "image2mesh", "proxy"))
    assert db["image"].startswith("postgres:") and "pg_isready" in db["healthcheck"]["test"]
    assert app["deploy"]["replicas"] == 2
    assert app["build"]["dockerfile"] == "docker/Dockerfile"
    assert app["depends_on"]["db"]["condition"] == "service_healthy"
    assert "store:/var/lib/image2mesh" in app["volumes"]  # one named volume: every replica's store
    assert any("/readyz" in part for part in app["healthcheck"]["test"])
    env = app["environment"]
    assert env["IMAGE2MESH_ADMIN_TOKEN_FILE"] == "/run/secrets/admin_token" and "admin_token" in app["secrets"]
    assert env["IMAGE2MESH_DATABASE_URL_FILE"] == "/run/secrets/database_url"
    assert "IMAGE2MESH_ADMIN_TOKEN" not in env and "IMAGE2MESH_DATABASE_URL" not in env  # no secret in the file
    assert proxy["depends_on"]["image2mesh"]["condition"] == "service_healthy"
    assert "./nginx.conf:/etc/nginx/nginx.conf:ro" in proxy["volumes"] and proxy["healthcheck"]
    assert set(doc["secrets"]) == {"admin_token", "db_password", "database_url"}


def _named_settings(text: str) -> set[str]:
    return set(re.findall(r"\bIMAGE2MESH_([A-Z0-9_]+)\b", text))


@pytest.mark.parametrize("path", [COMPOSE, DOCKER / "Dockerfile", DOCKER / "Dockerfile.cuda", *KUBERNETES],
                         ids=lambda p: p.name)
def test_every_setting_named_is_one_the_service_reads(path):
    fields = {name.upper() for name in Settings.model_fields}
    unknown = _named_settings(path.read_text()) - fields
    assert not unknown, f"{path.name} names settings the service does not have: {sorted(unknown)}"


def test_kubernetes_manifests_are_valid_at_the_pinned_version():
    r = subprocess.run([tool("kubernetes-validate"), "-k", KUBERNETES_VERSION, "--strict", *map(str, KUBERNETES)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.count("passed") == 5, r.stdout


def test_the_kubernetes_check_would_say_so(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((DOCKER / "kubernetes" / "deployment.yaml").read_text().replace("readinessProbe", "readinesProbe"))
    r = subprocess.run([tool("kubernetes-validate"), "-k", KUBERNETES_VERSION, "--strict", str(bad)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode != 0


def test_kubernetes_probes_resources_secret_and_shared_store():
    k = kubernetes()
    assert set(k) == {"Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget",
                      "PersistentVolumeClaim"}
    pod = k["Deployment"]["spec"]["template"]["spec"]
    (c,) = pod["containers"]
    assert c["readinessProbe"]["httpGet"]["path"] == "/readyz" and c["livenessProbe"]["httpGet"]["path"] == "/healthz"
    assert c["startupProbe"]["httpGet"]["path"] == "/readyz"
    assert c["resources"]["requests"]["memory"] == "768Mi" and c["resources"]["limits"]["memory"] == "1536Mi"
    env = {e["name"]: e["value"] for e in c["env"]}
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    volumes = {v["name"]: v for v in pod["volumes"]}
    assert env["IMAGE2MESH_DATABASE_URL_FILE"].startswith(mounts["secrets"] + "/")
    assert env["IMAGE2MESH_ADMIN_TOKEN_FILE"].startswith(mounts["secrets"] + "/")
    assert volumes["secrets"]["secret"]["secretName"] == "image2mesh"
    assert mounts["store"] == "/var/lib/image2mesh"
    claim = volumes["store"]["persistentVolumeClaim"]["claimName"]
    assert k["PersistentVolumeClaim"]["metadata"]["name"] == claim
    assert k["PersistentVolumeClaim"]["spec"]["accessModes"] == ["ReadWriteMany"]
    assert pod["securityContext"]["runAsUser"] == 10001
    assert k["HorizontalPodAutoscaler"]["spec"]["scaleTargetRef"]["name"] == k["Deployment"]["metadata"]["name"]
    assert k["Service"]["spec"]["selector"] == k["Deployment"]["spec"]["selector"]["matchLabels"]


def nginx() -> str | None:
    return shutil.which("nginx") or next((p for p in ("/usr/sbin/nginx",) if os.path.exists(p)), None)


@pytest.fixture
def proxy_config(tmp_path):
    """docker/nginx.conf as compose runs it, with loopback addresses for Docker's names."""
    def make(upstreams: list[str], port: int) -> Path:
        text = (DOCKER / "nginx.conf").read_text()
        servers = "".join(f"        server {u} max_fails=3 fail_timeout=5s;\n" for u in upstreams)
        text, n = re.subn(r"        server image2mesh:8000[^\n]*\n", servers, text)
        assert n == 1
        text = text.replace("listen 80;", f"listen 127.0.0.1:{port};")
        assert "user nginx;" in text  # the image's user: here the temporary folders are root's
        text = text.replace("user nginx;", "user root;")
        text = text.replace("pid /tmp/nginx.pid;", f"pid {tmp_path}/nginx.pid;")
        text = text.replace("http {\n", f"http {{\n    client_body_temp_path {tmp_path}/body;\n"
                                         f"    proxy_temp_path {tmp_path}/proxy;\n", 1)
        path = tmp_path / "nginx.conf"
        path.write_text(text)
        return path
    return make


@pytest.mark.slow
def test_the_proxy_config_in_front_of_two_replicas(tmp_path, bundle_cache, postgres, proxy_config):
    """nginx with docker/nginx.conf before two replicas on one PostgreSQL registry: a bundle pushed
    and activated through the proxy, then reconstructions through it, all answered by the new
    version, both replicas serving."""
    exe = nginx()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("nginx is needed under CI (.ci/system-packages installs it)")
        pytest.skip("nginx is not installed (make system)")
    for c in ("car", "chair"):
        relabel(bundle_cache(c, "1"), tmp_path / "models" / c / "1", "1")
    url = postgres.create_database("proxy")
    port = free_port()
    with serving_together(tmp_path, ["a", "b"], database_url=url) as (a, b):
        config = proxy_config([a.url.removeprefix("http://"), b.url.removeprefix("http://")], port)
        proc = subprocess.Popen([exe, "-c", str(config), "-p", str(tmp_path), "-g", "daemon off;"],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        front = f"http://127.0.0.1:{port}"
        try:
            deadline = time.monotonic() + 20
            while True:
                try:
                    if httpx.get(f"{front}/healthz", timeout=2).status_code == 200:
                        break
                except httpx.HTTPError:
                    pass
                assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read().decode()
                time.sleep(0.1)
            body = zip_folder(relabel(bundle_cache("car", "2"), tmp_path / "v2", "2"))
            r = httpx.post(f"{front}/models/car/versions", files={"bundle": ("b.zip", body)},
                           data={"activate": "true"}, headers=ADMIN, timeout=60)
            assert r.status_code == 201, r.text
            time.sleep(1.5)
            image = encode(drawn_gray())
            versions = []
            with httpx.Client(timeout=30) as client:
                for _ in range(20):
                    r = client.post(f"{front}/reconstruct", files={"image": ("x.png", image, "image/png")},
                                    data={"category": "car", "background": "none", "format": "json"})
                    assert r.status_code == 200, r.text
                    versions.append(r.headers["x-model-version"])
            assert set(versions) == {"2"}
            assert httpx.get(f"{front}/readyz", timeout=5).json()["status"] == "ready"
        finally:
            proc.terminate()
            proc.wait(10)
    served = [s.log.read_text().count('"path": "/reconstruct"') for s in (a, b)]
    assert all(n > 0 for n in served), served  # the proxy spread the requests over both replicas
