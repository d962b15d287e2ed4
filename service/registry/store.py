"""The bundle store on disk, ``<root>/<category>/<version>/``, and the unpacking of pushed archives.

A push is unpacked into a staging folder under the same root (``<root>/.staging/``), so moving it
into place is one ``rename``; a deletion renames the folder into ``<root>/.trash/`` first, so it
can be put back if the database change fails. Stored folders are never written again.

Archives: zip, or tar (gzip-compressed or not), with the bundle's files at the root or under one
folder. Only regular files and folders are unpacked; absolute names, ``..``, links and devices
are refused, and so is an archive unpacking to more than ``max_unpacked_bytes``.
"""
from __future__ import annotations

import errno
import os
import shutil
import tarfile
import time
import uuid
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from typing import IO

from service.bundle import MANIFEST
from service.errors import InsufficientStorage, InvalidBundle, UnsupportedMediaType, VersionConflict

_IGNORED = {"__MACOSX", ".DS_Store"}


class BundleStore:
    """Stored bundle folders under ``root``."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root).resolve()

    def path(self, category: str, version: str) -> Path:
        return self.root / category / version

    @contextmanager
    def staging(self) -> Iterator[Path]:
        """A fresh empty folder on the store's file system, removed (with what is left in it) at exit."""
        folder = self.root / ".staging" / uuid.uuid4().hex
        folder.mkdir(parents=True)
        try:
            yield folder
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    def install(self, source: Path, category: str, version: str) -> Path:
        """Move ``source`` into place as ``category/version`` (one rename); 409 if it is there."""
        dest = self.path(category, version)
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.exists():
            raise VersionConflict(category, version, "the version is already stored")
        try:
            os.rename(source, dest)
        except OSError as e:  # a concurrent push of the same version won the race
            raise VersionConflict(category, version, f"the version is already stored ({e.strerror})") from None
        return dest

    def remove(self, category: str, version: str) -> None:
        shutil.rmtree(self.path(category, version), ignore_errors=True)

    def trash(self, category: str, version: str) -> Path | None:
        """Move ``category/version`` out of the way; returns where to, or None if it is not there.
        The name keeps both (``<category>~<version>~<id>``), so that ``recover`` can put it back."""
        src = self.path(category, version)
        if not src.exists():
            return None
        dest = self.root / ".trash" / f"{category}~{version}~{uuid.uuid4().hex}"
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.rename(src, dest)
        return dest

    def restore(self, trashed: Path, category: str, version: str) -> None:
        os.rename(trashed, self.path(category, version))


    def recover(self, stored: set[tuple[str, str]], *, older_than: float) -> list[str]:
        """Undo what a killed process left, for entries older than ``older_than`` seconds (younger
        ones may belong to a push in progress on another replica sharing the store):

        - ``.staging/*``: an unpack or check that never finished: removed;
        - ``.trash/<category>~<version>~*``: a delete whose registry commit never happened (the
          version is still in ``stored`` and has no folder): moved back; otherwise removed;
        - ``<category>/<version>`` not in ``stored``: installed by a push whose commit never
          happened: removed.

        ``stored`` holds the registry's (category, version) pairs. Returns what was done, a line each."""
        done: list[str] = []
        now = time.time()

        def stale(path: Path) -> bool:
            try:
                return now - path.stat().st_mtime >= older_than
            except FileNotFoundError:
                return False

        for entry in sorted((self.root / ".staging").glob("*")):
            if stale(entry):
                shutil.rmtree(entry, ignore_errors=True)
                done.append(f"removed unfinished staging {entry.name}")
        for entry in sorted((self.root / ".trash").glob("*")):
            if not stale(entry):
                continue
            category, _, rest = entry.name.partition("~")
            version = rest.rpartition("~")[0]
            if (category, version) in stored and not self.path(category, version).exists():
                self.path(category, version).parent.mkdir(parents=True, exist_ok=True)
                os.rename(entry, self.path(category, version))
                done.append(f"restored {category}/{version}: its delete was never committed")
            else:
                shutil.rmtree(entry, ignore_errors=True)
                done.append(f"removed deleted {entry.name}")
        for folder in sorted(p for p in self.root.glob("*/*") if not p.parts[-2].startswith(".")):
            if folder.is_dir() and (folder.parent.name, folder.name) not in stored and stale(folder):
                shutil.rmtree(folder, ignore_errors=True)
                done.append(f"removed {folder.parent.name}/{folder.name}: its push was never committed")
        return done


def _safe_member(name: str) -> PurePosixPath:
    p = PurePosixPath(name.replace("\\", "/"))
    if p.is_absolute() or ".." in p.parts or (p.parts and ":" in p.parts[0]):
        raise InvalidBundle([f"the archive member {name!r} points outside the bundle"])
    return p


def _out_of_space(e: OSError) -> InsufficientStorage | None:
    if e.errno in (errno.ENOSPC, errno.EDQUOT):
        return InsufficientStorage(f"the bundle store is out of disk space ({e.strerror}); nothing was stored")
    return None


def copy_file(src: str, dest: str) -> str:
    """``shutil.copy2`` for ``copytree``, with a full disk as ``InsufficientStorage``."""
    try:
        return shutil.copy2(src, dest)
    except OSError as e:
        full = _out_of_space(e)
        if full is not None:
            raise full from None
        raise


def _copy_limited(src: IO[bytes], dest: Path, budget: list[int]) -> None:
    try:
        with open(dest, "wb") as out:
            while block := src.read(2**20):
                budget[0] -= len(block)
                if budget[0] < 0:
                    raise InvalidBundle(["the archive unpacks to more than the limit of unpacked bytes"])
                out.write(block)
    except OSError as e:
        full = _out_of_space(e)
        if full is not None:
            raise full from None
        raise


def _unzip(archive: IO[bytes], dest: Path, budget: list[int]) -> None:
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as e:
        raise InvalidBundle([f"not a readable zip archive ({e})"]) from None
    with zf:
        declared = sum(i.file_size for i in zf.infolist())
        if declared > budget[0]:  # a zip bomb says what it is in its directory; the copy checks liars
            raise InvalidBundle([f"the archive unpacks to {declared} bytes, more than the limit of unpacked bytes"])
        for info in zf.infolist():
            rel = _safe_member(info.filename)
            if (info.external_attr >> 16) & 0o170000 == 0o120000:
                raise InvalidBundle([f"the archive member {info.filename!r} is a symbolic link"])
            target = dest.joinpath(*rel.parts)
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                with zf.open(info) as src:
                    _copy_limited(src, target, budget)
            except (zipfile.BadZipFile, OSError, EOFError) as e:
                raise InvalidBundle([f"the archive member {info.filename!r} is damaged ({e})"]) from None


def _untar(archive: IO[bytes], dest: Path, budget: list[int]) -> None:
    try:
        tf = tarfile.open(fileobj=archive, mode="r:*")
    except (tarfile.TarError, OSError, EOFError) as e:
        raise InvalidBundle([f"not a readable tar archive ({e})"]) from None
    with tf:
        try:
            for member in tf:
                rel = _safe_member(member.name)
                target = dest.joinpath(*rel.parts)
                if member.isdir():
                    target.mkdir(parents=True, exist_ok=True)
                elif member.isfile():
                    if member.size > budget[0]:
                        raise InvalidBundle([f"the archive member {member.name!r} unpacks to {member.size} bytes, "
                                             "more than the limit of unpacked bytes"])
                    target.parent.mkdir(parents=True, exist_ok=True)
                    src = tf.extractfile(member)
                    if src is not None:
                        _copy_limited(src, target, budget)
                else:
                    raise InvalidBundle([f"the archive member {member.name!r} is not a regular file or folder"])
        except (tarfile.TarError, OSError, EOFError) as e:
            raise InvalidBundle([f"the tar archive is damaged ({e})"]) from None


def archive_kind(head: bytes) -> str | None:
    """``zip``, ``tar`` or None from the first 512 bytes of a file."""
    if head.startswith(b"PK\x03\x04") or head.startswith(b"PK\x05\x06"):
        return "zip"
    if head.startswith(b"\x1f\x8b") or head[257:262] == b"ustar" or head.startswith((b"BZh", b"\xfd7zXZ")):
        return "tar"
    return None


def unpack_archive(archive: IO[bytes], dest: Path, *, max_unpacked_bytes: int) -> Path:
    """Unpack ``archive`` (a seekable binary file) into ``dest``; returns the bundle's folder in it."""
    head = archive.read(512)
    archive.seek(0)
    kind = archive_kind(head)
    if kind is None:
        raise UnsupportedMediaType("the bundle is not a zip or tar.gz archive")
    budget = [max_unpacked_bytes]
    (_unzip if kind == "zip" else _untar)(archive, dest, budget)
    for junk in _IGNORED:
        shutil.rmtree(dest / junk, ignore_errors=True)
        (dest / junk).unlink(missing_ok=True)
    if (dest / MANIFEST).is_file():
        return dest
    entries = [p for p in dest.iterdir() if p.name not in _IGNORED]
    if len(entries) == 1 and entries[0].is_dir() and (entries[0] / MANIFEST).is_file():
        for junk in _IGNORED:
            (entries[0] / junk).unlink(missing_ok=True)
        return entries[0]
    raise InvalidBundle([f"the archive holds no {MANIFEST} at its root or under one folder"])
