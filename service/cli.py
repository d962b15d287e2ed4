"""The service's sub-commands of ``image2mesh`` (DESIGN section 5): serve, reconstruct, push, openapi.

``training/cli/__init__.py`` registers them with ``add_commands(subparsers)``; each imports what it runs
when it runs. Settings come from the environment (``IMAGE2MESH_*``, see ``service.settings``).
"""
from __future__ import annotations

import argparse
import getpass
import io
import logging
import socket
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from service.errors import Image2MeshError, NoActiveModel

log = logging.getLogger("image2mesh")


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from service.app import create_app, open_registry
    from service.observability import configure_logging
    from service.settings import Settings

    base = Settings()
    settings = base.model_copy(update={k: v for k, v in (("host", args.host), ("port", args.port),
                                                         ("workers", args.workers)) if v is not None})
    configure_logging(settings.log_level, settings.log_json)
    common: dict[str, Any] = {"host": settings.host, "port": settings.port, "log_config": None,
                              "access_log": False, "proxy_headers": True}
    if settings.workers == 1:
        uvicorn.run(create_app(settings), **common)
        return 0
    # several workers: migrate and seed once here, then each worker loads what is active
    _, engine = open_registry(settings, load=False)
    engine.dispose()
    uvicorn.run("service.app:create_app_from_env", factory=True, workers=settings.workers, **common)
    return 0


def find_bundle(category: str) -> Path:
    """The bundle ``image2mesh reconstruct`` uses: the registry's active version where there is a
    registry, else the newest shipped bundle of ``models/``."""
    from service.app import open_registry
    from service.bundle import newest_shipped
    from service.settings import Settings

    settings = Settings()
    if settings.database_url or (settings.data_dir / "registry.db").exists():
        registry, engine = open_registry(settings, seed=False, load=False)
        try:
            path = registry.active_path(category)
        finally:
            engine.dispose()
        if path is not None:
            return path
    shipped = newest_shipped(settings.models_dir, category)
    if shipped is None:
        raise NoActiveModel(category, f"has no active version in the registry and no bundle in {settings.models_dir}")
    return shipped


def cmd_reconstruct(args: argparse.Namespace) -> int:
    from service.imaging.background import BackgroundParams
    from service.imaging.hints import parse_box
    from service.inference.model import load_model
    from service.inference.pipeline import ImageLimits, export_result, reconstruct_image
    from service.inference.sessions import SessionConfig
    from service.settings import Settings

    settings = Settings()
    bundle = args.bundle or find_bundle(args.category)
    model = load_model(bundle, SessionConfig(cuda=settings.onnx_cuda, intra_op_threads=0, inter_op_threads=0))
    if model.category != args.category:
        raise Image2MeshError(f"{bundle} is a {model.category} bundle, not {args.category}")
    image: Path = args.image
    try:
        data = image.read_bytes()
    except OSError as e:
        raise Image2MeshError(f"{image}: {e.strerror}") from None
    try:
        mask = None if args.mask is None else args.mask.read_bytes()
    except OSError as e:
        raise Image2MeshError(f"{args.mask}: {e.strerror}") from None
    params = BackgroundParams(white_level=settings.white_level, white_border_fraction=settings.white_border_fraction,
                              iterations=settings.grabcut_iterations, work_side=settings.grabcut_side)
    box = None if args.box is None else parse_box(args.box)
    result = reconstruct_image(model, data, background=args.background, params=params, box=box, mask=mask,
                               limits=ImageLimits(settings.max_image_bytes, settings.max_image_pixels))
    out = export_result(result, args.format, stages=args.stages)
    target: Path = args.out or Path(f"{image.stem}.{args.format}")
    target.write_bytes(out.body)
    p = result.prediction
    print(f"{target}: {model.category}/{model.version}, template {p.node} ({model.graph.nodes[p.node].name}, "
          f"p = {p.confidence:.2f}), background {result.background}, {sum(result.timings_ms.values()):.1f} ms")
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return 0


def _archive(bundle: Path) -> tuple[str, bytes, str]:
    """(category, archive bytes, file name) of a bundle folder or archive file."""
    from service.bundle import read_manifest
    from service.registry.store import unpack_archive

    if bundle.is_dir():
        manifest = read_manifest(bundle)
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(bundle.iterdir()):
                if f.is_file():
                    z.write(f, f.name)
        return manifest.category, buf.getvalue(), f"{manifest.category}-{manifest.version}.zip"
    try:
        data = bundle.read_bytes()
    except OSError as e:
        raise Image2MeshError(f"{bundle}: {e.strerror}") from None
    with tempfile.TemporaryDirectory() as tmp:
        root = unpack_archive(io.BytesIO(data), Path(tmp), max_unpacked_bytes=1 << 40)
        manifest = read_manifest(root)
    return manifest.category, data, bundle.name


def cmd_push(args: argparse.Namespace) -> int:
    import httpx

    from service.settings import Settings

    token = args.token or (t.get_secret_value() if (t := Settings().admin_token) else None)
    if not token:
        raise Image2MeshError("no admin token: pass --token or set IMAGE2MESH_ADMIN_TOKEN")
    category, body, name = _archive(args.bundle)
    url = f"{args.url.rstrip('/')}/models/{category}/versions"
    headers = {"Authorization": f"Bearer {token}", "X-Actor": f"{getpass.getuser()}@{socket.gethostname()}"}
    mime = "application/zip" if name.endswith(".zip") else "application/gzip"
    print(f"pushing {args.bundle} ({len(body) / 2**20:.1f} MiB) to {url}", file=sys.stderr)
    try:
        r = httpx.post(url, files={"bundle": (name, body, mime)}, data={"activate": str(args.activate).lower()},
                       headers=headers, timeout=args.timeout)
    except httpx.HTTPError as e:
        raise Image2MeshError(f"{url}: {e}") from None
    if r.status_code != 201:
        try:
            problem = r.json()
            detail = problem.get("detail", r.text)
            errors = problem.get("errors") or []
        except ValueError:
            detail, errors = r.text[:500], []
        print(f"image2mesh push: {r.status_code}: {detail}", file=sys.stderr)
        for finding in errors:
            print(f"  - {finding}", file=sys.stderr)
        return 2
    v = r.json()
    print(f"{v['category']}/{v['version']} stored ({v['status']})")
    return 0


def cmd_openapi(args: argparse.Namespace) -> int:
    from service.api.openapi import openapi_yaml

    text = openapi_yaml()
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


def add_commands(sub: Any) -> None:
    """Register serve, reconstruct, push and openapi on the ``add_subparsers()`` object ``sub``."""
    s = sub.add_parser("serve", help="run the HTTP service (registers the bundles of models/ it does not hold yet)")
    s.add_argument("--host", default=None, help="default IMAGE2MESH_HOST or 127.0.0.1")
    s.add_argument("--port", type=int, default=None, help="default IMAGE2MESH_PORT or 8000")
    s.add_argument("--workers", type=int, default=None, help="processes (default IMAGE2MESH_WORKERS or 1)")
    s.set_defaults(func=cmd_serve)

    r = sub.add_parser("reconstruct", help="reconstruct a mesh from one image, offline (the service's code path)")
    r.add_argument("image", type=Path)
    r.add_argument("--category", required=True)
    r.add_argument("-o", "--out", type=Path, default=None, help="default ./<image name>.<format>")
    r.add_argument("--format", choices=["glb", "obj", "json"], default="glb")
    r.add_argument("--background", choices=["auto", "grabcut", "none"], default="auto")
    r.add_argument("--stages", action="store_true", help="json: also the template and after-FFD meshes")
    r.add_argument("--box", default=None, metavar="X0,Y0,X1,Y1",
                   help="where the object is, in pixels of the image as displayed (GrabCut starts from it)")
    r.add_argument("--mask", type=Path, default=None,
                   help="an image of the image's size, non-zero = object (replaces background removal)")
    r.add_argument("--bundle", type=Path, default=None,
                   help="a bundle folder (default: the registry's active version, else the newest in models/)")
    r.set_defaults(func=cmd_reconstruct)

    p = sub.add_parser("push", help="push a bundle (folder, zip or tar.gz) to a running service")
    p.add_argument("bundle", type=Path)
    p.add_argument("--url", required=True, help="e.g. http://127.0.0.1:8000")
    p.add_argument("--token", default=None, help="admin token (default IMAGE2MESH_ADMIN_TOKEN)")
    p.add_argument("--activate", action="store_true", help="also make it the active version")
    p.add_argument("--timeout", type=float, default=600.0, help="seconds (default 600)")
    p.set_defaults(func=cmd_push)

    o = sub.add_parser("openapi", help="print the service's OpenAPI document as YAML (openapi.yaml)")
    o.add_argument("-o", "--out", type=Path, default=None)
    o.set_defaults(func=cmd_openapi)
