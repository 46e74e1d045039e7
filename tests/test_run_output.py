"""A run directory holds the resolved scene, PLY and VTU frames with a PVD index, and stats.csv."""

import csv
import struct
import tomllib
import xml.etree.ElementTree as ET

from conftest import froth_cmd

REQUIRED = ["frame", "time", "steps", "dt", "n_liquid", "wall_s"]


def read_ply(path):
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    n = int(next(l for l in header if l.startswith("element vertex")).split()[-1])
    props = [l.split()[1:] for l in header if l.startswith("property")]
    fmt = "<" + "".join("f" if t == "float" else "I" for t, _ in props)
    size = struct.calcsize(fmt)
    rows = [struct.unpack_from(fmt, data, end + i * size) for i in range(n)]
    return [name for _, name in props], rows, len(data) - end - n * size


def test_run_directory(tmp_path):
    out = tmp_path / "run"
    rc, stdout, err = froth_cmd("run", "hydrostatic", "--preview", "--until", "0.12", "--out", out, "--set", "simulation.fps=50")
    assert rc == 0, err
    scene = tomllib.loads((out / "scene.toml").read_text())
    assert scene["simulation"]["end_time"] == 0.12 and scene["liquid"]["particle_radius"] == 0.01
    rows = list(csv.DictReader((out / "stats.csv").open()))
    assert [int(r["frame"]) for r in rows] == list(range(7))
    assert all(c in rows[0] for c in REQUIRED)
    assert abs(float(rows[-1]["time"]) - 0.12) < 1e-9
    names, ply, extra = read_ply(out / "liquid_00006.ply")
    assert extra == 0
    for col in ["x", "y", "z", "id", "velocity_x", "density", "pressure"]:
        assert col in names
    assert len(ply) == int(rows[-1]["n_liquid"])
    rho = [r[names.index("density")] for r in ply]
    assert 900 < sum(rho) / len(rho) < 1010
    ids = [r[names.index("id")] for r in ply]
    assert len(set(ids)) == len(ids)
    pvd = ET.parse(out / "liquid.pvd").getroot()
    sets = pvd.findall(".//DataSet")
    assert len(sets) == 7 and sets[-1].get("file") == "liquid_00006.vtu"
    vtu = ET.parse(out / "liquid_00006.vtu").getroot()
    assert vtu.find(".//Piece").get("NumberOfPoints") == str(len(ply))
    assert not list(out.glob(".*.partial")), "no temporary files left"


def test_scenes_lists_shipped():
    rc, out, _ = froth_cmd("scenes")
    assert rc == 0
    for name in ["ale", "dambreak", "hydrostatic", "tank"]:
        assert name in out


import pytest

from froth.scenes_index import shipped_scenes

SHIPPED = sorted(shipped_scenes())


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scene_checks(name):
    for extra in ([], ["--preview"]):
        rc, out, err = froth_cmd("check", name, *extra)
        assert rc == 0 and "ok" in out, (name, extra, err)


def test_stout_preview_runs_and_nucleates(tmp_path):
    import csv

    out = tmp_path / "stout"
    rc, _, err = froth_cmd("run", "stout", "--preview", "--until", "0.4", "--out", out, "--quiet")
    assert rc == 0, err
    last = list(csv.DictReader(open(out / "stats.csv")))[-1]
    assert int(last["n_nucleated"]) > 0 and float(last["gas_in_bubbles"]) > 0, last
    # On the `stout` preset its preview's sites release bubbles of 0.5-0.65 mm (the ale's:
    # 0.7-0.85 mm), which grow from there, and the pour entrains air in bubbles of 1.2-2.4 mm.
    from froth.frames import read_ply

    assert int(last["n_entrained"]) > 0, last
    frame = int(last["frame"])
    b = read_ply(out / f"bubbles_{frame:05d}.ply")
    born = b["site"] > 0
    assert 0.5e-3 * (1 - 1e-6) <= b["radius"][born & (b["dry"] == 0)].min() < 0.65e-3
    assert b["radius"][~born].max() > 1.2e-3
