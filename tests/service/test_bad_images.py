"""Bad and odd images against a real server: each gets its documented status and problem+json (or a
mesh, where the image is valid) in bounded time, memory stays bounded, and the process stays up."""
from __future__ import annotations

import io
import struct
import time
import zlib

import httpx
import numpy as np
import pytest
from PIL import Image

from tests.service.helpers import relabel
from tests.service.servers import rss_mb, serving


def save(img: Image.Image, fmt: str, **kw) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format=fmt, **kw)
    return buf.getvalue()


def png_header_only(width: int, height: int) -> bytes:
    """A PNG whose IHDR claims width x height (8-bit grey) with one tiny IDAT: a decompression bomb."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


def scene(h: int = 192, w: int = 256) -> np.ndarray:
    a = np.full((h, w, 3), 255, np.uint8)
    a[h // 4:3 * h // 4, w // 4:3 * w // 4] = (120, 40, 40)
    return a


def animated(fmt: str) -> bytes:
    frames = [Image.fromarray(scene()), Image.fromarray(255 - scene())]
    return save(frames[0], fmt, save_all=True, append_images=frames[1:], duration=100, loop=0)


def cases() -> list[tuple[str, bytes, int, str | None]]:
    """(name, bytes, status, problem type or None for a mesh)."""
    png = save(Image.fromarray(scene()), "PNG")
    jpeg = save(Image.fromarray(scene()), "JPEG", quality=90)
    rgba = np.dstack([scene(), np.where(scene()[..., 0] < 200, 255, 0).astype(np.uint8)])
    grey16 = (np.linspace(0, 65535, 192 * 256).reshape(192, 256)).astype(np.uint16)
    return [
        ("empty body", b"", 400, "undecodable-image"),
        ("truncated PNG", png[: len(png) // 2], 400, "undecodable-image"),
        ("truncated JPEG", jpeg[: len(jpeg) // 2], 400, "undecodable-image"),
        ("a text file named .png", b"this is not an image\n" * 20, 400, "undecodable-image"),
        ("PNG header of 100,000 x 100,000", png_header_only(100_000, 100_000), 413, "image-too-large"),
        ("1 x 1", save(Image.new("RGB", (1, 1), (10, 10, 10)), "PNG"), 200, None),
        ("10,000 x 10", save(Image.fromarray(np.full((10, 10_000, 3), 90, np.uint8)), "PNG"), 200, None),
        ("16-bit grey PNG", save(Image.fromarray(grey16), "PNG"), 200, None),
        ("palette PNG", save(Image.fromarray(scene()).convert("P", palette=Image.Palette.ADAPTIVE), "PNG"), 200, None),
        ("CMYK JPEG", save(Image.fromarray(scene()).convert("CMYK"), "JPEG"), 200, None),
        ("animated GIF", animated("GIF"), 415, "unsupported-media-type"),
        ("animated WebP", animated("WEBP"), 200, None),
        ("RGBA with an alpha channel", save(Image.fromarray(rgba, "RGBA"), "PNG"), 200, None),
        ("all white", save(Image.new("RGB", (256, 192), (255, 255, 255)), "PNG"), 200, None),
        ("all black", save(Image.new("RGB", (256, 192), (0, 0, 0)), "PNG"), 200, None),
    ]


@pytest.fixture(scope="module")
def server(tmp_path_factory, bundle_cache):
    root = tmp_path_factory.mktemp("bad-images")
    relabel(bundle_cache("car", "1"), root / "models" / "car" / "1", "1")
    with serving(root, max_image_pixels="40000000") as s:
        yield s


@pytest.mark.slow
def test_every_bad_or_odd_image_gets_its_answer_and_the_server_stays_up(server):
    url = server["url"]
    before = rss_mb(server["pid"])
    seen = []
    with httpx.Client(timeout=30) as c:
        for name, data, status, kind in cases():
            t0 = time.monotonic()
            r = c.post(f"{url}/reconstruct", files={"image": ("x.png", data, "image/png")},
                       data={"category": "car", "format": "json"})
            seconds = time.monotonic() - t0
            seen.append((name, r.status_code, round(seconds, 2)))
            assert r.status_code == status, (name, r.status_code, r.text[:300])
            if kind is None:
                assert r.json()["mesh"]["faces"], name
                if name.startswith("RGBA"):
                    assert r.json()["cutout"]["method"] == "alpha"
            else:
                assert r.headers["content-type"].startswith("application/problem+json"), name
                assert r.json()["type"].endswith(kind) and r.json()["detail"], name
            assert seconds < 10, (name, seconds)  # bounded; the figures are in the closing note
        assert c.get(f"{url}/healthz").status_code == 200
    assert server["process"].poll() is None
    grown = rss_mb(server["pid"]) - before
    print("\n".join(f"{n}: {code} in {t} s" for n, code, t in seen), f"\nRSS grew {grown:.0f} MB")
    assert grown < 400, seen
