"""Hostile bundles pushed through the API: each refused with a clear reason, nothing written outside
the store, nothing half-registered, the push's temporary files removed."""
from __future__ import annotations

import io
import json
import tarfile
import zipfile
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import helper

from tests.service.helpers import ADMIN, push, rehash, relabel, zip_folder


def zip_entries(entries: dict[str, bytes], links: dict[str, str] | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
        for name, target in (links or {}).items():
            info = zipfile.ZipInfo(name)
            info.external_attr = (0o120777 << 16)
            z.writestr(info, target)
    return buf.getvalue()


def tar_with(folder: Path, member: tarfile.TarInfo) -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as t:
        for f in sorted(folder.iterdir()):
            t.add(f, f.name)
        t.addfile(member)
    return buf.getvalue()


def zip_bomb(gigabytes: int) -> bytes:
    """A zip of a few MB whose one member unpacks to ``gigabytes`` GB of zeros, beside a manifest."""
    buf = io.BytesIO()
    block = b"\0" * (1 << 24)
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        z.writestr("manifest.json", b"{}")
        with z.open("weights.bin", "w", force_zip64=True) as f:
            for _ in range(gigabytes * 64):
                f.write(block)
    return buf.getvalue()


def with_external_data(folder: Path) -> None:
    model = onnx.load(str(folder / "classifier.onnx"))
    t = model.graph.initializer[0]
    t.ClearField("raw_data")
    t.data_location = onnx.TensorProto.EXTERNAL
    entry = t.external_data.add()
    entry.key, entry.value = "location", "../../../../etc/passwd"
    onnx.save(model, str(folder / "classifier.onnx"))


def with_custom_op(folder: Path) -> None:
    model = onnx.load(str(folder / "regressor.onnx"))
    out = model.graph.output[0].name
    last = model.graph.node[-1]
    last.output[0] = "pre"
    model.graph.node.append(helper.make_node("Evil", ["pre"], [out], domain="com.example.evil"))
    model.opset_import.append(helper.make_opsetid("com.example.evil", 1))
    onnx.save(model, str(folder / "regressor.onnx"))


def with_pickled_graph(folder: Path) -> None:
    with np.load(folder / "graph.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["names"] = np.array([{"a": 1}] * len(arrays["names"]), dtype=object)
    np.savez(folder / "graph.npz", **arrays)


def edit_manifest(folder: Path, change) -> None:
    m = json.loads((folder / "manifest.json").read_text())
    change(m)
    (folder / "manifest.json").write_text(json.dumps(m))


def cases(v2: Path, tmp: Path) -> list[tuple[str, bytes, int, str]]:
    """(name, archive, status, a word the reason must contain)."""
    def variant(name: str, change, hashed: bool = True) -> bytes:
        folder = relabel(v2, tmp / name, "2")
        change(folder)
        if hashed:
            rehash(folder)
        return zip_folder(folder)

    def tar_member(kind: bytes, linkname: str = "") -> tarfile.TarInfo:
        info = tarfile.TarInfo("extra")
        info.type, info.linkname = kind, linkname
        return info

    manifest = (v2 / "manifest.json").read_bytes()
    return [
        ("zip with ../", zip_entries({"manifest.json": manifest, "../../evil.txt": b"x"}), 422, "outside"),
        ("zip with an absolute path", zip_entries({"manifest.json": manifest, "/tmp/evil.txt": b"x"}), 422,
         "outside"),
        ("zip with a symlink", zip_entries({"manifest.json": manifest}, {"graph.npz": "/etc/passwd"}), 422,
         "symbolic link"),
        ("tar with a symlink", tar_with(v2, tar_member(tarfile.SYMTYPE, "/etc/passwd")), 422, "not a regular file"),
        ("tar with a hard link", tar_with(v2, tar_member(tarfile.LNKTYPE, "manifest.json")), 422,
         "not a regular file"),
        ("tar with a device file", tar_with(v2, tar_member(tarfile.CHRTYPE)), 422, "not a regular file"),
        ("zip bomb of 10 GB", zip_bomb(10), 422, "limit of unpacked bytes"),
        ("ONNX with external data", variant("external", with_external_data), 422, "external data"),
        ("ONNX with a custom-op domain", variant("custom", with_custom_op), 422, "operator domains"),
        ("graph.npz that needs pickle", variant("pickle", with_pickled_graph), 422, "pickle"),
        ("manifest K unlike the ONNX shapes", variant("k", lambda f: edit_manifest(
            f, lambda m: m["graph"].update(nodes=m["graph"]["nodes"] + 1))), 422, "want"),
        ("wrong sha256", variant("sha", lambda f: edit_manifest(
            f, lambda m: m["files"].update({"graph.npz": "0" * 64})), hashed=False), 422, "sha256"),
        ("huge manifest", variant("huge", lambda f: edit_manifest(f, lambda m: m.update(pad="x" * (2 << 20))),
                                  hashed=False), 422, "limit"),
    ]


@pytest.fixture
def v2(tmp_path, bundle_cache):
    return relabel(bundle_cache("car", "2"), tmp_path / "v2", "2")


@pytest.mark.slow
def test_hostile_bundles_are_refused_and_leave_nothing(client, v2, tmp_path):
    absolute_before = Path("/tmp/evil.txt").exists()
    store = client.app.state.settings.bundles_dir
    before_files = sorted(p.relative_to(store) for p in store.rglob("*") if ".staging" not in p.parts)
    outside = sorted(tmp_path.parent.rglob("evil*"))
    for name, body, status, word in cases(v2, tmp_path):
        r = push(client, "car", body)
        assert r.status_code == status, (name, r.status_code, r.text[:500])
        assert r.headers["content-type"].startswith("application/problem+json"), name
        reasons = " ".join(r.json().get("errors", [])) + " " + r.json()["detail"]
        assert word in reasons, (name, reasons[:500])
        assert [v["version"] for v in client.get("/models/car/versions").json()["versions"]] == ["1"], name
        assert not any((store / ".staging").iterdir()), name
    after_files = sorted(p.relative_to(store) for p in store.rglob("*") if ".staging" not in p.parts)
    assert after_files == before_files
    assert sorted(tmp_path.parent.rglob("evil*")) == outside
    assert Path("/tmp/evil.txt").exists() == absolute_before
    events = client.get("/models/car/audit", headers=ADMIN).json()["events"]
    assert [e["action"] for e in events] == ["activate", "push"]  # only the seeding's
