"""Faults: a process SIGKILLed in the middle of a push, an activation and a delete, then started
again; and a full disk during a push. The registry is the truth: after the restart it opens, the
active versions are the last committed ones, and no orphan file or row is left."""
from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
import zipfile
from contextlib import contextmanager
from pathlib import Path

import pytest

from service.app import open_registry
from tests.service.helpers import ADMIN, make_settings, push, relabel, zip_folder
from tests.service.servers import ROOT

pytestmark = pytest.mark.usefixtures("on_each_database")


PRELUDE = """
import os, signal, sys
from pathlib import Path
from service.app import open_registry
from service.settings import Settings

def die(*_a, **_k):
    os.kill(os.getpid(), signal.SIGKILL)

def then_die(owner, name):
    # owner.name does its work, then the process is SIGKILLed before anything else happens
    real = getattr(owner, name)
    def wrapped(*a, **k):
        real(*a, **k)
        die()
    setattr(owner, name, wrapped)

settings = Settings(data_dir=Path(sys.argv[1]), models_dir=Path(sys.argv[2]), admin_token="t",
                    registry_sync_seconds=0, log_json=False)
registry, _ = open_registry(settings, load=False)
"""


def killed(data_dir: Path, models_dir: Path, code: str) -> None:
    """Run ``code`` after ``PRELUDE`` in a child process; it must end by SIGKILL."""
    script = PRELUDE + textwrap.dedent(code)
    r = subprocess.run([sys.executable, "-c", script, str(data_dir), str(models_dir)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stdout + r.stderr


@contextmanager
def reopened(settings):
    """The registry as a fresh start opens it (recovery included), its engine closed at the end."""
    registry, engine = open_registry(settings, load=False)
    try:
        yield registry
    finally:
        engine.dispose()


@pytest.fixture
def setup(tmp_path, models_dir, bundle_cache):
    """A registry seeded with the fixture models (car active at 1), and a car bundle 2 as a zip."""
    settings = make_settings(tmp_path, models_dir, recover_after_seconds=0)
    with reopened(settings):
        pass
    archive = tmp_path / "v2.zip"
    archive.write_bytes(zip_folder(relabel(bundle_cache("car", "2"), tmp_path / "v2", "2")))
    return settings, archive


def car_versions(registry) -> list[str]:
    return [v.version for v in registry.versions("car")]


def store_entries(settings) -> list[str]:
    root = settings.bundles_dir
    return sorted(str(p.relative_to(root)) for p in root.glob("*/*") if p.is_dir())


def test_killed_after_the_push_installed_its_folder_before_the_commit(setup):
    settings, archive = setup
    killed(settings.data_dir, settings.models_dir, f"""
        from service.registry.store import BundleStore
        then_die(BundleStore, "install")
        registry.push(open({str(archive)!r}, "rb"), category="car", actor="test")
    """)
    assert (settings.bundles_dir / "car" / "2").is_dir()  # the orphan the kill left
    with reopened(settings) as registry:
        assert car_versions(registry) == ["1"] and registry.category("car").active_version == "1"
        assert not (settings.bundles_dir / "car" / "2").exists()
        with open(archive, "rb") as f:  # and the push can be made again
            assert registry.push(f, category="car", actor="test").version == "2"


def test_killed_while_unpacking(setup):
    settings, archive = setup
    killed(settings.data_dir, settings.models_dir, f"""
        import service.registry.store as store
        store._copy_limited = die
        registry.push(open({str(archive)!r}, "rb"), category="car", actor="test")
    """)
    assert any((settings.bundles_dir / ".staging").iterdir())
    with reopened(settings) as registry:
        assert not any((settings.bundles_dir / ".staging").iterdir())
        assert car_versions(registry) == ["1"]


def pushed(settings, archive) -> None:
    with reopened(settings) as registry, open(archive, "rb") as f:
        registry.push(f, category="car", actor="test")


def test_killed_during_an_activation_keeps_the_last_committed_one(setup):
    settings, archive = setup
    pushed(settings, archive)
    killed(settings.data_dir, settings.models_dir, """
        from service.registry.operations import ModelRegistry
        then_die(ModelRegistry, "_make_active")
        registry.activate(category="car", version="2", actor="test")
    """)
    with reopened(settings) as registry:
        assert registry.category("car").active_version == "1"
        assert registry.activate(category="car", version="2", actor="test").active_version == "2"


def test_killed_during_a_delete_puts_the_files_back(setup):
    settings, archive = setup
    pushed(settings, archive)
    killed(settings.data_dir, settings.models_dir, """
        from service.registry.store import BundleStore
        then_die(BundleStore, "trash")
        registry.delete(category="car", version="2", actor="test")
    """)
    assert not (settings.bundles_dir / "car" / "2").exists()  # moved to the trash, not committed
    with reopened(settings) as registry:
        assert car_versions(registry) == ["1", "2"] and (settings.bundles_dir / "car" / "2" / "manifest.json").is_file()
        assert not any((settings.bundles_dir / ".trash").iterdir())
        registry.delete(category="car", version="2", actor="test")
        assert car_versions(registry) == ["1"]


def test_young_leftovers_are_left_alone(setup):
    """Another replica sharing the store may be in the middle of a push: only old entries go."""
    settings, _ = setup
    staging = settings.bundles_dir / ".staging" / "someone-else"
    staging.mkdir(parents=True)
    with reopened(settings.model_copy(update={"recover_after_seconds": 3600})):
        pass
    assert staging.is_dir()


@pytest.fixture
def small_disk(tmp_path):
    """The data dir's bundle store on an 8 MiB tmpfs (needs the mount privilege, as root here)."""
    store = tmp_path / "var" / "bundles"
    store.mkdir(parents=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(store)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {r.stderr.strip()}")
    yield store
    subprocess.run(["umount", "-l", str(store)], check=False)


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a tmpfs needs root")
def test_a_full_disk_during_a_push_is_507_and_leaves_nothing(tmp_path, client_for, bundle_cache, small_disk):
    models = tmp_path / "models"
    relabel(bundle_cache("car", "1"), models / "car" / "1", "1")
    client = client_for(make_settings(tmp_path, models))
    folder = relabel(bundle_cache("car", "2"), tmp_path / "big", "2")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(folder.iterdir()):
            z.write(f, f.name)
        z.writestr("padding.bin", os.urandom(12 << 20))  # more than the 8 MiB the store has
    r = push(client, "car", buf.getvalue())
    assert r.status_code == 507, r.text
    assert r.headers["content-type"].startswith("application/problem+json") and "disk space" in r.json()["detail"]
    assert not any((small_disk / ".staging").iterdir())
    assert [v["version"] for v in client.get("/models/car/versions").json()["versions"]] == ["1"]
    assert [e["action"] for e in client.get("/models/car/audit", headers=ADMIN).json()["events"]] == ["activate",
                                                                                                     "push"]
