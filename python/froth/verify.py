"""``froth verify RUN_DIR``: whether a run directory holds what `froth run` writes, whole.

Each check is a function taking a `RunDir` and returning its problems, one line each, every one
naming the file; `verify` runs the functions of `CHECKS` in order. The checks:

- `scene`: scene.toml is there and the engine loads it;
- `frame_files`: every frame file parses: the PLY frames as `froth.frames.read_ply` reads them
  (header, columns and their types, length, finite values, radii, dry flags), the VTU frames as
  VTK XML whose point arrays hold `NumberOfPoints` points, as many as the PLY frame beside;
- `numbering`: frames are numbered 0..N without a gap, in every format the scene writes, and
  liquid and bubble frames match one to one when the scene has bubbles;
- `pvd`: each .pvd lists exactly the VTU frames present, in order, at increasing times;
- `stats`: stats.csv has the documented columns (`froth.run.STATS_COLUMNS`) and one row per
  frame in order, matching the frames (`n_liquid` the liquid frame's points, `n_bubbles_wet +
  n_bubbles_dry` the bubble frame's and `n_bubbles_dry` its dry flags), `time` increasing and
  equal to the .pvd's times to the printed precision, and the gas budget closed (`gas_total`
  equal to `gas_expected` to 1e-9 of it);
- `surfaces`: every surface_NNNNN.ply parses and belongs to a liquid frame;
- `solids`: each solid of the scene has its mesh in every format the scene writes (at rest
  `solid_NAME.ply` once, moving `solid_NAME_NNNNN.ply` for every frame; `froth.solids`), each
  parses and is the engine's mesh of that solid at the frame's time, each `solid_NAME.pvd`
  lists the solid's VTU mesh at every frame's time, and no other `solid_*` file is there;
- `stage`: a `stage.usdc` (a run with "usd" in output.formats writes one at its end) opens,
  runs at the scene's frame rate over frames of the run, and has the point counts of its last
  frame's files;
- `partials`: no temporary file of an unfinished write (`.NAME.partial`) anywhere in it.

Another check (say of RUN_DIR/checkpoints/) is one more function `check_NAME(run) -> list[str]`
appended to `CHECKS`; `RunDir` reads each file once for all of them.
"""

from __future__ import annotations

import base64
import math
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Callable

from froth.frames import FRAME_KINDS, FRAME_RE, PARTIAL_RE, SURFACE_RE, RunDirError, engine_text, frame_numbers, read_ply, read_scene_toml, read_stats

GAS_TOLERANCE = 1e-9  # relative, as README promises
_VTK_SIZES = {"Int8": 1, "UInt8": 1, "Int16": 2, "UInt16": 2, "Int32": 4, "UInt32": 4, "Int64": 8, "UInt64": 8,
              "Float32": 4, "Float64": 8}


class RunDir:
    """A run directory being verified: its files, each read (and checked) at most once. A file
    that cannot be read gives None here; the check that owns it reports why."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._cache: dict = {}

    def _once(self, key, read):
        if key not in self._cache:
            try:
                self._cache[key] = (read(), None)
            except RunDirError as e:
                self._cache[key] = (None, str(e))
        return self._cache[key]

    def table(self) -> dict | None:
        """scene.toml as a table (tomllib)."""
        return self._once("table", lambda: read_scene_toml(self.path))[0]

    def formats(self) -> list[str]:
        """The frame formats the run wrote: the scene's output.formats (ply and vtk, by file
        extension ply and vtu), else whatever is there."""
        out = (self.table() or {}).get("output", {})
        formats = out.get("formats") if isinstance(out, dict) else None
        if isinstance(formats, list) and all(f in ("ply", "vtk", "usd") for f in formats):
            # "usd" is the stage made at the end (check_stage), not a frame format.
            return ["vtu" if f == "vtk" else "ply" for f in formats if f != "usd"]
        return [ext for ext in ("ply", "vtu") if frame_numbers(self.path, "liquid", ext)]

    def has_bubbles(self) -> bool:
        b = (self.table() or {}).get("bubbles")
        if self.table() is None:
            return bool(frame_numbers(self.path, "bubbles", "ply") or frame_numbers(self.path, "bubbles", "vtu"))
        return isinstance(b, dict) and b.get("enabled", True) is not False

    def frames(self, kind: str, ext: str) -> list[int]:
        return frame_numbers(self.path, kind, ext)

    def ply(self, kind: str, k: int) -> tuple[dict | None, str | None]:
        """The columns of a PLY frame, or (None, what is wrong with it)."""
        p = self.path / f"{kind}_{k:05d}.ply"
        return self._once(("ply", kind, k), lambda: read_ply(p, FRAME_KINDS[kind]))

    def vtu(self, kind: str, k: int) -> tuple[int | None, str | None]:
        """The point count of a VTU frame, or (None, what is wrong with it)."""
        p = self.path / f"{kind}_{k:05d}.vtu"
        return self._once(("vtu", kind, k), lambda: read_vtu(p))

    def stats(self) -> tuple[dict | None, str | None]:
        return self._once("stats", lambda: read_stats(self.path))

    def pvd(self, kind: str) -> tuple[list | None, str | None]:
        p = self.path / f"{kind}.pvd"
        return self._once(("pvd", kind), lambda: read_pvd(p))


def read_vtu(path: Path) -> int:
    """The point count of a VTU frame froth wrote, checked: VTK XML of an unstructured grid whose
    Points and PointData arrays hold NumberOfPoints values each (base64 binary or ASCII), with as
    many vertex cells as points."""
    try:
        root = ET.parse(path).getroot()
    except IsADirectoryError:
        raise RunDirError(f"{path}: a directory, not a frame file") from None
    except OSError as e:
        raise RunDirError(f"{path}: cannot be read ({e.strerror or e})") from None
    except ET.ParseError as e:
        raise RunDirError(f"{path}: not VTK XML ({e}): a truncated or damaged file") from None
    if root.tag != "VTKFile" or root.get("type") != "UnstructuredGrid":
        raise RunDirError(f"{path}: not a VTK unstructured grid (froth's VTU frames are)")
    pieces = root.findall("./UnstructuredGrid/Piece")
    if len(pieces) != 1:
        raise RunDirError(f"{path}: {len(pieces)} pieces; froth writes one")
    piece = pieces[0]
    n_text = piece.get("NumberOfPoints", "")
    if not n_text.isdigit():
        raise RunDirError(f"{path}: NumberOfPoints {n_text!r} is not a count")
    n = int(n_text)
    header = 8 if root.get("header_type", "UInt32") == "UInt64" else 4
    arrays = piece.findall("./Points/DataArray") + piece.findall("./PointData/DataArray")
    if not piece.findall("./Points/DataArray"):
        raise RunDirError(f"{path}: no Points array")
    for a in arrays:
        name = a.get("Name", "Points")
        size = _VTK_SIZES.get(a.get("type", ""))
        comps = a.get("NumberOfComponents", "1")
        if size is None or not comps.isdigit():
            raise RunDirError(f"{path}: array {name}: type {a.get('type')!r}, {comps!r} components: not one froth writes")
        want = n * int(comps)
        text = (a.text or "").strip()
        if a.get("format") == "binary":
            try:
                raw = base64.b64decode(text, validate=True)
            except ValueError:
                raise RunDirError(f"{path}: array {name}: not base64 data") from None
            declared = int.from_bytes(raw[:header], "little") if len(raw) >= header else -1
            if declared != len(raw) - header or declared != want * size:
                raise RunDirError(f"{path}: array {name}: {max(len(raw) - header, 0) // size} values, "
                                  f"{n} points of {comps} components need {want}")
        elif a.get("format") == "ascii":
            if len(text.split()) != want:
                raise RunDirError(f"{path}: array {name}: {len(text.split())} values, {n} points of {comps} components need {want}")
        else:
            raise RunDirError(f"{path}: array {name}: format {a.get('format')!r}: froth writes binary or ascii")
    if piece.get("NumberOfCells") != n_text:
        # One vertex cell a point; without the attribute VTK's reader and meshio refuse the file.
        raise RunDirError(f"{path}: NumberOfCells {piece.get('NumberOfCells')!r}: froth writes one vertex cell a point ({n})")
    return n


def read_pvd(path: Path) -> list[tuple[float, str]]:
    """The (time, file) entries of a ParaView collection."""
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise RunDirError(f"{path}: missing (the run wrote VTU frames)") from None
    except OSError as e:
        raise RunDirError(f"{path}: cannot be read ({e.strerror or e})") from None
    except ET.ParseError as e:
        raise RunDirError(f"{path}: not a ParaView collection ({e})") from None
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise RunDirError(f"{path}: not a ParaView collection (VTKFile type=\"Collection\")")
    out = []
    for e in root.iter("DataSet"):
        try:
            t = float(e.get("timestep", ""))
        except ValueError:
            raise RunDirError(f"{path}: DataSet {e.get('file')!r}: timestep {e.get('timestep')!r} is not a number") from None
        out.append((t, e.get("file", "")))
    return out


# ---------------------------------------------------------------------------------------------
# The checks


def check_scene(run: RunDir) -> list[str]:
    from froth import _froth

    path = run.path / "scene.toml"
    if not path.exists():
        return [f"{path}: missing (`froth run` writes the resolved scene there)"]
    if not path.is_file():
        return [f"{path}: a directory, not the run's scene file"]
    try:
        _froth.load_scene(engine_text(path, "the run's scene"))
    except RunDirError as e:
        return [str(e)]
    except _froth.SceneError as e:
        lines = [l.strip() for l in str(e).splitlines() if l.strip()]
        return [f"{path}: does not load: {'; '.join(lines)[:400]}"]
    if run.table() is None:
        return [run._cache["table"][1]]
    return []


def check_frame_files(run: RunDir) -> list[str]:
    problems = []
    for kind in ("liquid", "bubbles"):
        for k in run.frames(kind, "ply"):
            cols, err = run.ply(kind, k)
            if err:
                problems.append(err)
        for k in run.frames(kind, "vtu"):
            n, err = run.vtu(kind, k)
            if err:
                problems.append(err)
                continue
            cols, _ = run.ply(kind, k) if (run.path / f"{kind}_{k:05d}.ply").exists() else (None, None)
            if cols is not None and len(cols["x"]) != n:
                problems.append(f"{run.path / f'{kind}_{k:05d}.vtu'}: {n} points, {kind}_{k:05d}.ply has {len(cols['x'])}")
    return problems


def _missing(numbers: list[int], upto: int) -> list[int]:
    have = set(numbers)
    return [k for k in range(upto) if k not in have]


def _names(kind: str, ext: str, ks: list[int], most: int = 5) -> str:
    s = ", ".join(f"{kind}_{k:05d}.{ext}" for k in ks[:most])
    return s + (f" and {len(ks) - most} more" if len(ks) > most else "")


def check_numbering(run: RunDir) -> list[str]:
    problems = []
    kinds = ["liquid"] + (["bubbles"] if run.has_bubbles() else [])
    sets = {(kind, ext): run.frames(kind, ext) for kind in ("liquid", "bubbles") for ext in ("ply", "vtu")}
    expected = [(kind, ext) for kind in kinds for ext in run.formats()]
    top = max((max(v) + 1 for v in sets.values() if v), default=0)
    if not any(sets[e] for e in expected):
        return [f"{run.path}: no frames ({', '.join(f'{k}_NNNNN.{e}' for k, e in expected)})"]
    for kind, ext in expected:
        gone = _missing(sets[(kind, ext)], top)
        if gone:
            problems.append(f"{run.path}: frame{'s' if len(gone) > 1 else ''} missing: {_names(kind, ext, gone)} "
                            f"(the run has frames 0 to {top - 1})")
    for (kind, ext), ks in sets.items():
        if ks and (kind, ext) not in expected:
            why = "the scene has no bubbles" if kind == "bubbles" and not run.has_bubbles() else f"the scene writes {', '.join(run.formats())}"
            problems.append(f"{run.path}: {_names(kind, ext, ks)}: not frames of this run ({why})")
    return problems


def check_pvd(run: RunDir) -> list[str]:
    problems = []
    for kind in ("liquid", "bubbles"):
        present = run.frames(kind, "vtu")
        if not present and not (run.path / f"{kind}.pvd").exists():
            continue
        path = run.path / f"{kind}.pvd"
        entries, err = run.pvd(kind)
        if err:
            problems.append(err)
            continue
        listed = [f for _, f in entries]
        want = [f"{kind}_{k:05d}.vtu" for k in present]
        for f in listed:
            if not (run.path / f).is_file():
                problems.append(f"{path}: lists {f}, which is not there")
        unlisted = [f for f in want if f not in listed]
        if unlisted:
            problems.append(f"{path}: does not list {', '.join(unlisted[:5])}{' ...' if len(unlisted) > 5 else ''}")
        if len(set(listed)) != len(listed) or [f for f in listed if f in want] != [f for f in want if f in listed]:
            problems.append(f"{path}: its entries are not the frames in order, each once")
        times = [t for t, _ in entries]
        if any(not math.isfinite(t) for t in times) or any(b <= a for a, b in zip(times, times[1:])):
            problems.append(f"{path}: its times do not increase")
    return problems


def _pvd_times(run: RunDir) -> dict[int, float]:
    entries, _ = run.pvd("liquid") if (run.path / "liquid.pvd").exists() else (None, None)
    out = {}
    for t, f in entries or []:
        m = re.fullmatch(r"liquid_(\d+)\.vtu", f)
        if m:
            out[int(m.group(1))] = t
    return out


def check_stats(run: RunDir) -> list[str]:
    from froth.run import STATS_COLUMNS

    path = run.path / "stats.csv"
    st, err = run.stats()
    if err:
        return [err]
    problems = []
    missing = [c for c in STATS_COLUMNS if c not in st]
    extra = [c for c in st if c not in STATS_COLUMNS]
    if missing:
        problems.append(f"{path}: no column{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
    if extra:
        problems.append(f"{path}: column{'s' if len(extra) > 1 else ''} froth does not write: {', '.join(extra)}")
    if not missing and not extra and list(st) != STATS_COLUMNS:
        problems.append(f"{path}: its columns are not in the documented order")
    rows = [int(k) for k in st["frame"]]
    if rows != list(range(len(rows))):
        bad = next(i for i, k in enumerate(rows) if k != i)
        problems.append(f"{path}: row {bad + 1} is frame {rows[bad]}; the rows must be frames 0, 1, 2, ... in order")
    liquid = set(run.frames("liquid", "ply")) | set(run.frames("liquid", "vtu"))
    no_frame = [k for k in rows if k not in liquid]
    no_row = sorted(k for k in liquid if k not in set(rows))
    if no_frame:
        problems.append(f"{path}: rows for frame{'s' if len(no_frame) > 1 else ''} {', '.join(map(str, no_frame[:5]))}, "
                        f"which {'are' if len(no_frame) > 1 else 'is'} not there")
    if no_row:
        problems.append(f"{path}: no row for frame{'s' if len(no_row) > 1 else ''} {', '.join(map(str, no_row[:5]))}")
    t = st["time"]
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            problems.append(f"{path}: row {i + 1} (frame {rows[i]}): time {t[i]:.9g} s does not increase from {t[i - 1]:.9g} s")
            break
    pvd = _pvd_times(run)
    for i, k in enumerate(rows):
        line = f"{path}: row {i + 1} (frame {k})"
        if k in pvd:
            # stats.csv prints 9 significant digits, the pvd 9 decimals.
            tol = 5e-10 + 5e-9 * abs(t[i]) + 1e-15
            if abs(t[i] - pvd[k]) > tol:
                problems.append(f"{line}: time {t[i]:.9g} s, liquid.pvd has {pvd[k]:.9f} s")
        if "n_liquid" in st:
            cols = _points(run, "liquid", k)
            if cols is not None and st["n_liquid"][i] != cols[0]:
                problems.append(f"{line}: n_liquid {st['n_liquid'][i]:g}, {cols[1]} has {cols[0]} particles")
        if run.has_bubbles() and "n_bubbles_wet" in st and "n_bubbles_dry" in st:
            cols = _points(run, "bubbles", k)
            total = st["n_bubbles_wet"][i] + st["n_bubbles_dry"][i]
            if cols is not None and total != cols[0]:
                problems.append(f"{line}: n_bubbles_wet + n_bubbles_dry = {total:g}, {cols[1]} has {cols[0]} bubbles")
            ply, _ = run.ply("bubbles", k) if (run.path / f"bubbles_{k:05d}.ply").is_file() else (None, None)
            if ply is not None and st["n_bubbles_dry"][i] != int(ply["dry"].sum()):
                problems.append(f"{line}: n_bubbles_dry {st['n_bubbles_dry'][i]:g}, bubbles_{k:05d}.ply has {int(ply['dry'].sum())} dry")
        if "gas_total" in st and "gas_expected" in st:
            a, b = st["gas_total"][i], st["gas_expected"][i]
            if not (math.isfinite(a) and math.isfinite(b) and abs(a - b) <= GAS_TOLERANCE * max(abs(a), abs(b))):
                problems.append(f"{line}: gas_total {a:.12e} m^3 and gas_expected {b:.12e} m^3 differ by more than "
                                f"{GAS_TOLERANCE:g} of the gas")
    return problems


def _points(run: RunDir, kind: str, k: int) -> tuple[int, str] | None:
    """A frame's point count and the file it comes from (its PLY, else its VTU), if it reads."""
    if (run.path / f"{kind}_{k:05d}.ply").is_file():
        cols, _ = run.ply(kind, k)
        return (len(cols["x"]), f"{kind}_{k:05d}.ply") if cols is not None else None
    if (run.path / f"{kind}_{k:05d}.vtu").is_file():
        n, _ = run.vtu(kind, k)
        return (n, f"{kind}_{k:05d}.vtu") if n is not None else None
    return None


def check_surfaces(run: RunDir) -> list[str]:
    from froth.surface import read_mesh_ply

    problems = []
    liquid = set(run.frames("liquid", "ply"))
    for p in sorted(run.path.glob("surface_*.ply")):
        m = SURFACE_RE.fullmatch(p.name)
        if not m:
            continue
        if int(m.group(1)) not in liquid:
            problems.append(f"{p}: no liquid frame {p.name[8:13]}: a surface of another run (`froth surface --force` remakes them)")
            continue
        try:
            read_mesh_ply(p)
        except RunDirError as e:
            problems.append(str(e))
    return problems


def _engine_scene(run: RunDir):
    """The run's scene loaded by the engine, or None (check_scene says why)."""
    from froth import _froth

    def load():
        try:
            return _froth.load_scene(engine_text(run.path / "scene.toml", "the run's scene"))
        except _froth.SceneError as e:
            raise RunDirError(str(e)) from None

    return run._once("engine_scene", load)[0] if (run.path / "scene.toml").is_file() else None


def check_solids(run: RunDir) -> list[str]:
    import numpy as np

    from froth.frames import SOLID_RE
    from froth.solids import SEGMENTS, pvd_entries, run_solids
    from froth.surface import read_mesh_ply, read_mesh_vtu

    table = run.table()
    if table is None:
        return []
    solids = run_solids(table)
    st, _ = run.stats()
    times = dict(zip((int(k) for k in st["frame"]), st["time"])) if st is not None else {}
    scene = _engine_scene(run)
    posed: dict[float, list] = {}

    def engine_mesh(s, k):
        if scene is None or k not in times:
            return None
        t = float(times[k])
        if t not in posed:
            posed[t] = scene.solid_meshes(t, SEGMENTS)
        return posed[t][s.index][2]

    problems, expected = [], set()
    for ext in run.formats():
        frames = run.frames("liquid", ext)
        for s in solids:
            ks = frames if s.moving else frames[:1]
            missing = []
            for k in ks:
                p = s.path(run.path, k, ext)
                expected.add(p.name)
                if not p.is_file():
                    missing.append(p.name)
                    continue
                try:
                    v = read_mesh_vtu(p)[0] if ext == "vtu" else read_mesh_ply(p, kind="solid")[0]
                except RunDirError as e:
                    problems.append(str(e))
                    continue
                want = engine_mesh(s, k)
                if want is None:
                    continue
                off = float(np.abs(v - want).max()) if v.shape == want.shape else math.inf
                if not off <= 1e-6 + 1e-6 * float(np.abs(want).max(initial=0.0)):
                    what = f"{len(v)} vertices, the engine's has {len(want)}" if off == math.inf else f"off by {off:.3g} m"
                    problems.append(f"{p}: not the mesh of solid '{s.name}' at frame {k}'s time {float(times[k]):.9g} s ({what})")
            if missing:
                more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
                problems.append(f"{run.path}: missing the mesh of solid '{s.name}': {', '.join(missing[:5])}{more}"
                                + (" (a moving solid has one per frame)" if s.moving else ""))
            if ext == "vtu" and frames:
                pvd = s.pvd(run.path)
                expected.add(pvd.name)
                try:
                    entries = read_pvd(pvd)
                except RunDirError as e:
                    problems.append(str(e))
                    continue
                liquid = _pvd_times(run)
                want = pvd_entries(s, [liquid.get(k, math.nan) for k in range(len(frames))])
                if [f for _, f in entries] != [f for _, f in want]:
                    problems.append(f"{pvd}: does not list {s.path(run.path, 0, 'vtu').name if not s.moving else s.stem + '_NNNNN.vtu'} "
                                    f"once for each of the {len(frames)} frames, in order")
                elif any(not abs(a - b) <= 5e-10 for (a, _), (b, _) in zip(entries, want) if math.isfinite(b)):
                    problems.append(f"{pvd}: its times are not liquid.pvd's")
    names = ", ".join(f"'{s.name}'" for s in solids) or "none"
    for p in sorted(run.path.glob("solid_*")):
        if SOLID_RE.fullmatch(p.name) and p.name not in expected:
            problems.append(f"{p}: not a mesh of this run's solids (the scene's solids: {names}; formats {', '.join(run.formats())})")
    return problems


def check_stage(run: RunDir) -> list[str]:
    from froth.frames import STAGE_NAME

    path = run.path / STAGE_NAME
    out = (run.table() or {}).get("output", {})
    wanted = isinstance(out, dict) and "usd" in (out.get("formats") or [])
    st, _ = run.stats()
    if not path.exists():
        sim = (run.table() or {}).get("simulation", {})
        try:
            planned = int(math.floor(float(sim["end_time"]) * float(sim["fps"]) + 1e-9)) + 1
        except (KeyError, TypeError, ValueError):
            return []
        if wanted and st is not None and len(st["frame"]) >= planned:
            return [f"{path}: missing (the scene's output.formats has \"usd\"; `froth export {run.path}` makes it)"]
        return []
    try:
        from pxr import Usd, UsdGeom
    except ImportError:
        return [f"{path}: cannot be checked here: usd-core (pxr) is not installed"]
    stage = Usd.Stage.Open(str(path)) if path.is_file() else None
    if stage is None:
        return [f"{path}: does not open as a USD stage (`froth export {run.path}` writes it again)"]
    problems = []
    sim = (run.table() or {}).get("simulation", {})
    fps = sim.get("fps") if isinstance(sim, dict) else None
    if isinstance(fps, (int, float)) and stage.GetTimeCodesPerSecond() != fps:
        problems.append(f"{path}: {stage.GetTimeCodesPerSecond():g} time codes per second, the scene's fps is {fps:g}")
    if UsdGeom.GetStageMetersPerUnit(stage) != 1.0 or UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.z:
        problems.append(f"{path}: not metres and Z up as froth writes")
    end = stage.GetEndTimeCode()
    rows = [int(k) for k in st["frame"]] if st is not None else []
    if rows and (stage.GetStartTimeCode() < 0 or end > rows[-1] or end != int(end)):
        problems.append(f"{path}: frames {stage.GetStartTimeCode():g} to {end:g}, the run has 0 to {rows[-1]}: a stage of another run")
    elif rows:
        i = rows.index(int(end))
        for prim, cols in (("Liquid", ("n_liquid",)), ("Bubbles", ("n_bubbles_wet", "n_bubbles_dry"))):
            pts = UsdGeom.Points(stage.GetPrimAtPath(f"/Froth/{prim}"))
            if not pts or not all(c in st for c in cols):
                continue
            n, want = len(pts.GetPointsAttr().Get(end) or []), int(sum(st[c][i] for c in cols))
            if n != want:
                problems.append(f"{path}: /Froth/{prim} has {n} points at frame {int(end)}, stats.csv {want}: "
                                f"not this run's (`froth export {run.path}` writes it again)")
    return problems


def check_partials(run: RunDir) -> list[str]:
    """Temporary files where froth writes: the run directory and its render*/, plots/ and
    checkpoints/ folders (not folders of the user's)."""
    out = []
    places = [run.path] + sorted(d for d in run.path.iterdir() if d.is_dir() and not d.is_symlink() and
                                 (d.name in ("render", "plots", "checkpoints") or d.name.startswith("render-")))
    for place in places:
        walk = os.walk(place) if place != run.path else [(str(place), [], [p.name for p in place.iterdir()])]
        for root, dirs, files in walk:
            dirs.sort()
            for f in sorted(files):
                if PARTIAL_RE.fullmatch(f) and (Path(root) / f).is_file():
                    out.append(f"{Path(root) / f}: the temporary file of an unfinished write (a run or command stopped while writing it)")
    return out


def check_checkpoints(run: RunDir) -> list[str]:
    """Every checkpoint reads back whole (checksum, state), belongs to this engine and to the
    run's scene, and agrees with the frame and the stats row it was written after: step count,
    particle and bubble counts, the frame times."""
    from froth import _froth

    folder = run.path / "checkpoints"
    files = sorted(folder.glob("frame_*.ckpt")) if folder.is_dir() else []
    if not files:
        return [f"{folder}: no checkpoint: `froth run --resume` cannot continue this run"]
    try:
        engine_text(folder, "the checkpoint folder")
    except RunDirError as e:
        return [str(e)]
    problems = []
    scene = None
    try:
        scene = _froth.load_scene(str(run.path / "scene.toml")).to_toml()
    except (_froth.SceneError, OSError):
        pass  # check_scene reports it
    st, _ = run.stats()
    liquid = set(run.frames("liquid", "ply")) | set(run.frames("liquid", "vtu"))
    pvd = _pvd_times(run)
    for p in files:
        try:
            h = _froth.checkpoint_header(str(p))
        except _froth.CheckpointError as e:
            problems.append(str(e))
            continue
        k = int(h["frame"])
        if p.name != f"frame_{k:05d}.ckpt":
            problems.append(f"{p}: it holds frame {k}, its name says another")
        if h["engine"] != _froth.engine_id():
            problems.append(f"{p}: written by {h['engine']}, this is {_froth.engine_id()}: only that version can resume it")
        if scene is not None and h["scene"] != scene:
            problems.append(f"{p}: its scene differs from {run.path / 'scene.toml'}: the scene changed after it was written")
        if k not in liquid:
            problems.append(f"{p}: written after frame {k}, which is not there")
        times = h["frame_times"]
        if len(times) != k + 1 or times[-1] != h["time"]:
            problems.append(f"{p}: it lists {len(times)} frame times for frames 0..{k}")
        for f, t in enumerate(times):
            if f in pvd and abs(pvd[f] - t) > 5e-10 + 1e-15:
                problems.append(f"{p}: frame {f} at {t:.9f} s, liquid.pvd has {pvd[f]:.9f} s")
                break
        if st is not None and "frame" in st:
            rows = [int(x) for x in st["frame"]]
            if k not in rows:
                problems.append(f"{p}: stats.csv has no row for its frame {k}")
                continue
            i = rows.index(k)
            for col, key in (("steps", "steps"), ("n_liquid", "n_liquid")):
                if col in st and st[col][i] != h[key]:
                    problems.append(f"{p}: {key} {h[key]}, stats.csv row {i + 1} has {st[col][i]:g}")
            if "n_bubbles_wet" in st and "n_bubbles_dry" in st:
                n = st["n_bubbles_wet"][i] + st["n_bubbles_dry"][i]
                if n != h["n_bubbles"]:
                    problems.append(f"{p}: {h['n_bubbles']} bubbles, stats.csv row {i + 1} has {n:g}")
    return problems


CHECKS: list[Callable[[RunDir], list[str]]] = [
    check_scene,
    check_frame_files,
    check_numbering,
    check_pvd,
    check_stats,
    check_surfaces,
    check_solids,
    check_stage,
    check_partials,
    check_checkpoints,
]


def verify(run_dir: str | os.PathLike) -> list[str]:
    """Every problem of a run directory, one line each naming its file; empty when it is whole."""
    path = Path(run_dir)
    if not path.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    names = {p.name for p in path.iterdir()}
    if not ({"scene.toml", "stats.csv", "liquid.pvd"} & names or any(FRAME_RE.fullmatch(n) for n in names)):
        return [f"{run_dir}: not a froth run directory (no scene.toml, stats.csv or frames)"]
    run = RunDir(path)
    return [p for check in CHECKS for p in check(run)]
