"""Mesh ingestion on real files: every messy case is built with trimesh and written to disk."""
from __future__ import annotations

import logging
import time

import numpy as np
import pytest
import trimesh
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from service.errors import MeshError
from service.geometry.frame import axis_rotation, to_canonical
from service.geometry.surface import sample_points
from training import ingest
from training.ingest import IngestedMesh, ingest_folder, ingest_mesh, load_mesh, reduce_mesh

# ---------------------------------------------------------------------------------------------
# builders


def _box(centre, size) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=size, transform=trimesh.transformations.translation_matrix(centre))


def _concat(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    vertices, faces, offset = [], [], 0
    for m in meshes:
        vertices.append(np.asarray(m.vertices))
        faces.append(np.asarray(m.faces) + offset)
        offset += len(m.vertices)
    return trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)


def _marked_tower() -> trimesh.Trimesh:
    """Canonical-frame test object: a tall thin box, a small marker above it at +X, front (-Z)."""
    return _concat(_box([0, 0, 0], [0.3, 2.0, 0.5]), _box([0.1, 1.1, -0.2], [0.1, 0.1, 0.1]))


def _symmetric_blob(count: int = 100) -> trimesh.Trimesh:
    """~count**2 * 2 vertices, closed, mirror-symmetric across X = 0 as a surface (not as a tessellation)."""
    sphere = trimesh.creation.uv_sphere(count=[count, count])
    rotation = trimesh.transformations.rotation_matrix(0.7, [1.0, 0.0, 0.0])[:3, :3]  # keeps X symmetry
    tilt = trimesh.transformations.rotation_matrix(0.4, [0.3, 0.5, 0.8])[:3, :3]
    v = sphere.vertices @ tilt.T  # still a sphere, but its tessellation no longer mirrors across X
    v = v @ rotation.T
    x, y, z = v.T
    v = np.stack([x, 0.6 * y + 0.3 * x**2, 2 * z + 0.2 * np.sin(2 * y)], axis=1)
    return trimesh.Trimesh(v, sphere.faces, process=False)


def _write_obj(path, vertices, faces) -> None:
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def _parts(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """Face indices of each edge-connected part."""
    adjacency = mesh.face_adjacency
    m = len(mesh.faces)
    graph = sparse.coo_matrix((np.ones(len(adjacency)), (adjacency[:, 0], adjacency[:, 1])), shape=(m, m))
    _, label = csgraph.connected_components(graph, directed=False)
    return [np.flatnonzero(label == k) for k in range(label.max() + 1)]


def _assert_outward(mesh: trimesh.Trimesh) -> None:
    """Every face's normal points away from the centre of its (convex) part."""
    for faces in _parts(mesh):
        centre = mesh.vertices[np.unique(mesh.faces[faces])].mean(axis=0)
        away = np.einsum("ij,ij->i", mesh.face_normals[faces], mesh.triangles_center[faces] - centre)
        assert (away > 0).all()


def _assert_same_vertex_set(a: np.ndarray, b: np.ndarray, atol: float) -> None:
    assert a.shape == b.shape
    np.testing.assert_allclose(cKDTree(b).query(a)[0], 0.0, atol=atol)
    np.testing.assert_allclose(cKDTree(a).query(b)[0], 0.0, atol=atol)


def _mirror_gap(vertices: np.ndarray) -> float:
    """Largest distance from a vertex's mirror image (across X = 0) to the nearest vertex."""
    return float(cKDTree(vertices).query(vertices * [-1.0, 1.0, 1.0])[0].max())


def _assert_canonical(mesh: trimesh.Trimesh) -> None:
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    np.testing.assert_allclose(np.linalg.norm(hi - lo), 1.0, atol=1e-12)
    np.testing.assert_allclose((lo + hi) / 2, 0.0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# cleaning real messes


def test_polygon_soup_with_every_vertex_three_times_is_welded(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2)
    n = len(sphere.vertices)
    copies = np.concatenate([sphere.vertices, sphere.vertices + 1e-9, sphere.vertices - 1e-9])
    corners = sphere.faces.ravel()
    order = np.argsort(corners, kind="stable")
    rank = np.empty(len(corners), dtype=np.int64)  # k-th use of a vertex takes copy k % 3
    rank[order] = np.arange(len(corners)) - np.searchsorted(corners[order], corners[order])
    faces = (corners + n * (rank % 3)).reshape(-1, 3)
    _write_obj(tmp_path / "soup.obj", copies, faces)

    result = ingest_mesh(tmp_path / "soup.obj")

    assert result.original_vertices == 3 * n
    assert len(result.mesh.vertices) == n
    assert len(result.mesh.faces) == len(sphere.faces)
    assert result.mesh.is_watertight and result.mesh.is_winding_consistent
    assert result.mesh.volume > 0
    _assert_canonical(result.mesh)


def test_degenerate_and_duplicate_faces_are_removed(tmp_path):
    box = _box([0, 0, 0], [1, 2, 3])
    vertices = np.concatenate([box.vertices, [(box.vertices[0] + box.vertices[1]) / 2]])  # on edge 0-1
    # a repeated corner, three collinear corners, a duplicate, a back side
    extra = np.array([[0, 0, 1], [0, 8, 1], box.faces[0], box.faces[1][::-1]])
    _write_obj(tmp_path / "messy.obj", vertices, np.concatenate([box.faces, extra]))

    mesh, report = ingest.clean_mesh(load_mesh(tmp_path / "messy.obj"))

    assert (report.degenerate_faces, report.duplicate_faces) == (2, 2)
    assert len(mesh.faces) == 12 and len(mesh.vertices) == 8
    assert mesh.is_watertight and mesh.volume > 0


def test_open_box_keeps_its_hole_and_gets_outward_normals(tmp_path):
    box = _box([0, 0, 0], [1, 1, 1])
    open_box = trimesh.Trimesh(box.vertices, box.faces[box.face_normals[:, 1] < 0.5], process=False)
    inverted = trimesh.Trimesh(open_box.vertices, open_box.faces[:, ::-1], process=False)
    open_box.export(tmp_path / "open.ply")
    inverted.export(tmp_path / "inverted.ply")

    for name in ("open", "inverted"):
        result = ingest_mesh(tmp_path / f"{name}.ply")
        assert len(result.mesh.faces) == 10
        assert not result.mesh.is_watertight
        _assert_outward(result.mesh)


def test_flipped_normals_are_made_consistent_per_part(tmp_path):
    good = _box([0, 0, 0], [1, 1, 1])
    inverted = _box([3, 0, 0], [1, 1, 1])
    inverted = trimesh.Trimesh(inverted.vertices, inverted.faces[:, ::-1], process=False)
    patchy = trimesh.creation.icosphere(subdivisions=2)
    faces = patchy.faces.copy()
    flip = np.random.default_rng(2).choice(len(faces), size=len(faces) // 3, replace=False)
    faces[flip] = faces[flip, ::-1]
    patchy = trimesh.Trimesh(patchy.vertices + [0, 0, 4], faces, process=False)
    _concat(good, inverted, patchy).export(tmp_path / "flipped.off")

    result = ingest_mesh(tmp_path / "flipped.off")

    assert result.parts == 3
    assert result.mesh.is_winding_consistent
    _assert_outward(result.mesh)


def test_twenty_disconnected_parts_are_kept_and_debris_dropped(tmp_path):
    spheres = [trimesh.creation.icosphere(subdivisions=1, radius=0.4) for _ in range(20)]
    for k, s in enumerate(spheres):
        s.apply_translation([k % 5, k // 5, 0])
    debris = trimesh.Trimesh([[10, 0, 0], [10.001, 0, 0], [10, 0.001, 0]], [[0, 1, 2]], process=False)
    scene_mesh = _concat(*spheres, debris)
    scene_mesh.export(tmp_path / "parts.stl")

    result = ingest_mesh(tmp_path / "parts.stl")

    assert result.parts == 20 and result.dropped_parts == 1
    assert len(result.mesh.vertices) == 20 * len(spheres[0].vertices)
    assert len(_parts(result.mesh)) == 20
    assert result.mesh.is_watertight and result.mesh.volume > 0


# ---------------------------------------------------------------------------------------------
# frames and units


@pytest.mark.parametrize(("up", "front"), [("+z", "-y"), ("-y", "-z")], ids=["z-up", "y-down"])
def test_other_conventions_end_plus_y_up(tmp_path, up, front):
    tower = _marked_tower()
    in_file = tower.vertices @ axis_rotation(up, front)  # the inverse of the canonical rotation
    assert in_file[-8:, 1].mean() < 0  # in the file, the marker on top is not towards +Y
    _write_obj(tmp_path / "tower.obj", in_file, tower.faces)

    mesh = ingest_mesh(tmp_path / "tower.obj", up=up, front=front).mesh

    _assert_same_vertex_set(mesh.vertices, to_canonical(tower.vertices), atol=1e-9)
    assert np.argmax(np.ptp(mesh.vertices, axis=0)) == 1  # tallest along Y
    marker = mesh.vertices[mesh.vertices[:, 1] > 0.43]
    assert len(marker) == 8  # the marker alone is above the tower's top
    assert (marker[:, 0] > 0).all() and (marker[:, 2] < 0).all()  # on +X, at the front (-Z)


def test_metres_and_tens_of_units_give_the_same_canonical_mesh(tmp_path):
    tower = _marked_tower()
    _write_obj(tmp_path / "metres.obj", tower.vertices, tower.faces)
    _write_obj(tmp_path / "tens.obj", tower.vertices * 10 + [120.0, -40.0, 7.0], tower.faces)

    metres = ingest_mesh(tmp_path / "metres.obj")
    tens = ingest_mesh(tmp_path / "tens.obj")

    np.testing.assert_allclose(tens.mesh.vertices, metres.mesh.vertices, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tens.mesh.faces, metres.mesh.faces)
    np.testing.assert_allclose(metres.scale / tens.scale, 10.0, rtol=1e-12)
    _assert_canonical(metres.mesh)


def _toy_car() -> trimesh.Trimesh:
    """Mirror-symmetric across X = 0, not across Z = 0 (the cabin sits towards the back, +Z)."""
    wheels = [_box([sx * 0.55, -0.2, sz * 0.7], [0.1, 0.3, 0.3]) for sx in (-1, 1) for sz in (-1, 1)]
    return _concat(_box([0, 0, 0], [1.0, 0.4, 2.0]), _box([0, 0.35, 0.3], [0.8, 0.3, 0.9]), *wheels)


def test_auto_front_puts_the_mirror_plane_at_x(tmp_path):
    car = _toy_car()
    sideways = car.vertices @ trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])[:3, :3].T
    _write_obj(tmp_path / "usual.obj", car.vertices, car.faces)
    _write_obj(tmp_path / "sideways.obj", sideways, car.faces)  # mirror plane across Z in the file

    usual = ingest_mesh(tmp_path / "usual.obj", front="auto")
    turned = ingest_mesh(tmp_path / "sideways.obj", front="auto")
    explicit = ingest_mesh(tmp_path / "usual.obj")

    assert usual.front == "-z" and turned.front == "-x"
    np.testing.assert_allclose(usual.mesh.vertices, explicit.mesh.vertices, atol=1e-12)
    assert turned.symmetry_error < 1e-6 and turned.symmetric
    # front "-x" maps the file's -x to -Z: the car's front, as it happens (auto cannot tell)
    _assert_same_vertex_set(turned.mesh.vertices, explicit.mesh.vertices, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# formats


@pytest.mark.parametrize("ext", ["obj", "off", "ply", "stl"])
def test_each_format_reads_to_the_same_mesh(tmp_path, ext):
    tower = _marked_tower()
    tower.export(tmp_path / f"tower.{ext}")

    mesh = ingest_mesh(tmp_path / f"tower.{ext}").mesh

    atol = 1e-6 if ext == "stl" else 1e-7  # STL is float32, OBJ export writes 8 decimals
    _assert_same_vertex_set(mesh.vertices, to_canonical(tower.vertices), atol=atol)
    assert len(mesh.faces) == len(tower.faces)


@pytest.mark.parametrize("ext", ["glb", "gltf"])
def test_scene_nodes_are_merged_with_their_transforms(tmp_path, ext):
    box = _box([0, 0, 0], [1.0, 0.5, 0.25])
    ball = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    first = trimesh.transformations.rotation_matrix(np.pi / 6, [0, 1, 0])
    first[:3, 3] = [0.0, 1.0, 0.0]
    second = trimesh.transformations.translation_matrix([2.0, 0.0, -1.0])
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="body", geom_name="box", transform=first)
    scene.add_geometry(ball, node_name="head", geom_name="ball", transform=second)
    scene.export(tmp_path / f"scene.{ext}")

    raw = load_mesh(tmp_path / f"scene.{ext}")
    mesh = ingest_mesh(tmp_path / f"scene.{ext}").mesh

    expected = np.concatenate([trimesh.transform_points(box.vertices, first),
                               trimesh.transform_points(ball.vertices, second)])
    assert len(raw.faces) == len(box.faces) + len(ball.faces)
    _assert_same_vertex_set(mesh.vertices, to_canonical(expected), atol=1e-6)  # GLB stores float32
    assert len(_parts(mesh)) == 2 and mesh.is_watertight and mesh.volume > 0


# ---------------------------------------------------------------------------------------------
# vertex budget


def test_symmetric_mesh_of_20k_vertices_is_reduced_and_stays_exactly_symmetric(tmp_path):
    blob = _symmetric_blob()
    assert len(blob.vertices) > 19_000
    assert _mirror_gap(to_canonical(blob.vertices)) > 1e-3  # the tessellation itself is not symmetric
    blob.export(tmp_path / "blob.ply")

    start = time.perf_counter()
    result = ingest_mesh(tmp_path / "blob.ply", budget=2500)
    elapsed = time.perf_counter() - start

    mesh = result.mesh
    assert result.symmetric and result.symmetry_error < 1e-3
    assert 2000 <= len(mesh.vertices) <= 2500
    assert _mirror_gap(mesh.vertices) <= 1e-9
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    _assert_canonical(mesh)
    reference = to_canonical(blob.vertices)
    samples = sample_points(mesh.vertices, mesh.faces, 5000, np.random.default_rng(0))
    gap = trimesh.Trimesh(reference, blob.faces, process=False).nearest.on_surface(samples)[1]
    assert gap.mean() < 5e-3  # the shape survives the reduction
    assert elapsed < 3.0


def test_asymmetric_mesh_is_reduced_whole():
    blob = _symmetric_blob(60)
    v = blob.vertices.copy()
    v[:, 1] += 0.5 * v[:, 0] ** 3 + 0.4 * v[:, 0]  # leans to one side
    canonical = trimesh.Trimesh(to_canonical(v), blob.faces, process=False)
    assert ingest.symmetry_error(canonical, centre=0.0) > ingest.TOLERANCES.symmetric_below

    mesh = reduce_mesh(canonical, budget=1000)

    assert 800 <= len(mesh.vertices) <= 1000
    assert mesh.is_watertight
    _assert_canonical(mesh)


def test_mesh_under_budget_is_kept_as_it_is():
    car = _toy_car()
    canonical = trimesh.Trimesh(to_canonical(car.vertices), car.faces, process=False)

    mesh = reduce_mesh(canonical, budget=2500)

    np.testing.assert_allclose(mesh.vertices, canonical.vertices, atol=0)
    np.testing.assert_array_equal(mesh.faces, canonical.faces)


def test_snapping_makes_near_mirror_pairs_exact():
    car = _toy_car()
    noisy = to_canonical(car.vertices) + np.random.default_rng(3).normal(scale=1e-6, size=car.vertices.shape)
    assert _mirror_gap(noisy) > 1e-7

    snapped = ingest.snap_mirror_pairs(noisy, distance=1e-4)

    assert _mirror_gap(snapped) == 0.0
    np.testing.assert_allclose(snapped, noisy, atol=1e-5)


# ---------------------------------------------------------------------------------------------
# bad inputs


def _junk(path):
    path.write_bytes(np.random.default_rng(4).bytes(4000))


def _nan_obj(path):
    path.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n")


def _point_cloud(path):
    trimesh.PointCloud(np.random.default_rng(5).random((200, 3))).export(path)


def _line(path):
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")


@pytest.mark.parametrize(("name", "make", "reason"), [
    ("junk.ply", _junk, "cannot be parsed as PLY"),
    ("junk.glb", _junk, "cannot be parsed as GLB"),
    ("junk.obj", _junk, "OBJ"),
    ("empty.stl", lambda p: p.write_bytes(b""), "empty file"),
    ("nan.obj", _nan_obj, "NaN or inf"),
    ("cloud.ply", _point_cloud, "point cloud, no faces"),
    ("line.obj", _line, "degenerate bounding box"),
    ("model.fbx", lambda p: p.write_bytes(b"Kaydara FBX Binary"), "unsupported extension '.fbx'"),
    ("text.obj", lambda p: p.write_text("hello\nworld\n"), "parses to nothing"),
])
def test_bad_files_raise_a_mesh_error_naming_file_and_reason(tmp_path, name, make, reason):
    path = tmp_path / name
    make(path)

    with pytest.raises(MeshError) as caught:
        ingest_mesh(path)

    assert caught.value.path == path
    assert reason in caught.value.reason
    assert name in str(caught.value)


def test_missing_file_and_all_degenerate_faces(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        load_mesh(tmp_path / "nothing.obj")
    box = _box([0, 0, 0], [1, 1, 1])
    _write_obj(tmp_path / "flat.obj", box.vertices, [[0, 0, 1], [2, 3, 3]])
    with pytest.raises(MeshError, match="degenerate"):
        ingest_mesh(tmp_path / "flat.obj")


def test_huge_file_is_refused_by_its_size_without_being_read(tmp_path, monkeypatch):
    huge = tmp_path / "huge.obj"
    with huge.open("wb") as f:
        f.truncate(2**30)  # sparse: no gigabyte is written

    def refuse(*args, **kwargs):
        raise AssertionError("the file was read")

    monkeypatch.setattr(trimesh, "load_scene", refuse)
    start = time.perf_counter()
    with pytest.raises(MeshError, match="larger than the 256.0 MiB limit") as caught:
        load_mesh(huge)
    assert time.perf_counter() - start < 0.5
    assert caught.value.path == huge


def test_size_limit_is_configurable(tmp_path):
    _marked_tower().export(tmp_path / "tower.ply")
    with pytest.raises(MeshError, match="limit"):
        load_mesh(tmp_path / "tower.ply", max_bytes=100)
    assert len(load_mesh(tmp_path / "tower.ply", max_bytes=10_000).faces) == 24


# ---------------------------------------------------------------------------------------------
# folders


def _messy_folder(folder):
    _marked_tower().export(folder / "b_tower.ply")
    _toy_car().export(folder / "a_car.obj")
    _junk(folder / "c_junk.ply")
    _nan_obj(folder / "d_nan.obj")
    (folder / "e_model.fbx").write_bytes(b"Kaydara FBX Binary")
    (folder / "README.txt").write_text("meshes from the customer")


def test_folder_skips_bad_files_with_a_warning(tmp_path, caplog):
    _messy_folder(tmp_path)

    with caplog.at_level(logging.WARNING, logger="image2mesh.ingest"):
        meshes = ingest_folder(tmp_path, skip_bad=True)

    assert [m.name for m in meshes] == ["a_car", "b_tower"]
    assert all(isinstance(m, IngestedMesh) and m.source.parent == tmp_path for m in meshes)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 3
    for name, reason in [("c_junk.ply", "PLY"), ("d_nan.obj", "NaN"), ("e_model.fbx", "unsupported")]:
        assert any(name in w and reason in w for w in warnings)
    assert meshes[0].symmetric and meshes[0].symmetry_error < 1e-9
    assert meshes[0].original_vertices == 48 and meshes[0].parts == 6


def test_folder_raises_on_the_first_bad_file_by_default(tmp_path):
    _messy_folder(tmp_path)
    with pytest.raises(MeshError) as caught:
        ingest_folder(tmp_path)
    assert caught.value.path == tmp_path / "c_junk.ply"


def test_empty_folder_or_no_usable_mesh_is_an_error_on_the_folder(tmp_path):
    with pytest.raises(MeshError) as caught:
        ingest_folder(tmp_path)
    assert caught.value.path == tmp_path
    _junk(tmp_path / "junk.ply")
    with pytest.raises(MeshError, match="no usable mesh") as caught:
        ingest_folder(tmp_path, skip_bad=True)
    assert caught.value.path == tmp_path


def test_bad_axis_options_are_refused_before_reading(tmp_path):
    with pytest.raises(ValueError):
        ingest_folder(tmp_path, up="+y", front="+y")
    with pytest.raises(ValueError):
        ingest_folder(tmp_path, up="auto")
