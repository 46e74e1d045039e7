"""``froth render RUN_DIR``: physically based pictures of a run, in layers (the paper's Fig. 4).

Each frame is rendered by Blender's Cycles (``froth.cycles``, the default: denoised by Open
Image Denoise with albedo and normal passes) or by Mitsuba 3 (``renderer="mitsuba"``: its
``scalar_rgb`` variant, a CPU path tracer that runs on any Python; the LLVM variants need a
newer LLVM than many systems have) with a volumetric path tracer, into these layers, each a
PNG with an alpha channel:

- ``liquid``: the liquid's surface (``surface_NNNNN.ply``, reconstructed by splashsurf; made on
  the fly when missing) as a dielectric holding an absorbing medium: amber and clear for ale,
  near black for stout;
- ``bubbles``: the bubbles in the liquid, each a sphere of its radius: gas in liquid, an
  index-matched interface (gas inside, liquid outside, the liquid's absorbing medium around
  it), not an opaque ball. Inside or outside is decided against the liquid's surface itself (a
  ray's crossings), so a bubble is never drawn as gas where the picture shows air or as foam
  where it shows liquid;
- ``foam``: the bubbles outside the liquid. Mitsuba draws each as a thin liquid film, white
  (cream for stout) and slightly translucent, more opaque when the simulation marks it dry;
  Cycles draws the head's dry bubbles as one scattering medium, with such films only at its
  boundary and for the wet ones (``froth.cycles``);
- ``glass``: the solids: glasses and tanks as dielectric shells (index 1.5) from the same
  profile and walls the simulation uses, other bodies as grey plastic, at their pose at the
  frame's time;
- ``composite``: all of them in one scene, with the floor: light refracts through the glass
  into the liquid and around the bubbles, which compositing flat layers cannot do; in Cycles
  the liquid and a glass share one interface where they touch (``froth.contact``).

The light is an environment map (a studio: a soft box above, two strip lights behind to
either side, a dim floor-coloured lower half) plus the floor in the composite. Layers are
rendered over a transparent background: the environment lights them but is not seen directly.

Frames whose requested layers exist, newer than the frame's files, are skipped unless
``force``; settings that differ from those the frames were made with (look, camera, size,
samples) re-render them. Each PNG is written to a temporary name and renamed.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from froth import contact
from froth.frames import RunDirError, dir_name, frame_numbers, positions, read_ply, run_scene, up_to_date, write_atomic
from froth.surface import mesh_ply_bytes, parse_frames, read_mesh_ply, surfaces

LAYERS = ("liquid", "bubbles", "foam", "glass", "composite")
VARIANT = "scalar_rgb"

IOR_GAS = 1.000293
# Liquid surface to solid surface [m]: over Mitsuba's self-intersection offset (about 1e-4 of
# the scene's scale), so the two interfaces stay apart.
WALL_GAP = 2.5e-4
IOR_GLASS = 1.5


@dataclass(frozen=True)
class Look:
    """Materials of a liquid and its bubbles."""

    # Absorption coefficient of the liquid [1/m] in linear R, G, B: the transmittance through a
    # depth d is exp(-sigma d).
    absorption: tuple[float, float, float]
    ior: float
    # Diffuse colour of foam (bubbles outside the liquid).
    foam: tuple[float, float, float]
    # Bubbles inside the liquid: "gas" = index-matched dielectric interface; "cream" = they
    # scatter like the dense microbubble surge of a nitrogenated stout (diffuse, `foam` colour).
    in_liquid: str


# Ale: an amber beer, about EBC 15: through its 8 cm glass it keeps 85 % of red, 45 % of green,
# 8 % of blue. Stout: a centimetre passes under 1 % (a ruby glint at the thinnest edges).
LOOKS = {
    "ale": Look(absorption=(2.0, 10.0, 31.6), ior=1.345, foam=(0.92, 0.90, 0.84), in_liquid="gas"),
    "stout": Look(absorption=(160.0, 380.0, 520.0), ior=1.345, foam=(0.86, 0.74, 0.55), in_liquid="cream"),
    "champagne": Look(absorption=(0.6, 1.3, 6.4), ior=1.34, foam=(0.95, 0.95, 0.93), in_liquid="gas"),
    "water": Look(absorption=(0.45, 0.06, 0.015), ior=1.333, foam=(0.95, 0.96, 0.97), in_liquid="gas"),
}


@dataclass(frozen=True)
class Quality:
    long_edge: int  # pixels of the image's longer side
    spp: int  # samples per pixel
    max_depth: int  # path length (dielectrics need many bounces)


FINAL = Quality(long_edge=960, spp=128, max_depth=32)
PREVIEW = Quality(long_edge=320, spp=12, max_depth=16)
# Cycles denoises (Open Image Denoise with albedo and normal passes), so it needs far fewer
# samples for the same error (docs/design/rendering.md, "Choosing the renderer").
CYCLES_FINAL = Quality(long_edge=960, spp=8, max_depth=32)
# A preview at 2 samples, denoised, is 18x closer to the converged frame than raw and 4x closer
# than Mitsuba's 12-sample preview (relative MSE 0.0078 against 0.14 and 0.030; 8 denoised
# samples: 0.0057), at a third of the 8-sample frame's time.
CYCLES_PREVIEW = Quality(long_edge=320, spp=2, max_depth=16)
RENDERERS = ("cycles", "mitsuba")


@dataclass(frozen=True)
class Camera:
    name: str
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float  # horizontal [deg]
    aspect: float  # width / height


class RenderError(RunDirError):
    """A render that cannot be made (the message says why)."""


def _mitsuba():
    try:
        import mitsuba as mi
    except ImportError as e:  # pragma: no cover - the render extra brings it, and the command line checks first
        raise RenderError(f"Mitsuba 3 is not installed ({e}): pip install 'froth[render]', or run scripts/setup.sh") from None
    if mi.variant() != VARIANT:
        mi.set_variant(VARIANT)
    return mi


def default_camera(meshes: list, aspect: float | None = None, aspect_limits=(0.62, 1.9), elevation_deg: float = 12.0) -> Camera:
    """A side view (from -y) that fits the glasses and tanks (or every solid) in the frame; the
    image's `aspect` (width / height) follows their shape unless given."""
    pick = [v for _, kind, v, _ in meshes if kind in ("glass", "container")] or [v for _, _, v, _ in meshes]
    if not pick:
        raise RenderError("the scene has no solid to frame; give a [[render.camera]] in the scene file")
    pts = np.vstack(pick)
    lo, hi = pts.min(0), pts.max(0)
    c = 0.5 * (lo + hi)
    size = hi - lo
    w, h, depth = float(size[0]), float(size[2]), float(size[1])
    if aspect is None:
        aspect = float(np.clip(w / h, *aspect_limits)) if h > 0 else 1.0
    fov = 28.0
    th = math.tan(math.radians(fov) / 2)
    tv = th / aspect
    margin = 1.18
    d = max(margin * w / 2 / th, margin * h / 2 / tv) + depth / 2
    e = math.radians(elevation_deg)
    pos = c + d * np.array([0.0, -math.cos(e), math.sin(e)])
    return Camera("default", tuple(pos), tuple(c), (0.0, 0.0, 1.0), fov, aspect)


def scene_camera(scene, meshes, name: str | None, aspect: float | None = None) -> Camera:
    cams = scene.cameras()
    auto = default_camera(meshes, aspect)
    if name in (None, "", "default") and not cams:
        return auto
    if name in (None, ""):
        name = cams[0][0]
    for n, p, t, u, fov in cams:
        if n == name:
            return Camera(n, tuple(p), tuple(t), tuple(u), fov, auto.aspect)
    if name == "default":
        return auto
    allowed = ", ".join(["default"] + [c[0] for c in cams])
    raise RenderError(f"--camera '{name}': the scene has no such camera; allowed: {allowed}")


def parse_size(size) -> tuple[int, int] | int | None:
    """`--size`: N (the longer side; the other follows the camera) or WxH, in pixels."""
    if size is None or isinstance(size, (int, tuple)):
        parts = size if isinstance(size, tuple) else ((size,) if size is not None else ())
    else:
        try:
            parts = tuple(int(x) for x in str(size).lower().split("x"))
        except ValueError:
            raise RenderError(f"--size '{size}': not N or WxH in pixels (e.g. 960 or 1920x1080)") from None
    if not parts:
        return None
    if len(parts) > 2 or not all(16 <= p <= 8192 for p in parts):
        raise RenderError(f"--size '{size}': allowed 16 to 8192 pixels, as N (the longer side) or WxH")
    return parts if len(parts) == 2 else parts[0]


def image_size(cam: Camera, q: Quality, long_edge: int | None = None) -> tuple[int, int]:
    """Width and height in pixels for a longer side, both even (H.264 needs even sizes)."""
    L = long_edge or q.long_edge
    if cam.aspect >= 1:
        w, h = L, L / cam.aspect
    else:
        w, h = L * cam.aspect, L
    return max(2, int(round(w / 2)) * 2), max(2, int(round(h / 2)) * 2)


def studio_radiance(elev: np.ndarray, strip_offsets) -> np.ndarray:
    """The studio's radiance (grey, linear) at elevations `elev` [rad], one map for both
    renderers: dim neutral walls, darker below the horizon; a large soft box overhead; vertical
    strip lights, where the angular distances in azimuth from a strip (`strip_offsets`, one
    array per strip, [rad]) are small. Each renderer's map gives the directions its own way."""
    out = np.where(elev > 0, 0.18 + 0.12 * np.sin(elev), 0.06)
    out = np.where(math.pi / 2 - elev < math.radians(28), 6.0, out)
    for d in strip_offsets:
        out = np.where((d < math.radians(6)) & (elev > math.radians(-5)) & (elev < math.radians(50)), 4.0, out)
    return out


def studio_envmap(mi, width: int = 256) -> object:
    """A studio environment as a lat-long bitmap (z up after the emitter's transform)."""
    h = width // 2
    # Mitsuba's envmap: v runs from the +y pole (top row) to -y; with the emitter rotated so its
    # y is world z, the top row is straight up.
    theta = (np.arange(h) + 0.5) / h * math.pi  # from the zenith
    phi = (np.arange(width) + 0.5) / width * 2 * math.pi
    T, P = np.meshgrid(theta, phi, indexing="ij")
    # Two vertical strip lights at azimuths 55 and 125 degrees of the emitter's frame (the camera
    # looks along +y from -y).
    strips = [np.abs(((P - az + math.pi) % (2 * math.pi)) - math.pi) for az in (math.radians(55), math.radians(125))]
    img = np.repeat(studio_radiance(math.pi / 2 - T, strips)[..., None], 3, axis=-1).astype(np.float32)
    return mi.Bitmap(img)


def points_inside(mi, surface: Path | None, x: np.ndarray) -> np.ndarray:
    """Whether each point of `x` is inside the closed mesh in `surface`: odd crossings of a ray."""
    inside = np.zeros(len(x), dtype=bool)
    if surface is None or len(x) == 0:
        return inside
    scene = mi.load_dict({"type": "scene", "liquid": {"type": "ply", "filename": str(surface)}})
    top = float(scene.bbox().max[2])
    # A slightly tilted direction, so a ray never runs along a mesh edge.
    d = np.array([0.0123, 0.0371, 1.0])
    d /= np.linalg.norm(d)
    dv = mi.ScalarVector3f(*d)
    for i, p in enumerate(x):
        if p[2] > top:
            continue
        o = mi.ScalarPoint3f(*map(float, p))
        n = 0
        for _ in range(256):
            si = scene.ray_intersect(mi.ScalarRay3f(o, dv))
            if not si.is_valid():
                break
            n += 1
            o = si.p + dv * 1e-7
        inside[i] = n % 2 == 1
    return inside


def _rgb(c) -> dict:
    return {"type": "rgb", "value": [float(x) for x in c]}


def _foam_bsdf(color, dry: bool) -> dict:
    # A foam bubble's film scatters light many times: mostly diffuse, partly seen through.
    # Dry foam (drained films, packed) is whiter and more opaque than a wet bubble at the surface.
    diffuse = 0.8 if dry else 0.45
    return {
        "type": "blendbsdf",
        "weight": 1.0 - diffuse,
        "bsdf_0": {"type": "diffuse", "reflectance": _rgb(color)},
        "bsdf_1": {"type": "thindielectric", "int_ior": 1.34, "ext_ior": 1.0},
    }


@dataclass
class FrameData:
    surface: Path | None  # the liquid's surface mesh (None: no liquid)
    bubble_x: np.ndarray
    bubble_r: np.ndarray
    bubble_dry: np.ndarray
    bubble_inside: np.ndarray  # inside the liquid's surface (gas in liquid) or not (foam)
    solids: list  # (name, kind, PLY path)
    floor_z: float
    # Where the liquid touches the solids (``froth.contact``): its triangles in the wall band
    # (None: none) and, per solid index, the wet map of a glass's or tank's inner wall.
    wall_faces: np.ndarray | None = None
    wet: dict = field(default_factory=dict)


def _spheres(prefix: str, x: np.ndarray, r: np.ndarray, bsdf: dict, exterior: dict | None = None) -> dict:
    out = {}
    for i in range(len(x)):
        s = {"type": "sphere", "center": [float(c) for c in x[i]], "radius": float(r[i]), "bsdf": bsdf}
        if exterior is not None:
            s["exterior"] = exterior
        out[f"{prefix}{i}"] = s
    return out


def build_scene(mi, frame: FrameData, look: Look, cam: Camera, layer: str, size: tuple[int, int], q: Quality, spp: int, env) -> dict:
    """The Mitsuba scene dict of one layer of one frame."""
    w, h = size
    eye, tgt, up = (mi.ScalarPoint3f(*map(float, c)) for c in (cam.position, cam.target, cam.up))
    sc: dict = {
        "type": "scene",
        # Layers hide the environment seen straight from the camera: transparent background.
        "integrator": {"type": "volpath", "max_depth": q.max_depth, "hide_emitters": layer != "composite"},
        "sensor": {
            "type": "perspective",
            "fov": float(cam.fov),
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=tgt, up=up),
            "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgba", "rfilter": {"type": "gaussian"}},
            "sampler": {"type": "independent", "sample_count": int(spp)},
        },
        "env": {"type": "envmap", "bitmap": env, "to_world": mi.ScalarTransform4f().rotate(axis=[1, 0, 0], angle=90)},
        "liquid_medium": {
            "type": "homogeneous",
            "albedo": _rgb((0.0, 0.0, 0.0)),
            # Mitsuba takes an RGB in [0, 1] and a scale.
            "sigma_t": _rgb(np.divide(look.absorption, max(look.absorption))),
            "scale": float(max(look.absorption)),
        },
    }
    medium = {"type": "ref", "id": "liquid_medium"}
    want = {"liquid", "bubbles", "foam", "glass"} if layer == "composite" else {layer}
    if "liquid" in want and frame.surface is not None:
        sc["liquid"] = {
            "type": "ply",
            "filename": str(frame.surface),
            "bsdf": {"type": "dielectric", "int_ior": look.ior, "ext_ior": 1.0},
            "interior": medium,
        }
    inside = frame.bubble_inside
    x, r = frame.bubble_x, frame.bubble_r
    if "bubbles" in want and len(frame.bubble_x):
        if look.in_liquid == "gas":
            # Gas in liquid: the interface's index ratio is liquid to gas, and the liquid's
            # absorbing medium surrounds the bubble when the liquid is in the picture.
            gas = {"type": "dielectric", "int_ior": IOR_GAS, "ext_ior": look.ior}
            ext = medium if "liquid" in want and frame.surface is not None else None
            sc.update(_spheres("gas", x[inside], r[inside], gas, ext))
        else:
            cream = {"type": "diffuse", "reflectance": _rgb(look.foam)}
            sc.update(_spheres("gas", x[inside], r[inside], cream))
    if "foam" in want and len(frame.bubble_x):
        # Mitsuba draws the head as its bubbles (Cycles as a scattering medium, froth.cycles).
        for dry in (True, False):
            sel = ~inside & (frame.bubble_dry == dry)
            sc.update(_spheres(f"foam{int(dry)}_", x[sel], r[sel], _foam_bsdf(look.foam, dry)))
    if "glass" in want:
        for k, (name, kind, path) in enumerate(frame.solids):
            if kind in ("glass", "container"):
                bsdf = {"type": "dielectric", "int_ior": IOR_GLASS, "ext_ior": 1.0}
            else:
                bsdf = {"type": "plastic", "diffuse_reflectance": _rgb((0.55, 0.56, 0.58)), "int_ior": 1.5}
            sc[f"solid{k}"] = {"type": "ply", "filename": str(path), "bsdf": bsdf}
    if layer == "composite":
        span = 40.0 * max(1e-3, float(np.linalg.norm(np.subtract(cam.position, cam.target))))
        sc["floor"] = {
            "type": "rectangle",
            "to_world": mi.ScalarTransform4f().translate([float(cam.target[0]), float(cam.target[1]), frame.floor_z]).scale(span),
            "bsdf": {"type": "diffuse", "reflectance": _rgb((0.06, 0.06, 0.065))},
        }
    return sc


def _to_png(mi, img, path: Path) -> None:
    """Linear RGBA render -> sRGB 8-bit PNG with alpha, encoded in memory and written atomically
    (`write_atomic`: a full disk fails loudly and leaves no half image)."""
    import io

    from PIL import Image

    bmp = mi.Bitmap(img, channel_names=["R", "G", "B", "A"]) if not isinstance(img, mi.Bitmap) else img
    bmp = bmp.convert(mi.Bitmap.PixelFormat.RGBA, mi.Struct.Type.UInt8, srgb_gamma=True)
    buf = io.BytesIO()
    Image.fromarray(np.array(bmp, copy=True).reshape(bmp.height(), bmp.width(), 4), "RGBA").save(buf, format="PNG")
    write_atomic(path, buf.getvalue())


def _write_temporary(path: Path, data: bytes) -> None:
    try:
        path.write_bytes(data)
    except OSError as e:
        raise OSError(e.errno, f"cannot write {path} (a temporary file of the render): {e.strerror or e}") from None


def frame_files(run_dir: Path, k: int) -> list[Path]:
    """What a render of frame `k` is made from: its liquid, bubbles and surface."""
    return [run_dir / f"{kind}_{k:05d}.ply" for kind in ("liquid", "bubbles", "surface")]


def load_frame(mi, run_dir: Path, k: int, scene, time: float, tmp: Path, solid_set=None, segments: int = 160) -> FrameData:
    """Frame `k` at `time` ready to render: its surface (pulled out of the solids), bubbles
    (classified against that surface) and solid meshes, written under `tmp`. `solid_set`:
    `scene.solids()`, built once per run of frames (made here if not given)."""
    surface = run_dir / f"surface_{k:05d}.ply"
    if not up_to_date([surface], [run_dir / f"liquid_{k:05d}.ply"]):
        surfaces(run_dir, str(k), progress=False)
    # Read (and so checked) before Mitsuba sees it: Mitsuba takes any PLY.
    v, t, n = read_mesh_ply(surface, normals=True) if surface.exists() else (None, np.zeros((0, 3)), None)
    has_liquid = len(t) > 0
    bx, br, bd = np.zeros((0, 3)), np.zeros(0), np.zeros(0, bool)
    bpath = run_dir / f"bubbles_{k:05d}.ply"
    if bpath.exists():
        cols = read_ply(bpath)
        if len(cols["x"]):
            bx = positions(cols)
            br = cols["radius"].astype(np.float64)
            bd = cols["dry"].astype(bool)
    meshes = scene.solid_meshes(time, segments)
    wall, wet = None, {}
    if has_liquid and meshes:
        # The reconstructed surface reaches a little past the particles, into a glass wall: pull
        # it back to WALL_GAP outside the solids, so that liquid and glass never overlap (two
        # overlapping dielectrics confuse which medium a ray is in).
        surface = tmp / f"liquid_at_walls_{k:05d}.ply"
        solid_set = solid_set or scene.solids()
        _write_temporary(surface, mesh_ply_bytes(solid_set.push_out(v, time, WALL_GAP), t, n))
        # Where it touches them, one interface (froth.contact).
        pb = solid_set.push_out(v, time, contact.WALL_BAND)
        band = contact.wall_band(v, pb)
        if band.any():
            wall = contact.wall_faces(t, band)
            d = pb[band] - v[band]
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
            for i, (_, kind, sv, _) in enumerate(meshes):
                if kind in ("glass", "container"):
                    m = contact.wet_map(pb[band], d, sv)
                    if m is not None:
                        wet[i] = m
    solids = []
    floor = math.inf
    for i, (name, kind, v, t) in enumerate(meshes):
        p = tmp / f"solid{i}_{k:05d}.ply"
        # No normals: Mitsuba smooths them per vertex, within each profile edge's rings.
        _write_temporary(p, mesh_ply_bytes(v, t))
        solids.append((name, kind, p))
        floor = min(floor, float(v[:, 2].min()))
    if not math.isfinite(floor):
        floor = 0.0
    # Inside or outside against the surface as splashsurf made it: a bubble at the glass, its
    # centre closer to the wall than the pulled-back surface, is in the beer (where that surface
    # touches the glass, the render shows one interface, froth.contact).
    inside = points_inside(mi, run_dir / f"surface_{k:05d}.ply" if has_liquid else None, bx)
    surface = surface if has_liquid else None
    return FrameData(surface, bx, br, bd, inside, solids, floor, wall, wet)


@dataclass
class Settings:
    look: str
    camera: Camera
    size: tuple[int, int]
    spp: int
    max_depth: int
    renderer: str = "mitsuba"
    denoise: bool = False

    def key(self) -> dict:
        """As `settings.json` holds it (tuples become lists), to compare with a stored one."""
        return json.loads(json.dumps(asdict(self)))


def render_dir(run_dir: Path, camera: str | None) -> Path:
    """Where a camera's layers go: `render/` for the default camera (no --camera), else
    `render-NAME/`, NAME the camera's name as one safe folder name (`froth.frames.dir_name`: a
    camera named `../x` renders into `render-x/`, inside the run directory)."""
    return run_dir / ("render" if not camera else f"render-{camera_name(camera)}")


def camera_name(camera: str) -> str:
    """A camera's name as part of a file or folder name."""
    return dir_name(camera) or "camera"


def parse_layers(spec: str | None) -> list[str]:
    if not spec:
        return list(LAYERS)
    out = [s.strip() for s in spec.split(",") if s.strip()]
    bad = [s for s in out if s not in LAYERS]
    if bad or not out:
        raise RenderError(f"--layers '{spec}': {', '.join(bad) or 'empty'}: allowed: {', '.join(LAYERS)} (comma separated)")
    return [l for l in LAYERS if l in out]


def render(run_dir, look: str | None = None, layers: str | None = None, preview: bool = False, frames: str | None = None,
           camera: str | None = None, force: bool = False, progress: bool = True, size: int | str | None = None,
           spp: int | None = None, out: str | os.PathLike | None = None, renderer: str | None = None,
           denoise: bool | None = None) -> list[Path]:
    """Renders the frames of a run (or `frames`, "A:B") into RUN_DIR/render/LAYER/NNNNN.png
    (or `out`/LAYER/NNNNN.png) with `renderer` ("cycles", the default, or "mitsuba"); returns
    the images written. `denoise` (Cycles only; default on) runs Open Image Denoise."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RenderError(f"{run_dir}: no such run directory")
    available = frame_numbers(run_dir)
    if not available:
        raise RenderError(f"{run_dir}: no liquid_NNNNN.ply frames (run the scene with ply in output.formats)")
    want_layers = parse_layers(layers)
    scene = run_scene(run_dir)
    look = look or scene.look
    if look not in LOOKS:
        raise RenderError(f"--look '{look}': allowed: {', '.join(LOOKS)}")
    renderer = renderer or "cycles"
    if renderer not in RENDERERS:
        raise RenderError(f"--renderer '{renderer}': allowed: {', '.join(RENDERERS)}")
    if renderer == "mitsuba" and denoise:
        raise RenderError("--denoise: Mitsuba's renders are not denoised (its Gaussian pixel filter correlates the noise); "
                          "use --renderer cycles, or --no-denoise")
    denoise = renderer == "cycles" if denoise is None else bool(denoise)
    q = (CYCLES_PREVIEW if preview else CYCLES_FINAL) if renderer == "cycles" else (PREVIEW if preview else FINAL)
    size = parse_size(size)
    if spp is not None and not 1 <= spp <= 65536:
        raise RenderError(f"--spp {spp}: allowed 1 to 65536 samples per pixel")
    todo = parse_frames(frames, available)
    if not todo:
        raise RenderError(f"{run_dir}: no frames in --frames '{frames}' (the run has {available[0]}:{available[-1]})")
    mi = _mitsuba()
    if renderer == "cycles":
        from froth import cycles

        cycles.check()
    wh = size if isinstance(size, tuple) else None
    cam = scene_camera(scene, scene.solid_meshes(0.0, 16), camera, wh[0] / wh[1] if wh else None)
    settings = Settings(look, cam, wh or image_size(cam, q, size), spp or q.spp, q.max_depth, renderer, denoise)
    out_dir = Path(out) if out else render_dir(run_dir, camera)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for l in want_layers:
            (out_dir / l).mkdir(exist_ok=True)
    except FileExistsError as e:
        raise OSError(f"cannot make {e.filename or out_dir}: a file of that name is in the way") from None
    except OSError as e:
        raise OSError(e.errno, f"cannot make {e.filename or out_dir}: {e.strerror or e}") from None
    stamp = out_dir / "settings.json"
    old = None
    if stamp.exists():
        try:
            old = json.loads(stamp.read_text())
        except (OSError, ValueError):
            old = None
        if old is not None and not isinstance(old, dict):
            old = {}  # not froth's: its images' settings are unknown
    stale = old is not None and old != settings.key()
    if stale:
        # One directory, one set of settings: a video never mixes two looks or sizes.
        gone = [p for l in LAYERS for p in (out_dir / l).glob("[0-9]*.png")]
        for p in gone:
            p.unlink()
        print(f"froth: {out_dir}: its {len(gone)} images were made with other settings "
              f"({', '.join(k for k in settings.key() if old.get(k) != settings.key()[k])}); removed, rendering again",
              file=sys.stderr)
    write_atomic(stamp, json.dumps(settings.key(), indent=1).encode())
    fps = scene.fps
    env = studio_envmap(mi) if renderer == "mitsuba" else None
    solid_set = scene.solids()
    written: list[Path] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="frame", file=sys.stderr, desc=f"render {look}")
    with tempfile.TemporaryDirectory(prefix="froth-render-") as td, ThreadPoolExecutor(max_workers=1) as pool:
        def paths_of(k):
            return {l: out_dir / l / f"{k:05d}.png" for l in want_layers}

        # Done: its images exist and are newer than the frame they show (a run simulated again
        # into the same directory, or a render into another, `out`, renders again).
        left = [k for k in todo if force or not up_to_date(paths_of(k).values(), frame_files(run_dir, k))]
        if bar is not None:
            bar.update(len(todo) - len(left))
        # With Cycles, the next frame is read while this one renders: Blender lets go of
        # Python's lock while it renders, and reading a frame (its surface, the bubbles' inside
        # test, the wet map) is a sixth of a preview frame's time, on one core. Mitsuba, which
        # the reading also uses (its ray casts), renders in turn with it.
        def load(k):
            return load_frame(mi, run_dir, k, scene, k / fps, Path(td), solid_set)

        ahead = None
        for i, k in enumerate(left):
            paths = paths_of(k)
            data = ahead.result() if ahead is not None else load(k)
            ahead = pool.submit(load, left[i + 1]) if renderer == "cycles" and i + 1 < len(left) else None
            if renderer == "cycles":
                # One Blender scene for all of the frame's layers.
                if bar is not None:
                    bar.set_postfix_str(f"t {k / fps:.3f} s, frame {k}, {len(data.bubble_x)} bubbles")
                cycles.render_frame(data, LOOKS[look], cam, paths, settings.size, settings.spp, q.max_depth, Path(td), seed=k,
                                    denoise=denoise, accurate=False)
                written += list(paths.values())
            else:
                for l, p in paths.items():
                    if bar is not None:
                        bar.set_postfix_str(f"t {k / fps:.3f} s, frame {k}, {l}, {len(data.bubble_x)} bubbles")
                    try:
                        sc = mi.load_dict(build_scene(mi, data, LOOKS[look], cam, l, settings.size, q, settings.spp, env))
                        img = mi.render(sc, seed=k)
                    except RuntimeError as e:
                        raise RenderError(f"{run_dir}: frame {k}, layer {l}: Mitsuba could not render it: {e}") from None
                    _to_png(mi, img, p)
                    written.append(p)
            for _, _, sp in data.solids:
                sp.unlink(missing_ok=True)
            if data.surface is not None and data.surface.parent == Path(td):
                data.surface.unlink(missing_ok=True)
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    return written
