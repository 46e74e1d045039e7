import sys
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def froth_cmd(*args, timeout=600):
    """Runs the froth command line in a subprocess; returns (returncode, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "froth.cli", *map(str, args)], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def write_scene(tmp_path):
    def _write(text: str, name: str = "scene.toml") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return _write


def run_to(world, t):
    """Steps a world until time t, landing on it exactly."""
    while world.time < t - 1e-12:
        world.step(t - world.time)


def froth_main(*args):
    """Runs the froth command line in this process (`froth.cli.main`); returns (exit code,
    stdout, stderr). An exception other than SystemExit escapes, as it would as a traceback."""
    import contextlib
    import io

    from froth.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in args])
        except SystemExit as e:  # argparse: --help (0) and bad arguments (2)
            rc = e.code if isinstance(e.code, int) else 1
    return rc, out.getvalue(), err.getvalue()


TINY_RUN = """
name = "tiny"
[simulation]
end_time = 0.1
fps = 20
[liquid]
particle_radius = "10 mm"
[[solid]]
shape = "container"
min = [0, 0, 0]
max = [0.1, 0.1, 0.2]
[[fluid]]
min = [0, 0, 0]
max = [0.06, 0.06, 0.06]
[bubbles]
[bubbles.nucleation]
site_density = 0
[[bubbles.source]]
min = [0.02, 0.02, 0.02]
max = [0.04, 0.04, 0.03]
rate = "200 1/s"
min_radius = "2 mm"
max_radius = "3 mm"
[output]
formats = ["ply", "vtk"]
"""


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """A run directory of a tiny scene (27 particles, a bubble source, 3 frames in PLY and VTU);
    copy it before damaging it (`copy_run`)."""
    d = tmp_path_factory.mktemp("tiny")
    (d / "tiny.toml").write_text(TINY_RUN)
    out = d / "run"
    rc, _, err = froth_cmd("run", d / "tiny.toml", "--out", out, "--quiet")
    assert rc == 0, err
    return out


@pytest.fixture
def copy_run(tiny_run, tmp_path):
    """A fresh copy of the tiny run directory, to damage."""
    import shutil

    counter = iter(range(10**6))

    def _copy() -> Path:
        dst = tmp_path / f"run{next(counter)}"
        shutil.copytree(tiny_run, dst)
        return dst

    return _copy


@pytest.fixture(scope="session")
def early_ale(tmp_path_factory):
    """The ale preview's first 0.4 s with every frame's surface: 13 frames, its first liquid
    and bubble frames empty (the stream has not landed, no bubble is released yet). Shared by
    the readers' and Blender's tests, which add files to it (a stage, a .blend) but change none."""
    run = tmp_path_factory.mktemp("early") / "ale"
    rc, _, err = froth_cmd("run", "ale", "--preview", "--until", "0.4", "--out", run, "--quiet")
    assert rc == 0, err
    rc, _, err = froth_cmd("surface", run, "--quiet")
    assert rc == 0, err
    return run
