"""Files that every stage of training writes the same way: JSON written atomically (a temporary
file in the same folder, then a rename), and paths as runs, bundles and reports record them."""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def write_json(path: Path | str, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` through a temporary file, then rename; a reader
    sees the old file or the new one, never half of one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(json.dumps(obj, indent=2) + "\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def portable_path(path: Path | str) -> str:
    """``path`` relative to the working directory when it lies below it (what a run, a bundle and
    a report record: no machine's folder names in files that get committed), else absolute."""
    resolved = Path(path).resolve()
    try:
        return str(resolved.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(resolved)


@contextmanager
def new_version(bundle: Path | str, out_root: Path | str, version: str) -> Iterator[tuple[Path, dict[str, Any]]]:
    """A new version of the bundle folder ``bundle`` at ``out_root/<category>/<version>``: yields a
    staging folder beside the target, holding copies of the bundle's files, and its manifest as a
    dict for the caller to change and write there; the folder is renamed into place when the block
    ends, and removed if the block raises. Refuses a version label that is not one, and a target
    that exists (a version never changes)."""
    from service.bundle import is_label, read_manifest

    bundle = Path(bundle)
    read_manifest(bundle)  # a valid bundle, or a clear error naming it
    manifest = json.loads((bundle / "manifest.json").read_text())
    if not is_label(version):
        raise ValueError(f"{version!r} is not a version label ([A-Za-z0-9._-], 1-64 characters)")
    target = Path(out_root) / manifest["category"] / version
    if target.exists():
        raise FileExistsError(f"{target} already exists; a version never changes (choose another --version)")
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{version}-", dir=target.parent))
    try:
        for name in manifest["files"]:
            shutil.copyfile(bundle / name, staging / name)
        yield staging, manifest
        staging.rename(target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
