"""Regressions of the hostile-input survey: blow-ups reported with exit 3 and a diagnostic,
runs too large for the machine refused at once with exit 2 naming the parameter, threads
capped, the Python API refusing what would break the world."""

import math
import time

import pytest

import froth
from conftest import froth_cmd, run_to


# A 1 m tank half full of water at the given particle radius.
METRE_TANK = """
version = 1
[liquid]
particle_radius = "{radius}"
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 0.5]
[[solid]]
shape = "container"
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
"""


def test_a_collapsing_wcsph_run_is_reported_not_done(tmp_path):
    """Regression: `speed_of_sound = 0.01` reached a 205 % density error, exit 0, "done"."""
    out = tmp_path / "run"
    rc, stdout, err = froth_cmd("run", "dambreak", "--preview", "--until", "0.5", "--out", out, "--quiet",
                                "--set", "liquid.pressure.solver=wcsph", "--set", "liquid.pressure.speed_of_sound=0.01")
    assert rc == 3, (rc, stdout, err)
    assert "diverged" in err and "compressed by" in err and "speed_of_sound" in err, err
    assert "Traceback" not in err and "done" not in stdout
    # The frames written before the failure are whole, the last checkpoint is kept.
    assert (out / "checkpoints" / "frame_00000.ckpt").is_file()


@pytest.mark.parametrize("radius,says", [
    # Too many cells for the neighbour search: the scene check refuses it.
    ("10 um", ["domain:", "cells of the kernel support (4e-5 m)", "particles larger"]),
    # The cells fit, the particles do not: the size estimate refuses it, naming the radius.
    ("1 mm", ["liquid.particle_radius = 0.001 m", "liquid particles", "this machine has"]),
])
def test_particle_radius_10_um_in_a_1_m_tank_is_refused_before_allocating(write_scene, tmp_path, radius, says):
    scene = write_scene(METRE_TANK.format(radius=radius))
    t = time.perf_counter()
    rc, _, err = froth_cmd("run", scene, "--out", tmp_path / "run", "--quiet")
    assert time.perf_counter() - t < 30
    assert rc == 2, err
    assert all(w in err for w in says), err


def test_site_density_1e9_is_refused_naming_it(tmp_path):
    t = time.perf_counter()
    rc, _, err = froth_cmd("run", "ale", "--preview", "--out", tmp_path / "run", "--quiet",
                           "--set", "bubbles.nucleation.site_density=1e9")
    assert time.perf_counter() - t < 30
    assert rc == 2, err
    assert "bubbles.nucleation.site_density = 1000000000 1/m^2" in err, err


def test_a_bubble_source_rate_of_1e9_is_refused_naming_it(tmp_path):
    rc, _, err = froth_cmd("run", "tank", "--preview", "--out", tmp_path / "run", "--quiet",
                           "--set", "bubbles.source[0].rate=1e9")
    assert rc == 2, err
    assert "bubbles.source[0].rate = 1000000000 1/s" in err, err


def test_threads_5000_are_capped_at_the_cores(tmp_path):
    """Regression: `--threads 5000` started 5000 threads and ran for minutes. The command line
    takes at most 1024, and a world never uses more than the machine's cores."""
    rc, _, err = froth_cmd("run", "hydrostatic", "--preview", "--until", "0.01", "--threads", "5000",
                           "--out", tmp_path / "run", "--quiet")
    assert rc == 2 and "--threads: 5000 is out of range" in err, err
    rc, _, err = froth_cmd("run", "hydrostatic", "--preview", "--until", "0.01", "--threads", "1000",
                           "--out", tmp_path / "run", "--quiet")
    assert rc == 0, err
    assert "--threads 1000: using" in err, err


def test_python_step_refuses_negative_and_nan():
    """Regression: `world.step(-1)` ran time backwards and `step(nan)` meant "no limit"."""
    w = froth.World(froth.load_scene(str(froth.scene_path("hydrostatic")), [], True), threads=1)
    for bad in (-1.0, 0.0, math.nan):
        with pytest.raises(ValueError, match="max_dt"):
            w.step(bad)
    assert w.time == 0.0
    assert w.step(math.inf) > 0


def test_python_add_bubble_refuses_nan_positions_and_huge_radii_and_the_world_goes_on():
    """Regression: NaN positions and a 1e6 m radius were accepted; a bubble far outside the
    domain left the world stuck."""
    w = froth.World(froth.load_scene(str(froth.scene_path("tank")), [], True), threads=1)
    for pos, r in (([math.nan, 0.0, 0.0], 1e-3), ([1e6, 0.0, 0.0], 1e-3), ([0.2, 0.04, 0.1], 1e6)):
        with pytest.raises(ValueError):
            w.add_bubble(pos, r)
    assert w.n_bubbles == 0
    w.add_bubble([0.2, 0.04, 0.1], 1e-3)
    run_to(w, 0.01)
    assert w.n_bubbles >= 1


def test_columns_come_from_the_store_tables():
    w = froth.World(froth.load_scene(str(froth.scene_path("tank")), [], True), threads=1)
    run_to(w, 0.02)
    names = [c["name"] for c in w.columns("bubbles")]
    assert names[:2] == ["id", "x"] and "radius" in names and "wall_bond" in names
    radius = next(c for c in w.columns("bubbles") if c["name"] == "radius")
    assert radius["stored"] == "false" and radius["unit"] == "m" and radius["export"] == "radius"
    assert (w.column("bubbles", "radius") == w.bubble_radii()).all()
    assert w.column("liquid", "x").shape == (w.n_liquid, 3)
    with pytest.raises(ValueError, match="a column of bubbles"):
        w.column("bubbles", "colour")
    with pytest.raises(ValueError, match="one of liquid, bubbles, sites"):
        w.columns("foam")


def test_check_refuses_what_run_would_refuse_for_its_size(write_scene):
    """Regression: `particle_radius = "1 mm"` in a 1 m box passed `froth check`, then `run`
    allocated for 76 s and aborted. `check` gives the size estimate `run` refuses with."""
    big = write_scene(METRE_TANK.format(radius="1 mm"), "big.toml")
    rc, out, err = froth_cmd("check", big)
    assert rc == 2 and "liquid.particle_radius = 0.001 m" in err and "this machine has" in err, (out, err)
    rc, out, err = froth_cmd("check", "dambreak", "--preview")
    assert rc == 0 and "ok" in out and "at most about" in out and "particles" in out, (out, err)
    rc, out, err = froth_cmd("check", "ale", "--set", "bubbles.nucleation.site_density=1e9")
    assert rc == 2 and "bubbles.nucleation.site_density" in err, (out, err)
