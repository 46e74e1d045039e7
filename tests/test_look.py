"""What a viewer must see in a render (docs/design/rendering.md, "Checks"), on one synthetic
frame made without a simulation: the TINY scene's mug, beer to 60 mm as a cylinder of the
liquid's surface touching the glass, and on it a head of dry bubbles to 80 mm. Each check
measures the rendered picture; each also fails on what it guards against (the head as bare
spheres, the liquid pulled off the glass), so the check is shown to see the defect."""

import math

import numpy as np
import pytest

pytest.importorskip("bpy")

from test_render import TINY  # noqa: E402

from froth import _froth, cycles  # noqa: E402
from froth import render as R  # noqa: E402
from froth.surface import mesh_ply_bytes  # noqa: E402

INNER = 0.040  # the mug's inner radius [m]
BASE = 0.015  # its inner floor
LEVEL = 0.060  # the beer's surface
TOP = 0.080  # the head's top


def cylinder(radius, z0, z1, n=256, rings=48):
    """A closed cylinder's surface with outward vertex normals (side, then the two caps)."""
    th = np.linspace(0, 2 * math.pi, n, endpoint=False)
    zs = np.linspace(z0, z1, rings + 1)
    v = [[radius * math.cos(a), radius * math.sin(a), z] for z in zs for a in th]
    nn = [[math.cos(a), math.sin(a), 0.0] for z in zs for a in th]
    t = []
    for j in range(rings):
        for i in range(n):
            a, b = j * n + i, j * n + (i + 1) % n
            c, d = a + n, b + n
            t += [[a, b, d], [a, d, c]]
    for z, up in ((z0, -1.0), (z1, 1.0)):
        ring = [len(v) + i for i in range(n)]
        v += [[radius * math.cos(a), radius * math.sin(a), z] for a in th]
        nn += [[0.0, 0.0, up]] * n
        centre = len(v)
        v.append([0.0, 0.0, z])
        nn.append([0.0, 0.0, up])
        for i in range(n):
            p, q = ring[i], ring[(i + 1) % n]
            t.append([centre, p, q] if up > 0 else [centre, q, p])
    return np.array(v), np.array(t), np.array(nn)


def head_bubbles(seed=1, r=1.1e-3, fraction=0.35):
    """Dry bubbles in the head as a wet foam holds them, liquid between them (the simulation's
    heads have liquid fractions of 0.35-0.55; its ale pour's median head radius is 1.1 mm): radii
    0.8-1.2 r placed at random without overlap (random sequential addition) to a gas fraction
    of `fraction`, from the beer's surface to TOP."""
    rng = np.random.default_rng(seed)
    vol = math.pi * (INNER - r) ** 2 * (TOP - LEVEL)
    want = int(fraction * vol / (4 / 3 * math.pi * r ** 3))
    cell = 2.4 * r
    grid: dict = {}
    xs, rs = [], []
    tries = 0
    while len(xs) < want and tries < 40 * want:
        tries += 1
        rr = r * rng.uniform(0.8, 1.2)
        a, q = rng.uniform(0, 2 * math.pi), (INNER - rr) * math.sqrt(rng.uniform())
        p = (q * math.cos(a), q * math.sin(a), rng.uniform(LEVEL + rr, TOP - rr))
        k = (int(p[0] // cell), int(p[1] // cell), int(p[2] // cell))
        near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                for j in grid.get((k[0] + dx, k[1] + dy, k[2] + dz), ())]
        if any((xs[j][0] - p[0]) ** 2 + (xs[j][1] - p[1]) ** 2 + (xs[j][2] - p[2]) ** 2 < (rs[j] + rr) ** 2 for j in near):
            continue
        grid.setdefault(k, []).append(len(xs))
        xs.append(p)
        rs.append(rr)
    return np.array(xs), np.array(rs)


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    d = tmp_path_factory.mktemp("look")
    (d / "tiny.toml").write_text(TINY)
    scene = _froth.load_scene(str(d / "tiny.toml"))
    meshes = scene.solid_meshes(0.0, 160)
    solids = []
    for i, (name, kind, v, t) in enumerate(meshes):
        p = d / f"solid{i}.ply"
        p.write_bytes(mesh_ply_bytes(v, t))
        solids.append((name, kind, p))
    # The beer reaches into the glass, as splashsurf's surface does, and is pulled back to the
    # render's gap by load_frame's own steps.
    v, t, n = cylinder(INNER + 2e-4, BASE - 2e-4, LEVEL)
    solid_set = scene.solids()
    from froth import contact

    pb = solid_set.push_out(v, 0.0, contact.WALL_BAND)
    band = contact.wall_band(v, pb)
    dirs = pb[band] - v[band]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    wet = {0: contact.wet_map(pb[band], dirs, meshes[0][2])}
    surface = d / "surface.ply"
    surface.write_bytes(mesh_ply_bytes(solid_set.push_out(v, 0.0, R.WALL_GAP), t, n))
    x, r = head_bubbles()
    data = R.FrameData(surface, x, r, np.ones(len(x), bool), np.zeros(len(x), bool), solids, 0.0,
                       contact.wall_faces(t, band), wet)
    cam = R.default_camera(meshes)
    # The head seen from above, 45 degrees up: where a raft's gaps show.
    above = R.Camera("above", (0.0, -0.11, 0.17), (0.0, 0.0, LEVEL), (0.0, 0.0, 1.0), 40.0, 1.0)
    return d, data, cam, above


def render(frame, look, layers, name, size=(112, 160), spp=16, top=False, **change):
    import dataclasses

    d, data, side, above = frame
    cam = above if top else side
    size = (size[1], size[1]) if top else size
    data = dataclasses.replace(data, **change)
    out = d / name
    out.mkdir(exist_ok=True)
    paths = {l: out / f"{l}.png" for l in layers}
    cycles.render_frame(data, R.LOOKS[look], cam, paths, size, spp, 16, d, seed=3, denoise=True, accurate=True)
    from PIL import Image

    return {l: np.asarray(Image.open(p).convert("RGBA"), float) / 255.0 for l, p in paths.items()}


def luminance(rgb):
    return rgb[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def mitsuba_render(frame, look, layers, spp=12, size=(112, 160)):
    """The same frame by the Mitsuba path (its heads are the bubbles as spheres), raw."""
    d, data, cam, _ = frame
    mi = R._mitsuba()
    env = R.studio_envmap(mi)
    q = R.PREVIEW
    out = {}
    for l in layers:
        img = mi.render(mi.load_dict(R.build_scene(mi, data, R.LOOKS[look], cam, l, size, q, spp, env)), seed=3)
        R._to_png(mi, img, d / f"mitsuba_{l}.png")
        from PIL import Image

        out[l] = np.asarray(Image.open(d / f"mitsuba_{l}.png").convert("RGBA"), float) / 255.0
    return out


def test_a_rendered_head_is_continuous(frame):
    """In the head (where the foam layer is opaque), under 2 % of the composite's pixels are
    holes, darker than half the head's median: the gaps between bubbles and their shaded
    undersides, where the beer or the glass's dark back shows through. The head drawn as bare
    spheres, as froth drew heads before (Mitsuba's path at its preview's 12 samples), has more
    than 4 % of them (measured: 0.000 and 0.100)."""
    def holes(images):
        foam = images["foam"][..., 3] > 0.9
        v = luminance(images["composite"])[foam]
        return float((v < 0.5 * np.median(v)).mean())

    layers = ("composite", "foam")
    size = (224, 320)
    f = holes(render(frame, "ale", layers, "head", size=size))
    old = holes(mitsuba_render(frame, "ale", layers, size=size))
    print(f"holes in the head: {f:.3f} as foam (Cycles), {old:.3f} as beads (Mitsuba)")
    assert f < 0.02 and old > 0.04, (f, old)


def test_stout_head_is_cream_and_ale_head_white(frame):
    """The head's measured colour (the mean of the composite's head pixels, linear RGB): ale's is
    white (blue over red above 0.8), stout's cream (blue over red under 0.7, green between red
    and blue). Measured: 0.86 and 0.56."""
    def colour(look):
        im = render(frame, look, ("composite", "foam"), f"colour_{look}")
        foam = im["foam"][..., 3] > 0.9
        srgb = im["composite"][..., :3][foam]
        lin = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
        return lin.mean(0)

    ale, stout = colour("ale"), colour("stout")
    print(f"head colour, linear RGB: ale {np.round(ale, 3)}, stout {np.round(stout, 3)}")
    assert ale[2] / ale[0] > 0.8, ale
    assert stout[2] / stout[0] < 0.7 and stout[2] < stout[1] < stout[0], stout


def test_no_air_film_between_beer_and_glass(frame):
    """Rows across the glass's left wall at mid-depth of the beer: from the glass's outer edge
    inwards, the composite turns to the beer's amber at once where beer and glass share one
    interface. With the liquid pulled off the glass (two interfaces and a film of air between)
    a grey band, the wall's inner edge seen by total reflection at the film, lies between them.
    Measured: the band's width, the pixels from the glass's edge to the first amber one
    (chroma (R - B) / (R + G + B) over 0.15), median over the rows: 4 px and 14 px here."""
    def band(images):
        rgb = images["composite"][..., :3]
        chroma = (rgb[..., 0] - rgb[..., 2]) / np.maximum(rgb.sum(-1), 1e-6)
        glass = images["glass"][..., 3] > 0.5
        h = rgb.shape[0]
        widths = []
        for j in range(int(h * 0.60), int(h * 0.72)):
            left = np.nonzero(glass[j])[0][0]
            amber = np.nonzero(chroma[j, left:] > 0.15)[0]
            widths.append(int(amber[0]) if len(amber) else rgb.shape[1])
        return float(np.median(widths))

    one = band(render(frame, "ale", ("composite", "glass"), "one", size=(224, 320)))
    two = band(render(frame, "ale", ("composite", "glass"), "two", size=(224, 320), wet={}, wall_faces=None))
    print(f"grey band between the glass's edge and the beer: {one:.0f} px with one interface, {two:.0f} px with an air film")
    assert one <= 6 and two >= 2 * one, (one, two)


def test_a_frame_renders_the_same_whatever_was_rendered_before(frame):
    """Cycles keeps its synced scene between the layers of a frame (persistent data), and a new
    frame must not inherit the last one's: kept across frames, it rendered 35-40 % of the ale
    preview's composites otherwise than the same frame rendered alone. Twelve frames, each with
    its own beer level (so its own wet glass), bubbles in the beer and head, rendered in a row,
    then each again after Cycles' session was freed: the same pixels."""
    import dataclasses

    from PIL import Image

    from froth import contact

    d, data, side, _ = frame
    scene = _froth.load_scene(str(d / "tiny.toml"))
    glass = scene.solid_meshes(0.0, 160)[0][2]
    solid_set = scene.solids()
    frames = []
    for i in range(12):
        rng = np.random.default_rng(10 + i)
        level = LEVEL - 0.012 + 0.002 * i
        v, t, nn = cylinder(INNER + 2e-4, BASE - 2e-4, level)
        pb = solid_set.push_out(v, 0.0, contact.WALL_BAND)
        band = contact.wall_band(v, pb)
        dirs = pb[band] - v[band]
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        surface = d / f"history_surface{i}.ply"
        surface.write_bytes(mesh_ply_bytes(solid_set.push_out(v, 0.0, R.WALL_GAP), t, nn))
        n = 100 + 80 * i
        a, q = rng.uniform(0, 2 * math.pi, n), (INNER - 2e-3) * np.sqrt(rng.uniform(size=n))
        gas = np.column_stack([q * np.cos(a), q * np.sin(a), rng.uniform(BASE + 2e-3, level - 2e-3, n)])
        hx, hr = head_bubbles(seed=20 + i, r=1.6e-3, fraction=0.3)
        hx[:, 2] += level - LEVEL
        x = np.vstack([gas, hx])
        r = np.concatenate([rng.uniform(4e-4, 9e-4, n), hr])
        inside = np.arange(len(x)) < n
        frames.append(dataclasses.replace(data, surface=surface, bubble_x=x, bubble_r=r, bubble_dry=~inside,
                                          bubble_inside=inside, wall_faces=contact.wall_faces(t, band),
                                          wet={0: contact.wet_map(pb[band], dirs, glass)}))

    def one(data, name, fresh):
        bpy = cycles._bpy()
        if fresh and bpy.context.scene.world is not None:
            bpy.context.scene.render.use_persistent_data = False
        p = d / f"history_{name}.png"
        cycles.render_frame(data, R.LOOKS["ale"], side, {"composite": p}, (56, 80), 1, 16, d, seed=5, denoise=False)
        return np.asarray(Image.open(p), int)

    in_a_row = [one(f, f"row{i}", False) for i, f in enumerate(frames)]
    alone = [one(f, f"alone{i}", True) for i, f in enumerate(frames)]
    differ = [i for i in range(len(frames)) if not np.array_equal(in_a_row[i], alone[i])]
    assert not differ, f"frames {differ} rendered otherwise after the frames before them"
