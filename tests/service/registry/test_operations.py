"""ModelRegistry without HTTP: seeding, what a failed push leaves, two workers on one database."""
import io
import shutil

import pytest
from sqlalchemy import select

from service.app import open_registry
from service.errors import InvalidBundle, NoPreviousVersion, VersionConflict
from service.registry.orm import AuditEvent, Version
from tests.service.bundles import write_manifest
from tests.service.helpers import make_settings, relabel, zip_folder

pytestmark = pytest.mark.usefixtures("on_each_database")


def rows(registry, cls):
    with registry.sessions() as s:
        return list(s.scalars(select(cls)))


def leftovers(settings):
    staging = settings.bundles_dir / ".staging"
    return list(staging.iterdir()) if staging.exists() else []


@pytest.fixture
def opened():
    engines = []

    def open_(settings, **kw):
        registry, engine = open_registry(settings, **kw)
        engines.append(engine)
        return registry

    yield open_
    for e in engines:
        e.dispose()


def test_seeding_an_empty_registry_with_no_bundles(tmp_path, opened):
    (tmp_path / "models").mkdir()
    registry = opened(make_settings(tmp_path, tmp_path / "models"))
    assert registry.categories() == [] and registry.readiness() == {}
    # a fresh clone may have no models/ folder at all (git keeps no empty folders)
    other = opened(make_settings(tmp_path / "other", tmp_path / "no-such-folder"))
    assert other.categories() == []


def test_seeding_registers_everything_and_activates_the_newest(tmp_path, bundle_cache, opened):
    models = tmp_path / "models"
    for version, day in (("old", "2026-01-01"), ("new", "2026-02-01")):
        relabel(bundle_cache("car", "1"), models / "car" / version, version)
        write_manifest(models / "car" / version, "car", version, 3, created_at=f"{day}T00:00:00+00:00")
    relabel(bundle_cache("chair", "1"), models / "chair" / "1", "1")
    broken = relabel(bundle_cache("sofa", "1"), models / "sofa" / "1", "1")
    (broken / "graph.npz").write_bytes(b"damaged")
    settings = make_settings(tmp_path, models)
    registry = opened(settings)
    cats = {c.name: c for c in registry.categories()}
    assert sorted(cats) == ["car", "chair"]  # the broken sofa bundle is left out
    assert cats["car"].active_version == "new" and cats["car"].loaded_version == "new"
    assert {v.version: v.status for v in registry.versions("car")} == {"old": "inactive", "new": "active"}
    assert all(v.pushed_by == "seed" for v in registry.versions("car"))
    assert (settings.bundles_dir / "car" / "new" / "encoder.onnx").is_file()
    assert registry.readiness() == {"car": True, "chair": True}
    # without updates, a registry that holds versions is not seeded again, whatever models/ holds
    shutil.rmtree(models / "chair")
    relabel(bundle_cache("bus", "1"), models / "bus" / "1", "1")
    again = opened(make_settings(tmp_path, models, shipped_updates=False))
    assert sorted(c.name for c in again.categories()) == ["car", "chair"]


def _ship(bundle_cache, models, category, version, day):
    relabel(bundle_cache(category, "1"), models / category / version, version)
    write_manifest(models / category / version, category, version, 3, created_at=f"{day}T00:00:00+00:00")


def test_a_newer_image_s_shipped_versions_are_registered_where_no_admin_chose(tmp_path, bundle_cache, opened):
    models = tmp_path / "models"
    for category in ("car", "chair", "sofa"):
        _ship(bundle_cache, models, category, "1", "2026-01-01")
    _ship(bundle_cache, models, "chair", "0", "2025-12-01")
    settings = make_settings(tmp_path, models)
    first = opened(settings)
    first.activate(category="chair", version="0", actor="admin")  # an admin's choice
    _ship(bundle_cache, models, "sofa", "0", "2025-06-01")
    # the next image ships car 2 and chair 2, drops car 1, and ships bus for the first time
    shutil.rmtree(models / "car" / "1")
    for category in ("car", "chair"):
        _ship(bundle_cache, models, category, "2", "2026-02-01")
    _ship(bundle_cache, models, "bus", "1", "2026-02-01")
    upgraded = opened(settings)
    cats = {c.name: c for c in upgraded.categories()}
    assert cats["car"].active_version == "2" and cats["car"].loaded_version == "2"
    assert {v.version for v in upgraded.versions("car")} == {"1", "2"}  # the old copy stays, inactive
    assert cats["chair"].active_version == "0"  # the admin's choice stands
    assert {v.version for v in upgraded.versions("chair")} == {"0", "1", "2"}
    assert cats["bus"].active_version == "1"
    # an older shipped version never replaces a newer active one
    assert cats["sofa"].active_version == "1" and {v.version for v in upgraded.versions("sofa")} == {"0", "1"}


def test_a_version_an_admin_deleted_is_not_registered_again(tmp_path, bundle_cache, opened):
    models = tmp_path / "models"
    for version, day in (("1", "2026-01-01"), ("2", "2026-02-01")):
        _ship(bundle_cache, models, "car", version, day)
    settings = make_settings(tmp_path, models)
    first = opened(settings)
    first.activate(category="car", version="1", actor="admin")
    first.delete(category="car", version="2", actor="admin")
    again = opened(settings)
    assert {v.version for v in again.versions("car")} == {"1"}
    assert again.category("car").active_version == "1"


def test_seeding_is_off_when_asked(tmp_path, models_dir, opened):
    registry = opened(make_settings(tmp_path, models_dir, seed_on_empty=False))
    assert registry.categories() == []


def test_a_push_failing_after_its_rows_were_written_leaves_nothing(tmp_path, models_dir, bundle_cache, opened):
    settings = make_settings(tmp_path, models_dir)
    registry = opened(settings)
    stray = settings.bundles_dir / "car" / "9"  # a folder nobody recorded blocks the final rename
    stray.mkdir(parents=True)
    body = zip_folder(relabel(bundle_cache("car", "1"), tmp_path / "b", "9"))
    before = (len(rows(registry, Version)), len(rows(registry, AuditEvent)))
    with pytest.raises(VersionConflict):
        registry.push(io.BytesIO(body), category="car", actor="t", activate=True)
    assert (len(rows(registry, Version)), len(rows(registry, AuditEvent))) == before
    assert list(stray.iterdir()) == [] and leftovers(settings) == []
    assert registry.category("car").active_version == "1" and registry.loaded()["car"] == "1"


def test_an_invalid_push_leaves_nothing(tmp_path, models_dir, bundle_cache, opened):
    settings = make_settings(tmp_path, models_dir)
    registry = opened(settings)
    bad = relabel(bundle_cache("car", "1"), tmp_path / "b", "2")
    (bad / "encoder.onnx").write_bytes(b"nope")
    with pytest.raises(InvalidBundle):
        registry.push(io.BytesIO(zip_folder(bad)), category="car", actor="t")
    assert [v.version for v in registry.versions("car")] == ["1"]
    assert not (settings.bundles_dir / "car" / "2").exists() and leftovers(settings) == []


def test_rollback_swaps_and_needs_a_previous_version(tmp_path, models_dir, bundle_cache, opened):
    registry = opened(make_settings(tmp_path, models_dir))
    with pytest.raises(NoPreviousVersion):
        registry.rollback(category="car", actor="t")
    registry.push(io.BytesIO(zip_folder(relabel(bundle_cache("car", "1"), tmp_path / "b", "2"))),
                  category="car", actor="t", activate=True)
    assert registry.category("car").active_version == "2" and registry.category("car").previous_version == "1"
    registry.rollback(category="car", actor="t")
    assert (registry.category("car").active_version, registry.category("car").previous_version) == ("1", "2")
    assert registry.model("car").version == "1"
    actions = [e.action for e in registry.audit("car")]
    assert actions[:3] == ["rollback", "activate", "push"]


def test_a_second_worker_follows_activations(tmp_path, models_dir, bundle_cache, opened):
    settings = make_settings(tmp_path, models_dir)
    a, b = opened(settings), opened(settings)
    a.push(io.BytesIO(zip_folder(relabel(bundle_cache("car", "1"), tmp_path / "b", "2"))),
           category="car", actor="t", activate=True)
    assert b.model("car").version == "1" and b.readiness()["car"] is False
    b.sync()
    assert b.model("car").version == "2" and b.readiness()["car"] is True
