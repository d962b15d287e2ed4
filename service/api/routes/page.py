"""The page at ``/``: static files of the package (``service/api/static/``), a client of the API
itself. Nothing is fetched from elsewhere: three.js is vendored (``static/vendor/README.md``). The
page's answers carry a Content-Security-Policy that allows only this origin, and the one inline
script (the import map) by its hash."""
from __future__ import annotations

import base64
import hashlib
import re
from functools import cache
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

STATIC = Path(__file__).resolve().parents[1] / "static"
router = APIRouter(include_in_schema=False)


@cache
def _page() -> tuple[str, str]:
    """index.html and its Content-Security-Policy (the import map's sha256 in script-src)."""
    html = (STATIC / "index.html").read_text(encoding="utf-8")
    scripts = re.findall(r"<script type=\"importmap\">(.*?)</script>", html, flags=re.S)
    hashes = " ".join(f"'sha256-{base64.b64encode(hashlib.sha256(s.encode()).digest()).decode()}'" for s in scripts)
    policy = (f"default-src 'self'; script-src 'self' {hashes}; img-src 'self' data: blob:; "
              "style-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'")
    return html, policy


@router.get("/", response_class=HTMLResponse)
def page() -> HTMLResponse:
    html, policy = _page()
    return HTMLResponse(html, headers={"Content-Security-Policy": policy, "Cache-Control": "no-cache"})


def static_files() -> StaticFiles:
    return StaticFiles(directory=STATIC)
