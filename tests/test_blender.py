"""`froth blender RUN_DIR`: a ready-to-render Blender scene of a run, built on its USD stage:
the scene loads with the expected objects and frame range, every bubble gets a sphere, and a
small Cycles render of it is neither empty nor blown out."""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import froth_cmd

pytest.importorskip("bpy")
pytest.importorskip("pxr")

SUMMARY = """
import json, sys
from froth.blender import blend_summary
print("SUMMARY" + json.dumps(blend_summary(sys.argv[1])))
"""


@pytest.fixture(scope="module")
def blend(early_ale):
    run = early_ale
    rc, out, err = froth_cmd("blender", run, "--render", "12", "--size", "120x150", "--spp", "8", "--quiet")
    assert rc == 0, err
    assert out.strip() == f"froth: {run / 'scene.blend'} and {run / 'blender_00012.png'}"
    p = subprocess.run([sys.executable, "-c", SUMMARY, str(run / "scene.blend")], capture_output=True, text=True,
                       timeout=300)
    line = [l for l in p.stdout.splitlines() if l.startswith("SUMMARY")]
    assert p.returncode == 0 and line, p.stderr[-2000:]
    return run, json.loads(line[0][7:])


def _points(path) -> int:
    header = path.read_bytes().split(b"end_header\n")[0].decode()
    return int(next(l.split()[2] for l in header.splitlines() if l.startswith("element vertex")))


def test_the_scene_has_the_runs_objects_and_frames(blend):
    run, s = blend
    assert (s["frame_start"], s["frame_end"], s["frame"]) == (0, 12, 12)
    assert s["fps"] == pytest.approx(30.0)
    assert s["camera"] == "camera" and s["engine"] == "CYCLES"
    o = s["objects"]
    assert {"Surface", "Bubbles", "Liquid", "mug", "camera", "key"} <= set(o)
    faces = int(next(l.split()[2] for l in (run / "surface_00012.ply").read_bytes().split(b"end_header")[0].decode()
                     .splitlines() if l.startswith("element face")))
    assert o["Surface"]["faces"] == faces and o["Surface"]["render"]
    # Every bubble of the frame is a sphere instanced by geometry nodes.
    assert "NODES" in o["Bubbles"]["modifiers"]
    assert o["Bubbles"]["instances"] == _points(run / "bubbles_00012.ply") > 100
    assert o["Liquid"]["points"] == _points(run / "liquid_00012.ply") and not o["Liquid"]["render"]
    assert o["mug"]["faces"] > 500


def test_its_render_is_neither_empty_nor_blown_out(blend):
    from PIL import Image

    run, _ = blend
    im = np.asarray(Image.open(run / "blender_00012.png").convert("RGB"), dtype=float) / 255.0
    assert im.shape == (150, 120, 3)
    assert 0.05 < im.mean() < 0.8
    assert im.std() > 0.03  # a picture, not a flat field
    assert (im.max(axis=2) >= 0.999).mean() < 0.05  # not blown out
    # The beer is amber where the liquid is: its red above its blue in the glass's lower half.
    lower = im[80:140, 30:90]
    assert lower[..., 0].mean() > 1.2 * lower[..., 2].mean()


def test_bad_arguments_are_clear(blend, tmp_path):
    run, _ = blend
    rc, _, err = froth_cmd("blender", run, "--render", "99")
    assert rc == 2 and err.strip() == "froth: --render 99: the run has frames 0 to 12"
    rc, _, err = froth_cmd("blender", run, "--out", tmp_path / "x.txt")
    assert rc == 2 and "ends in .blend" in err
    rc, _, err = froth_cmd("blender", tmp_path / "none")
    assert rc == 2 and "no such run directory" in err
