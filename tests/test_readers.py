"""Every frame file a run writes, empty ones included, reads in the tools a pipeline uses:
meshio, VTK (through pyvista), plyfile, trimesh and Blender, with the counts froth wrote.

The run is the ale preview's first 0.4 s: its first liquid frame is empty (the stream has not
left the spout) and so are its first bubble frames (no bubble released yet), which meshio and
VTK refused before the VTU writer named their zero cells."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest


meshio = pytest.importorskip("meshio")
plyfile = pytest.importorskip("plyfile")
trimesh = pytest.importorskip("trimesh")
pv = pytest.importorskip("pyvista")


def _is_mesh(name: str) -> bool:
    """A triangle mesh (a surface, the glass), not a point frame."""
    return name.startswith(("surface", "solid"))


def _counts(run: Path) -> dict[str, int]:
    """Points (or, for a mesh, faces) of each file, from its own PLY header."""
    out = {}
    for p in sorted(run.glob("*.ply")):
        header = p.read_bytes().split(b"end_header\n")[0].decode()
        sizes = {l.split()[1]: int(l.split()[2]) for l in header.splitlines() if l.startswith("element ")}
        out[p.name] = sizes.get("face", sizes["vertex"]) if _is_mesh(p.name) else sizes["vertex"]
    return out


def test_the_run_has_empty_frames_of_both_kinds(early_ale):
    counts = _counts(early_ale)
    assert counts["solid_mug.ply"] == 1024  # the glass, once: it does not move
    assert counts["liquid_00000.ply"] == 0 and counts["bubbles_00000.ply"] == 0
    assert counts["surface_00000.ply"] == 0
    assert counts["liquid_00012.ply"] > 300 and counts["bubbles_00012.ply"] > 100
    assert counts["surface_00012.ply"] > 2000


def test_vtu_frames_read_in_meshio_and_vtk(early_ale):
    vtus = sorted(early_ale.glob("*.vtu"))
    assert len(vtus) == 27  # 13 frames of the liquid and the bubbles, and the glass
    glass = pv.read(early_ale / "solid_mug.vtu")
    assert (glass.n_points, glass.n_cells) == (1280, 1024) and set(glass.celltypes) == {5}  # triangles
    assert len(meshio.read(early_ale / "solid_mug.vtu").cells_dict["triangle"]) == 1024
    ply = _counts(early_ale)
    for p in vtus:
        if p.name.startswith("solid"):
            continue
        n = ply[p.with_suffix(".ply").name]
        if n:
            m = meshio.read(p)
            assert len(m.points) == n, p.name
            assert sum(len(c.data) for c in m.cells) == n, p.name  # one vertex cell a point
        else:
            # meshio 5.3.5 reads no VTU without cells, not even its own or ParaView's
            # (github.com/nschloe/meshio issues 1412 and 1022): its cell blocks index the first
            # cell type. When it does, this fails and the frame must read as zero points.
            with pytest.raises(IndexError):
                meshio.read(p)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # pyvista turns VTK's reader errors into warnings
            g = pv.read(p)
        assert (g.n_points, g.n_cells) == (n, n), p.name
        if n:
            assert np.allclose(g.points, m.points)
            assert "radius" in g.point_data or "density" in g.point_data


def test_pvd_collections_read_in_vtk(early_ale):
    for kind in ("liquid", "bubbles"):
        reader = pv.get_reader(early_ale / f"{kind}.pvd")
        assert len(reader.time_values) == 13
        reader.set_active_time_point(12)
        assert reader.read()[0].n_points == _counts(early_ale)[f"{kind}_00012.ply"]
    # The glass at every frame's time, though written once.
    reader = pv.get_reader(early_ale / "solid_mug.pvd")
    assert len(reader.time_values) == 13
    reader.set_active_time_point(12)
    assert reader.read()[0].n_cells == 1024


def test_ply_frames_read_in_plyfile_meshio_and_trimesh(early_ale):
    counts = _counts(early_ale)
    for p in sorted(early_ale.glob("*.ply")):
        n = counts[p.name]
        d = plyfile.PlyData.read(p)
        if _is_mesh(p.name):
            assert len(d["face"]) == n, p.name
            mesh = trimesh.load(p, process=False)
            # trimesh gives an empty scene for a file without vertices.
            assert len(mesh.faces if n else mesh.geometry) == n, p.name
            if n:
                assert len(meshio.read(p).cells_dict["triangle"]) == n, p.name
        else:
            assert len(d["vertex"]) == n, p.name
            assert d.comments[0] == f"froth {p.name.split('_')[0]} frame, SI units", p.name
            assert len(meshio.read(p).points) == n, p.name
            cloud = trimesh.load(p, process=False)
            assert len(cloud.vertices if n else cloud.geometry) == n, p.name


BLENDER_IMPORT = """
import json, sys
import bpy
out = {}
for path in sys.argv[1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        bpy.ops.wm.ply_import(filepath=path, import_attributes=True)
    except RuntimeError as e:
        out[path.rsplit("/", 1)[-1]] = str(e).strip()
        continue
    objs = [o for o in bpy.data.objects if o.type == "MESH"]
    me = objs[0].data if objs else None
    out[path.rsplit("/", 1)[-1]] = [len(me.vertices), len(me.polygons)] if me else [0, 0]
print("COUNTS" + json.dumps(out))
"""


def test_ply_frames_read_in_blender_with_every_face(early_ale):
    """Blender keeps what froth wrote: every point of a frame, every face of a surface (it
    dropped a surface's pillow pair, two faces on one vertex triple, before they were removed)."""
    pytest.importorskip("bpy")
    names = ["liquid_00000.ply", "bubbles_00000.ply", "liquid_00012.ply", "bubbles_00012.ply",
             "surface_00006.ply", "surface_00012.ply", "solid_mug.ply"]
    p = subprocess.run([sys.executable, "-c", BLENDER_IMPORT, *[str(early_ale / n) for n in names]],
                       capture_output=True, text=True, timeout=300)
    line = [l for l in p.stdout.splitlines() if l.startswith("COUNTS")]
    assert p.returncode == 0 and line, p.stderr[-2000:]
    got = json.loads(line[0][6:])
    counts = _counts(early_ale)
    for n in names:
        if counts[n] == 0:
            # Blender's PLY importer refuses a file without vertices, by its own check (a USD
            # stage, `froth export --usd`, carries the empty frames into Blender).
            assert got[n] == "Error: PLY Importer: failed importing, no vertices", (n, got[n])
        elif _is_mesh(n):
            assert got[n][1] == counts[n], (n, got[n])
        else:
            assert got[n][0] == counts[n], (n, got[n])
