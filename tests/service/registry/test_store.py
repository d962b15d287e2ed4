import io
import tarfile
import zipfile

import pytest

from service.errors import InvalidBundle, UnsupportedMediaType, VersionConflict
from service.registry.store import BundleStore, unpack_archive
from tests.service.helpers import tgz_folder, zip_folder

LIMIT = 1 << 30


def unpack(body: bytes, dest, limit: int = LIMIT):
    dest.mkdir(exist_ok=True)
    return unpack_archive(io.BytesIO(body), dest, max_unpacked_bytes=limit)


@pytest.mark.parametrize("pack", [zip_folder, tgz_folder])
@pytest.mark.parametrize("under", [None, "car-1"])
def test_zip_and_tgz_at_the_root_or_under_one_folder(tmp_path, bundle_cache, pack, under):
    src = bundle_cache("car", "1")
    root = unpack(pack(src, under), tmp_path / "out")
    assert sorted(p.name for p in root.iterdir()) == sorted(p.name for p in src.iterdir())
    assert (root / "graph.npz").read_bytes() == (src / "graph.npz").read_bytes()


def zip_of(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return buf.getvalue()


@pytest.mark.parametrize("name", ["../evil.txt", "/etc/evil.txt", "a/../../evil.txt", "C:/evil.txt"])
def test_members_outside_the_bundle_are_refused(tmp_path, name):
    with pytest.raises(InvalidBundle, match="outside"):
        unpack(zip_of({"manifest.json": b"{}", name: b"x"}), tmp_path / "out")
    assert not (tmp_path / "evil.txt").exists()


def test_links_in_a_tar_are_refused(tmp_path):
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as t:
        info = tarfile.TarInfo("manifest.json")
        info.type, info.linkname = tarfile.SYMTYPE, "/etc/passwd"
        t.addfile(info)
    with pytest.raises(InvalidBundle, match="not a regular file"):
        unpack(buf.getvalue(), tmp_path / "out")


def test_unpacked_size_is_limited(tmp_path):
    with pytest.raises(InvalidBundle, match="more than the limit"):
        unpack(zip_of({"manifest.json": b"{}", "big.bin": b"\0" * 5000}), tmp_path / "out", limit=4000)


def test_not_an_archive_and_no_manifest(tmp_path):
    with pytest.raises(UnsupportedMediaType):
        unpack(b"just some text", tmp_path / "a")
    with pytest.raises(InvalidBundle, match="no manifest.json"):
        unpack(zip_of({"x/manifest.json": b"{}", "y/manifest.json": b"{}"}), tmp_path / "b")
    with pytest.raises(InvalidBundle, match="zip"):
        unpack(b"PK\x03\x04 broken", tmp_path / "c")


def test_install_is_one_rename_and_refuses_an_existing_version(tmp_path):
    store = BundleStore(tmp_path / "store")
    with store.staging() as staging:
        (staging / "b").mkdir()
        (staging / "b" / "f").write_text("1")
        dest = store.install(staging / "b", "car", "1")
        assert (dest / "f").read_text() == "1"
        (staging / "c").mkdir()
        with pytest.raises(VersionConflict):
            store.install(staging / "c", "car", "1")
    assert not any((tmp_path / "store" / ".staging").iterdir())
    trashed = store.trash("car", "1")
    assert trashed is not None and not dest.exists()
    store.restore(trashed, "car", "1")
    assert (dest / "f").read_text() == "1"
