"""The solids of a run directory: each solid's closed surface as a triangle mesh, posed at the
frame's time, beside the liquid and bubble frames, so that a PLY or ParaView user gets the glass
and the moving bodies too.

- a solid at rest (no `motion`, or keyframes that all give one pose) is written once:
  ``solid_NAME.ply`` (and ``solid_NAME.vtu`` with VTU frames);
- a moving solid is written per frame: ``solid_NAME_NNNNN.ply`` (``.vtu``), posed at the
  frame's time;
- with VTU frames, ``solid_NAME.pvd`` indexes a solid's VTU mesh at every frame time (a solid at
  rest: the one file at every time), as ``liquid.pvd`` does the liquid's.

NAME is the solid's name made a file name (`stem`). The meshes are the engine's
(`Scene.solid_meshes`, `SEGMENTS` facets around a glass's axis), the same surfaces the renders
draw, with area-weighted vertex normals: smooth around a glass's axis, sharp at its rim and
foot and at a box's edges (each profile edge and each box face has its own vertices). The PLY
is `froth.surface.mesh_ply_bytes`'s, the VTU `froth.surface.mesh_vtu_bytes`'s; both are written
atomically (`froth.frames.write_atomic`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from froth.frames import dir_name, write_atomic

# Facets around a glass's axis in the run directory's meshes and the USD stage.
SEGMENTS = 128


@dataclass(frozen=True)
class RunSolid:
    """A solid of a run's scene as the run directory holds it."""

    index: int  # its place in the scene's [[solid]] list (and in `Scene.solid_meshes`)
    name: str  # the scene's name for it (`solid<index>` when it has none)
    shape: str  # the scene's shape: glass, container, box or mesh
    stem: str  # its files' stem: solid_NAME
    moving: bool  # scripted motion through more than one pose: a mesh per frame

    def path(self, run_dir: Path, frame: int, ext: str) -> Path:
        """Its mesh file at `frame` (`ext` ply or vtu): the one file of a solid at rest."""
        return Path(run_dir) / (f"{self.stem}_{frame:05d}.{ext}" if self.moving else f"{self.stem}.{ext}")

    def pvd(self, run_dir: Path) -> Path:
        return Path(run_dir) / f"{self.stem}.pvd"


def _moves(motion) -> bool:
    if not isinstance(motion, dict):
        return False
    keys = motion.get("keyframes")
    if not isinstance(keys, list):
        return False
    poses = {(tuple(k.get("position", (0, 0, 0))), tuple(k.get("rotation", (0, 0, 0)))) for k in keys if isinstance(k, dict)}
    return len(poses) > 1


def run_solids(table: dict) -> list[RunSolid]:
    """The solids of a resolved scene (`scene.toml` as a table), in the scene's order. Each
    file stem is `solid_` and the name as a file name (`froth.frames.dir_name`; a final `_123`
    becomes `-123`, so that no file of a solid at rest reads as a frame of a moving one),
    made unique with `-INDEX`."""
    solids = table.get("solid") if isinstance(table, dict) else None
    out: list[RunSolid] = []
    stems: set[str] = set()
    for k, s in enumerate(solids if isinstance(solids, list) else []):
        s = s if isinstance(s, dict) else {}
        name = s.get("name") or f"solid{k}"
        safe = re.sub(r"_(\d+)$", r"-\1", dir_name(str(name))) or f"solid{k}"
        stem = f"solid_{safe}"
        if stem in stems:
            stem = f"{stem}-{k}"
        stems.add(stem)
        out.append(RunSolid(k, str(name), str(s.get("shape", "")), stem, _moves(s.get("motion"))))
    return out


def solid_normals(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Unit vertex normals of a solid's mesh: the area-weighted normals of each vertex's
    triangles (`froth.surface.repair_normals` of no given normals)."""
    from froth.surface import repair_normals

    return repair_normals(np.asarray(v, dtype=np.float64), np.asarray(t, dtype=np.int64), np.zeros((len(v), 3)))


def write_solids(run_dir: Path, scene, solids: list[RunSolid], frame: int, time: float, exts: list[str],
                 at_rest: bool) -> list[Path]:
    """Writes the solids' meshes of `frame` at `time` [s] in the formats `exts` (ply, vtu): the
    moving ones always, those at rest with `at_rest` (the first frame of a run, and a resumed
    run's first). Returns the files written."""
    from froth.surface import mesh_ply_bytes, mesh_vtu_bytes

    todo = [s for s in solids if s.moving or at_rest]
    if not todo or not exts:
        return []
    meshes = scene.solid_meshes(time, SEGMENTS)
    written = []
    for s in todo:
        _, _, v, t = meshes[s.index]
        n = solid_normals(v, t)
        for ext in exts:
            p = s.path(run_dir, frame, ext)
            if ext == "ply":
                # A mesh at rest names no time: a resumed run writes it again byte for byte.
                when = f" at {time:.9f} s" if s.moving else ""
                data = mesh_ply_bytes(v, t, n, comment=f"froth solid {s.name} ({s.shape}){when}")
            else:
                data = mesh_vtu_bytes(v, t, n)
            write_atomic(p, data)
            written.append(p)
    return written


def pvd_entries(solid: RunSolid, frame_times: list[float]) -> list[tuple[float, str]]:
    """A solid's .pvd entries for frames 0..N at `frame_times`: its VTU mesh at every time."""
    return [(t, solid.path(Path("."), k, "vtu").name) for k, t in enumerate(frame_times)]
