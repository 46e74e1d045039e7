"""``froth export RUN_DIR --usd FILE``: a run directory as one USD stage, for Houdini, Blender,
Omniverse and any other USD reader (``usd-core``'s ``pxr``).

The stage has a time sample at every frame: time code = frame number, ``timeCodesPerSecond`` =
``framesPerSecond`` = the scene's ``simulation.fps``, start and end time codes the first and
last frame; metres (``metersPerUnit`` 1) and Z up, as froth's frames. Under the default prim
``/Froth`` (an Xform whose ``froth:time`` attribute gives each frame's simulated time [s]):

- ``Liquid`` (UsdGeomPoints): the particles of ``liquid_NNNNN.ply``: ``points``,
  ``velocities`` [m/s] (for motion blur), ``ids``, ``widths`` 2 r (constant: the particle
  radius r) and the primvars ``id`` (int; Blender reads no ``ids``), ``radius`` (constant, m),
  ``density``, ``pressure`` and ``gas``;
- ``Bubbles`` (UsdGeomPoints, scenes with bubbles): the bubbles of ``bubbles_NNNNN.ply``:
  ``points``, ``velocities``, ``ids``, ``widths`` = 2 x radius, and the primvars ``id``,
  ``radius`` [m], ``dry`` (bool: dry foam), ``age`` [s], ``gas`` and ``film`` [m^3 at 1 atm]
  and ``site`` (int: 1 + the nucleation site, 0 from a source);
- ``Surface`` (UsdGeomMesh, where ``froth surface`` made ``surface_NNNNN.ply``): the liquid's
  surface: time-varying ``points``, ``faceVertexCounts``, ``faceVertexIndices`` and vertex
  ``normals``; a frame without a surface file is an empty mesh;
- one UsdGeomMesh per solid, named after it (``mug``, ``tank``, ``square``; made a valid,
  unique prim name): a solid at rest in world coordinates; a moving one as its mesh in its own
  frame (centred on its vertices' centroid) with time-sampled ``xformOp:translate`` and
  ``xformOp:orient``, the rigid motion the engine's posed meshes (``Scene.solid_meshes``) make
  from the first frame on: Blender turns it into a Transform Cache constraint and Houdini into
  an animated transform, instead of reading a new mesh every frame; renderers blur it by the
  transform, interpolated as a rotation. Each solid's prim carries ``froth:name`` and
  ``froth:shape`` (custom data).

A frame with no particle or no bubble is a sample of zero points, as valid as any; every mesh
has ``subdivisionScheme`` none (the triangles are the surface). The layer's
``customLayerData["froth"]`` names the scene, froth's version, the engine, the frame rate and
frames, and the particle radius. Frames are read checked (``froth.frames.read_ply``,
``froth.surface.read_mesh_ply``): a missing or damaged one is RunDirError naming the file. The
stage is written to ``.NAME.partial.EXT`` beside FILE, synced and renamed into place.
"""

from __future__ import annotations

import errno
import os
import re
import sys
from pathlib import Path

import numpy as np

from froth.frames import (STAGE_NAME, RunDirError, frame_numbers, has_bubbles, particle_radius, positions, read_ply,
                          read_scene_toml, read_stats, run_scene)
from froth.solids import SEGMENTS, run_solids, solid_normals

ROOT = "/Froth"
SUFFIXES = (".usd", ".usdc", ".usda")
# A moving solid's posed meshes are a rigid motion of its first one to this, relative to its size.
RIGID_TOLERANCE = 1e-9
_VEC = ("velocity_x", "velocity_y", "velocity_z")


class UsdError(RunDirError):
    """A USD stage that cannot be made (the message says why)."""


def _pxr():
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, Vt
    except ImportError as e:
        raise UsdError(f"writing USD needs usd-core's pxr module ({e}); `pip install usd-core` or run scripts/setup.sh") from None
    return Gf, Sdf, Usd, UsdGeom, Vt


def _units(path: Path) -> dict[str, str]:
    """Each column's SI unit from a froth frame's header comment (`comment units: x y z m; id
    1; ...`); a vector's unit is its components'."""
    head = path.read_bytes()[:4096].split(b"end_header\n")[0].decode("ascii", "replace")
    out: dict[str, str] = {}
    for line in head.splitlines():
        if line.startswith("comment units:"):
            for item in line[len("comment units:"):].split(";"):
                words = item.split()
                for name in words[:-1]:
                    out[name] = words[-1]
    return out


def _frame_list(run_dir: Path, frames: str | None) -> tuple[list[int], dict[int, float]]:
    """The frames to export (stats.csv's rows, or those of `frames`, A:B[:STEP]) and every
    frame's time [s]."""
    from froth.surface import parse_frames

    st = read_stats(run_dir)
    numbers = [int(k) for k in st["frame"]]
    if numbers != list(range(len(numbers))):
        raise RunDirError(f"{run_dir / 'stats.csv'}: its rows are not frames 0, 1, 2, ... in order (the file is damaged)")
    picked = parse_frames(frames, numbers)
    if not picked:
        raise UsdError(f"--frames '{frames}': no frame of the run (it has frames 0 to {numbers[-1]})")
    return picked, {k: float(t) for k, t in zip(numbers, st["time"])}


def _rigid(x0: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The rotation R and translation c with x = R (x0 - mean(x0)) + c, fitted by least squares
    (Kabsch), and the largest distance of a vertex from that fit [m]."""
    c0, c = x0.mean(axis=0), x.mean(axis=0)
    u, _, vt = np.linalg.svd((x0 - c0).T @ (x - c))
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    residual = float(np.abs((x0 - c0) @ r.T + c - x).max()) if len(x) else 0.0
    return r, c, residual


def _prim_name(name: str, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "solid"
    if base[0].isdigit():
        base = "_" + base
    out, k = base, 2
    while out in taken:
        out, k = f"{base}_{k}", k + 1
    taken.add(out)
    return out


class _Writer:
    """Authors the stage's prims frame by frame."""

    def __init__(self, stage, pxr) -> None:
        self.stage = stage
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, self.Vt = pxr
        self.points: dict[str, tuple] = {}  # prim path -> (prim, primvars by column, first file)

    # -- points ---------------------------------------------------------------------------

    def points_prim(self, path: str, doc: str, cols: dict, units: dict, constant_radius: float | None, first: Path):
        UsdGeom, Sdf = self.UsdGeom, self.Sdf
        pts = UsdGeom.Points.Define(self.stage, path)
        pts.GetPrim().SetDocumentation(doc)
        api = UsdGeom.PrimvarsAPI(pts)
        primvars = {}
        for name, col in cols.items():
            if name in ("x", "y", "z", *_VEC):
                continue
            if name == "dry":
                kind = Sdf.ValueTypeNames.BoolArray
            elif name == "id" or col.dtype.kind in "iu":
                kind = Sdf.ValueTypeNames.IntArray
            else:
                kind = Sdf.ValueTypeNames.FloatArray
            pv = api.CreatePrimvar(name, kind, UsdGeom.Tokens.vertex)
            unit = units.get(name, "")
            pv.GetAttr().SetDocumentation(f"{name} [{unit}], froth's frame column" if unit else f"{name}, froth's frame column")
            if unit:
                pv.GetAttr().SetCustomDataByKey("unit", unit)
            primvars[name] = pv
        pts.CreateVelocitiesAttr().SetDocumentation("velocity [m/s]")
        pts.CreateIdsAttr()
        widths = pts.CreateWidthsAttr()
        if constant_radius is not None:
            widths.Set(self.Vt.FloatArray([2.0 * constant_radius]))
            pts.SetWidthsInterpolation(UsdGeom.Tokens.constant)
            pv = api.CreatePrimvar("radius", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.constant)
            pv.Set(self.Vt.FloatArray([constant_radius]))
            pv.GetAttr().SetDocumentation("the particle radius [m]")
            pv.GetAttr().SetCustomDataByKey("unit", "m")
        else:
            pts.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
        self.points[path] = (pts, primvars, first)

    def points_sample(self, path: str, k: int, cols: dict, src: Path) -> None:
        Vt = self.Vt
        pts, primvars, first = self.points[path]
        names = {n for n in cols if n not in ("x", "y", "z", *_VEC)}
        if names != set(primvars):
            raise RunDirError(f"{src}: its columns ({', '.join(sorted(names))}) are not those of {first.name} "
                              f"({', '.join(sorted(primvars))})")
        x = positions(cols).astype(np.float32)
        v = np.stack([cols[c] for c in _VEC], axis=1).astype(np.float32) if len(x) else np.zeros((0, 3), np.float32)
        pts.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(x)), k)
        pts.GetVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(v)), k)
        ids = cols["id"].astype(np.int64)
        if len(ids) and ids.max() > 2**31 - 1:
            raise UsdError(f"{src}: id {int(ids.max())}: the primvar id is an int (below 2^31)")
        pts.GetIdsAttr().Set(Vt.Int64Array.FromNumpy(ids), k)
        if "radius" in cols:
            r = cols["radius"].astype(np.float32)
            pts.GetWidthsAttr().Set(Vt.FloatArray.FromNumpy(2.0 * r), k)
            half = r[:, None]
        else:
            half = pts.GetWidthsAttr().Get()[0] / 2.0
        for name, pv in primvars.items():
            c = cols[name]
            if name == "dry":
                pv.Set(Vt.BoolArray.FromNumpy(c.astype(bool)), k)
            elif name == "id" or c.dtype.kind in "iu":
                pv.Set(Vt.IntArray.FromNumpy(c.astype(np.int32)), k)
            else:
                pv.Set(Vt.FloatArray.FromNumpy(c.astype(np.float32)), k)
        pts.GetExtentAttr().Set(self._extent(x, half), k)

    def _extent(self, x: np.ndarray, half=0.0):
        Vt = self.Vt
        if len(x) == 0:  # USD's empty extent
            big = np.finfo(np.float32).max
            return Vt.Vec3fArray.FromNumpy(np.array([[big] * 3, [-big] * 3], dtype=np.float32))
        lo, hi = (x - half).min(axis=0), (x + half).max(axis=0)
        return Vt.Vec3fArray.FromNumpy(np.array([lo, hi], dtype=np.float32))

    # -- meshes ---------------------------------------------------------------------------

    def mesh_prim(self, path: str, doc: str):
        mesh = self.UsdGeom.Mesh.Define(self.stage, path)
        mesh.GetPrim().SetDocumentation(doc)
        mesh.CreateSubdivisionSchemeAttr(self.UsdGeom.Tokens.none)
        mesh.CreateNormalsAttr()
        mesh.SetNormalsInterpolation(self.UsdGeom.Tokens.vertex)
        return mesh

    def mesh_sample(self, mesh, v: np.ndarray, t: np.ndarray, n: np.ndarray, k=None) -> None:
        Vt = self.Vt
        at = self.Usd.TimeCode.Default() if k is None else k
        x = np.ascontiguousarray(v, dtype=np.float32)
        mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(x), at)
        mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray.FromNumpy(np.full(len(t), 3, dtype=np.int32)), at)
        mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(np.ascontiguousarray(t, dtype=np.int32).reshape(-1)), at)
        mesh.GetNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(n, dtype=np.float32)), at)
        mesh.GetExtentAttr().Set(self._extent(x), at)


def export_usd(run_dir: str | os.PathLike, path: str | os.PathLike | None = None, frames: str | None = None,
               progress: bool = True) -> Path:
    """Writes the run in `run_dir` as one USD stage to `path` (default RUN_DIR/stage.usdc; .usd,
    .usdc or .usda), of every frame or those of `frames` (A:B, A:B:STEP, N or a comma list), and
    returns its path. The layout is this module's doc."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    path = Path(path) if path is not None else run_dir / STAGE_NAME
    if path.suffix not in SUFFIXES:
        raise UsdError(f"--usd {path}: the name must end in .usdc (binary), .usda (text) or .usd; USD picks the format by it")
    pxr = _pxr()
    _, Sdf, Usd, UsdGeom, _ = pxr
    import froth
    from froth import _froth

    scene = run_scene(run_dir)
    table = read_scene_toml(run_dir)
    picked, times = _frame_list(run_dir, frames)
    radius = particle_radius(run_dir)
    bubbles = has_bubbles(run_dir)
    if not frame_numbers(run_dir, "liquid", "ply"):
        raise RunDirError(f"{run_dir}: no liquid_NNNNN.ply frames; the stage is made from the PLY frames "
                          f"(run the scene with \"ply\" in output.formats)")
    surfaces = [k for k in picked if (run_dir / f"surface_{k:05d}.ply").is_file()]
    name = scene.name or run_dir.name
    fps = float(scene.fps)

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    stage.SetStartTimeCode(picked[0])
    stage.SetEndTimeCode(picked[-1])
    root = UsdGeom.Xform.Define(stage, ROOT)
    stage.SetDefaultPrim(root.GetPrim())
    layer = stage.GetRootLayer()
    layer.documentation = (f"froth {froth.__version__}: scene '{name}' ({run_dir.name}), frames {picked[0]} to {picked[-1]} "
                           f"at {fps:g} frames/s (time code = frame number); SI units: metres, seconds, kilograms")
    layer.customLayerData = {"froth": {
        "scene": name, "description": scene.description, "version": froth.__version__, "engine": _froth.engine_id(),
        "run_dir": run_dir.name, "fps": fps, "first_frame": picked[0], "last_frame": picked[-1],
        "frames": len(picked), "particle_radius": radius, "glass_segments": SEGMENTS,
    }}
    clock = root.GetPrim().CreateAttribute("froth:time", Sdf.ValueTypeNames.Double)
    clock.SetDocumentation("the frame's simulated time [s]")
    w = _Writer(stage, pxr)

    first = run_dir / f"liquid_{picked[0]:05d}.ply"
    liquid0 = read_ply(first)
    w.points_prim(f"{ROOT}/Liquid", "froth's liquid particles (liquid_NNNNN.ply); widths: 2 x the particle radius",
                  liquid0, _units(first), radius, first)
    if bubbles:
        bfirst = run_dir / f"bubbles_{picked[0]:05d}.ply"
        w.points_prim(f"{ROOT}/Bubbles", "froth's bubbles (bubbles_NNNNN.ply); widths: 2 x radius",
                      read_ply(bfirst), _units(bfirst), None, bfirst)
    surface = w.mesh_prim(f"{ROOT}/Surface", "the liquid's surface (surface_NNNNN.ply, froth surface)") if surfaces else None

    # Solids: the engine's meshes at the frames' times; a moving one as its first mesh moved rigidly.
    solids = run_solids(table)
    taken = {"Liquid", "Bubbles", "Surface"}
    meshes0 = scene.solid_meshes(times[picked[0]], SEGMENTS)
    solid_prims = []
    for s in solids:
        _, shape, v0, t0 = meshes0[s.index]
        mesh = w.mesh_prim(f"{ROOT}/{_prim_name(s.name, taken)}", f"froth solid '{s.name}' ({shape})"
                           + (", moving" if s.moving else ", at rest"))
        mesh.GetPrim().SetCustomDataByKey("froth:name", s.name)
        mesh.GetPrim().SetCustomDataByKey("froth:shape", shape)
        v0 = np.asarray(v0, dtype=np.float64)
        centre = v0.mean(axis=0) if s.moving else np.zeros(3)
        w.mesh_sample(mesh, v0 - centre, t0, solid_normals(v0, t0))
        solid_prims.append((s, mesh, v0, t0, None))

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(picked), unit="frame", file=sys.stderr, desc="usd")
    try:
        _frames(w, run_dir, picked, times, scene, solid_prims, surface, bubbles, liquid0, clock, bar)
    finally:
        if bar is not None:
            bar.close()
    _save(layer, path)
    return path


def _frames(w: _Writer, run_dir: Path, picked: list[int], times: dict, scene, solid_prims: list, surface, bubbles: bool,
            liquid0: dict, clock, bar) -> None:
    """Every frame's samples."""
    from froth.surface import read_mesh_ply

    Gf, UsdGeom = w.Gf, w.UsdGeom
    moving = [i for i, (s, *_rest) in enumerate(solid_prims) if s.moving]
    for k in picked:
        clock.Set(times[k], k)
        src = run_dir / f"liquid_{k:05d}.ply"
        w.points_sample(f"{ROOT}/Liquid", k, liquid0 if k == picked[0] else read_ply(src), src)
        if bubbles:
            src = run_dir / f"bubbles_{k:05d}.ply"
            w.points_sample(f"{ROOT}/Bubbles", k, read_ply(src), src)
        if surface is not None:
            src = run_dir / f"surface_{k:05d}.ply"
            if src.is_file():
                v, t, n = read_mesh_ply(src, normals=True)
            else:
                v, t, n = np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3))
            w.mesh_sample(surface, v, t, n, k)
        if moving:
            meshes = scene.solid_meshes(times[k], SEGMENTS)
            for i in moving:
                s, mesh, v0, t0, ops = solid_prims[i]
                v = np.asarray(meshes[s.index][2], dtype=np.float64)
                r, c, residual = _rigid(v0, v)
                size = float(np.ptp(v0, axis=0).max()) if len(v0) else 0.0
                if residual > RIGID_TOLERANCE * max(size, 1e-3):
                    raise UsdError(f"{run_dir / 'scene.toml'}: solid '{s.name}' at {times[k]:.6g} s is not its first mesh "
                                   f"moved rigidly ({residual:.3g} m off); froth's solids are rigid bodies")
                if ops is None:
                    ops = (mesh.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble),
                           mesh.AddOrientOp(UsdGeom.XformOp.PrecisionDouble))
                    solid_prims[i] = (s, mesh, v0, t0, ops)
                ops[0].Set(Gf.Vec3d(*map(float, c)), k)
                ops[1].Set(Gf.Matrix3d(*map(float, r.T.reshape(-1))).ExtractRotation().GetQuat(), k)
        if bar is not None:
            bar.update(1)


def _save(layer, path: Path) -> None:
    """The layer written to `path` through `.NAME.partial.EXT` (USD picks the format by the
    extension), synced and renamed into place; on failure nothing is left behind."""
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    # USD would make missing folders: froth writes only into one that is there.
    if not path.parent.is_dir():
        missing = not path.parent.exists()
        raise OSError(errno.ENOENT if missing else errno.ENOTDIR,
                      f"cannot write {path}: {path.parent}: {'no such directory' if missing else 'not a directory'}")
    try:
        try:
            ok = layer.Export(str(tmp))
        except Exception as e:  # pxr.Tf.ErrorException: a folder that is not writable, a full disk
            why = str(e).strip().split(" : ")[-1].strip(" '\n")
            raise OSError(f"cannot write {path}: {why[:200]}") from None
        if not ok or not tmp.is_file():
            raise OSError(f"cannot write {path}: USD could not write {tmp.name}")
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        if isinstance(e, OSError) and not str(e).startswith("cannot write"):
            raise OSError(e.errno, f"cannot write {path}: {e.strerror or e}") from None
        raise
