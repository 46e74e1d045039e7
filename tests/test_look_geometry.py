"""The geometry and optics behind the look, without rendering: the wet map of a glass's wall
(`froth.contact`), the head's albedo, size levels and boundary (`froth.cycles`)."""

import math

import numpy as np

from froth import contact, cycles


def test_closing_fills_narrow_gaps_and_keeps_the_outline():
    """A closing by a 3 x 3 box fills a one-texel gap (also across the periodic seam of the
    azimuth) and leaves a wide gap and the outline of a block as they were."""
    a = np.zeros((20, 40), np.float32)
    a[5:15, :] = 1.0
    a[8, 10] = 0.0  # a one-texel hole
    a[5:15, 20:26] = 0.0  # a six-texel gap
    a[5:15, 0] = 0.0  # a gap at the seam (columns wrap)
    c = contact.close(a, 1, 1)
    assert c[8, 10] == 1.0 and c[8, 0] == 1.0
    assert np.all(c[5:15, 21:25] == 0.0)
    assert np.all(c[:5] == 0.0) and np.all(c[15:] == 0.0)


def test_wet_map_of_a_glass_filled_to_a_level():
    """Band vertices on a cylinder's inner wall (radius 40 mm) up to z = 60 mm, about 7 a square
    millimetre (a surface mesh's half-millimetre edges give 4-8), pushed towards the axis: the
    map is wet at every azimuth below 59.5 mm, its contact line (half the azimuths wet) lies
    within 1.5 texels of 60 mm, and nothing above 60 mm and a texel is wet. Points on the outer
    wall (pushed outwards) wet nothing."""
    rng = np.random.default_rng(0)
    n = 80000
    th = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(0.015, 0.060, n)
    p = np.stack([0.04 * np.cos(th), 0.04 * np.sin(th), z], axis=1)
    d = -np.stack([np.cos(th), np.sin(th), np.zeros(n)], axis=1)
    # The glass: a cylinder shell from 0 to 165 mm, outer radius 45 mm.
    a = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    sv = np.array([[0.045 * math.cos(t), 0.045 * math.sin(t), h] for h in (0.0, 0.165) for t in a])
    outer = np.stack([0.045 * np.cos(th[:500]), 0.045 * np.sin(th[:500]), np.full(500, 0.12)], axis=1)
    m = contact.wet_map(np.vstack([p, outer]), np.vstack([d, -d[:500]]), sv)
    rows = m.image.shape[0]
    zc = m.z0 + (np.arange(rows) + 0.5) * (m.z1 - m.z0) / rows
    wet = m.image.mean(1)
    line = zc[wet >= 0.5].max()
    assert abs(line - 0.060) < 1.5 * contact.TEXEL, line
    assert np.all(m.image[(zc > 0.016) & (zc < 0.0595)] == 1.0)
    assert np.all(m.image[zc > 0.060 + contact.TEXEL] == 0.0)


def test_wall_faces_are_those_with_every_vertex_in_the_band():
    t = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])
    band = np.array([True, True, True, False, True])
    assert contact.wall_faces(t, band).tolist() == [True, False, False]


def test_foam_albedo_gives_the_looks_reflectance():
    """Kubelka-Munk for a deep isotropic medium: R = (1 - s)/(1 + s), s = sqrt(1 - albedo); the
    albedo found for a reflectance gives that reflectance back, and whiter foam scatters with
    less absorption."""
    R = np.array([0.92, 0.74, 0.55])
    a = cycles.foam_albedo(R)
    s = np.sqrt(1 - a)
    assert np.allclose((1 - s) / (1 + s), R, atol=1e-12)
    assert a[0] > a[1] > a[2] and a[0] > 0.998


def test_foam_levels_follow_the_local_mean_diameter():
    """Two foams side by side, of 1 mm and 2 mm bubbles (the cubes of l* = 3.5 d hold one kind
    each): two levels, at 1 and 2 mm, every bubble in the level of its own foam."""
    rng = np.random.default_rng(1)
    small = rng.uniform([0.0, 0.0, 0.0], [0.03, 0.03, 0.02], (800, 3))
    large = rng.uniform([0.06, 0.0, 0.0], [0.09, 0.03, 0.02], (800, 3))
    x = np.vstack([small, large])
    r = np.r_[np.full(800, 0.5e-3), np.full(800, 1.0e-3)]
    levels = cycles.foam_levels(x, r)
    assert len(levels) == 2
    (d0, i0), (d1, i1) = levels
    assert math.isclose(d0, 1e-3) and math.isclose(d1, 2e-3)
    assert set(i0.tolist()) == set(range(800)) and set(i1.tolist()) == set(range(800, 1600))


def test_head_boundary_is_the_outer_shell_of_a_packed_block():
    """A block of touching bubbles, 10 x 10 x 10 on a cubic lattice: every bubble of its outer
    layer is at the boundary, and none deeper than the second layer (measured: 488 of 488 in the
    outer layer, 169 of 296 in the second, 0 of 216 deeper)."""
    r = 1e-3
    g = np.arange(10) * 2 * r
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    edge = cycles.head_boundary(x, np.full(len(x), r))
    k = np.round(x / (2 * r)).astype(int)
    depth = np.minimum(k, 9 - k).min(axis=1)
    assert edge[depth == 0].all()
    assert not edge[depth >= 2].any()
