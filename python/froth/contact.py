"""Where the liquid touches a glass: one interface there, not two.

The liquid's reconstructed surface is pulled back from the solids (``froth.render.WALL_GAP``),
so that the two dielectrics never overlap. Drawn as two surfaces (glass to air, then air to
liquid) the contact shows a film of air: a double edge along the wall. A path tracer without
nested media needs the contact drawn as one surface with the ratio of the two indices. froth
does it with two masks, both from the liquid surface's vertices that lie against a solid (the
"wall band"):

- the liquid's faces in the wall band become index-matched (they bend no ray; they only mark
  where a ray enters or leaves the liquid's absorbing medium);
- each glass's inner faces carry a wet map: an image over the azimuth around the glass's
  vertical axis and the height, 1 where the liquid lies against that wall. Where it is 1 the
  glass's inner surface refracts with the ratio glass over liquid, elsewhere glass over air.

The map is made per frame from the band's vertices (a morphological closing fills the gaps
between them, without growing the wetted area), so the contact line follows the liquid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# A liquid vertex closer to a solid than this [m] lies against it (the surface reaches about
# a particle radius past the particles, the particles sit about half a spacing from a wall).
WALL_BAND = 7.5e-4
# The wet map's texel: about 0.25 mm of height and half a degree of azimuth.
TEXEL = 2.5e-4
AZIMUTH_BINS = 720
# Gaps between band vertices filled by the closing [m]: a few of a surface triangle's edges.
CLOSING = 2.0e-3


@dataclass
class WetMap:
    """A glass's wetted inner wall: `image[j, i]` at height z0 + (j + 0.5) (z1 - z0) / rows and
    azimuth -pi + (i + 0.5) 2 pi / columns around the vertical axis through `centre` (x, y)."""

    image: np.ndarray  # (rows, columns) float32 in [0, 1]
    centre: tuple[float, float]
    z0: float
    z1: float


def wall_band(v: np.ndarray, pushed_band: np.ndarray) -> np.ndarray:
    """Which vertices `v` lie in the wall band, given `pushed_band` (the same vertices pushed
    out of the solids to WALL_BAND): those that pushing moved."""
    return np.any(np.abs(pushed_band - v) > 1e-12, axis=1)


def wall_faces(t: np.ndarray, band: np.ndarray) -> np.ndarray:
    """The liquid's triangles with all three vertices in the wall band."""
    if len(t) == 0:
        return np.zeros(0, bool)
    return band[np.asarray(t)].all(axis=1)


def _shift_max(a: np.ndarray, k: int, axis: int, wrap: bool) -> np.ndarray:
    out = a.copy()
    for s in range(1, k + 1):
        for d in (s, -s):
            if wrap:
                out = np.maximum(out, np.roll(a, d, axis=axis))
            else:
                sh = np.zeros_like(a)
                src = [slice(None)] * a.ndim
                dst = [slice(None)] * a.ndim
                if d > 0:
                    src[axis], dst[axis] = slice(0, -d), slice(d, None)
                else:
                    src[axis], dst[axis] = slice(-d, None), slice(0, d)
                sh[tuple(dst)] = a[tuple(src)]
                out = np.maximum(out, sh)
    return out


def _dilate(a: np.ndarray, kz: int, kt: int) -> np.ndarray:
    return _shift_max(_shift_max(a, kz, 0, False), kt, 1, True)


def close(a: np.ndarray, kz: int, kt: int) -> np.ndarray:
    """Morphological closing of a 0/1 image by a (2 kz + 1) x (2 kt + 1) box, the columns
    periodic (azimuth): fills gaps narrower than the box, keeps the outline elsewhere. The
    image's top and bottom count as wet for the erosion, so a wet region at an edge stays."""
    d = _dilate(a, kz, kt)
    pad = np.pad(d, ((kz, kz), (0, 0)), mode="edge")
    inv = 1 - pad
    e = 1 - _dilate(inv, kz, kt)
    return e[kz:kz + a.shape[0]]


def wet_map(points: np.ndarray, normals_out: np.ndarray, solid_v: np.ndarray) -> WetMap | None:
    """The wet map of a glass or tank with vertices `solid_v`, from the wall band's vertices
    `points` and the directions they were pushed along (`normals_out`, away from the solid
    that is nearest): only points inside the solid's bounds whose push points inward, towards
    the axis or up off the floor, wet its inner wall. None if no point does."""
    lo, hi = solid_v.min(0), solid_v.max(0)
    c = 0.5 * (lo[:2] + hi[:2])
    inb = np.all((points >= lo - WALL_BAND) & (points <= hi + WALL_BAND), axis=1)
    rad = points[:, :2] - c
    rn = np.linalg.norm(rad, axis=1)
    radial = np.where(rn > 1e-9, np.einsum("ij,ij->i", normals_out[:, :2], rad) / np.maximum(rn, 1e-9), 0.0)
    inward = (radial < -0.5) | (normals_out[:, 2] > 0.7)
    sel = inb & inward
    if not sel.any():
        return None
    rows = max(2, int(math.ceil((hi[2] - lo[2]) / TEXEL)))
    img = np.zeros((rows, AZIMUTH_BINS), np.float32)
    p = points[sel]
    theta = np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0])
    i = np.clip(((theta + math.pi) / (2 * math.pi) * AZIMUTH_BINS).astype(np.int64), 0, AZIMUTH_BINS - 1)
    j = np.clip(((p[:, 2] - lo[2]) / (hi[2] - lo[2]) * rows).astype(np.int64), 0, rows - 1)
    img[j, i] = 1.0
    # The floor's inner face maps, at every azimuth, to the few rows of its height: rows
    # that floor points wet are wet all round.
    floor = normals_out[sel, 2] > 0.7
    if floor.any():
        img[np.unique(j[floor]), :] = 1.0
    wall = sel & (normals_out[:, 2] <= 0.7)
    r_wall = float(np.median(rn[wall])) if wall.any() else float(np.max(hi[:2] - lo[:2]) / 2)
    kz = max(1, int(round(CLOSING / ((hi[2] - lo[2]) / rows))))
    kt = max(1, int(round(CLOSING / max(r_wall * 2 * math.pi / AZIMUTH_BINS, 1e-6))))
    img = close(img, kz, kt).astype(np.float32)
    return WetMap(img, (float(c[0]), float(c[1])), float(lo[2]), float(hi[2]))
