"""Renders (`froth render`) and video (`froth video`) of a tiny run, at 64 pixels and a few
samples: each layer shows what it must and nothing where it must not, and the video has one
frame per rendered frame."""

import math
import os

import numpy as np
import pytest
from PIL import Image

from conftest import froth_cmd

TINY = """
name = "tiny"
[simulation]
end_time = 0.1
fps = 20
[liquid]
particle_radius = "4 mm"
viscosity = { model = "laminar", kinematic = 1e-3 }
[[solid]]
name = "mug"
shape = "glass"
profile = "mug"
[[fluid]]
min = [-0.028, -0.028, 0.015]
max = [0.028, 0.028, 0.075]
[bubbles]
[bubbles.nucleation]
site_density = 0
[[bubbles.source]]
min = [-0.02, -0.02, 0.02]
max = [0.02, 0.02, 0.03]
rate = "2000 1/s"
min_radius = "2 mm"
max_radius = "3 mm"
[render]
look = "ale"
"""


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    scene = d / "tiny.toml"
    scene.write_text(TINY)
    out = d / "run"
    rc, _, err = froth_cmd("run", scene, "--out", out, "--quiet")
    assert rc == 0, err
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet")
    assert rc == 0, err
    return out, stdout


def rgba(path):
    return np.asarray(Image.open(path).convert("RGBA"), dtype=np.float64) / 255.0


def test_every_layer_of_every_frame_is_an_rgba_png(rendered):
    out, stdout = rendered
    assert "15 images written" in stdout, stdout
    for layer in ("liquid", "bubbles", "foam", "glass", "composite"):
        names = sorted(p.name for p in (out / "render" / layer).glob("*.png"))
        assert names == ["00000.png", "00001.png", "00002.png"], (layer, names)
        im = Image.open(out / "render" / layer / "00002.png")
        assert im.mode == "RGBA" and im.size == (64, 64), (im.mode, im.size)


def test_composite_is_neither_black_nor_blown_out(rendered):
    out, _ = rendered
    c = rgba(out / "render" / "composite" / "00002.png")
    lum = c[..., :3].mean(axis=2)
    assert lum.mean() > 0.08, lum.mean()
    assert (lum > 0.99).mean() < 0.05, (lum > 0.99).mean()
    assert np.all(c[..., 3] > 0.99)  # the composite is opaque: floor and environment behind


def camera_rays_hit(run_dir, frame, size, tmp):
    """Which pixels' centre rays hit the frame's liquid surface (Mitsuba's own camera)."""
    import mitsuba as mi

    from froth import _froth
    from froth.render import FINAL, _mitsuba, build_scene, load_frame, scene_camera, studio_envmap

    mi = _mitsuba()
    scene = _froth.load_scene(str(run_dir / "scene.toml"))
    cam = scene_camera(scene, scene.solid_meshes(0.0, 16), None, size[0] / size[1])
    data = load_frame(mi, run_dir, frame, scene, frame / scene.fps, tmp)
    sc = mi.load_dict(build_scene(mi, data, _look(), cam, "liquid", size, FINAL, 1, studio_envmap(mi, 32)))
    sensor = sc.sensors()[0]
    w, h = size
    hit = np.zeros((h, w), bool)
    for j in range(h):
        for i in range(w):
            ray, _ = sensor.sample_ray(0.0, 0.0, [(i + 0.5) / w, (j + 0.5) / h], [0.5, 0.5])
            hit[j, i] = sc.ray_intersect(ray).is_valid()
    return hit, data


def _look():
    from froth.render import LOOKS

    return LOOKS["ale"]


def test_liquid_layer_is_empty_where_there_is_no_liquid(rendered, tmp_path):
    out, _ = rendered
    liquid = rgba(out / "render" / "liquid" / "00002.png")
    h, w = liquid.shape[:2]
    hit, _ = camera_rays_hit(out, 2, (w, h), tmp_path)
    assert 0.05 < hit.mean() < 0.8, hit.mean()
    # Away from the silhouette (the pixel filter spreads it by a pixel or so):
    near = np.zeros_like(hit)
    for dj in range(-2, 3):
        for di in range(-2, 3):
            near |= np.roll(np.roll(hit, dj, 0), di, 1)
    far_inside = hit.copy()
    for dj in range(-2, 3):
        for di in range(-2, 3):
            far_inside &= np.roll(np.roll(hit, dj, 0), di, 1)
    alpha = liquid[..., 3]
    assert np.all(alpha[~near] == 0.0), alpha[~near].max()
    assert far_inside.any() and np.all(alpha[far_inside] > 0.9), alpha[far_inside].min()


def test_composite_differs_from_the_liquid_layer_where_bubbles_are(rendered, tmp_path):
    """The bubbles change the composite where they are and barely elsewhere: the composite
    without bubbles (same seed) differs from the one with bubbles mostly at bubble pixels."""
    import mitsuba as mi

    from froth import _froth
    from froth.render import PREVIEW, _mitsuba, build_scene, load_frame, scene_camera, studio_envmap

    out, _ = rendered
    comp = rgba(out / "render" / "composite" / "00002.png")
    liquid = rgba(out / "render" / "liquid" / "00002.png")
    bubbles = rgba(out / "render" / "bubbles" / "00002.png")
    h, w = comp.shape[:2]
    at = bubbles[..., 3] > 0.5
    assert 0.005 < at.mean() < 0.6, at.mean()
    assert np.abs(comp - liquid)[at][:, :3].mean() > 0.05

    mi = _mitsuba()
    scene = _froth.load_scene(str(out / "scene.toml"))
    cam = scene_camera(scene, scene.solid_meshes(0.0, 16), None, w / h)
    data = load_frame(mi, out, 2, scene, 0.1, tmp_path)
    assert len(data.bubble_x) > 5
    env = studio_envmap(mi)

    def shot(d):
        sc = mi.load_dict(build_scene(mi, d, _look(), cam, "composite", (w, h), PREVIEW, 16, env))
        return np.clip(np.asarray(mi.render(sc, seed=7))[..., :3], 0, 1)

    with_b = shot(data)
    data.bubble_x, data.bubble_r, data.bubble_dry, data.bubble_inside = (
        data.bubble_x[:0], data.bubble_r[:0], data.bubble_dry[:0], data.bubble_inside[:0])
    without = shot(data)
    diff = np.abs(with_b - without).mean(axis=2)
    assert diff[at].mean() > 3.0 * diff[~at].mean(), (diff[at].mean(), diff[~at].mean())


def test_video_has_a_frame_per_rendered_frame(rendered):
    import imageio_ffmpeg

    out, _ = rendered
    rc, stdout, err = froth_cmd("video", out)
    assert rc == 0 and "3 frames" in stdout, (stdout, err)
    n, secs = imageio_ffmpeg.count_frames_and_secs(str(out / "composite.mp4"))
    assert n == 3 and math.isclose(secs, 3 / 20, rel_tol=0.1), (n, secs)
    rc, stdout, err = froth_cmd("video", out, "--layer", "bubbles", "--fps", "10")
    assert rc == 0
    n, secs = imageio_ffmpeg.count_frames_and_secs(str(out / "bubbles.mp4"))
    assert n == 3 and math.isclose(secs, 0.3, rel_tol=0.1), (n, secs)
    # Odd sizes (H.264 wants even ones) get a row and a column of background.
    rc, _, err = froth_cmd("render", out, "--preview", "--size", "33x21", "--spp", "1", "--quiet",
                           "--layers", "glass", "--out", out / "odd")
    assert rc == 0, err
    rc, stdout, err = froth_cmd("video", out, "--layer", "glass", "--render-dir", out / "odd", "--out", out / "odd.mp4")
    assert rc == 0 and "3 frames" in stdout, (stdout, err)
    reader = imageio_ffmpeg.read_frames(str(out / "odd.mp4"))
    meta = next(reader)
    assert meta["size"] == (34, 22) and sum(1 for _ in reader) == 3, meta


def test_rerender_skips_done_frames_and_force_redoes_them(rendered):
    out, _ = rendered
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet")
    assert rc == 0 and "0 images written" in stdout, (stdout, err)
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet",
                                "--force", "--frames", "1", "--layers", "glass,liquid")
    assert rc == 0 and "2 images written" in stdout, (stdout, err)
    # Other settings (here the look) make the images stale: all are removed, the asked ones
    # rendered again.
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet",
                                "--frames", "0:1", "--layers", "liquid", "--look", "stout")
    assert rc == 0 and "2 images written" in stdout and "15 images were made with other settings (look)" in err, (stdout, err)
    assert sorted(p.name for p in (out / "render").rglob("*.png")) == ["00000.png", "00001.png"]
    stout = rgba(out / "render" / "liquid" / "00001.png")
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet",
                                "--frames", "0:1", "--layers", "liquid")
    assert rc == 0 and "2 images written" in stdout, (stdout, err)
    ale = rgba(out / "render" / "liquid" / "00001.png")
    # --out puts them elsewhere, leaving these alone.
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "32", "--spp", "2", "--quiet",
                                "--frames", "2", "--layers", "bubbles", "--out", out / "small")
    assert rc == 0 and "1 images written" in stdout, (stdout, err)
    # N is the longer side; the mug's frame is portrait.
    assert Image.open(out / "small" / "bubbles" / "00002.png").size == (20, 32)
    assert (out / "render" / "liquid" / "00001.png").exists()
    inside = (ale[..., 3] > 0.9) & (stout[..., 3] > 0.9)
    # Stout is darker than ale.
    assert stout[inside][:, :3].mean() < 0.8 * ale[inside][:, :3].mean()


def test_bad_requests_say_what_is_allowed(rendered, tmp_path):
    out, _ = rendered
    cases = [
        (("render", tmp_path / "nope"), "no such run directory"),
        (("render", out, "--layers", "liquid,froth"), "allowed: liquid, bubbles, foam, glass, composite"),
        (("render", out, "--camera", "top"), "allowed: default"),
        (("render", out, "--frames", "7:9"), "no frames in --frames"),
        (("render", out, "--size", "8"), "allowed 16 to 8192"),
        (("render", out, "--size", "64y64"), "not N or WxH"),
        (("render", out, "--renderer", "povray"), "invalid choice: 'povray' (choose from 'cycles', 'mitsuba')"),
        (("render", out, "--renderer", "mitsuba", "--denoise"), "Mitsuba's renders are not denoised"),
        (("video", tmp_path), "no rendered frames"),
        (("video", out, "--layer", "froth"), "allowed: liquid"),
    ]
    for args, words in cases:
        rc, _, err = froth_cmd(*args)
        assert rc == 2 and words in err and "Traceback" not in err, (args, err)


def test_scene_cameras_are_checked_and_chosen(tmp_path, write_scene):
    bad = write_scene(TINY + """
[[render.camera]]
name = "top"
position = [0, 0, 0.5]
target = [0, 0, 0.0]
[[render.camera]]
name = "top"
position = [0, 0, 0.5]
target = [0, 0, 0.5]
fov = 200
""", "bad.toml")
    rc, _, err = froth_cmd("check", bad)
    assert rc == 2, err
    assert "render.camera[0].up" in err and "along the view direction" in err
    assert "render.camera[1].name" in err and "names two cameras" in err
    assert "render.camera[1].target" in err
    assert "render.camera[1].fov" in err and "allowed (0, 170]" in err
    rc, _, err = froth_cmd("check", write_scene(TINY.replace('look = "ale"', 'look = "lager"'), "look.toml"))
    assert rc == 2 and "render.look" in err and "stout" in err, err


def test_points_inside_a_surface_and_bubbles_on_it_are_not_swallowed():
    """A bubble resting on the liquid (its centre half a particle radius above the top
    particles' surface) is outside the reconstructed surface; one below the surface is in."""
    import tempfile
    from pathlib import Path

    from froth.render import _mitsuba, points_inside
    from froth.surface import mesh_ply_bytes, reconstruct

    r = 0.002
    g = np.arange(20) * 2 * r + r  # particles fill [0, 0.08]^3
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    v, t, _ = reconstruct(x, r)
    mi = _mitsuba()
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / "s.ply"
        p.write_bytes(mesh_ply_bytes(v, t))
        xy = np.random.default_rng(1).uniform(0.01, 0.07, (200, 2))
        above = np.column_stack([xy, np.full(200, 0.08 + 0.5 * r)])
        below = np.column_stack([xy, np.full(200, 0.08 - 1.0 * r)])
        deep = np.column_stack([xy, np.full(200, 0.03)])
        outside = np.column_stack([xy[:, 0] + 0.1, xy[:, 1], np.full(200, 0.03)])
        assert not points_inside(mi, p, above).any()
        assert points_inside(mi, p, below).all()
        assert points_inside(mi, p, deep).all()
        assert not points_inside(mi, p, outside).any()


def test_liquid_surface_is_pulled_out_of_the_glass(tmp_path, write_scene):
    """Surface vertices inside the mug's wall (inner radius 40 mm, base 15 mm) or within the
    gap of it go to the gap inside the wall; vertices in the open liquid stay where they are."""
    from froth import _froth

    scene = _froth.load_scene(str(write_scene(TINY)))
    gap = 2.5e-4
    pts = np.array([
        [0.0402, 0.0, 0.08],   # in the side wall
        [0.0, -0.0399, 0.05],  # in the liquid, within the gap of the wall
        [0.0, 0.0, 0.0148],    # in the base
        [0.01, 0.02, 0.05],    # in the liquid
    ])
    out = scene.solids().push_out(pts, 0.0, gap)
    assert math.isclose(math.hypot(*out[0, :2]), 0.040 - gap, abs_tol=1e-9) and out[0, 2] == 0.08
    assert math.isclose(math.hypot(*out[1, :2]), 0.040 - gap, abs_tol=1e-9)
    assert math.isclose(out[2, 2], 0.015 + gap, abs_tol=1e-9)
    assert np.array_equal(out[3], pts[3])


def test_a_truncated_frame_is_named_not_a_traceback(rendered, tmp_path):
    import shutil

    out, _ = rendered
    run = tmp_path / "run"
    shutil.copytree(out, run, ignore=shutil.ignore_patterns("render", "small", "*.mp4"))
    b = run / "bubbles_00001.ply"
    b.write_bytes(b.read_bytes()[:-40])
    rc, _, err = froth_cmd("render", run, "--preview", "--size", "32", "--spp", "1", "--frames", "1", "--quiet")
    assert rc == 2 and "bubbles_00001.ply" in err and "truncated" in err and "Traceback" not in err, err
    s = run / "surface_00002.ply"
    s.write_bytes(s.read_bytes()[:300])
    rc, _, err = froth_cmd("render", run, "--preview", "--size", "32", "--spp", "1", "--frames", "2", "--quiet")
    assert rc == 2 and "surface_00002.ply" in err and "--force" in err and "Traceback" not in err, err


def test_a_mesh_solid_renders_from_the_run_directory(tmp_path):
    """The run's scene.toml names mesh files by absolute path, so `froth render` finds them."""
    from test_solids import OBJ_CUP

    src = tmp_path / "scenes"
    src.mkdir()
    (src / "block.obj").write_text(OBJ_CUP)
    (src / "s.toml").write_text("""
[simulation]
end_time = 0.05
fps = 20
[liquid]
particle_radius = 0.005
[[fluid]]
min = [0.02, 0.02, 0.12]
max = [0.08, 0.08, 0.16]
[[solid]]
shape = "mesh"
file = "block.obj"
""")
    out = tmp_path / "elsewhere" / "run"
    rc, _, err = froth_cmd("run", src / "s.toml", "--out", out, "--quiet")
    assert rc == 0, err
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "32", "--spp", "2", "--layers", "glass", "--quiet")
    assert rc == 0 and "2 images written" in stdout, (stdout, err)
    assert rgba(out / "render" / "glass" / "00001.png")[..., 3].max() > 0.9


def test_solids_are_posed_at_the_asked_time():
    """The tank's square (6 cm, at x = 0.12 m at t = 0, 0.253 m at t = 0.5 s) pushes a point
    at its t = 0.5 s centre out only when posed at 0.5 s."""
    from froth import _froth
    from froth.scenes_index import scene_path

    solids = _froth.load_scene(str(scene_path("tank"))).solids()
    p = np.array([[0.12 + 0.16 * 0.5 / 0.6, 0.04, 0.12]])
    assert np.array_equal(solids.push_out(p, 0.0), p)
    moved = solids.push_out(p, 0.5)
    assert np.abs(moved - p).max() == pytest.approx(0.03, abs=1e-9)
    assert np.array_equal(solids.push_out(p, 0.0), p)  # posed again, not left at 0.5 s


def test_denoising_brings_a_preview_closer_to_the_converged_frame(rendered):
    """Cycles' preview composite (its default samples, froth.render.CYCLES_PREVIEW), raw and
    denoised (Open Image Denoise with albedo and normal passes), against the same frame at 512
    samples: the denoised error is under a third of the raw one (measured here at 2 samples:
    0.0626 against 0.0078, 8x)."""
    out, _ = rendered
    errs = {}
    for tag, extra in (("ref", ("--spp", "512", "--no-denoise")), ("raw", ("--no-denoise",)), ("dn", ("--denoise",))):
        rc, _, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--frames", "2", "--layers", "composite",
                               "--quiet", "--out", out / f"dn_{tag}", *extra)
        assert rc == 0, err
        errs[tag] = rgba(out / f"dn_{tag}" / "composite" / "00002.png")
    from froth.render_bench import rel_mse  # the measure docs/design/rendering.md quotes

    raw, dn = rel_mse(errs["raw"], errs["ref"]), rel_mse(errs["dn"], errs["ref"])
    print(f"relative MSE at the preview's samples: raw {raw:.4f}, denoised {dn:.4f}")
    assert dn < raw / 3, (raw, dn)


def test_mitsuba_still_renders_every_layer(rendered):
    """The second renderer (`--renderer mitsuba`) makes the same layers, and sees the same
    picture: its composite is within a tenth in mean brightness of Cycles' one."""
    out, _ = rendered
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "16", "--frames", "2",
                                "--renderer", "mitsuba", "--quiet", "--out", out / "mitsuba")
    assert rc == 0 and "5 images written" in stdout, (stdout, err)
    for layer in ("liquid", "bubbles", "foam", "glass", "composite"):
        im = Image.open(out / "mitsuba" / layer / "00002.png")
        assert im.mode == "RGBA" and im.size == (64, 64)
    rc, stdout, err = froth_cmd("render", out, "--preview", "--size", "64x64", "--spp", "16", "--frames", "2",
                                "--layers", "composite", "--quiet", "--out", out / "cycles")
    assert rc == 0, err
    m = rgba(out / "mitsuba" / "composite" / "00002.png")[..., :3].mean()
    c = rgba(out / "cycles" / "composite" / "00002.png")[..., :3].mean()
    assert abs(m - c) < 0.1, (m, c)
    settings = (out / "mitsuba" / "settings.json").read_text()
    assert '"renderer": "mitsuba"' in settings and '"denoise": false' in settings, settings


def test_without_blender_cycles_says_what_to_do(rendered):
    """Where bpy cannot be imported (another Python than 3.11), `froth render` names the cause
    and the way out, with exit status 2 and no traceback; `--renderer mitsuba` still works."""
    import subprocess
    import sys

    out, _ = rendered
    code = "import sys; sys.modules['bpy'] = None; from froth.cli import main; sys.exit(main())"
    base = [sys.executable, "-c", code, "render", str(out), "--preview", "--size", "32", "--spp", "1", "--frames", "2",
            "--quiet", "--out", str(out / "nobpy")]
    p = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "needs Blender's bpy 5.0.1" in p.stderr and "--renderer mitsuba" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
    p = subprocess.run(base + ["--renderer", "mitsuba"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr


def test_a_frame_simulated_again_is_rendered_again(rendered, tmp_path):
    # Regression: images were kept whenever they existed. scripts/gallery.sh simulated the
    # previews again (into out/ale-preview) and rendered into out/gallery/ale, and `froth
    # render` wrote "0 images written", keeping the pictures of the run before.
    out, _ = rendered
    args = ("render", out, "--preview", "--size", "64x64", "--spp", "4", "--quiet", "--frames", "1",
            "--layers", "liquid", "--out", tmp_path / "r")
    rc, stdout, err = froth_cmd(*args)
    assert rc == 0 and "1 images written" in stdout, (stdout, err)
    rc, stdout, err = froth_cmd(*args)
    assert rc == 0 and "0 images written" in stdout, (stdout, err)
    frame = out / "liquid_00001.ply"
    st = frame.stat()
    try:
        os.utime(frame, (st.st_atime, st.st_mtime + 100))  # the frame written again, after its image
        rc, stdout, err = froth_cmd(*args)
        assert rc == 0 and "1 images written" in stdout, (stdout, err)
    finally:
        os.utime(frame, (st.st_atime, st.st_mtime))
