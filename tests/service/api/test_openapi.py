from pathlib import Path

import yaml

from service.api.openapi import openapi_yaml

ROOT = Path(__file__).resolve().parents[3]


def test_openapi_yaml_is_what_the_app_serves(client):
    """Regenerate with `image2mesh openapi > openapi.yaml` when this fails."""
    text = (ROOT / "openapi.yaml").read_text()
    assert yaml.safe_load(text) == client.get("/openapi.json").json()
    assert text == openapi_yaml()


def test_the_written_contract_has_the_design_endpoints():
    doc = yaml.safe_load((ROOT / "openapi.yaml").read_text())
    want = {("post", "/reconstruct"), ("get", "/models"), ("get", "/models/{category}/versions"),
            ("post", "/models/{category}/versions"), ("post", "/models/{category}/versions/{version}/activate"),
            ("post", "/models/{category}/rollback"), ("delete", "/models/{category}/versions/{version}"),
            ("get", "/healthz"), ("get", "/readyz"), ("get", "/metrics")}
    assert want <= {(m, p) for p, ops in doc["paths"].items() for m in ops}
    reconstruct = doc["paths"]["/reconstruct"]["post"]
    assert set(reconstruct["responses"]) == {"200", "400", "401", "403", "404", "413", "415", "422", "503"}
    assert "+Y up" in reconstruct["description"] and "-Z" in reconstruct["description"]
    assert set(reconstruct["responses"]["200"]["content"]) == {"model/gltf-binary", "model/obj", "application/json"}
