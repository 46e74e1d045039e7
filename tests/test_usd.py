"""The run directory's solid meshes and the USD stage (`froth export --usd`, `output.formats`
"usd"), read back with usd-core and imported into Blender, against the frame files and the
engine's own meshes.

Two short runs: the ale preview's first 0.4 s (13 frames; the first liquid and bubble frames
are empty: nothing has left the spout yet), with surfaces for every third frame, exported
afterwards; and the tank preview's first 0.2 s (7 frames) with "usd" in its formats, whose
square block moves right at 0.16 m / 0.6 s through the water while the tank stays put."""

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import froth_cmd

pxr = pytest.importorskip("pxr")
from pxr import Usd, UsdGeom  # noqa: E402

import froth  # noqa: E402
from froth.frames import read_ply, read_stats  # noqa: E402
from froth.surface import read_mesh_ply, read_mesh_vtu  # noqa: E402

SQUARE_SPEED = (0.28 - 0.12) / 0.6  # m/s along x, the tank scene's keyframes


@pytest.fixture(scope="module")
def ale(tmp_path_factory):
    run = tmp_path_factory.mktemp("usd") / "ale"
    rc, _, err = froth_cmd("run", "ale", "--preview", "--until", "0.4", "--out", run, "--quiet")
    assert rc == 0, err
    rc, _, err = froth_cmd("surface", run, "--frames", "0:12:3", "--quiet")
    assert rc == 0, err
    rc, out, err = froth_cmd("export", run, "--quiet")
    assert rc == 0, err
    assert out.strip() == f"froth: {run / 'stage.usdc'}"
    return run


@pytest.fixture(scope="module")
def tank(tmp_path_factory):
    run = tmp_path_factory.mktemp("usd") / "tank"
    rc, _, err = froth_cmd("run", "tank", "--preview", "--until", "0.2", "--out", run, "--quiet",
                           "--set", 'output.formats=["ply", "vtk", "usd"]', "--set", "output.checkpoint_every=3")
    assert rc == 0, err
    return run


def _times(run: Path) -> list[float]:
    return [float(t) for t in read_stats(run)["time"]]


def _world(mesh, k) -> np.ndarray:
    """A mesh prim's points at time code k in world coordinates."""
    m = np.array(mesh.ComputeLocalToWorldTransform(k))
    p = np.array(mesh.GetPointsAttr().Get(k), dtype=np.float64)
    return (np.c_[p, np.ones(len(p))] @ m)[:, :3]


def _solid(scene, name, t):
    return next((v, f) for n, _, v, f in scene.solid_meshes(t, 128) if n == name)


# ---------------------------------------------------------------------------------------------
# The solids' meshes in the run directory


def test_a_static_glass_is_written_once_as_the_engines_mesh(ale):
    scene = froth.load_scene(str(ale / "scene.toml"))
    v, f = _solid(scene, "mug", 0.0)
    assert v.shape == (1280, 3) and f.shape == (1024, 3)
    assert sorted(p.name for p in ale.glob("solid_*")) == ["solid_mug.ply", "solid_mug.pvd", "solid_mug.vtu"]
    pv, pf, pn = read_mesh_ply(ale / "solid_mug.ply", normals=True, kind="solid")
    assert np.abs(pv - v).max() < 1e-7 and (pf == f).all()  # float32 PLY
    assert np.allclose(np.linalg.norm(pn, axis=1), 1.0, atol=1e-6)
    # Normals face outwards: away from the glass's axis on its outermost side wall (the rest of
    # the vertices there are its rim's, facing up).
    r = np.hypot(pv[:, 0], pv[:, 1])
    outer = r > 0.98 * r.max()
    radial = np.einsum("ij,ij->i", pn[outer, :2], pv[outer, :2]) / r[outer]
    side = np.abs(radial) > 0.5
    assert side.sum() >= 128 and (radial[side] > 0.99).all()
    vv, vf = read_mesh_vtu(ale / "solid_mug.vtu")
    assert np.abs(vv - v).max() < 1e-7 and (vf == f).all()  # Float32, as the PLY
    entries = re.findall(r'timestep="([^"]+)".*file="([^"]+)"', (ale / "solid_mug.pvd").read_text())
    liquid = re.findall(r'timestep="([^"]+)"', (ale / "liquid.pvd").read_text())
    assert [f for _, f in entries] == ["solid_mug.vtu"] * 13  # at every frame's time
    assert [t for t, _ in entries] == liquid and len(liquid) == 13


def test_a_moving_solid_is_written_per_frame_moved_by_the_scenes_motion(tank):
    scene = froth.load_scene(str(tank / "scene.toml"))
    times = _times(tank)
    assert len(times) == 7
    assert [p.name for p in sorted(tank.glob("solid_tank*"))] == ["solid_tank.ply", "solid_tank.pvd", "solid_tank.vtu"]
    frames = sorted(tank.glob("solid_square_*.ply"))
    assert [p.name for p in frames] == [f"solid_square_{k:05d}.ply" for k in range(7)]
    assert len(list(tank.glob("solid_square_*.vtu"))) == 7
    x0, f0 = read_mesh_ply(frames[0], kind="solid")
    x6, f6 = read_mesh_ply(frames[6], kind="solid")
    assert x0.shape == (24, 3) and (f0 == f6).all()
    shift = x6 - x0
    assert np.allclose(shift[:, 0], SQUARE_SPEED * (times[6] - times[0]), atol=2e-7)  # 5.3 cm
    assert np.abs(shift[:, 1:]).max() < 1e-7
    for k in (0, 3, 6):
        v, _ = _solid(scene, "square", times[k])
        assert np.abs(read_mesh_ply(frames[k], kind="solid")[0] - v).max() < 1e-7
        assert np.abs(read_mesh_vtu(tank / f"solid_square_{k:05d}.vtu")[0] - v).max() < 1e-7
    tv, _ = _solid(scene, "tank", 0.0)
    assert np.abs(read_mesh_ply(tank / "solid_tank.ply", kind="solid")[0] - tv).max() < 1e-7
    rc, out, err = froth_cmd("verify", tank)
    assert rc == 0 and out.strip() == f"{tank}: ok", out + err


def test_verify_names_a_missing_or_damaged_solid_mesh(tank, tmp_path):
    run = tmp_path / "tank"
    shutil.copytree(tank, run)
    (run / "solid_square_00003.ply").unlink()
    data = (run / "solid_tank.vtu").read_bytes()
    (run / "solid_tank.vtu").write_bytes(data[: len(data) // 2])
    (run / "solid_cube.ply").write_bytes((run / "solid_tank.ply").read_bytes())
    (run / "stage.usdc").unlink()
    rc, out, _ = froth_cmd("verify", run)
    assert rc == 2
    assert f"{run / 'stage.usdc'}: missing (the scene's output.formats has \"usd\"; `froth export {run}` makes it)" in out
    assert f"{run}: missing the mesh of solid 'square': solid_square_00003.ply (a moving solid has one per frame)" in out
    assert f"{run / 'solid_tank.vtu'}: not a mesh written by `froth run`" in out
    assert f"{run / 'solid_cube.ply'}: not a mesh of this run's solids (the scene's solids: 'tank', 'square'" in out


def test_a_resumed_run_writes_the_same_solid_meshes_and_the_stage_again(tank, tmp_path):
    run = tmp_path / "tank"
    shutil.copytree(tank, run)
    before = {p.name: p.read_bytes() for p in run.glob("solid_*")}
    (run / "checkpoints" / "frame_00006.ckpt").unlink()  # resume from frame 3
    for name in ("solid_square_00005.ply", "solid_tank.ply", "stage.usdc"):
        (run / name).unlink()
    rc, _, err = froth_cmd("run", "--resume", run, "--quiet")
    assert rc == 0, err
    after = {p.name: p.read_bytes() for p in run.glob("solid_*")}
    assert after == before  # every mesh back, byte for byte
    stage = Usd.Stage.Open(str(run / "stage.usdc"))
    assert stage.GetEndTimeCode() == 6
    pts = UsdGeom.Points(stage.GetPrimAtPath("/Froth/Liquid"))
    assert len(pts.GetPointsAttr().Get(6)) == len(read_ply(run / "liquid_00006.ply")["x"])


# ---------------------------------------------------------------------------------------------
# The stage


def test_the_stage_has_the_units_axes_rate_and_metadata(ale):
    stage = Usd.Stage.Open(str(ale / "stage.usdc"))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert stage.GetTimeCodesPerSecond() == 30 and stage.GetFramesPerSecond() == 30
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0, 12)
    assert stage.GetDefaultPrim().GetPath() == "/Froth"
    meta = stage.GetRootLayer().customLayerData["froth"]
    assert meta["scene"] == "ale" and meta["version"] == froth.__version__
    assert meta["particle_radius"] == pytest.approx(0.003) and meta["fps"] == 30 and meta["frames"] == 13
    assert "froth " + froth.__version__ in stage.GetRootLayer().documentation
    clock = stage.GetPrimAtPath("/Froth").GetAttribute("froth:time")
    assert [clock.Get(k) for k in range(13)] == pytest.approx(_times(ale), abs=1e-12)


def test_the_stage_holds_points_surface_and_glass_with_a_sample_at_every_frame(ale):
    stage = Usd.Stage.Open(str(ale / "stage.usdc"))
    kids = {p.GetName(): p.GetTypeName() for p in stage.GetPrimAtPath("/Froth").GetChildren()}
    assert kids == {"Liquid": "Points", "Bubbles": "Points", "Surface": "Mesh", "mug": "Mesh"}
    for path, attr in (("/Froth/Liquid", "points"), ("/Froth/Bubbles", "points"), ("/Froth/Bubbles", "widths"),
                       ("/Froth/Bubbles", "primvars:dry"), ("/Froth/Surface", "faceVertexIndices")):
        assert stage.GetPrimAtPath(path).GetAttribute(attr).GetTimeSamples() == list(range(13)), (path, attr)


def test_points_are_the_frames_with_radii_ids_and_dry_flags(ale):
    stage = Usd.Stage.Open(str(ale / "stage.usdc"))
    liquid = UsdGeom.Points(stage.GetPrimAtPath("/Froth/Liquid"))
    bubbles = UsdGeom.Points(stage.GetPrimAtPath("/Froth/Bubbles"))
    assert liquid.GetWidthsInterpolation() == "constant"
    assert list(liquid.GetWidthsAttr().Get()) == pytest.approx([0.006])
    for k in (0, 6, 12):
        lc, bc = read_ply(ale / f"liquid_{k:05d}.ply"), read_ply(ale / f"bubbles_{k:05d}.ply")
        x = np.array(liquid.GetPointsAttr().Get(k)).reshape(-1, 3)
        assert len(x) == len(lc["x"])
        assert (x == np.stack([lc["x"], lc["y"], lc["z"]], axis=1)).all()
        assert list(liquid.GetIdsAttr().Get(k)) == lc["id"].tolist()
        b = np.array(bubbles.GetPointsAttr().Get(k)).reshape(-1, 3)
        assert len(b) == len(bc["x"])
        w = np.array(bubbles.GetWidthsAttr().Get(k))
        assert len(w) == len(b) and (w == 2 * bc["radius"]).all()
        assert list(bubbles.GetIdsAttr().Get(k)) == bc["id"].tolist()
        pv = UsdGeom.PrimvarsAPI(bubbles)
        assert list(pv.GetPrimvar("id").Get(k)) == bc["id"].tolist()
        assert list(pv.GetPrimvar("dry").Get(k)) == (bc["dry"] == 1).tolist()
        assert (np.array(pv.GetPrimvar("age").Get(k)) == bc["age"]).all()
        assert (np.array(pv.GetPrimvar("radius").Get(k)) == bc["radius"]).all()
        v = np.array(bubbles.GetVelocitiesAttr().Get(k)).reshape(-1, 3)
        assert (v == np.stack([bc["velocity_x"], bc["velocity_y"], bc["velocity_z"]], axis=1)).all()
        if k == 0:  # the empty frames: zero points, an empty extent
            assert len(x) == 0 and len(b) == 0
            ext = np.array(bubbles.GetExtentAttr().Get(0))
            assert (ext[0] > ext[1]).all()
        else:
            assert len(x) > 250 and len(b) > 150
            ext = np.array(bubbles.GetExtentAttr().Get(k))
            assert (ext[0] <= b.min(0)).all() and (ext[1] >= b.max(0)).all()
    assert UsdGeom.PrimvarsAPI(bubbles).GetPrimvar("age").GetAttr().GetCustomDataByKey("unit") == "s"


def test_the_surface_is_there_where_froth_surface_made_it_and_empty_elsewhere(ale):
    stage = Usd.Stage.Open(str(ale / "stage.usdc"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Froth/Surface"))
    assert mesh.GetSubdivisionSchemeAttr().Get() == "none"
    for k in range(13):
        pts = mesh.GetPointsAttr().Get(k)
        idx = mesh.GetFaceVertexIndicesAttr().Get(k)
        if k % 3 == 0:
            v, t, n = read_mesh_ply(ale / f"surface_{k:05d}.ply", normals=True)
            assert len(pts) == len(v) and len(idx) == 3 * len(t), k
            assert list(idx) == t.reshape(-1).tolist()
            assert len(mesh.GetNormalsAttr().Get(k)) == len(v)
            assert set(mesh.GetFaceVertexCountsAttr().Get(k)) <= {3}
            if k >= 6:
                assert len(t) > 2000
        else:
            assert not (ale / f"surface_{k:05d}.ply").exists()
            assert len(pts) == 0 and len(idx) == 0, k


def test_the_glass_at_rest_is_the_engines_mesh_in_place(ale):
    stage = Usd.Stage.Open(str(ale / "stage.usdc"))
    mug = UsdGeom.Mesh(stage.GetPrimAtPath("/Froth/mug"))
    assert mug.GetOrderedXformOps() == [] and not mug.GetPointsAttr().GetTimeSamples()
    v, f = _solid(froth.load_scene(str(ale / "scene.toml")), "mug", 0.0)
    assert np.abs(_world(mug, 12) - v).max() < 1e-7
    assert list(mug.GetFaceVertexIndicesAttr().Get()) == f.reshape(-1).tolist()
    assert mug.GetPrim().GetCustomDataByKey("froth:shape") == "glass"


def test_a_moving_body_is_its_mesh_moved_by_a_transform_at_every_frame(tank):
    """The run wrote stage.usdc itself ("usd" in output.formats); the square's mesh is constant and
    its transform takes it to the engine's posed mesh at every frame."""
    stage = Usd.Stage.Open(str(tank / "stage.usdc"))
    scene = froth.load_scene(str(tank / "scene.toml"))
    times = _times(tank)
    square = UsdGeom.Mesh(stage.GetPrimAtPath("/Froth/square"))
    ops = square.GetOrderedXformOps()
    assert [op.GetOpName() for op in ops] == ["xformOp:translate", "xformOp:orient"]
    assert all(op.GetAttr().GetTimeSamples() == list(range(7)) for op in ops)
    assert not square.GetPointsAttr().GetTimeSamples()
    for k in (0, 6):
        v, _ = _solid(scene, "square", times[k])
        assert np.abs(_world(square, k) - v).max() < 1e-7, k
    moved = np.array(ops[0].Get(6)) - np.array(ops[0].Get(0))
    assert moved == pytest.approx([SQUARE_SPEED * (times[6] - times[0]), 0, 0], abs=1e-9)
    tank_mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Froth/tank"))
    assert tank_mesh.GetOrderedXformOps() == []
    assert np.abs(_world(tank_mesh, 3) - _solid(scene, "tank", 0.0)[0]).max() < 1e-7
    for k in range(7):
        n = len(read_ply(tank / f"bubbles_{k:05d}.ply")["x"])
        assert len(UsdGeom.Points(stage.GetPrimAtPath("/Froth/Bubbles")).GetPointsAttr().Get(k)) == n


def test_a_missing_or_damaged_frame_is_named_not_a_traceback(ale, tmp_path):
    run = tmp_path / "ale"
    shutil.copytree(ale, run)
    data = (run / "bubbles_00008.ply").read_bytes()
    (run / "bubbles_00008.ply").write_bytes(data[:-7])
    rc, out, err = froth_cmd("export", run, "--usd", tmp_path / "x.usdc", "--quiet")
    assert rc == 2 and "Traceback" not in err
    n = len(read_ply(ale / "bubbles_00008.ply")["x"])
    assert err.startswith(f"froth: {run / 'bubbles_00008.ply'}: shorter than its header says ({n} vertices of ")
    assert err.strip().endswith("a truncated file")
    assert not (tmp_path / "x.usdc").exists() and not list(tmp_path.glob(".*partial*"))
    (run / "liquid_00004.ply").unlink()
    rc, _, err = froth_cmd("export", run, "--frames", "0:4", "--quiet")
    assert rc == 2 and err.strip() == f"froth: {run / 'liquid_00004.ply'}: no such file"
    rc, _, err = froth_cmd("export", run, "--usd", tmp_path / "x.abc")
    assert rc == 2 and "the name must end in .usdc (binary), .usda (text) or .usd" in err
    rc, _, err = froth_cmd("export", run, "--frames", "40:50")
    assert rc == 2 and "--frames '40:50': no frame of the run (it has frames 0 to 12)" in err


BLENDER_IMPORT = """
import json, sys
import bpy
out = {}
for path in sys.argv[1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.usd_import(filepath=path)
    sc = bpy.context.scene
    got = {"range": [sc.frame_start, sc.frame_end],
           "objects": sorted([o.name, o.type, o.parent.name if o.parent else None] for o in bpy.data.objects)}
    for f in (0, 6, 12):
        if f > sc.frame_end:
            continue
        sc.frame_set(f)
        dg = bpy.context.evaluated_depsgraph_get()
        for o in bpy.data.objects:
            e = o.evaluated_get(dg)
            if o.type == "POINTCLOUD":
                d = e.data
                got[f"{o.name}@{f}"] = [len(d.points), sorted(a.name for a in d.attributes),
                                        [v.value for v in d.attributes["radius"].data][:50] if len(d.points) else []]
            elif o.type == "MESH":
                got[f"{o.name}@{f}"] = [len(e.data.vertices), len(e.data.polygons), list(e.matrix_world.translation)]
    out[path] = got
print("IMPORTED" + json.dumps(out))
"""


def test_blender_imports_the_stage_with_every_object_and_point(ale, tank):
    if importlib.util.find_spec("bpy") is None:  # not imported here: it is heavy (the subprocess loads it)
        pytest.skip("Blender's bpy module is not installed")
    paths = [str(ale / "stage.usdc"), str(tank / "stage.usdc")]
    p = subprocess.run([sys.executable, "-c", BLENDER_IMPORT, *paths], capture_output=True, text=True, timeout=300)
    line = [l for l in p.stdout.splitlines() if l.startswith("IMPORTED")]
    assert p.returncode == 0 and line, p.stderr[-2000:]
    got = json.loads(line[0][8:])
    a, t = got[paths[0]], got[paths[1]]
    assert a["range"] == [0, 12] and t["range"] == [0, 6]
    assert a["objects"] == [["Bubbles", "POINTCLOUD", "Froth"], ["Froth", "EMPTY", None], ["Liquid", "POINTCLOUD", "Froth"],
                            ["Surface", "MESH", "Froth"], ["mug", "MESH", "Froth"]]
    for k in (0, 6, 12):
        lc, bc = read_ply(ale / f"liquid_{k:05d}.ply"), read_ply(ale / f"bubbles_{k:05d}.ply")
        n, attrs, radii = a[f"Bubbles@{k}"]
        assert n == len(bc["x"]), k
        assert radii == pytest.approx(bc["radius"][:50].tolist(), rel=1e-6)  # widths / 2
        assert a[f"Liquid@{k}"][0] == len(lc["x"]), k
        assert a[f"mug@{k}"][:2] == [1280, 1024]
        if k:
            assert {"radius", "velocity", "dry", "age", "gas", "film", "site", "id"} <= set(attrs)
        if k in (0, 6, 12):
            v, tri, _ = read_mesh_ply(ale / f"surface_{k:05d}.ply", normals=True)
            assert a[f"Surface@{k}"][:2] == [len(v), len(tri)], k
    assert a["Liquid@0"][0] == 0 and a["Bubbles@0"][0] == 0  # the empty frames come through USD
    times = _times(tank)
    square = np.array(t["square@6"][2]) - np.array(t["square@0"][2])
    assert square == pytest.approx([SQUARE_SPEED * (times[6] - times[0]), 0, 0], abs=1e-6)
    assert t["tank@6"][2] == [0, 0, 0]
