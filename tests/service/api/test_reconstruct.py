"""POST /reconstruct through the app's HTTP stack: the three formats, the headers, every error."""
import base64
import io
import json

import numpy as np
import pytest
import trimesh

from tests.service.helpers import ADMIN, drawn_gray, encode, make_settings, post_image, push, relabel, zip_folder


def is_problem(r, status: int, kind: str) -> None:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    body = r.json()
    assert body["status"] == status and body["type"].endswith(kind) and body["detail"]
    assert body["request_id"] == r.headers["x-request-id"]


def test_glb_with_the_contract_headers(client, png):
    r = post_image(client, png, category="car")
    assert r.status_code == 200 and r.headers["content-type"] == "model/gltf-binary"
    assert r.headers["x-model-category"] == "car" and r.headers["x-model-version"] == "1"
    assert int(r.headers["x-template-index"]) in range(3) and r.headers["x-request-id"]
    stages = [part.split(";")[0] for part in r.headers["server-timing"].split(", ")]
    assert stages == ["decode", "background", "preprocess", "encoder", "novelty", "classifier", "regressor", "batching",
                      "geometry", "export", "total"]
    mesh = trimesh.load(io.BytesIO(r.content), file_type="glb", force="mesh")
    assert len(mesh.vertices) >= 100 and len(mesh.faces) >= 100


def test_obj_and_json_are_the_same_mesh_as_glb(client, png):
    glb = post_image(client, png, category="car", background="none")
    obj = post_image(client, png, category="car", background="none", format="obj")
    js = post_image(client, png, category="car", background="none", format="json")
    assert obj.headers["content-type"] == "model/obj" and js.headers["content-type"] == "application/json"
    doc = js.json()
    assert doc["template_index"] == int(glb.headers["x-template-index"])
    for body, fmt in ((glb.content, "glb"), (obj.content, "obj")):
        m = trimesh.load(io.BytesIO(body), file_type=fmt, force="mesh", process=False)
        np.testing.assert_allclose(m.vertices, doc["mesh"]["vertices"], atol=1e-5)
    assert 0 < doc["template_confidence"] <= 1 and len(doc["alphas"]) == 3 and doc["blend_gain"] == 1.0
    assert np.asarray(doc["ffd_displacements"]).shape == (32, 3) and "stages" not in doc


def test_json_stages(client, png):
    doc = post_image(client, png, category="car", format="json", stages="true").json()
    assert set(doc["stages"]) == {"template", "ffd", "final", "input_png"}
    assert doc["stages"]["final"] == doc["mesh"]
    assert doc["stages"]["template"]["faces"] == doc["mesh"]["faces"]
    head, data = doc["stages"]["input_png"].split(",", 1)
    assert head == "data:image/png;base64"
    from PIL import Image

    net = Image.open(io.BytesIO(base64.b64decode(data)))
    assert net.size == (220, 220) and net.mode == "L"


def test_background_modes(client, png):
    photo = np.clip(np.random.default_rng(0).normal(150, 20, (120, 160)), 0, 255).astype(np.uint8)
    photo[30:90, 40:120] = 40
    for mode, data, want in (("auto", png, "white-border"), ("auto", encode(photo), "grabcut"),
                             ("grabcut", png, "grabcut"), ("none", encode(photo), "none")):
        r = post_image(client, data, category="car", background=mode, format="json")
        assert r.status_code == 200 and r.json()["background"] == want, (mode, want)


def test_category_may_be_left_out_when_one_is_served(tmp_path, bundle_cache, client_for, png, client):
    is_problem(post_image(client, png), 422, "invalid-field")  # two categories served here
    models = tmp_path / "one"
    relabel(bundle_cache("bus", "1"), models / "bus" / "1", "1")
    one = client_for(make_settings(tmp_path / "x", models))
    assert post_image(one, png).headers["x-model-category"] == "bus"


def test_the_request_id_of_the_client_is_kept(client, png):
    r = client.post("/reconstruct", files={"image": ("x.png", png, "image/png")}, data={"category": "car"},
                    headers={"X-Request-Id": "abc-123"})
    assert r.headers["x-request-id"] == "abc-123"
    r = client.get("/healthz", headers={"X-Request-Id": "bad id with spaces"})
    assert r.headers["x-request-id"] != "bad id with spaces" and len(r.headers["x-request-id"]) == 32


def test_400_undecodable(client):
    is_problem(post_image(client, b"this is not an image", category="car"), 400, "undecodable-image")
    is_problem(post_image(client, encode(drawn_gray())[:300], category="car"), 400, "undecodable-image")


def test_400_malformed_multipart(client):
    r = client.post("/reconstruct", content=b"--xyz\r\nbroken", headers={"content-type": "multipart/form-data"})
    is_problem(r, 400, "malformed-request")


def test_401_403_when_reconstruct_needs_a_token(tmp_path, models_dir, client_for, png):
    c = client_for(make_settings(tmp_path, models_dir, reconstruct_token="r-token"))
    is_problem(post_image(c, png, category="car"), 401, "missing-token")
    r = c.post("/reconstruct", files={"image": ("x.png", png)}, data={"category": "car"}, headers=ADMIN)
    is_problem(r, 403, "wrong-token")
    r = c.post("/reconstruct", files={"image": ("x.png", png)}, data={"category": "car"},
               headers={"Authorization": "Bearer r-token"})
    assert r.status_code == 200


def test_404_unknown_category(client, png):
    is_problem(post_image(client, png, category="no-such-category"), 404, "unknown-category")


def test_413_bytes_pixels_and_body(tmp_path, models_dir, client_for, png):
    c = client_for(make_settings(tmp_path, models_dir, max_image_bytes=len(png) - 1, max_image_pixels=10_000))
    is_problem(post_image(c, png, category="car"), 413, "image-too-large")
    small_but_wide = encode(np.full((10, 2000), 255, np.uint8))
    is_problem(post_image(c, small_but_wide, category="car"), 413, "image-too-large")
    r = c.post("/reconstruct", content=b"x" * 10, headers={"content-type": "multipart/form-data; boundary=b",
                                                            "content-length": str(2 << 20)})
    is_problem(r, 413, "payload-too-large")


def test_413_for_a_body_streamed_past_the_limit(tmp_path, models_dir, client_for, png):
    c = client_for(make_settings(tmp_path, models_dir, max_image_bytes=1000))

    def chunks():
        yield b"--b\r\nContent-Disposition: form-data; name=\"image\"; filename=\"x.png\"\r\n\r\n"
        for _ in range(40):
            yield b"\0" * 65536

    r = c.post("/reconstruct", content=chunks(), headers={"content-type": "multipart/form-data; boundary=b"})
    is_problem(r, 413, "payload-too-large")


def test_415_unsupported_image_and_body(client):
    is_problem(post_image(client, encode(drawn_gray(), "GIF"), category="car"), 415, "unsupported-media-type")
    is_problem(client.post("/reconstruct", json={"category": "car"}), 415, "unsupported-media-type")


@pytest.mark.parametrize("fields, field", [({"format": "stl"}, "format"), ({"background": "magic"}, "background"),
                                           ({"stages": "perhaps"}, "stages")])
def test_422_invalid_fields(client, png, fields, field):
    r = post_image(client, png, category="car", **fields)
    is_problem(r, 422, "invalid-field")
    assert [e["field"] for e in r.json()["errors"]] == [field]


def test_422_no_image(client):
    r = client.post("/reconstruct", data={"category": "car"}, files={"other": ("x", b"1")})
    is_problem(r, 422, "invalid-field")
    assert r.json()["errors"][0]["field"] == "image"


def test_503_a_category_without_an_active_version(client, bundle_cache, tmp_path, png):
    lamp = relabel(bundle_cache("lamp", "1"), tmp_path / "lamp", "1")
    assert push(client, "lamp", zip_folder(lamp)).status_code == 201
    r = post_image(client, png, category="lamp")
    is_problem(r, 503, "no-active-model")
    assert r.headers["retry-after"]
    models = client.get("/models").json()["categories"]
    assert {c["name"]: c["active_version"] for c in models}["lamp"] is None


def test_json_errors_are_not_html(client):
    r = client.get("/no/such/path")
    is_problem(r, 404, "not-found")
    r = client.put("/reconstruct")
    assert r.status_code == 405 and json.loads(r.text)["status"] == 405


@pytest.mark.parametrize("box", ["1,2,3", "10,10,5,20", "0,0,9999,10", "-1,0,10,10"])
def test_422_a_bad_box_names_the_field(client, png, box):
    r = post_image(client, png, category="car", box=box)
    is_problem(r, 422, "invalid-field")
    assert [e["field"] for e in r.json()["errors"]] == ["box"]


def test_422_a_mask_of_another_size_names_the_field(client, png):
    r = client.post("/reconstruct", data={"category": "car"},
                    files={"image": ("x.png", png, "image/png"),
                           "mask": ("m.png", encode(np.zeros((10, 10), np.uint8)), "image/png")})
    is_problem(r, 422, "invalid-field")
    assert [e["field"] for e in r.json()["errors"]] == ["mask"] and "10 x 10" in r.json()["detail"]


def test_box_and_mask_steer_the_cut_out_and_the_answer_says_how(client):
    h, w = 192, 256
    rng = np.random.default_rng(0)
    scene = np.clip(150 + rng.normal(0, 20, (h, w)), 0, 255).astype(np.uint8)  # clutter, no white border
    scene[60:140, 150:230] = 40
    body = encode(scene)
    boxed = post_image(client, body, category="car", format="json", box="140,50,240,150").json()
    assert boxed["cutout"]["method"] in ("grabcut", "grabcut-implausible")
    x0, y0, x1, y1 = boxed["cutout"]["box"]
    assert x0 >= 140 - 16 and x1 <= 240 + 16 and y0 >= 50 - 16 and y1 <= 150 + 16
    mask = np.zeros((h, w), np.uint8)
    mask[60:140, 150:230] = 255
    r = client.post("/reconstruct", data={"category": "car", "format": "json"},
                    files={"image": ("x.png", body, "image/png"), "mask": ("m.png", encode(mask), "image/png")})
    doc = r.json()
    assert r.status_code == 200 and r.headers["x-cutout"] == "mask" and doc["cutout"]["box"] == [150, 60, 230, 140]
    assert doc["cutout"]["fraction"] == pytest.approx(80 * 80 / (h * w), abs=1e-4)
    assert float(r.headers["x-template-confidence"]) == pytest.approx(doc["template_confidence"], abs=1e-4)
    assert doc["warnings"] == [] and r.headers["x-warnings"] == "0"


def test_the_json_answer_is_the_projected_kappa(client, png):
    doc = post_image(client, png, category="car", format="json", background="none").json()
    alphas = np.array(doc["alphas"])
    assert (alphas >= 0).all() and alphas.sum() == pytest.approx(1.0, abs=1e-6)
    assert set(doc["projection"]) == {"dp_clipped", "alphas_changed"}


def test_a_failed_cut_out_is_a_warning_not_a_silent_whole_photo(client):
    flat = encode(np.full((120, 160), 128, np.uint8))
    r = post_image(client, flat, category="car", format="json", background="grabcut")
    doc = r.json()
    assert r.status_code == 200 and doc["warnings"] and doc["warnings"][0].startswith("cutout:")
    assert doc["cutout"]["method"] in ("grabcut-empty", "grabcut-implausible") and r.headers["x-warnings"] == "1"
