"""``froth surface RUN_DIR``: the liquid's surface, reconstructed per frame with splashsurf.

For each liquid frame ``liquid_NNNNN.ply`` of a run this writes ``surface_NNNNN.ply``, a
triangle mesh of the liquid's free surface with vertex normals, by splashsurf's
reconstruction pipeline (pysplashsurf): an SPH colour field of the particles, marching cubes,
then weighted Laplacian smoothing of the mesh and of its normals (splashsurf's normals are
written). Resolution follows the
particles: the kernel's smoothing length is 2 particle radii and the marching-cubes cell half
a radius (pysplashsurf takes both as multiples of the particle radius), the iso-value 0.6.
Frames already reconstructed, since their liquid frame was written, are skipped unless
``force``; each file is written to a temporary name and renamed, so an interrupted run leaves
no half mesh.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, _read_bytes, frame_numbers, particle_radius, positions, read_ply, up_to_date, write_atomic

SMOOTHING_LENGTH = 2.0  # particle radii
CUBE_SIZE = 0.5  # particle radii
ISO_VALUE = 0.6
MESH_SMOOTHING_ITERS = 15
NORMALS_SMOOTHING_ITERS = 10




def reconstruct(x: np.ndarray, particle_radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface mesh of particles `x` (n, 3) of radius `particle_radius` [m]: vertices (m, 3),
    triangles (k, 3) and unit vertex normals (m, 3). No particles, no triangles."""
    import pysplashsurf

    x = np.ascontiguousarray(x, dtype=np.float64)
    if len(x) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3))
    mesh_with_data, _ = pysplashsurf.reconstruction_pipeline(
        x,
        particle_radius=particle_radius,
        rest_density=1000.0,
        smoothing_length=SMOOTHING_LENGTH,
        cube_size=CUBE_SIZE,
        iso_surface_threshold=ISO_VALUE,
        mesh_cleanup=True,
        mesh_smoothing_weights=True,
        mesh_smoothing_iters=MESH_SMOOTHING_ITERS,
        normals_smoothing_iters=NORMALS_SMOOTHING_ITERS,
        compute_normals=True,
    )
    mesh = mesh_with_data.mesh
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    n = np.asarray(mesh_with_data.point_attributes["normals"], dtype=np.float64)
    v, t, n = remove_duplicate_faces(v, t, n)
    return v, t, repair_normals(v, t, n)


def remove_duplicate_faces(v: np.ndarray, t: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh without faces over the same three vertices. Marching cubes with splashsurf's
    clean-up leaves, now and then, a zero-volume pillow: two triangles on one vertex triple,
    facing opposite ways (the ale preview had one in frame 52 and two in frame 56), which
    Blender drops on import and renderers shade as a speck. Each opposite pair goes (the rest of
    the mesh stays closed: the pillow's edges belong to it alone); of faces repeated with one
    orientation, one stays. Vertices no face uses any more go too."""
    if len(t) == 0:
        return v, t, n
    key = np.sort(t, axis=1)
    _, group, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    if (count == 1).all():
        return v, t, n
    # A face's orientation: whether its vertices are an even permutation of the sorted triple.
    even = np.zeros(len(t), dtype=bool)
    for shift in range(3):
        even |= (np.roll(t, shift, axis=1) == key).all(axis=1)
    keep = np.ones(len(t), dtype=bool)
    for g in np.nonzero(count > 1)[0]:
        faces = np.nonzero(group == g)[0]
        up, down = faces[even[faces]], faces[~even[faces]]
        pairs = min(len(up), len(down))
        # Opposite faces cancel in pairs; of what is left (all one way), one stays.
        left = np.concatenate([up[pairs:], down[pairs:]])
        keep[faces] = False
        if len(left):
            keep[left[0]] = True
    t = t[keep]
    used = np.zeros(len(v), dtype=bool)
    used[t.reshape(-1)] = True
    index = np.cumsum(used) - 1
    return v[used], index[t], n[used]


def repair_normals(v: np.ndarray, t: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Unit vertex normals: splashsurf's smoothed ones where they are finite and not zero (a few
    vertices of a fold come out NaN: the ale preview's frame 15 has three), else the
    area-weighted normal of the vertex's triangles, else +z for a vertex in no triangle."""
    n = np.array(n, dtype=np.float64, copy=True)
    length = np.linalg.norm(n, axis=1)
    bad = ~(np.isfinite(length) & (length > 1e-12))
    if bad.any():
        face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])  # twice the area, outward
        acc = np.zeros_like(v)
        for k in range(3):
            np.add.at(acc, t[:, k], face)
        n[bad] = acc[bad]
        length = np.linalg.norm(n, axis=1)
        still = ~(np.isfinite(length) & (length > 1e-30))
        n[still] = (0.0, 0.0, 1.0)
        length[still] = 1.0
    return n / length[:, None]


def mesh_ply_bytes(v: np.ndarray, t: np.ndarray, n: np.ndarray | None = None, comment: str = "froth mesh") -> bytes:
    """Binary little-endian PLY of a triangle mesh, with vertex normals `n` if given; its header
    comment is `comment` and ", SI units"."""
    comment = " ".join(comment.split()).encode("ascii", "replace").decode()  # one header line, ASCII
    header = (
        f"ply\nformat binary_little_endian 1.0\ncomment {comment}, SI units\n"
        f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
        + ("property float nx\nproperty float ny\nproperty float nz\n" if n is not None else "")
        + f"element face {len(t)}\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    verts = (np.hstack([v, n]) if n is not None else np.asarray(v)).astype("<f4").tobytes()
    faces = np.zeros(len(t), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"] = 3
    faces["i"] = t
    return header + verts + faces.tobytes()


def mesh_vtu_bytes(v: np.ndarray, t: np.ndarray, n: np.ndarray | None = None) -> bytes:
    """VTK XML unstructured grid of a triangle mesh (ParaView, VTK, meshio): points (Float32, as
    the PLY meshes), one triangle cell per face (Int32 indices) and the vertex normals `n` (point
    data "Normals") if given; base64 binary with UInt64 headers, as froth's VTU frames."""
    import base64

    def array(a: np.ndarray, vtk_type: str, name: str, comps: int) -> str:
        raw = np.ascontiguousarray(a).tobytes()
        data = base64.b64encode(len(raw).to_bytes(8, "little") + raw).decode()
        return (f'<DataArray type="{vtk_type}" Name="{name}" NumberOfComponents="{comps}" format="binary">'
                f"{data}</DataArray>")

    v = np.asarray(v, dtype="<f4").reshape(-1, 3)
    t = np.asarray(t, dtype="<i4").reshape(-1, 3)
    point_data = f'<PointData Normals="Normals">{array(np.asarray(n, dtype="<f4"), "Float32", "Normals", 3)}</PointData>' if n is not None else ""
    cells = (array(t, "Int32", "connectivity", 1) + array(3 * np.arange(1, len(t) + 1, dtype="<i4"), "Int32", "offsets", 1)
             + array(np.full(len(t), 5, dtype="u1"), "UInt8", "types", 1))  # 5: VTK_TRIANGLE
    return (
        '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">'
        f'<UnstructuredGrid><Piece NumberOfPoints="{len(v)}" NumberOfCells="{len(t)}">{point_data}'
        f'<Points>{array(v, "Float32", "Points", 3)}</Points><Cells>{cells}</Cells></Piece></UnstructuredGrid></VTKFile>\n'
    ).encode()


def read_mesh_vtu(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a mesh written by `mesh_vtu_bytes`, checked: VTK XML of one
    piece whose arrays hold as many values as its counts say, triangle cells only, finite points
    and vertex indices within range. A file that is not one is RunDirError naming it."""
    import base64
    import xml.etree.ElementTree as ET

    path = Path(path)
    data = _read_bytes(path)

    def values(piece, where: str, name: str, dtype: str, count: int) -> np.ndarray:
        a = piece.find(f"./{where}/DataArray[@Name='{name}']")
        if a is None or a.get("format") != "binary":
            raise ValueError(f"no binary {where} array {name!r}")
        raw = base64.b64decode((a.text or "").strip(), validate=True)
        size = np.dtype(dtype).itemsize
        if len(raw) < 8 or int.from_bytes(raw[:8], "little") != len(raw) - 8 or len(raw) - 8 != count * size:
            raise ValueError(f"array {name}: {max(len(raw) - 8, 0) // size} values, its counts need {count}")
        return np.frombuffer(raw, dtype=dtype, offset=8)

    try:
        root = ET.fromstring(data)
        if root.tag != "VTKFile" or root.get("type") != "UnstructuredGrid" or root.get("header_type") != "UInt64":
            raise ValueError("not a VTK unstructured grid with UInt64 headers")
        pieces = root.findall("./UnstructuredGrid/Piece")
        if len(pieces) != 1:
            raise ValueError(f"{len(pieces)} pieces, froth writes one")
        nv, nf = int(pieces[0].get("NumberOfPoints", "")), int(pieces[0].get("NumberOfCells", ""))
        v = values(pieces[0], "Points", "Points", "<f4", 3 * nv).reshape(nv, 3)
        t = values(pieces[0], "Cells", "connectivity", "<i4", 3 * nf).reshape(nf, 3)
        offsets = values(pieces[0], "Cells", "offsets", "<i4", nf)
        types = values(pieces[0], "Cells", "types", "u1", nf)
        if not np.isfinite(v).all():
            raise ValueError("a point that is not finite")
        if (types != 5).any() or (offsets != 3 * np.arange(1, nf + 1)).any() or (nf and (t.min() < 0 or t.max() >= nv)):
            raise ValueError("a cell that is not a triangle of its points")
    except (ValueError, ET.ParseError) as e:  # binascii.Error is a ValueError
        raise RunDirError(f"{path}: not a mesh written by `froth run` ({e}); run the scene again") from None
    return v.astype(np.float64), t.astype(np.int64)


def read_mesh_ply(path: Path, normals: bool = False, kind: str = "surface"):
    """Vertices and triangles (and with `normals`, the vertex normals) of a mesh written by
    `mesh_ply_bytes`, with normals (a surface, a run's solid) or without (a render's solids,
    read only with `normals` False), checked: its header, its length, finite vertices and
    triangles of three vertex indices within range. `kind`: "surface" (`froth surface`'s) or
    "solid" (`froth run`'s), for the message that names a damaged file."""
    data = _read_bytes(path)
    again = "make it again with `froth surface --force`" if kind == "surface" else "run the scene again"
    try:
        end = data.index(b"end_header\n") + len(b"end_header\n")
        head = data[:end].decode("ascii").splitlines()
        if head[:2] != ["ply", "format binary_little_endian 1.0"]:
            raise ValueError("not binary little-endian PLY")
        nv = int(next(h for h in head if h.startswith("element vertex")).split()[2])
        nf = int(next(h for h in head if h.startswith("element face")).split()[2])
        props = [h.split()[1:] for h in head if h.startswith("property")]
        faces_prop = [["list", "uchar", "int", "vertex_indices"]]
        xyz = [["float", c] for c in ("x", "y", "z")]
        nrm = [["float", c] for c in ("nx", "ny", "nz")]
        # With normals (froth surface) or without (the solids' meshes of a render).
        if props == xyz + nrm + faces_prop:
            width = 6
        elif props == xyz + faces_prop and not normals:
            width = 3
        else:
            raise ValueError("not x, y, z, nx, ny, nz and vertex_indices")
        if nv < 0 or nf < 0:
            raise ValueError("a negative count")
        if len(data) - end != nv * 4 * width + nf * 13:
            raise ValueError(f"{len(data) - end} bytes of data, its header says {nv * 4 * width + nf * 13}: truncated or padded")
        verts = np.frombuffer(data, dtype="<f4", count=nv * width, offset=end).reshape(nv, width)
        faces = np.frombuffer(data, dtype=[("n", "u1"), ("i", "<i4", (3,))], count=nf, offset=end + nv * 4 * width)
        if not np.isfinite(verts).all():
            raise ValueError("a vertex that is not finite")
        if nf and ((faces["n"] != 3).any() or faces["i"].min() < 0 or faces["i"].max() >= nv):
            raise ValueError("a face that is not a triangle of its vertices")
    except (ValueError, StopIteration, IndexError, UnicodeDecodeError) as e:
        what = "a surface mesh written by `froth surface`" if kind == "surface" else "a solid's mesh written by `froth run`"
        raise RunDirError(f"{path}: not {what} ({e or 'truncated'}); {again}") from None
    if normals:
        return verts[:, :3].astype(np.float64), faces["i"].astype(np.int64), verts[:, 3:].astype(np.float64)
    return verts[:, :3].astype(np.float64), faces["i"].astype(np.int64)


def parse_frames(spec: str | None, available: list[int]) -> list[int]:
    """`A:B` (inclusive, either side may be empty), `A:B:STEP` (every STEP-th from A), a
    single frame number, or a comma-separated list of these."""
    if not spec:
        return available
    if "," in spec:
        picked = set()
        for part in spec.split(","):
            if not part.strip():
                raise RunDirError(f"--frames '{spec}': an empty item in the list")
            picked.update(parse_frames(part.strip(), available))
        return sorted(picked)
    step = 1
    try:
        parts = spec.split(":")
        if len(parts) > 3:
            raise ValueError
        if len(parts) >= 2:
            lo = int(parts[0]) if parts[0].strip() else min(available, default=0)
            hi = int(parts[1]) if parts[1].strip() else max(available, default=0)
            if len(parts) == 3:
                step = int(parts[2])
        else:
            lo = hi = int(spec)
    except ValueError:
        raise RunDirError(f"--frames '{spec}': not A:B, A:B:STEP or a frame number (e.g. 0:30, 0:90:10)") from None
    if step < 1:
        raise RunDirError(f"--frames '{spec}': the step {step} must be 1 or more")
    return [k for k in available if lo <= k <= hi and (k - lo) % step == 0]


def surfaces(run_dir: str | os.PathLike, frames: str | None = None, force: bool = False, progress: bool = True) -> list[Path]:
    """Reconstructs the surface of every liquid frame of a run (or `frames`, "A:B");
    returns the files written (skipped frames are not listed)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    available = frame_numbers(run_dir)
    if not available:
        raise RunDirError(f"{run_dir}: no liquid_NNNNN.ply frames (run the scene with ply in output.formats)")
    r = particle_radius(run_dir)
    todo = parse_frames(frames, available)
    written = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="frame", file=sys.stderr, desc="surfaces")
    for k in todo:
        out = run_dir / f"surface_{k:05d}.ply"
        src = run_dir / f"liquid_{k:05d}.ply"
        if force or not up_to_date([out], [src]):
            x = positions(read_ply(src))
            try:
                v, t, n = reconstruct(x, r)
            except RuntimeError as e:  # splashsurf's own refusal, e.g. particles too far apart to grid
                why = str(e).strip().splitlines()
                why = " ".join(w.strip() for w in why[:4] if w.strip() and "backtrace" not in w.lower())
                raise RunDirError(f"{src}: splashsurf cannot reconstruct a surface from its particles ({why[:200]})") from None
            write_atomic(out, mesh_ply_bytes(v, t, n))
            written.append(out)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return written
