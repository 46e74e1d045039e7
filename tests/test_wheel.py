"""The wheel as a user gets it: `maturin build --release` makes it (reusing the dev build's
target/, so seconds once scripts/setup.sh has run), tagged manylinux and abi3 from Python 3.11;
it installs into a fresh virtual environment with its core dependencies only (numpy, tqdm) and no
Rust toolchain on PATH, runs a scene there, and a command that needs an extra says which one to
install, with exit 2 and no traceback."""

import csv
import importlib.util
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(sys.platform != "linux" or shutil.which("cargo") is None,
                                reason="builds the Linux wheel, which needs cargo")

# The shipped hydrostatic column at preview resolution: 0.2 x 0.2 x 0.4 m of water in particles
# of radius 10 mm, one per (20 mm)^3 cell: 10 x 10 x 20.
COLUMN_PARTICLES = 10 * 10 * 20
# Its 25 frames a second to 0.05 s: frames 0 (t = 0) and 1 (t = 0.04 s).
COLUMN_FRAMES = 2
CORE = {"froth", "numpy", "tqdm", "pip", "setuptools", "wheel"}


def _bare_env(venv: Path) -> dict:
    """The environment of a user with only the fresh venv: its bin first, then the rest of PATH
    less every folder with cargo, rustc or maturin (the dev venv's included); nothing that points
    Python at this checkout."""
    keep = [d for d in os.environ.get("PATH", "").split(os.pathsep)
            if d and not any((Path(d) / t).exists() for t in ("cargo", "rustc", "maturin"))
            and Path(d).resolve() != (ROOT / ".venv" / "bin").resolve()]
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "CARGO_HOME", "RUSTUP_HOME")}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), *keep])
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheels")
    t0 = time.monotonic()
    # The dev venv's interpreter, as `maturin develop` in scripts/setup.sh uses: the same pyo3
    # configuration, so cargo finds its artifacts up to date.
    p = subprocess.run([sys.executable, "-m", "maturin", "build", "--release", "-i", sys.executable, "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    wheels = sorted(out.glob("*.whl"))
    assert len(wheels) == 1, wheels
    print(f"wheel built in {time.monotonic() - t0:.1f} s: {wheels[0].name}")
    return wheels[0]


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> tuple[Path, dict]:
    """A fresh venv with the wheel and its core dependencies: (the venv, its environment)."""
    venv = tmp_path_factory.mktemp("venv") / "env"
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    env = _bare_env(venv)
    assert shutil.which("cargo", path=env["PATH"]) is None and shutil.which("rustc", path=env["PATH"]) is None
    p = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-input", str(wheel)],
                       env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    print(f"fresh venv and pip install in {time.monotonic() - t0:.1f} s")
    return venv, env


def _froth(installed, *args, cwd):
    venv, env = installed
    return subprocess.run([str(venv / "bin" / "froth"), *map(str, args)], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_wheel_is_manylinux_abi3_from_311(wheel):
    name, version, py, abi, plat = wheel.stem.split("-")
    assert (name, py, abi) == ("froth", "cp311", "abi3"), wheel.name
    assert re.fullmatch(rf"manylinux_2_(\d+)_{platform.machine()}", plat), wheel.name
    if importlib.util.find_spec("auditwheel") is None:
        pytest.skip("auditwheel is not installed (scripts/setup.sh installs it)")
    p = subprocess.run([sys.executable, "-m", "auditwheel", "show", str(wheel)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    said = " ".join(p.stdout.split())
    # auditwheel names the most compatible tag the wheel qualifies for: the one it carries.
    assert f'is consistent with the following platform tag: "{plat}"' in said, said


def test_core_install_runs_a_scene(installed, tmp_path):
    venv, env = installed
    p = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "list", "--format=json"], env=env,
                       capture_output=True, text=True, timeout=120)
    assert {d["name"].lower() for d in json.loads(p.stdout)} <= CORE, p.stdout
    p = subprocess.run([str(venv / "bin" / "python"), "-c", "import froth, froth._froth; print(froth.__file__)"],
                       env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and Path(p.stdout.strip()).is_relative_to(venv), p.stdout + p.stderr

    p = _froth(installed, "run", "hydrostatic", "--preview", "--until", "0.05", "--out", "run", "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"done: {COLUMN_FRAMES} frames" in p.stdout, p.stdout
    run = tmp_path / "run"
    frames = sorted(run.glob("liquid_*.ply"))
    assert [f.name for f in frames] == [f"liquid_{k:05d}.ply" for k in range(COLUMN_FRAMES)]
    with open(run / "stats.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["frame"]) for r in rows] == list(range(COLUMN_FRAMES))
    assert [int(r["n_liquid"]) for r in rows] == [COLUMN_PARTICLES] * COLUMN_FRAMES
    for f in frames:
        header = f.read_bytes()[:2048].split(b"end_header")[0].decode()
        assert f"element vertex {COLUMN_PARTICLES}\n" in header, (f, header)
    p = _froth(installed, "verify", "run", cwd=tmp_path)
    assert (p.returncode, p.stdout.strip()) == (0, "run: ok"), p.stdout + p.stderr

    # With the core only, a command that needs an extra names it and stops.
    for args, says in [
        (["surface", "run"], "froth surface needs the render extra: pip install 'froth[render]'"),
        (["render", "run", "--renderer", "mitsuba"], "froth render needs the render extra: pip install 'froth[render]'"),
        (["render", "run"], "froth render: Cycles, the default renderer, needs Blender's bpy 5.0.1"
         + (": pip install 'froth[blender]'" if sys.version_info[:2] == (3, 11) else ", which needs Python 3.11")),
        (["video", "run"], "froth video needs the render extra: pip install 'froth[render]'"),
        (["plot", "run"], "froth plot needs the plot extra: pip install 'froth[plot]'"),
        (["export", "run"], "froth export needs the usd extra: pip install 'froth[usd]'"),
    ]:
        p = _froth(installed, *args, cwd=tmp_path)
        assert p.returncode == 2 and says in p.stderr and "Traceback" not in p.stderr, (args, p.returncode, p.stderr)
    assert not (run / "surface_00000.ply").exists() and not (run / "render").exists() and not (run / "plots").exists()
