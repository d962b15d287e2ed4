import shutil

from tests.service.helpers import ADMIN, post_image, push, relabel, zip_folder


def test_healthz_and_readyz(client):
    assert client.get("/healthz").json() == {"status": "ok"}
    r = client.get("/readyz")
    cpu = "CPUExecutionProvider"
    assert r.status_code == 200 and r.json() == {"status": "ready", "categories": {"car": True, "chair": True},
                                                 "providers": {"car": cpu, "chair": cpu}}


def test_readyz_says_the_cpu_runs_a_model_where_cuda_was_asked_for_and_is_not_there(settings, client_for, caplog):
    """IMAGE2MESH_ONNX_CUDA=true on an onnxruntime without the CUDA provider (this machine): served
    on the CPU, said in /readyz and in the log."""
    c = client_for(settings.model_copy(update={"onnx_cuda": True}))
    assert c.get("/readyz").json()["providers"] == {"car": "CPUExecutionProvider", "chair": "CPUExecutionProvider"}
    assert "the CUDA provider was asked for" in caplog.text


def test_readyz_is_503_while_an_active_version_is_not_loaded(settings, client_for, png):
    from fastapi.testclient import TestClient

    from service.app import create_app

    with TestClient(create_app(settings)) as first:  # seeds the registry
        assert first.get("/readyz").status_code == 200
    shutil.rmtree(settings.bundles_dir / "car" / "1")  # the stored files of the active car are gone
    c = client_for(settings)
    r = c.get("/readyz")
    assert r.status_code == 503 and r.headers["content-type"].startswith("application/problem+json")
    assert r.json()["categories"] == {"car": False, "chair": True}
    assert r.json()["providers"] == {"chair": "CPUExecutionProvider"}
    assert post_image(c, png, category="car").status_code == 503
    assert post_image(c, png, category="chair").status_code == 200
    assert c.get("/healthz").status_code == 200


def test_metrics(client, png, tmp_path, bundle_cache):
    post_image(client, png, category="car")
    post_image(client, b"junk", category="car")
    text = client.get("/metrics").text
    assert client.get("/metrics").headers["content-type"].startswith("text/plain")
    assert 'image2mesh_requests_total{method="POST",route="/reconstruct",status="200"} 1.0' in text
    assert 'image2mesh_errors_total{route="/reconstruct",status="400"} 1.0' in text
    assert 'image2mesh_request_duration_seconds_bucket{le="0.5",method="POST",route="/reconstruct"}' in text
    for stage in ("decode", "background", "preprocess", "encoder", "novelty", "classifier", "regressor", "geometry",
                  "export"):
        assert f'image2mesh_stage_duration_seconds_count{{stage="{stage}"}} 1.0' in text
    assert 'image2mesh_active_model_info{category="car",version="1"} 1.0' in text
    assert 'image2mesh_reconstructions_total{category="car",format="glb",version="1"} 1.0' in text
    v2 = relabel(bundle_cache("car", "2"), tmp_path / "v2", "2")
    push(client, "car", zip_folder(v2), activate="true")
    info = [line for line in client.get("/metrics").text.splitlines() if line.startswith("image2mesh_active_model")]
    assert info == ['image2mesh_active_model_info{category="car",version="2"} 1.0',
                    'image2mesh_active_model_info{category="chair",version="1"} 1.0']
    assert client.get("/models/car/audit", headers=ADMIN).status_code == 200


def test_access_log_has_the_request_id_and_the_model(client, png, caplog):
    with caplog.at_level("INFO", logger="image2mesh.access"):
        r = post_image(client, png, category="car")
    record = next(rec for rec in caplog.records if rec.name == "image2mesh.access")
    assert record.request_id == r.headers["x-request-id"] and record.status == 200
    assert record.route == "/reconstruct" and record.category == "car" and record.model_version == "1"
    assert record.duration_ms > 0
