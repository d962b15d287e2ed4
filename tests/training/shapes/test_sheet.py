import numpy as np
import pytest
import trimesh
from PIL import Image

from training.shapes import parts
from training.shapes.sheet import contact_sheet
from training.sheets import LABEL_HEIGHT


@pytest.fixture(scope="module")
def meshes() -> list[tuple[str, trimesh.Trimesh]]:
    solids = [
        ("box", trimesh.creation.box((1, 0.5, 2))),
        ("cylinder", trimesh.creation.cylinder(0.5, 1.5, sections=24)),
        ("icosphere", trimesh.creation.icosphere(2)),
        ("capsule", trimesh.creation.capsule(1.0, 0.3)),
        ("wheel", parts.to_trimesh(parts.wheel_x((0, 0, 0), 0.5, 0.2))),
    ]
    return [(name, parts.to_canonical(mesh)) for name, mesh in solids]


def test_sheet_is_written_with_the_right_size(tmp_path, meshes):
    tile = (96, 72)
    path = contact_sheet(meshes, tmp_path / "sub" / "sheet.png", tile=tile, columns=3)
    assert path == tmp_path / "sub" / "sheet.png" and path.is_file()
    assert [p.name for p in path.parent.iterdir()] == ["sheet.png"]  # no temporary file left
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert image.size == (3 * 96, 2 * (72 + LABEL_HEIGHT))
        pixels = np.asarray(image.convert("L"))
    cell_h = 72 + LABEL_HEIGHT
    for i in range(len(meshes)):  # every tile shows a model and a name
        r, c = divmod(i, 3)
        render = pixels[r * cell_h + 1: r * cell_h + 72, c * 96 + 1: (c + 1) * 96]
        label = pixels[r * cell_h + 72: (r + 1) * cell_h, c * 96 + 1: (c + 1) * 96]
        assert np.mean(render < 250) > 0.05
        assert label.min() < 128
    empty = pixels[cell_h + 1:, 2 * 96 + 1:]  # sixth cell: nothing
    assert empty.min() == 255


def test_few_meshes_use_fewer_columns(tmp_path, meshes):
    path = contact_sheet(meshes[:2], tmp_path / "two.png", tile=(64, 48))
    with Image.open(path) as image:
        assert image.size == (2 * 64, 48 + LABEL_HEIGHT)


def test_sheet_overwrites_and_rejects_empty(tmp_path, meshes):
    path = tmp_path / "sheet.png"
    contact_sheet(meshes[:1], path, tile=(64, 48))
    contact_sheet(meshes[:3], path, tile=(64, 48))
    with Image.open(path) as image:
        assert image.size == (3 * 64, 48 + LABEL_HEIGHT)
    with pytest.raises(ValueError):
        contact_sheet([], tmp_path / "none.png")
    assert not (tmp_path / "none.png").exists()
