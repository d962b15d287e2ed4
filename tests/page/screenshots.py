"""The README's screenshots of the page (docs/page-desktop.png, docs/page-phone.png), against a
running service with the shipped models (``make run``), as a person would use it: the car example,
a box drawn around it, the mesh made; the same at phone size with the chair.

    .venv/bin/python tests/page/screenshots.py [http://127.0.0.1:8000] [docs]
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from tests.service.test_page import CHROMIUM_ARGS, DESKTOP, PHONE, reconstruct_example  # noqa: E402


def main() -> None:
    url = sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8000"
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "docs"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=CHROMIUM_ARGS)
        for name, viewport, example, box, scale in (("desktop", DESKTOP, "Car", (0.2, 0.3, 0.8, 0.85), 1),
                                                    ("phone", PHONE, "Chair", (0.25, 0.05, 0.78, 0.97), 1)):
            context = browser.new_context(viewport=viewport, device_scale_factor=scale, bypass_csp=True)
            page = context.new_page()
            page.goto(url + "/")
            page.wait_for_function("document.getElementById('category').options.length > 0")
            reconstruct_example(page, example, box)
            page.wait_for_timeout(500)
            path = out / f"page-{name}.png"
            page.screenshot(path=str(path), full_page=True)
            print(f"wrote {path}")
            context.close()
        browser.close()


if __name__ == "__main__":
    main()
