"""Liquid surfaces by splashsurf (`froth surface`): the mesh of a block of particles is a
closed box of the block's volume; a run gets one mesh per frame, skipped when it is newer than its frame."""

import os
from pathlib import Path
import numpy as np

from conftest import froth_cmd
from froth.surface import read_mesh_ply, reconstruct


def mesh_volume(v, t):
    """Enclosed volume by the divergence theorem (signed tetrahedra from the origin)."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_block_surface_is_closed_and_has_the_block_volume():
    r = 0.005
    g = np.arange(10) * 2 * r + r  # 10 particles per axis fill [0, 0.1]^3
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    v, t, n = reconstruct(x, r)
    assert len(t) > 1000
    lo, hi = v.min(0), v.max(0)
    assert np.all(np.abs(lo - 0.0) < 0.5 * r) and np.all(np.abs(hi - 0.1) < 0.5 * r), (lo, hi)
    vol = mesh_volume(v, t)
    # Smoothing rounds the edges: a little less than the 1e-3 m^3 of the block.
    assert 0.93e-3 < abs(vol) < 1.01e-3, vol
    # Closed: every edge is shared by exactly two triangles.
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert np.all(counts == 2)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)


def test_surface_command_writes_a_mesh_per_frame_and_skips_done_ones(tmp_path, write_scene):
    scene = write_scene(
        """
[simulation]
end_time = 0.1
fps = 20
[liquid]
particle_radius = "5 mm"
[[solid]]
shape = "container"
min = [0, 0, 0]
max = [0.1, 0.1, 0.2]
[[fluid]]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
"""
    )
    out = tmp_path / "run"
    rc, _, err = froth_cmd("run", scene, "--out", out, "--quiet")
    assert rc == 0, err
    rc, stdout, err = froth_cmd("surface", out, "--quiet")
    assert rc == 0 and "3 surface meshes" in stdout, (stdout, err)
    assert sorted(p.name for p in out.glob("surface_*.ply")) == ["surface_00000.ply", "surface_00001.ply", "surface_00002.ply"]
    # The written mesh is the reconstruction of that frame's particles: the 0.1 m block.
    v, t = read_mesh_ply(out / "surface_00002.ply")
    assert len(t) > 1000 and abs(v[:, 0].max() - 0.1) < 0.01 and abs(v[:, 2].max() - 0.1) < 0.01
    rc, stdout, _ = froth_cmd("surface", out, "--quiet")
    assert rc == 0 and "0 surface meshes" in stdout
    rc, stdout, _ = froth_cmd("surface", out, "--quiet", "--force", "--frames", "1:2")
    assert rc == 0 and "2 surface meshes" in stdout
    # A frame written again after its mesh (here its time pushed on) makes that mesh stale:
    # it is made again, and only it. Regression: any existing mesh was kept.
    frame = out / "liquid_00001.ply"
    st = frame.stat()
    os.utime(frame, (st.st_atime, st.st_mtime + 100))
    rc, stdout, _ = froth_cmd("surface", out, "--quiet")
    assert rc == 0 and "1 surface meshes" in stdout, stdout
    rc, _, err = froth_cmd("surface", tmp_path / "nope", "--quiet")
    assert rc == 2 and "no such run directory" in err and "Traceback" not in err
    rc, _, err = froth_cmd("surface", out, "--frames", "x:y")
    assert rc == 2 and "--frames 'x:y'" in err


def test_frame_lists_ranges_steps_and_bad_specs():
    import pytest

    from froth.frames import RunDirError
    from froth.surface import parse_frames

    frames = list(range(0, 91))
    assert parse_frames("15:90:15", frames) == [15, 30, 45, 60, 75, 90]
    assert parse_frames("15,30,60,90", frames) == [15, 30, 60, 90]
    assert parse_frames(":3,88:", frames) == [0, 1, 2, 3, 88, 89, 90]
    assert parse_frames("7", frames) == [7] and parse_frames("200", frames) == []
    for bad in ("x", "1:2:0", "1:2:3:4", "1,,2"):
        with pytest.raises(RunDirError, match="--frames"):
            parse_frames(bad, frames)


def test_normals_that_come_out_nan_are_repaired_from_the_faces():
    """Regression: splashsurf gave three vertices of the ale preview's frame 15 NaN normals, and
    `froth render` refused the mesh (`froth surface` had written it as it came)."""
    from froth.surface import repair_normals

    # A tetrahedron, outward triangles; vertex 0's normal NaN, vertex 1's zero.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    t = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    n = np.array([[np.nan] * 3, [0, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    r = repair_normals(v, t, n)
    assert np.allclose(np.linalg.norm(r, axis=1), 1.0)
    # Vertex 0 is the corner at the origin: its faces face -x, -y, -z, equal areas.
    assert np.allclose(r[0], -np.ones(3) / np.sqrt(3))
    # Vertex 1: faces -z and -y (area 1/2 each) and the slanted one (area sqrt(3)/2 along
    # (1, 1, 1)/sqrt(3)): (0, 0, -1/2) + (0, -1/2, 0) + (1/2, 1/2, 1/2) = (1/2, 0, 0).
    assert np.allclose(r[1], [1.0, 0.0, 0.0])
    assert np.allclose(r[2:], n[2:])


def test_ale_preview_surfaces_to_frame_15_all_read_back(tmp_path):
    """The frame whose splashsurf normals came out NaN: every surface of the run reads back."""
    from froth.surface import read_mesh_ply

    run = tmp_path / "ale"
    rc, _, err = froth_cmd("run", "ale", "--preview", "--until", "0.5", "--out", run, "--quiet")
    assert rc == 0, err
    rc, _, err = froth_cmd("surface", run, "--frames", "15", "--quiet")
    assert rc == 0, err
    v, t, n = read_mesh_ply(run / "surface_00015.ply", normals=True)
    assert len(t) > 1000 and np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)


def _repeated_faces(t: np.ndarray) -> int:
    _, count = np.unique(np.sort(t, axis=1), axis=0, return_counts=True)
    return int((count > 1).sum())


def test_no_surface_holds_two_faces_on_the_same_vertices():
    """124 particles of the ale preview's frame 52 (physical preset, around (-22, -3, 63) mm),
    where splashsurf's marching cubes and clean-up left a zero-volume pillow: two triangles on
    one vertex triple, facing opposite ways. Blender dropped the pair on import. The surface
    must hold no such pair and stay closed (every edge in exactly two faces)."""
    x = np.load(Path(__file__).parent / "data" / "pillow_particles.npy").astype(np.float64)
    v, t, n = reconstruct(x, 0.003)
    assert len(t) > 3000
    assert _repeated_faces(t) == 0
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, valence = np.unique(edges, axis=0, return_counts=True)
    assert (valence == 2).all()
    assert len(v) == len(n) and np.unique(t).size == len(v)  # no vertex left without a face


def test_duplicate_faces_removed_by_orientation():
    from froth.surface import remove_duplicate_faces

    v = np.eye(4, 3)
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    # A pillow (0 1 2 against 1 0 2), a face twice one way (1 2 3 and 2 3 1) and one alone.
    t = np.array([[0, 1, 2], [1, 0, 2], [1, 2, 3], [2, 3, 1], [0, 2, 3]])
    v2, t2, n2 = remove_duplicate_faces(v, t, n)
    assert sorted(map(tuple, np.sort(t2, axis=1))) == [(0, 2, 3), (1, 2, 3)]
    assert len(v2) == 4 and len(n2) == 4
