"""The registry on its own: what is stored and what is active, with nothing of inference loaded
(``RecordsOnly``), and the two layers' imports kept apart."""
import subprocess
import sys
from pathlib import Path

import pytest

from service.errors import NoActiveModel, NoPreviousVersion
from service.registry.db import create_registry_engine, migrate, session_factory
from service.registry.operations import ModelRegistry, RecordsOnly
from service.registry.store import BundleStore
from tests.service.helpers import relabel

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture
def registry(tmp_path):
    engine = create_registry_engine(f"sqlite:///{tmp_path / 'registry.db'}")
    migrate(engine)
    yield ModelRegistry(sessions=session_factory(engine), store=BundleStore(tmp_path / "bundles"),
                        max_unpacked_bytes=1 << 30)
    engine.dispose()


def test_a_records_only_registry_stores_activates_and_rolls_back(registry, bundle_cache, tmp_path):
    assert isinstance(registry.serving, RecordsOnly)
    for label in ("1", "2"):
        registry.register_folder(relabel(bundle_cache("car", "1"), tmp_path / f"car-{label}", label), actor="t")
    assert registry.loaded() == {} and registry.readiness() == {}
    registry.activate(category="car", version="1", actor="t")
    registry.activate(category="car", version="2", actor="t")
    assert registry.loaded() == {"car": "2"} and registry.readiness() == {"car": True}
    assert registry.category("car").previous_version == "1"
    registry.rollback(category="car", actor="t")
    assert registry.loaded() == {"car": "1"} and registry.category("car").active_version == "1"
    with pytest.raises(NoActiveModel, match="records-only"):
        registry.model("car")  # recorded, never run
    registry.delete(category="car", version="2", actor="t")
    with pytest.raises(NoPreviousVersion):
        registry.rollback(category="car", actor="t")
    actions = [a.action for a in registry.audit("car")][::-1]  # oldest first
    assert actions == ["push", "push", "activate", "activate", "rollback", "delete"]


@pytest.mark.parametrize("module, apart", [
    ("service.registry.operations", ("service.inference", "onnxruntime")),
    ("service.bundle", ("service.inference", "service.registry", "onnxruntime")),
    ("service.inference.pipeline", ("service.registry",)),
])
def test_the_layers_import_apart(module, apart):
    code = (f"import sys, {module}; bad = sorted(m for m in sys.modules if m.startswith({apart!r})); "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"{module} imports {r.stdout.strip()} {r.stderr[-500:]}"
