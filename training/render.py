"""CPU renderer: grayscale Lambert images of a mesh by embree ray casting (trimesh + embreex).

One primary ray per pixel centre finds the first triangle it hits; the pixel's grey level is
``255 * albedo * (ambient + (1 - ambient) * |n . l|)`` with ``n`` the triangle's unit normal and
``l`` the camera's viewing direction (a headlight), so shading is flat per face and two-sided: a
mesh with flipped or inconsistent winding renders exactly like the original. Pixels that hit
nothing are ``background`` (255, white); ``albedo < 1`` keeps every object pixel darker than the
background, so with the default white background the object mask is also ``image < 255``.

Camera (canonical frame of DESIGN section 2: +Y up, the object's front towards -Z): a pinhole at
``distance`` from the origin, looking at the origin, with +Y projecting upwards in the image.

- ``azimuth`` (degrees) turns the camera about +Y. 0 puts it on the -Z side, facing the object's
  front; positive values move it towards +X (the object's right-hand side), 90 looks at that side
  from +X, 180 at the back.
- ``elevation`` (degrees) lifts it above the horizon (negative: below).
- ``fov`` (degrees) is the vertical field of view; the horizontal one follows from the aspect.

Eye position: ``distance * (cos(el) sin(az), sin(el), -cos(el) cos(az))``.

The defaults (``fov`` 30, ``distance`` 2.1) fit the bounding sphere of any canonical mesh
(bounding-box diagonal 1, centred: radius at most 0.5) inside the image height with about 9 %
margin, from every viewpoint, so nothing is ever clipped.

Use ``MeshRenderer`` to render many views of one mesh (the embree scene is built once); ``render``
is the one-shot pure function of (vertices, faces, view).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
import trimesh

#: the paper's rendering size (width x height)
DEFAULT_WIDTH = 256
DEFAULT_HEIGHT = 192


@dataclass(frozen=True)
class View:
    """A camera on a sphere around the origin, looking at the origin (see the module docstring).

    Attributes
    ----------
    azimuth : float
        Degrees about +Y; 0 looks at the object's front from -Z, 90 at its right side from +X.
    elevation : float
        Degrees above the horizon.
    distance : float
        Distance of the eye from the origin, in canonical units (bounding-box diagonal 1).
    fov : float
        Vertical field of view in degrees, in (0, 180).
    """

    azimuth: float = 0.0
    elevation: float = 0.0
    distance: float = 2.1
    fov: float = 30.0

    def __post_init__(self) -> None:
        if not self.distance > 0:
            raise ValueError(f"distance must be positive, got {self.distance}")
        if not 0 < self.fov < 180:
            raise ValueError(f"fov must be in (0, 180) degrees, got {self.fov}")

    def eye(self) -> np.ndarray:
        """Camera position: (3,) float64."""
        az, el = np.radians(self.azimuth), np.radians(self.elevation)
        return self.distance * np.array([np.cos(el) * np.sin(az), np.sin(el), -np.cos(el) * np.cos(az)])

    def basis(self) -> np.ndarray:
        """Camera axes as rows ``(right, up, forward)``: (3, 3) float64, orthonormal, right-handed.

        ``forward`` points from the eye to the origin; ``up`` is world +Y projected onto the image
        plane (at elevation +-90, where that vanishes, the image's up is the object's back, +Z).
        """
        forward = -self.eye() / self.distance
        right = np.cross(forward, [0.0, 1.0, 0.0])
        norm = np.linalg.norm(right)
        if norm < 1e-9:  # looking straight down or up
            right = np.cross(forward, [0.0, 0.0, 1.0])
            norm = np.linalg.norm(right)
        right /= norm
        up = np.cross(right, forward)
        return np.stack([right, up, forward])


#: the three-quarter front view used for looking at models
THREE_QUARTER = View(azimuth=35.0, elevation=20.0)


def camera_rays(view: View, width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT) -> np.ndarray:
    """Unit direction of the ray through each pixel centre, row 0 at the top of the image.

    Returns
    -------
    directions : (height * width, 3) float64
        Row-major over the image (index ``row * width + col``), in world coordinates.
    """
    return _pixel_directions(width, height, view.fov) @ view.basis()


def _pixel_directions(width: int, height: int, fov: float) -> np.ndarray:
    """Unit ray directions in camera axes (right, up, forward): (height * width, 3) float64."""
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width} x {height}")
    half = np.tan(np.radians(fov) / 2)
    xs = ((np.arange(width) + 0.5) / width * 2 - 1) * half * width / height
    ys = (1 - (np.arange(height) + 0.5) / height * 2) * half
    gx, gy = np.meshgrid(xs, ys)
    cam = np.stack([gx.ravel(), gy.ravel(), np.ones(gx.size)], axis=1)
    cam /= np.linalg.norm(cam, axis=1, keepdims=True)
    return cam


def embree_intersector(mesh: trimesh.Trimesh):
    """The mesh's embree intersector, or a clear error when embree is not what trimesh uses."""
    try:
        from trimesh.ray.ray_pyembree import RayMeshIntersector
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise RuntimeError("the renderer needs embree: install the 'embreex' package") from exc
    ray = mesh.ray
    if not isinstance(ray, RayMeshIntersector):  # pragma: no cover - depends on the installation
        raise RuntimeError(f"trimesh is using {type(ray).__module__}.{type(ray).__name__} instead of "
                           "embree (far too slow to render); install the 'embreex' package")
    return ray


class MeshRenderer:
    """Renders one mesh from many viewpoints; the embree scene is built once.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Any mesh; winding and normals need not be consistent. Not modified (a copy is kept).
    width, height : int
        Image size in pixels (default 256 x 192).
    ambient : float
        Fraction of the light that reaches faces seen edge-on, in [0, 1].
    albedo : float
        Grey level of a face facing the camera, as a fraction of 255, in (0, 1); below 1 so the
        object stays distinguishable from the white background.
    background : int
        Grey level of pixels that miss the mesh (default 255).
    supersample : int
        Rays per pixel along each axis (1: one ray through the pixel centre). Above 1 the image is
        anti-aliased (the mean of ``supersample**2`` sub-pixels) and the mask marks pixels at least
        half covered, so edge pixels can be grey outside the mask.
    """

    def __init__(self, mesh: trimesh.Trimesh, *, width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT,
                 ambient: float = 0.15, albedo: float = 0.8, background: int = 255,
                 supersample: int = 1) -> None:
        if len(mesh.faces) == 0:
            raise ValueError("cannot render a mesh without faces")
        if not 0 <= ambient <= 1:
            raise ValueError(f"ambient must be in [0, 1], got {ambient}")
        if not 0 < albedo < 1:
            raise ValueError(f"albedo must be in (0, 1), got {albedo}")
        if not 0 <= background <= 255:
            raise ValueError(f"background must be in [0, 255], got {background}")
        if supersample < 1:
            raise ValueError(f"supersample must be at least 1, got {supersample}")
        self.width, self.height, self.supersample = int(width), int(height), int(supersample)
        self.ambient, self.albedo, self.background = float(ambient), float(albedo), int(background)
        self.mesh = trimesh.Trimesh(mesh.vertices.copy(), mesh.faces.copy(), process=False)
        self._normals = np.asarray(self.mesh.face_normals, dtype=np.float64)
        self._ray = embree_intersector(self.mesh)
        self._directions: dict[tuple[int, int, float], np.ndarray] = {}  # camera-axis rays by (w, h, fov)

    @overload
    def render(self, view: View = ..., *, return_mask: Literal[False] = ...) -> np.ndarray: ...

    @overload
    def render(self, view: View = ..., *, return_mask: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...

    def render(self, view: View = THREE_QUARTER, *, return_mask: bool = False):
        """Render the mesh from ``view``.

        Returns
        -------
        image : (height, width) uint8
            Grey levels; ``background`` where no ray hits the mesh.
        mask : (height, width) bool
            Only with ``return_mask=True``: True where the pixel's ray hits the mesh (with
            ``supersample`` > 1: where at least half of its sub-pixel rays do).
        """
        s = self.supersample
        level, hit = self._trace(view, self.width * s, self.height * s)
        if s == 1:
            image = np.where(hit, np.rint(level), self.background).astype(np.uint8)
        else:
            level = np.where(hit, level, float(self.background))
            image = np.rint(_block_mean(level, s)).astype(np.uint8)
            hit = _block_mean(hit.astype(np.float64), s) >= 0.5
        if return_mask:
            return image, hit
        return image

    def _trace(self, view: View, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Grey level (height, width) float64 (undefined off the mesh) and hit mask (height, width) bool."""
        key = (width, height, view.fov)
        if key not in self._directions:
            self._directions = {key: _pixel_directions(width, height, view.fov)}  # keep one: they are big
        directions = self._directions[key] @ view.basis()
        origins = np.broadcast_to(view.eye(), directions.shape)
        tri = self._ray.intersects_first(origins, directions)
        hit = tri >= 0
        lambert = np.abs(self._normals[np.where(hit, tri, 0)] @ view.basis()[2])
        level = 255.0 * self.albedo * (self.ambient + (1.0 - self.ambient) * lambert)
        return level.reshape(height, width), hit.reshape(height, width)

    def render_views(self, views: list[View]) -> np.ndarray:
        """Render each of ``views``: (len(views), height, width) uint8."""
        out = np.empty((len(views), self.height, self.width), dtype=np.uint8)
        for i, view in enumerate(views):
            out[i] = self.render(view)
        return out


def _block_mean(values: np.ndarray, s: int) -> np.ndarray:
    """Mean over s x s blocks: (h * s, w * s) -> (h, w) float64."""
    h, w = values.shape[0] // s, values.shape[1] // s
    return values.reshape(h, s, w, s).mean(axis=(1, 3))


@overload
def render(vertices: np.ndarray, faces: np.ndarray, view: View = ..., *, width: int = ..., height: int = ...,
           supersample: int = ..., return_mask: Literal[False] = ...) -> np.ndarray: ...


@overload
def render(vertices: np.ndarray, faces: np.ndarray, view: View = ..., *, width: int = ..., height: int = ...,
           supersample: int = ..., return_mask: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...


def render(vertices: np.ndarray, faces: np.ndarray, view: View = THREE_QUARTER, *,
           width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT, supersample: int = 1,
           return_mask: bool = False):
    """Render a triangle mesh once; see ``MeshRenderer`` (faster for many views of one mesh).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    view : View
    width, height, supersample : int
        As for ``MeshRenderer``.
    return_mask : bool

    Returns
    -------
    image : (height, width) uint8
    mask : (height, width) bool, only with ``return_mask=True``
    """
    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64),
                           process=False)
    renderer = MeshRenderer(mesh, width=width, height=height, supersample=supersample)
    if return_mask:
        return renderer.render(view, return_mask=True)
    return renderer.render(view)
