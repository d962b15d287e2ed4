"""The page at ``/`` in a real browser (Debian's Chromium, driven by Playwright) against a real
``image2mesh serve`` on a loopback port: an example photo with a box drawn on it becomes a mesh in
the viewer (its pixels read back), the stages, the version and the downloads; a bad file shows the
API's own words; the registry view activates and rolls back; axe-core finds no accessibility
violation. Screenshots at desktop and phone size are kept in ``build/page/`` (the test artefacts).

Under CI a missing Chromium or axe-core fails (``.ci/system-packages``, ``make test``); elsewhere
the tests skip with the reason."""
from __future__ import annotations

import base64
import hashlib
import io
import os
import shutil
from pathlib import Path

import httpx
import numpy as np
import pytest
from PIL import Image

from tests.service.helpers import ADMIN, TOKEN, relabel, ship, zip_folder
from tests.service.servers import serving

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "service" / "api" / "static"
AXE = ROOT / "tests" / "page" / "node_modules" / "axe-core" / "axe.min.js"
ARTIFACTS = ROOT / "build" / "page"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                 "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--disable-quic"]
DESKTOP, PHONE = {"width": 1280, "height": 800}, {"width": 390, "height": 844}
#: the vendored three.js files, as static/vendor/README.md lists them (three 0.187.0 from npm)
VENDORED = {
    "three.core.js": "613e370f76638fdef83926642bf256dc9615684922de1ce1f63a8583e5d78578",
    "three.module.js": "104f56145899722094556490d787aae0617cc2fc3382f31df02d724ea1aee341",
    "addons/controls/OrbitControls.js": "e7fca2fe9e7670a828af9b28084669a5909445b7f36f1f26cee9bf8f2961c32c",
}


def need(what: str, ok: bool) -> None:
    if not ok:
        if os.environ.get("CI"):
            pytest.fail(f"{what} is needed under CI")
        pytest.skip(f"{what} is not installed")


def test_the_vendored_three_js_is_the_pinned_release_with_its_licence():
    for name, digest in VENDORED.items():
        assert hashlib.sha256((STATIC / "vendor" / "three" / name).read_bytes()).hexdigest() == digest, name
    assert "MIT License" in (STATIC / "vendor" / "three" / "LICENSE").read_text()
    assert "0.187.0" in (STATIC / "vendor" / "README.md").read_text()


def test_the_page_loads_nothing_from_elsewhere():
    for f in [*STATIC.glob("*.html"), *STATIC.glob("*.js"), *STATIC.glob("*.css")]:
        text = f.read_text()
        assert "http://" not in text and "https://" not in text, f.name


@pytest.fixture(scope="module")
def server(tmp_path_factory, bundle_cache):
    """car 1 (active) and 2, chair 1: a registry to activate and roll back in."""
    root = ship(bundle_cache, tmp_path_factory.mktemp("page"))
    with serving(root) as s:
        body = zip_folder(relabel(bundle_cache("car", "2"), root / "car-2", "2"))
        r = httpx.post(f"{s['url']}/models/car/versions", files={"bundle": ("b.zip", body)}, headers=ADMIN, timeout=60)
        assert r.status_code == 201, r.text
        yield s


@pytest.fixture(scope="module")
def browser():
    need("Chromium (/usr/bin/chromium)", shutil.which("chromium") is not None)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=shutil.which("chromium"), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    context = browser.new_context(viewport=DESKTOP, accept_downloads=True, bypass_csp=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(server["url"] + "/")
    page.wait_for_function("document.getElementById('category').options.length > 0")
    yield page
    context.close()
    assert errors == []


def reconstruct_example(page, name: str = "Car", box: tuple[float, float, float, float] = (0.2, 0.3, 0.8, 0.85)):
    page.get_by_role("button", name=name, exact=True).click()
    page.wait_for_function("document.getElementById('status').textContent.startsWith('Photo ')")
    page.locator("#photo").scroll_into_view_if_needed()
    r = page.locator("#photo").bounding_box()
    page.mouse.move(r["x"] + r["width"] * box[0], r["y"] + r["height"] * box[1])
    page.mouse.down()
    page.mouse.move(r["x"] + r["width"] * box[2], r["y"] + r["height"] * box[3], steps=6)
    page.mouse.up()
    page.get_by_role("button", name="Reconstruct the mesh").click()
    page.wait_for_selector("#result:not([hidden])", timeout=60000)
    page.wait_for_function("document.getElementById('status').textContent.startsWith('Done')")


def canvas_pixels(page, selector: str) -> np.ndarray:
    url = page.eval_on_selector(selector, "c => c.toDataURL('image/png')")
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))


def drawn_share(pixels: np.ndarray) -> float:
    """The share of pixels other than the viewer's clear colour (#eef1f5)."""
    return float(np.mean(np.abs(pixels.astype(int) - (0xEE, 0xF1, 0xF5)).sum(axis=2) > 12))


def test_an_example_with_a_box_becomes_a_mesh_in_the_viewer(page, server):
    reconstruct_example(page)
    box_text = page.locator("#box-text").inner_text()
    assert box_text.startswith("Box: ")
    assert 0.02 < drawn_share(canvas_pixels(page, "#viewer")) < 0.9  # a mesh, not a blank canvas
    for stage in ("#stage-template", "#stage-ffd", "#stage-final"):
        assert drawn_share(canvas_pixels(page, stage)) > 0.02, stage
    captions = page.locator(".stages figcaption").all_inner_texts()
    assert captions == ["The cut-out", "Selected template", "After FFD", "Final"]
    assert page.eval_on_selector("#net-input", "i => i.complete && i.naturalWidth") == 220
    facts = page.locator("#facts").inner_text()
    assert "car 1" in facts and "Template" in facts and "Confidence" in facts and "Cut-out" in facts
    stages = page.locator("#timings tbody").inner_text()
    assert "encoder" in stages and "total" in stages
    # dragging turns it: the picture changes
    before = canvas_pixels(page, "#viewer")
    page.locator("#viewer").scroll_into_view_if_needed()
    r = page.locator("#viewer").bounding_box()
    page.mouse.move(r["x"] + r["width"] / 2, r["y"] + r["height"] / 2)
    page.mouse.down()
    page.mouse.move(r["x"] + r["width"] / 2 + 150, r["y"] + r["height"] / 2, steps=8)
    page.mouse.up()
    assert np.abs(canvas_pixels(page, "#viewer").astype(int) - before).sum() > 0
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "desktop.png"), full_page=True)


def test_the_downloads_are_the_meshes(page):
    reconstruct_example(page, "Chair", (0.1, 0.05, 0.9, 0.95))
    with page.expect_download() as d:
        page.get_by_role("button", name="Download GLB").click()
    assert Path(d.value.path()).read_bytes()[:4] == b"glTF" and d.value.suggested_filename == "chair.glb"
    with page.expect_download() as d:
        page.get_by_role("button", name="Download OBJ").click()
    assert b"\nf " in Path(d.value.path()).read_bytes()


def test_a_bad_file_shows_the_api_s_own_words(page, tmp_path):
    bad = tmp_path / "notes.png"
    bad.write_bytes(b"these are not the pixels you are looking for")
    page.set_input_files("#file", str(bad))
    page.get_by_role("button", name="Reconstruct the mesh").click()
    error = page.get_by_role("alert").first
    error.wait_for(state="visible", timeout=30000)
    assert error.inner_text().startswith("400 Bad Request: the bytes are not an image")
    assert page.locator("#go").is_enabled() and page.locator("#status").inner_text() == ""


def test_the_registry_view_activates_and_rolls_back(page, server):
    url = server["url"]
    page.get_by_role("button", name="Registry").click()
    page.get_by_role("button", name="Activate car 2").wait_for()
    page.get_by_role("button", name="Activate car 2").click()  # no token yet: the API says no
    alert = page.locator("#registry-error")
    alert.wait_for(state="visible")
    assert alert.inner_text().startswith("401 Unauthorized: ")
    page.get_by_label("Admin token").fill(TOKEN)
    page.get_by_role("button", name="Activate car 2").click()
    page.wait_for_function("document.getElementById('registry-status').textContent.endsWith('done.')")
    assert httpx.get(f"{url}/models/car").json()["active_version"] == "2"
    assert page.get_by_role("heading", name="car: 2").is_visible()
    page.get_by_role("button", name="Roll back car to 1").click()
    page.wait_for_function("document.getElementById('registry-status').textContent.endsWith('back: done.')")
    assert httpx.get(f"{url}/models/car").json()["active_version"] == "1"
    assert page.get_by_role("heading", name="car: 1").is_visible()
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "registry.png"), full_page=True)


def axe_violations(page) -> list[dict]:
    page.add_script_tag(path=str(AXE))
    return page.evaluate("""async () => {
        const r = await axe.run(document, {resultTypes: ['violations']});
        return r.violations.map(v => ({id: v.id, impact: v.impact, nodes: v.nodes.map(n => n.target.join(' '))}));
    }""")


def test_no_accessibility_violation_on_either_view(page):
    need("axe-core (make test runs npm ci in tests/page)", AXE.is_file())
    reconstruct_example(page)
    assert axe_violations(page) == []
    page.get_by_role("button", name="Registry").click()
    page.get_by_role("button", name="Activate car 2").wait_for()
    assert axe_violations(page) == []


def test_the_upload_and_buttons_work_from_the_keyboard(page):
    page.keyboard.press("Tab")  # the first control: the tabs, then the file picker and the examples
    seen = []
    for _ in range(8):
        seen.append(page.evaluate("document.activeElement.id || document.activeElement.textContent.trim()"))
        page.keyboard.press("Tab")
    assert "file" in seen and "Car" in seen
    page.get_by_role("button", name="Car", exact=True).focus()
    page.keyboard.press("Enter")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('Photo ')")
    page.locator("#go").focus()
    page.keyboard.press("Enter")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('Done')", timeout=60000)


def test_the_phone_layout(browser, server):
    context = browser.new_context(viewport=PHONE, device_scale_factor=2, is_mobile=True, has_touch=True,
                                  bypass_csp=True)
    page = context.new_page()
    page.goto(server["url"] + "/")
    page.wait_for_function("document.getElementById('category').options.length > 0")
    reconstruct_example(page, "Chair", (0.1, 0.05, 0.9, 0.95))
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= PHONE["width"], "the page scrolls sideways on a phone"
    assert drawn_share(canvas_pixels(page, "#viewer")) > 0.02
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "phone.png"), full_page=True)
    context.close()


def test_the_page_runs_under_its_own_content_security_policy(browser, server):
    """No bypass here: the page's scripts (the import map by its hash, the modules from this
    origin) run under the policy it is served with. Only locators (no script evaluated in the page)."""
    import re

    from playwright.sync_api import expect

    r = httpx.get(server["url"] + "/")
    policy = r.headers["content-security-policy"]
    assert "default-src 'self'" in policy and "'unsafe-inline'" not in policy and "'unsafe-eval'" not in policy
    context = browser.new_context(viewport=DESKTOP)
    page = context.new_page()
    blocked: list[str] = []
    page.on("console", lambda m: blocked.append(m.text) if "Content Security Policy" in m.text else None)
    page.goto(server["url"] + "/")
    expect(page.locator("#category option")).not_to_have_count(0)
    page.get_by_role("button", name="Chair", exact=True).click()
    expect(page.locator("#status")).to_have_text(re.compile("^Photo "))
    page.get_by_role("button", name="Reconstruct the mesh").click()
    expect(page.locator("#status")).to_have_text(re.compile("^Done in "), timeout=60000)
    assert blocked == []
    context.close()
