"""/models through the app's HTTP stack: listing, push, activate, rollback, delete, tokens, audit."""
import pytest

from tests.service.helpers import ADMIN, make_settings, post_image, push, relabel, tgz_folder, zip_folder


def served(client, png, category="car"):
    return post_image(client, png, category=category, background="none").headers["x-model-version"]


@pytest.fixture
def v2(tmp_path, bundle_cache):
    return relabel(bundle_cache("car", "2"), tmp_path / "v2", "2")


def test_listing(client):
    doc = client.get("/models").json()
    assert doc["count"] == 2
    assert {c["name"]: (c["active_version"], c["loaded_version"]) for c in doc["categories"]} == {
        "car": ("1", "1"), "chair": ("1", "1")}
    versions = client.get("/models/car/versions").json()
    assert versions["count"] == 1 and versions["versions"][0]["status"] == "active"
    assert versions["versions"][0]["metrics"]["accuracy"] == 0.5 and "graph.npz" in versions["versions"][0]["sha256"]
    detail = client.get("/models/car/versions/1").json()
    assert detail["manifest"]["graph"]["nodes"] == 3
    assert client.get("/models/car").json()["active_version"] == "1"


def test_unknown_category_and_version_are_404(client):
    for path in ("/models/nope", "/models/nope/versions", "/models/car/versions/9"):
        r = client.get(path)
        assert r.status_code == 404 and r.headers["content-type"].startswith("application/problem+json"), path
    assert client.post("/models/car/versions/9/activate", headers=ADMIN).status_code == 404
    assert client.post("/models/nope/rollback", headers=ADMIN).status_code == 404
    assert client.delete("/models/car/versions/9", headers=ADMIN).status_code == 404


@pytest.mark.parametrize("method, path", [("post", "/models/car/versions/1/activate"), ("post", "/models/car/rollback"),
                                          ("delete", "/models/car/versions/1"), ("get", "/models/car/audit")])
def test_admin_endpoints_need_the_token(client, method, path):
    assert getattr(client, method)(path).status_code == 401
    assert getattr(client, method)(path, headers={"Authorization": "Bearer wrong"}).status_code == 403
    assert getattr(client, method)(path, headers={"Authorization": "Basic eDp5"}).status_code == 401


def test_push_needs_the_token(client, v2):
    body = zip_folder(v2)
    r = push(client, "car", body, headers={})
    assert r.status_code == 401 and r.headers["www-authenticate"].startswith("Bearer")
    assert push(client, "car", body, headers={"Authorization": "Bearer wrong"}).status_code == 403
    assert [v["version"] for v in client.get("/models/car/versions").json()["versions"]] == ["1"]


def test_without_an_admin_token_set_every_admin_call_is_refused(tmp_path, models_dir, client_for, v2):
    c = client_for(make_settings(tmp_path, models_dir, admin_token=None))
    assert push(c, "car", zip_folder(v2)).status_code == 403
    assert c.post("/models/car/rollback", headers=ADMIN).status_code == 403


def test_push_activate_reconstruct_rollback_delete(client, png, v2):
    assert served(client, png) == "1"
    r = push(client, "car", zip_folder(v2), headers=ADMIN | {"X-Actor": "alice"})
    assert r.status_code == 201 and r.headers["location"] == "/models/car/versions/2"
    assert r.json()["status"] == "inactive" and r.json()["pushed_by"].startswith("alice")
    assert served(client, png) == "1"  # stored, not yet served
    assert push(client, "car", zip_folder(v2)).status_code == 409
    r = client.post("/models/car/versions/2/activate", headers=ADMIN)
    assert r.status_code == 200 and r.json()["active_version"] == "2" and r.json()["previous_version"] == "1"
    assert served(client, png) == "2"
    statuses = {v["version"]: v["status"] for v in client.get("/models/car/versions").json()["versions"]}
    assert statuses == {"1": "previous", "2": "active"}
    assert client.delete("/models/car/versions/2", headers=ADMIN).status_code == 409
    r = client.post("/models/car/rollback", headers=ADMIN)
    assert r.status_code == 200 and r.json()["active_version"] == "1"
    assert served(client, png) == "1"
    stored = client.app.state.settings.bundles_dir / "car" / "2"
    assert stored.is_dir()
    r = client.delete("/models/car/versions/2", headers=ADMIN)
    assert r.status_code == 204 and not r.content
    assert not stored.exists() and client.get("/models/car/versions/2").status_code == 404
    assert client.post("/models/car/rollback", headers=ADMIN).status_code == 409  # nothing to go back to
    events = client.get("/models/car/audit", headers=ADMIN).json()["events"]
    assert [(e["action"], e["version"]) for e in events] == [("delete", "2"), ("rollback", "1"), ("activate", "2"),
                                                             ("push", "2"), ("activate", "1"), ("push", "1")]
    assert events[3]["actor"].startswith("alice") and events[1]["detail"] == {"from": "2"}
    assert events[-1]["actor"] == "seed"


def test_push_with_activate_and_tar_gz_under_a_folder(client, png, v2):
    r = push(client, "car", tgz_folder(v2, under="car-2"), name="b.tar.gz", activate="true")
    assert r.status_code == 201 and r.json()["status"] == "active"
    assert served(client, png) == "2"


def test_push_to_a_new_category(client, png, tmp_path, bundle_cache):
    sofa = relabel(bundle_cache("sofa", "1"), tmp_path / "sofa", "s1")
    assert push(client, "sofa", zip_folder(sofa), activate="true").status_code == 201
    assert served(client, png, "sofa") == "s1"


def test_a_corrupt_push_is_422_with_what_failed_and_leaves_nothing(client, v2):
    (v2 / "encoder.onnx").write_bytes((v2 / "encoder.onnx").read_bytes()[:2000])
    r = push(client, "car", zip_folder(v2))
    assert r.status_code == 422 and r.headers["content-type"].startswith("application/problem+json")
    assert any("sha256" in e for e in r.json()["errors"])
    store = client.app.state.settings.bundles_dir
    assert not (store / "car" / "2").exists() and not any((store / ".staging").iterdir())
    assert [v["version"] for v in client.get("/models/car/versions").json()["versions"]] == ["1"]
    assert [e["action"] for e in client.get("/models/car/audit", headers=ADMIN).json()["events"]] == ["activate",
                                                                                                     "push"]


def test_push_errors(client, v2, tmp_path, bundle_cache):
    assert push(client, "chair", zip_folder(v2)).status_code == 422  # a car bundle pushed as a chair
    assert push(client, "car", b"plain text, no archive").status_code == 415
    assert push(client, "bad name!", zip_folder(v2)).status_code == 422
    r = client.post("/models/car/versions", data={"activate": "true"}, files={"x": ("x", b"1")}, headers=ADMIN)
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "bundle"
    assert client.post("/models/car/versions", json={}, headers=ADMIN).status_code == 415


def test_push_over_the_byte_limit(tmp_path, models_dir, client_for, v2):
    c = client_for(make_settings(tmp_path, models_dir, max_bundle_bytes=10_000))
    r = push(c, "car", zip_folder(v2))
    assert r.status_code == 413 and r.json()["type"].endswith("payload-too-large")


def test_a_second_app_on_the_same_database_follows(tmp_path, models_dir, client_for, png, v2):
    settings = make_settings(tmp_path, models_dir)
    a = client_for(settings)
    b = client_for(settings.model_copy(update={"registry_sync_seconds": 0.1}))
    assert push(a, "car", zip_folder(v2), activate="true").status_code == 201
    import time

    deadline = time.monotonic() + 10
    while served(b, png) != "2" and time.monotonic() < deadline:
        time.sleep(0.05)
    assert served(b, png) == "2" and b.get("/readyz").status_code == 200
