"""Hostile and broken scene input from the command line: each gives exit 2 and a message naming
the file, the field, the value and what is allowed, never a traceback or a hang."""

import struct

from conftest import froth_cmd
from test_scene_errors import GOOD

CUBE = """v 0 0 0
v 0.1 0 0
v 0.1 0.1 0
v 0 0.1 0
v 0 0 0.1
v 0.1 0 0.1
v 0.1 0.1 0.1
v 0 0.1 0.1
f 1 4 3 2
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
f 5 6 7 8
"""


def bad(*args, timeout=60):
    rc, out, err = froth_cmd(*args, timeout=timeout)
    text = out + err
    assert "Traceback" not in text and "panicked" not in text, text
    assert rc == 2, (rc, text)
    return text


def mesh_scene(write_scene, tmp_path, name, body):
    path = tmp_path / name
    if isinstance(body, bytes):
        path.write_bytes(body)
    else:
        path.write_text(body)
    return write_scene(GOOD + f'\n[[solid]]\nshape = "mesh"\nfile = "{name}"\nposition = [0.3, 0, 0]\n')


def test_run_of_dev_zero_is_refused_before_reading():
    text = bad("run", "/dev/zero", timeout=30)
    assert "/dev/zero" in text and "is not a regular file" in text


def test_scene_file_over_the_size_cap(tmp_path):
    p = tmp_path / "big.toml"
    with p.open("wb") as f:
        f.truncate((16 << 20) + 1)
    text = bad("check", p)
    assert f"'{p}' is 16777217 bytes; the scene file may be at most 16 MiB" in text


def test_ten_um_is_exactly_the_minimum(write_scene):
    scene = GOOD.replace("particle_radius = 0.01", 'particle_radius = "10 um"').replace("max = [0.1, 0.1, 0.1]", "max = [0.001, 0.001, 0.001]").replace("max = [0.1, 0.1, 0.2]", "max = [0.001, 0.001, 0.002]")
    rc, out, err = froth_cmd("check", write_scene(scene))
    assert rc == 0, out + err


def test_nan_emitter_direction_is_not_finite(write_scene):
    p = write_scene(GOOD + '\n[[emitter]]\ntype = "pour"\nposition = [0.05, 0.05, 0.15]\ndirection = [nan, 0, -1]\ndiameter = 0.05\nspeed = 1\n')
    text = bad("check", p)
    assert str(p) in text
    assert "emitter[0].direction: [NaN, 0, -1] is not a finite vector; allowed finite, not zero" in text


def test_gravity_is_checked(write_scene):
    p = write_scene(GOOD.replace("end_time = 0.1", "end_time = 0.1\ngravity = [0, 0, -98100]"))
    text = bad("check", p)
    assert "simulation.gravity: [0, 0, -9.81e4] m/s² has length 9.81e4 m/s², more than 1000 m/s² (line 5)" in text


def test_set_of_huge_and_negative_seed(write_scene):
    p = write_scene(GOOD)
    text = bad("check", p, "--set", "simulation.seed=99999999999999999999999")
    assert "simulation.seed: 99999999999999999999999 is out of range; allowed integers are at most 9223372036854775807 in size" in text
    text = bad("check", p, "--set", "simulation.seed=-1")
    assert "simulation.seed: -1 is out of range; allowed integers in [0, 9223372036854775807]" in text


def test_bubble_source_outside_the_domain_fails_check(write_scene):
    p = write_scene(GOOD + '\n[bubbles]\n[[bubbles.source]]\nmin = [5.17, 0.0, 0.0]\nmax = [5.3, 0.05, 0.01]\nrate = 10\nmin_radius = "1 mm"\nmax_radius = "2 mm"\n')
    text = bad("check", p)
    assert "bubbles.source[0]: the box [5.17, 0, 0] .. [5.3, 0.05, 0.01] m is not inside the domain" in text


def test_duplicate_solid_names(write_scene):
    p = write_scene(GOOD.replace('shape = "container"', 'name = "tank"\nshape = "container"') + '\n[[solid]]\nname = "tank"\nshape = "box"\nmin = [0, 0, 0]\nmax = [0.01, 0.01, 0.01]\n')
    text = bad("check", p)
    assert "solid[1].name: 'tank' is also the name of solid[0]; names must differ" in text


def test_pressure_field_of_the_other_solver(write_scene):
    p = write_scene(GOOD + "\n[liquid.pressure]\nspeed_of_sound = 30\n")
    text = bad("check", p)
    assert 'liquid.pressure.speed_of_sound: `speed_of_sound` belongs to solver = "wcsph"' in text


def test_preview_values_are_checked_without_preview(write_scene):
    p = write_scene(GOOD + '\n[preview]\n"liquid.particle_radius" = "-3 mm"\n')
    text = bad("check", p)
    assert "liquid.particle_radius: with --preview: -0.003 m is out of range; allowed [1e-5, 1] m (line 16)" in text


def test_broken_meshes_fail_check(write_scene, tmp_path):
    cases = [
        ("garbage.obj", bytes(range(256)) * 8, "has no triangles"),
        ("index.obj", CUBE + "f 1 2 99\n", "line 15: vertex index 99 is out of range; 8 vertices are defined so far"),
        ("open.obj", CUBE.replace("f 5 6 7 8\n", ""), "4 boundary edges: the mesh is open"),
        ("inward.obj", "\n".join(" ".join(["f", *reversed(l.split()[1:])]) if l.startswith("f") else l for l in CUBE.splitlines()), "its triangles face inward (signed volume -0.0010000000447034842 m^3): flip them"),
        ("billions.stl", b"\0" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 50, "its header says 4294967295 triangles"),
        ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "1 of its 1 triangles are degenerate (zero area)"),
    ]
    for name, body, words in cases:
        p = mesh_scene(write_scene, tmp_path, name, body)
        text = bad("check", p)
        assert "solid[1].file: " in text and name in text and words in text, (name, text)


def test_good_mesh_passes(write_scene, tmp_path):
    rc, out, err = froth_cmd("check", mesh_scene(write_scene, tmp_path, "cube.obj", CUBE))
    assert rc == 0, out + err
