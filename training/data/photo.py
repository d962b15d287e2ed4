"""Photo-like renders (domain randomisation): colour, texture, lights, background, sensor.

The paper's training images are grey Lambert renders with a headlight on white, so their grey
levels encode the surface normal alone; a photo has colours, textures, highlights, several lights,
a background and a camera. ``render_photo`` draws all of that at random per sample, from the
sample's own generator, on the same embree ray caster as ``training.render``:

- appearance: 1-4 colour regions (the faces nearest to random seed points, mirror-symmetric
  across X = 0), each a random base colour times a procedural texture of the 3-D hit point
  (smooth noise, stripes or a checker);
- light: an ambient term and 1-3 directional lights of random direction and intensity,
  Blinn-Phong specular highlights, and a hard shadow of the first light (one more ray a pixel);
- camera: a roll of a few degrees, field of view 20-50 degrees at the distance that frames the
  object alike, and now and then a shift that truncates the object at the frame edge;
- scene: a random background (gradient, smooth noise, "dead leaves" discs, stripes), often a
  floor under the object (a textured plane at its lowest point, fading into the background
  towards the horizon) that takes the object's soft shadow of the first light and a soft contact
  shadow beneath it, and now and then an occluder in front of part of the object;
- sensor: gamma and contrast jitter, blur, noise, and a JPEG round trip.

It returns the RGB picture and the object's visible mask (the truth the tests and a mask-aware
writer can use). ``training.data.write`` then treats it as the service treats a photo: the same
grey conversion as decoding, the service's own GrabCut, the same preprocessing.
"""
from __future__ import annotations

import io
from dataclasses import dataclass

import cv2
import numpy as np
import trimesh
from PIL import Image

from training.render import MeshRenderer, View, _pixel_directions


@dataclass(frozen=True)
class PhotoSettings:
    """Ranges of the randomisation (``render_photo``); every draw is uniform in its range."""

    regions: tuple[int, int] = (1, 4)
    texture_strength: tuple[float, float] = (0.0, 0.45)
    ambient: tuple[float, float] = (0.1, 0.45)
    lights: tuple[int, int] = (1, 3)
    specular: tuple[float, float] = (0.0, 0.6)
    shininess: tuple[float, float] = (8.0, 64.0)
    shadow: float = 0.7  # probability of the first light's hard shadow
    floor: float = 0.6  # probability of a floor plane under the object, with its shadows
    floor_shadow: tuple[float, float] = (0.3, 0.8)  # how dark the object's shadows on the floor are
    roll: float = 6.0  # degrees, either way
    fov: tuple[float, float] = (20.0, 50.0)
    truncate: float = 0.1  # probability of a shift that cuts the object at the frame edge
    occlude: float = 0.15  # probability of an occluder in front of part of the object
    gamma: tuple[float, float] = (0.7, 1.4)
    contrast: tuple[float, float] = (0.7, 1.2)
    blur: tuple[float, float] = (0.0, 1.2)  # Gaussian sigma in pixels
    noise: tuple[float, float] = (0.0, 8.0)  # grey levels
    jpeg: tuple[int, int] = (35, 95)


DEFAULT_PHOTO = PhotoSettings()


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def framed(view: View, fov: float) -> View:
    """``view`` with field of view ``fov`` at the distance that keeps the object's size in the image."""
    d = view.distance * np.tan(np.radians(view.fov) / 2) / np.tan(np.radians(fov) / 2)
    return View(azimuth=view.azimuth, elevation=view.elevation, distance=float(d), fov=float(fov))


def region_of_faces(mesh: trimesh.Trimesh, rng: np.random.Generator, count: int) -> np.ndarray:
    """(faces,) int: the colour region of each face, the nearest of ``count`` random seed points
    (distances on |x|, so the regions are mirror-symmetric across X = 0)."""
    centres = np.asarray(mesh.triangles_center)
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    seeds = rng.uniform(lo, hi, (count, 3))
    folded = centres.copy()
    folded[:, 0] = np.abs(folded[:, 0])
    seeds[:, 0] = np.abs(seeds[:, 0])
    return np.argmin(np.linalg.norm(folded[:, None] - seeds[None], axis=2), axis=1)


def _colours(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) float in [0, 1]: random colours, from grey to saturated (most objects are not vivid)."""
    grey = rng.uniform(0.05, 0.9, (n, 1))
    saturation = rng.uniform(0.0, 1.0, (n, 1)) ** 2
    return np.clip(grey + saturation * (rng.uniform(0.0, 1.0, (n, 3)) - grey), 0.0, 1.0)


def texture(points: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(n,) float in [0, 1]: a procedural texture of 3-D points (n, 3): smooth noise, stripes or a checker."""
    kind = int(rng.integers(3))
    if kind == 0:  # a few random sinusoids: smooth noise
        freqs = rng.normal(0.0, 12.0, (4, 3))
        phases = rng.uniform(0, 2 * np.pi, 4)
        t = np.sin(points @ freqs.T + phases).mean(axis=1)
        return (t + 1) / 2
    if kind == 1:  # stripes along a random direction
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        return (np.sin(points @ direction * rng.uniform(20, 80)) > 0).astype(np.float64)
    size = rng.uniform(0.03, 0.12)
    return (np.floor(points / size).astype(np.int64).sum(axis=1) % 2).astype(np.float64)


def background(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """(height, width, 3) float64 in [0, 255]: a gradient, smooth noise, dead-leaves discs, stripes."""
    a, b = 255.0 * _colours(rng, 2)
    ramp = np.linspace(0.0, 1.0, height)[:, None, None] if rng.random() < 0.6 else \
        np.linspace(0.0, 1.0, width)[None, :, None]
    img = np.broadcast_to(a + (b - a) * ramp, (height, width, 3)).astype(np.float64).copy()
    coarse = rng.normal(0, rng.uniform(5, 30), (int(rng.integers(3, 10)), int(rng.integers(3, 10)), 3))
    img += cv2.resize(coarse, (width, height), interpolation=cv2.INTER_CUBIC)
    yy, xx = np.mgrid[:height, :width]
    leaves = int(rng.integers(0, 30)) if rng.random() < 0.6 else 0
    for colour in 255.0 * _colours(rng, leaves):  # dead leaves: discs of random colours, in layers
        cy, cx = rng.uniform(0, height), rng.uniform(0, width)
        r = rng.uniform(3, max(height, width) / 6)
        img[(yy - cy) ** 2 + (xx - cx) ** 2 <= r * r] = colour
    if rng.random() < 0.3:  # stripes (blinds, tiles, railings)
        period = rng.uniform(6, 40)
        img[(xx // period).astype(int) % 2 == 0] *= rng.uniform(0.5, 0.9)
    return np.clip(img, 0, 255)


def render_photo(mesh: trimesh.Trimesh, view: View, rng: np.random.Generator, *, width: int, height: int,
                 settings: PhotoSettings = DEFAULT_PHOTO,
                 renderer: MeshRenderer | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A photo-like picture of ``mesh`` from about ``view`` (module docstring).

    Returns
    -------
    rgb : (height, width, 3) uint8
    mask : (height, width) bool, the object's visible pixels (occluders and truncation removed)
    """
    s = settings
    renderer = renderer or MeshRenderer(mesh, width=width, height=height)
    cam = framed(view, _uniform(rng, s.fov))
    roll = np.radians(rng.uniform(-s.roll, s.roll))
    spin = np.array([[np.cos(roll), np.sin(roll), 0.0], [-np.sin(roll), np.cos(roll), 0.0], [0.0, 0.0, 1.0]])
    basis = spin @ cam.basis()
    directions = _pixel_directions(width, height, cam.fov) @ basis
    eye = cam.eye()
    ray = renderer._ray
    tri, pixel_rays, points = ray.intersects_id(np.broadcast_to(eye, directions.shape), directions,
                                                multiple_hits=False, return_locations=True)
    hit = np.zeros(len(directions), bool)
    hit[pixel_rays] = True
    # colours per face: base colour of its region times its texture
    regions = region_of_faces(renderer.mesh, rng, int(rng.integers(s.regions[0], s.regions[1] + 1)))
    base = _colours(rng, regions.max() + 1)
    strength = _uniform(rng, s.texture_strength)
    albedo = base[regions[tri]] * (1 - strength * texture(points, rng))[:, None]
    # shading: ambient + lights (two-sided normals, facing the camera), Blinn-Phong, one shadow
    normals = renderer._normals[tri]
    view_dir = -directions[pixel_rays]
    normals = np.where((np.sum(normals * view_dir, axis=1) < 0)[:, None], -normals, normals)
    ambient = _uniform(rng, s.ambient)
    shade = np.full((len(tri), 1), ambient)
    spec = np.zeros((len(tri), 1))
    ks, shininess = _uniform(rng, s.specular), _uniform(rng, s.shininess)
    lights = []
    for k in range(int(rng.integers(s.lights[0], s.lights[1] + 1))):
        light = rng.normal(size=3) + [0.0, 1.0, 0.0] + 0.5 * view_dir.mean(axis=0)  # mostly from above
        light /= np.linalg.norm(light)
        power = rng.uniform(0.4, 1.0)
        lights.append((light, power))
        lit = np.clip(normals @ light, 0, None)[:, None]
        if k == 0 and rng.random() < s.shadow:
            origins = points + 1e-4 * normals
            blocked = ray.intersects_any(origins, np.broadcast_to(light, origins.shape))
            lit[blocked] = 0.0
        half = light + view_dir
        half /= np.linalg.norm(half, axis=1, keepdims=True)
        shade += power * lit
        spec += power * ks * np.clip(np.sum(normals * half, axis=1), 0, None)[:, None] ** shininess * (lit > 0)
    layer = np.zeros((height * width, 3))
    layer[pixel_rays] = 255.0 * (albedo * shade + spec)
    layer = layer.reshape(height, width, 3)
    mask = hit.reshape(height, width)
    cover = mask.copy()  # the object and the floor: what the background shows behind
    if rng.random() < s.floor:
        floor_rgb, on_floor = _floor(renderer, eye, directions, hit, lights, ambient, rng, s)
        layer = np.where(on_floor[..., None], floor_rgb, layer)
        cover |= on_floor
    if rng.random() < s.truncate:
        layer, mask, cover = _shift([layer, mask, cover], rng)
    img = np.where(cover[..., None], layer, background(rng, height, width))
    if rng.random() < s.occlude:
        img, mask = _occlude(img, mask, rng)
    return _sensor(img, rng, s), mask


def _floor(renderer: MeshRenderer, eye: np.ndarray, directions: np.ndarray, hit: np.ndarray, lights: list,
           ambient: float, rng: np.random.Generator, s: PhotoSettings) -> tuple[np.ndarray, np.ndarray]:
    """(rgb (h, w, 3) float64, floor pixels (h, w) bool) of a textured floor plane at the object's
    lowest point: lit by the lights, darkened by the object's soft shadow of the first light and by
    a soft contact shadow beneath it (the object seen from straight above), fading into the
    background colour towards the horizon."""
    h, w = renderer.height, renderer.width
    y0 = float(renderer.mesh.vertices[:, 1].min())
    dy = directions[:, 1]
    t = np.where(dy < -1e-6, (y0 - eye[1]) / np.where(dy < -1e-6, dy, -1.0), np.inf)
    plane = (t > 0) & np.isfinite(t)  # rays that meet the floor, behind the object or not
    on = plane & ~hit
    every = eye + t[plane, None] * directions[plane]
    points = every[on[plane]]
    albedo = _colours(rng, 1)[0] * (1 - _uniform(rng, (0.0, 0.5)) * texture(points, rng))[:, None]
    shade = np.full(len(points), ambient)
    darkness = _uniform(rng, s.floor_shadow)
    origins = every + [0.0, 1e-4, 0.0]
    ray = renderer._ray

    def blurred(direction: np.ndarray, sigma: float) -> np.ndarray:
        """How much of the floor around each visible floor pixel the object hides from ``direction``."""
        blocked = np.zeros(h * w)
        blocked[plane] = ray.intersects_any(origins, np.broadcast_to(direction, origins.shape))
        return cv2.GaussianBlur(blocked.reshape(h, w), (0, 0), sigma).ravel()[on]

    for k, (light, power) in enumerate(lights):
        lit = np.full(len(points), max(float(light[1]), 0.0))
        if k == 0 and light[1] > 0.05:  # the first light casts the object's shadow, softened
            lit *= 1 - darkness * blurred(light, rng.uniform(0.5, 3.0))
        shade += power * lit
    # contact shadow: the object's footprint (seen from straight above), blurred
    shade *= 1 - 0.8 * darkness * np.clip(1.5 * blurred(np.array([0.0, 1.0, 0.0]), 4.0), 0, 1)
    rgb = np.zeros((h * w, 3))
    rgb[on] = 255.0 * albedo * shade[:, None]
    # fog towards the horizon, so the plane ends in the background rather than at a hard line
    fade = np.zeros(h * w)
    fade[on] = np.clip((t[on] - 3.0) / rng.uniform(3.0, 12.0), 0, 1)
    fog = 255.0 * _colours(rng, 1)[0]
    rgb = rgb * (1 - fade[:, None]) + fog * fade[:, None]
    return rgb.reshape(h, w, 3), on.reshape(h, w)


def _shift(layers: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
    """The layers (the object's picture and masks) moved by up to 30 % of the frame; what leaves it
    is cut off, and what wraps round is neither object nor floor."""
    h, w = layers[0].shape[:2]
    dy, dx = int(rng.uniform(-0.3, 0.3) * h), int(rng.uniform(-0.3, 0.3) * w)
    edge = np.zeros((h, w), bool)
    if dy > 0:
        edge[:dy] = True
    elif dy < 0:
        edge[dy:] = True
    if dx > 0:
        edge[:, :dx] = True
    elif dx < 0:
        edge[:, dx:] = True
    moved = [np.roll(a, (dy, dx), axis=(0, 1)) for a in layers]
    for a in moved[1:]:
        a[edge] = False
    return moved


def _occlude(img: np.ndarray, mask: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return img, mask
    oh = max(2, int((rows[-1] - rows[0]) * rng.uniform(0.15, 0.45)))
    ow = max(2, int((cols[-1] - cols[0]) * rng.uniform(0.15, 0.45)))
    y0 = int(rng.integers(rows[0], max(rows[0] + 1, rows[-1] - oh)))
    x0 = int(rng.integers(cols[0], max(cols[0] + 1, cols[-1] - ow)))
    img, mask = img.copy(), mask.copy()
    img[y0:y0 + oh, x0:x0 + ow] = rng.uniform(0, 255, 3)
    mask[y0:y0 + oh, x0:x0 + ow] = False
    return img, mask


def _sensor(img: np.ndarray, rng: np.random.Generator, s: PhotoSettings) -> np.ndarray:
    """Gamma and contrast jitter, blur, noise and a JPEG round trip: (h, w, 3) uint8."""
    x = np.clip(img, 0, 255) / 255.0
    x = x ** _uniform(rng, s.gamma)
    x = (x - 0.5) * _uniform(rng, s.contrast) + 0.5
    x = np.clip(x * 255.0, 0, 255).astype(np.float32)
    sigma = _uniform(rng, s.blur)
    if sigma > 0.05:
        x = cv2.GaussianBlur(x, (0, 0), sigma)
    x = x + rng.normal(0, _uniform(rng, s.noise), x.shape).astype(np.float32)
    buf = io.BytesIO()
    Image.fromarray(np.clip(x, 0, 255).astype(np.uint8)).save(buf, format="JPEG",
                                                                 quality=int(rng.integers(s.jpeg[0], s.jpeg[1] + 1)))
    with Image.open(io.BytesIO(buf.getvalue())) as im:
        return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
