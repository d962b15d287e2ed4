"""The locks in requirements/: complete, hashed, consistent with pyproject.toml, and installed.

``test_the_environment_is_the_lock`` is the one that fails on a reused machine: every distribution
installed beside the project must be in the lock at the lock's version, and every locked one
installed. A missing pin or a package upgraded by hand shows up here, not on the next new machine.
"""
from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import pytest
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
DEV_LOCK = ROOT / "requirements" / "dev.txt"
SERVICE_LOCK = ROOT / "requirements" / "service.txt"
CUDA_LOCK = ROOT / "requirements" / "service-cuda.txt"
#: installed beside the locked packages and not pinned by them: the project itself, and the
#: installer that came with the virtual environment
UNLOCKED = {"image2mesh", "pip"}
TORCH = "2.13.0"


@dataclass(frozen=True)
class Pin:
    name: str
    version: Version
    hashes: tuple[str, ...]


def read_lock(path: Path) -> dict[str, Pin]:
    """``name -> Pin`` of a ``uv pip compile --generate-hashes`` file (one ``name==version \\`` line
    per package, then its ``--hash=sha256:...`` lines)."""
    pins: dict[str, Pin] = {}
    current: tuple[str, str] | None = None
    hashes: list[str] = []
    for raw in path.read_text().splitlines() + [""]:
        line = raw.strip()
        starts_pin = bool(line) and not line.startswith(("#", "--"))
        if (starts_pin or not line) and current is not None:
            pins[canonicalize_name(current[0])] = Pin(current[0], Version(current[1]), tuple(hashes))
            current, hashes = None, []
        if starts_pin:
            match = re.fullmatch(r"([A-Za-z0-9._-]+)==([^\s;\\]+)\s*\\?", line)
            assert match, f"{path.name}: not a pinned requirement: {raw!r}"
            current = (match[1], match[2])
        elif line.startswith("--hash=") and current is not None:
            hashes.append(line.removeprefix("--hash=").rstrip(" \\"))
    return pins


def project_requirements(*extras: str) -> list[Requirement]:
    """The direct requirements of pyproject.toml with ``extras`` resolved (self-references too)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = [Requirement(r) for r in project["dependencies"]]
    todo, seen = list(extras), set()
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for r in map(Requirement, project["optional-dependencies"][extra]):
            if canonicalize_name(r.name) == "image2mesh":
                todo.extend(r.extras)
            else:
                reqs.append(r)
    return reqs


@pytest.fixture(scope="module")
def dev_lock() -> dict[str, Pin]:
    return read_lock(DEV_LOCK)


@pytest.fixture(scope="module")
def service_lock() -> dict[str, Pin]:
    return read_lock(SERVICE_LOCK)


def test_the_environment_is_the_lock(dev_lock):
    installed = {canonicalize_name(d.metadata["Name"]): Version(d.version) for d in metadata.distributions()}
    unlocked = {canonicalize_name(n) for n in UNLOCKED}
    extra = sorted(f"{n}=={v}" for n, v in installed.items() if n not in dev_lock and n not in unlocked)
    missing = sorted(p.name for n, p in dev_lock.items() if n not in installed)
    drifted = sorted(f"{p.name}: lock {p.version}, installed {installed[n]}" for n, p in dev_lock.items()
                     if n in installed and installed[n] != p.version)
    assert not (extra or missing or drifted), (
        "the environment differs from requirements/dev.txt (rebuild it: make clean test; "
        f"or pin the change: make lock):\n  not in the lock: {extra}\n  not installed: {missing}\n"
        f"  other version: {drifted}")


@pytest.mark.parametrize("path", [DEV_LOCK, SERVICE_LOCK, CUDA_LOCK], ids=lambda p: p.name)
def test_every_pin_carries_a_hash(path):
    pins = read_lock(path)
    assert len(pins) > 20
    unhashed = [p.name for p in pins.values() if not p.hashes or not all(h.startswith("sha256:") for h in p.hashes)]
    assert not unhashed, f"{path.name}: pins without sha256 hashes: {unhashed}"


@pytest.mark.parametrize(("path", "extras"), [(DEV_LOCK, ("train", "dev")), (SERVICE_LOCK, ())],
                         ids=["dev", "service"])
def test_the_lock_satisfies_pyproject(path, extras):
    """A range edited in pyproject.toml without ``make lock`` fails here."""
    pins = read_lock(path)
    env = default_environment()
    for req in project_requirements(*extras):
        if req.marker is not None and not req.marker.evaluate(env):
            continue
        pin = pins.get(canonicalize_name(req.name))
        assert pin is not None, f"{path.name} lacks {req.name} (run make lock)"
        assert req.specifier.contains(pin.version, prereleases=True), (
            f"{path.name} pins {pin.name}=={pin.version}, outside pyproject's {req} (run make lock)")


def test_the_service_lock_is_the_full_lock_without_training(dev_lock, service_lock):
    """Docker's environment holds exactly the versions (and files) that the tests ran on."""
    differ = [n for n, p in service_lock.items() if n not in dev_lock or dev_lock[n] != p]
    assert not differ, f"requirements/service.txt disagrees with requirements/dev.txt on {differ}"
    heavy = {"torch", "manifold3d", "embreex", "scikit-learn", "matplotlib", "pytest"} & set(service_lock)
    assert not heavy, f"the service lock pulls training or dev packages: {sorted(heavy)}"


def test_the_cuda_lock_is_the_service_lock_with_the_gpu_onnxruntime(service_lock):
    """docker/Dockerfile.cuda: the same versions as the CPU image, but onnxruntime-gpu (at the CPU
    build's version) in place of onnxruntime."""
    cuda = read_lock(CUDA_LOCK)
    assert "onnxruntime" not in cuda and cuda["onnxruntime-gpu"].version == service_lock["onnxruntime"].version
    rest = {n: p for n, p in cuda.items() if n != "onnxruntime-gpu"}
    assert rest == {n: p for n, p in service_lock.items() if n != "onnxruntime"}


def test_torch_is_the_cpu_build_and_nothing_cuda(dev_lock):
    torch = dev_lock["torch"]
    assert torch.version == Version(f"{TORCH}+cpu"), torch.version
    assert len(torch.hashes) == 1  # the one CPU wheel for CPython 3.11 on x86_64 Linux
    cuda = [p.name for n, p in dev_lock.items() if n.startswith(("nvidia-", "cuda-", "triton"))]
    assert not cuda, f"the lock pulls CUDA packages: {cuda}"


def test_pyproject_bounds_every_direct_dependency(dev_lock):
    """Each range stops below the next major release after the locked one (1 for a 0.x release),
    so `make upgrade` never crosses a major release unseen; torch is pinned exactly (a range
    could take a CUDA build)."""
    for req in project_requirements("train", "dev"):
        if canonicalize_name(req.name) == "torch":
            assert str(req.specifier) == f"=={TORCH}", req
            continue
        uppers = [Version(s.version) for s in req.specifier if s.operator == "<"]
        assert uppers and any(s.operator == ">=" for s in req.specifier), (
            f"pyproject.toml: {req} needs a lower and an upper bound")
        locked = dev_lock[canonicalize_name(req.name)].version
        assert uppers == [Version(str(locked.major + 1))], (
            f"pyproject.toml: {req}: the upper bound should be {locked.major + 1}, the next major "
            f"release after the locked {locked}")


def test_every_install_path_reads_a_lock():
    makefile = (ROOT / "Makefile").read_text()
    assert "--require-hashes --no-deps -r $(LOCK)" in makefile and "LOCK := requirements/dev.txt" in makefile
    assert "make test" in (ROOT / ".ci" / "run").read_text()
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
    assert "--require-hashes" in dockerfile and "requirements/service.txt" in dockerfile
    cuda = (ROOT / "docker" / "Dockerfile.cuda").read_text()
    assert "--require-hashes" in cuda and "requirements/service-cuda.txt" in cuda
