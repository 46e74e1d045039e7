"""validation/reproduction/corner_density.py: the densest particle in a glass's inside corner,
on a hand-built frame whose densities are known."""

import subprocess
import sys

import numpy as np

from conftest import ROOT
from froth.frames import LIQUID_COLUMNS

SCRIPT = ROOT / "validation" / "reproduction" / "corner_density.py"


def _write_liquid(path, xyz, rho):
    cols = list(LIQUID_COLUMNS)
    dtype = [(c, "<u4" if c == "id" else "<f4") for c in cols]
    a = np.zeros(len(rho), dtype=dtype)
    a["x"], a["y"], a["z"] = xyz.T
    a["id"] = np.arange(len(rho))
    a["density"] = rho
    head = ["ply", "format binary_little_endian 1.0", f"element vertex {len(rho)}"]
    head += [f"property {'uint' if c == 'id' else 'float'} {c}" for c in cols] + ["end_header"]
    path.write_bytes(("\n".join(head) + "\n").encode() + a.tobytes())


def test_the_corner_ring_and_the_glass_each_give_their_densest_particle(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "scene.toml").write_text("[liquid]\nrest_density = 1000.0\n")
    xyz = np.array([
        [0.038, 0.0, 0.017],   # in the corner ring: 2 mm off the wall, 2 mm over the floor
        [0.0, 0.037, 0.016],   # in it too, across the axis
        [0.020, 0.0, 0.017],   # on the floor, away from the wall
        [0.038, 0.0, 0.080],   # on the wall, away from the floor
        [0.050, 0.0, 0.017],   # outside the glass
    ])
    _write_liquid(run / "liquid_00003.ply", xyz, np.array([1050.0, 1020.0, 1080.0, 990.0, 2000.0]))
    r = subprocess.run([sys.executable, str(SCRIPT), str(run), "--frames", "3"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "frame 3: corner 1050 kg/m^3 (+5.0 %, 2 particles), glass 1080 kg/m^3 (+8.0 %)" in r.stdout, r.stdout


def test_a_missing_frame_is_named(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "scene.toml").write_text("[liquid]\nrest_density = 1000.0\n")
    r = subprocess.run([sys.executable, str(SCRIPT), str(run), "--frames", "7"], capture_output=True, text=True)
    assert r.returncode == 2 and "no frame 7" in r.stderr and "Traceback" not in r.stderr, r.stderr
