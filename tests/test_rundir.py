"""A damaged run directory is named, not a traceback: `froth plot`, `froth surface` and
`froth render` on frames, scene.toml or stats.csv that are damaged end with exit 2 and one line
naming the file and what is wrong."""

import math
import struct

import numpy as np
import pytest

from conftest import froth_cmd, froth_main

# ---------------------------------------------------------------------------------------------
# Ways to damage a frame file of froth's binary PLY: each takes the file's bytes and returns the
# damaged bytes (or does something else to the path), with words the message must hold.


def split(data: bytes) -> tuple[bytes, bytes]:
    end = data.index(b"end_header\n") + len(b"end_header\n")
    return data[:end], data[end:]


def garbage_body(data):
    head, body = split(data)
    return head + np.random.default_rng(7).bytes(len(body))


def nan_value(data):
    head, body = split(data)
    return head + struct.pack("<f", math.nan) + body[4:]  # the first vertex's x


def inf_value(data):
    head, body = split(data)
    return head + body[:4] + struct.pack("<f", math.inf) + body[8:]  # the first vertex's y


def foreign_properties(data):
    head, body = split(data)
    n = int(next(l for l in head.decode().splitlines() if l.startswith("element vertex")).split()[2])
    k = len(body) // max(n, 1) // 4
    props = "".join(f"property float p{i}\n" for i in range(k))
    return f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\n{props}end_header\n".encode() + body


def count_too_small(data):
    head, body = split(data)
    lines = head.decode().splitlines(keepends=True)
    n = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
    return "".join(f"element vertex {n - 1}\n" if l.startswith("element vertex") else l for l in lines).encode() + body


def count_not_a_number(data):
    head, body = split(data)
    lines = head.decode().splitlines(keepends=True)
    return "".join("element vertex many\n" if l.startswith("element vertex") else l for l in lines).encode() + body


def count_negative(data):
    head, body = split(data)
    lines = head.decode().splitlines(keepends=True)
    return "".join("element vertex -1\n" if l.startswith("element vertex") else l for l in lines).encode() + body


def truncated(data):
    return data[:-10]


def empty(data):
    return b""


def ascii_format(data):
    return data.replace(b"binary_little_endian", b"ascii", 1)


def x_as_uint(data):
    return data.replace(b"property float x\n", b"property uint x\n", 1)


def duplicate_property(data):
    return data.replace(b"property float y\n", b"property float x\n", 1)


def face_element(data):
    return data.replace(b"end_header\n", b"element face 0\nproperty list uchar int vertex_indices\nend_header\n", 1)


FRAME_DAMAGE = [
    (garbage_body, "not finite"),
    (nan_value, "x: not finite"),
    (inf_value, "y: not finite"),
    (foreign_properties, "no property 'x'"),
    (count_too_small, "bytes after its"),
    (count_not_a_number, "element vertex many"),
    (count_negative, "element vertex -1"),
    (truncated, "truncated"),
    (empty, "not a PLY file"),
    (ascii_format, "binary little-endian"),
    (x_as_uint, "x: uint"),
    (duplicate_property, "two properties 'x'"),
    (face_element, "element 'face'"),
]


def damage(path, how):
    path.write_bytes(how(path.read_bytes()))


def assert_named(rc, err, *words):
    assert rc == 2, (rc, err)
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    for w in words:
        # A tuple: any one of its words.
        assert any(a in err for a in w) if isinstance(w, tuple) else w in err, (w, err)


@pytest.mark.parametrize("how,words", FRAME_DAMAGE, ids=[f.__name__ for f, _ in FRAME_DAMAGE])
def test_damaged_liquid_frame_is_named_by_plot_surface_and_render(copy_run, how, words):
    run = copy_run()
    damage(run / "liquid_00001.ply", how)
    for args in (("plot", run), ("surface", run, "--quiet"),
                 ("render", run, "--frames", "1", "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet")):
        rc, _, err = froth_main(*args)
        assert_named(rc, err, "liquid_00001.ply", words)


# Random bytes hold few floats that are not finite in a frame of nine bubbles: whichever check
# meets the garbage first (a value not finite, a radius not positive, a dry flag not 0 or 1)
# names it.
BUBBLE_DAMAGE = [(garbage_body, ("not finite", "bubble radii are positive", "dry"))] + FRAME_DAMAGE[1:] + [
    (lambda d: d.replace(b"property float radius\n", b"property float size\n", 1), "no property 'radius'"),
]


def negative_radius(path):
    from froth.frames import read_ply

    cols = read_ply(path)
    head, body = split(path.read_bytes())
    row = np.frombuffer(body, dtype=np.dtype([(k, v.dtype) for k, v in cols.items()])).copy()
    row["radius"][0] = -0.002
    path.write_bytes(head + row.tobytes())


def dry_not_0_or_1(path):
    from froth.frames import read_ply

    cols = read_ply(path)
    head, body = split(path.read_bytes())
    row = np.frombuffer(body, dtype=np.dtype([(k, v.dtype) for k, v in cols.items()])).copy()
    row["dry"][0] = 7
    path.write_bytes(head + row.tobytes())


@pytest.mark.parametrize("how,words", BUBBLE_DAMAGE, ids=[f.__name__ for f, _ in FRAME_DAMAGE] + ["no_radius"])
def test_damaged_bubble_frame_is_named_by_plot_and_render(copy_run, how, words):
    run = copy_run()
    damage(run / "bubbles_00001.ply", how)
    for args in (("plot", run, "--times", "0.05"),
                 ("render", run, "--frames", "1", "--size", "16", "--spp", "1", "--layers", "bubbles", "--quiet")):
        rc, _, err = froth_main(*args)
        assert_named(rc, err, "bubbles_00001.ply", words)


@pytest.mark.parametrize("how,words", [(negative_radius, "radius: -0.002"), (dry_not_0_or_1, "dry: 7")])
def test_bubble_frame_with_impossible_values_is_named(copy_run, how, words):
    run = copy_run()
    how(run / "bubbles_00001.ply")
    rc, _, err = froth_main("plot", run, "--times", "0.05")
    assert_named(rc, err, "bubbles_00001.ply", words)


def test_directory_named_like_a_frame_is_named(copy_run):
    run = copy_run()
    (run / "liquid_00001.ply").unlink()
    (run / "liquid_00001.ply").mkdir()
    for args in (("plot", run), ("surface", run, "--quiet"),
                 ("render", run, "--frames", "1", "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet")):
        rc, _, err = froth_main(*args)
        assert_named(rc, err, "liquid_00001.ply", "a directory")


def test_frame_file_with_a_name_froth_does_not_write_is_not_a_traceback(copy_run):
    run = copy_run()
    (run / "liquid_1x.ply").write_bytes((run / "liquid_00001.ply").read_bytes())
    rc, stdout, err = froth_main("surface", run, "--quiet")
    assert rc == 0 and "3 surface meshes" in stdout and "Traceback" not in err, err


def test_huge_finite_coordinates_are_named_by_surface_and_plot(copy_run):
    """Finite but absurd positions (1e30 m) are not a frame of this run: splashsurf cannot grid
    them and the plot's level histogram would need 1e32 bins."""
    run = copy_run()
    p = run / "liquid_00001.ply"
    head, body = split(p.read_bytes())
    p.write_bytes(head + body[:8] + struct.pack("<f", 1e30) + body[12:])  # the first vertex's z
    rc, _, err = froth_main("surface", run, "--quiet")
    assert_named(rc, err, "liquid_00001.ply", "splashsurf")
    rc, _, err = froth_main("plot", run)
    assert_named(rc, err, "liquid_00001.ply", "span")


# ---------------------------------------------------------------------------------------------
# scene.toml and stats.csv


SCENE_DAMAGE = [
    ("missing", None, "no scene.toml"),
    ("garbage", np.random.default_rng(3).bytes(300), "scene.toml"),
    ("empty", b"", "scene.toml"),
    ("liquid not a table", b"version = 1\nliquid = 3\n", "scene.toml"),
    ("radius negative", b"version = 1\n[liquid]\nparticle_radius = -1.0\n", "scene.toml"),
    ("radius a word", b"version = 1\n[liquid]\nparticle_radius = \"big\"\n", "scene.toml"),
    ("a directory", "dir", "scene.toml"),
]


@pytest.mark.parametrize("what,content,words", SCENE_DAMAGE, ids=[s[0] for s in SCENE_DAMAGE])
def test_damaged_scene_toml_is_named(copy_run, what, content, words):
    run = copy_run()
    p = run / "scene.toml"
    p.unlink()
    if content == "dir":
        p.mkdir()
    elif content is not None:
        p.write_bytes(content)
    for args in (("plot", run), ("surface", run, "--quiet"),
                 ("render", run, "--frames", "1", "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet"),
                 ("video", run, "--layer", "liquid")):
        if args[0] == "video":
            (run / "render" / "liquid").mkdir(parents=True, exist_ok=True)
            (run / "render" / "liquid" / "00000.png").write_bytes(b"")
        rc, _, err = froth_main(*args)
        assert rc == 2 and "Traceback" not in err and words in err, (args, err)


STATS_DAMAGE = [
    ("missing", None, "no stats.csv"),
    ("empty", b"", "no header"),
    ("header only", b"frame,time,n_liquid\n", "no rows"),
    ("binary garbage", np.random.default_rng(5).bytes(400), "stats.csv"),
    ("a NUL byte", b"frame,time\n0,0\x00\n", "stats.csv"),
    ("no time column", b"frame,n_liquid\n0,27\n", "no column 'time'"),
    ("a short row", b"frame,time,n_liquid\n0,0,27\n1,0.05\n", "row 2"),
    ("a long row", b"frame,time,n_liquid\n0,0,27,5\n", "row 1"),
    ("a word for a number", b"frame,time,n_liquid\n0,0,lots\n", "n_liquid"),
    ("a fractional frame", b"frame,time\n0.5,0\n", "frame"),
    ("a negative frame", b"frame,time\n-1,0\n", "frame"),
    ("a huge frame", b"frame,time\n1e30,0\n", "frame"),
    ("time not finite", b"frame,time\n0,nan\n", "time"),
    ("a directory", "dir", "stats.csv"),
]


@pytest.mark.parametrize("what,content,words", STATS_DAMAGE, ids=[s[0] for s in STATS_DAMAGE])
def test_damaged_stats_csv_is_named_by_plot(copy_run, what, content, words):
    run = copy_run()
    p = run / "stats.csv"
    p.unlink()
    if content == "dir":
        p.mkdir()
    elif content is not None:
        p.write_bytes(content)
    rc, _, err = froth_main("plot", run)
    assert_named(rc, err, "stats.csv", words)


def test_damaged_frame_reported_through_the_real_command_line(copy_run):
    run = copy_run()
    damage(run / "liquid_00002.ply", garbage_body)
    rc, _, err = froth_cmd("plot", run)
    assert_named(rc, err, "liquid_00002.ply", "not finite")


# ---------------------------------------------------------------------------------------------
# A new run in an old run directory; the default run directory's name


EARLIER = [  # every kind of file froth derives from a run, by its name
    "surface_00000.ply", "surface_00007.ply", "render/settings.json", "render/composite/00000.png",
    "render/liquid/00001.png", "render/liquid/.00002.partial.png", "render-top/settings.json",
    "render-top/glass/00000.png", "plots/summary.png", "plots/head.png", "plots/.gas_budget.png.partial",
    "composite.mp4", "bubbles-top.mp4", ".composite.partial.mp4", ".liquid_00009.ply.partial",
    "liquid_00009.ply", "bubbles_00009.vtu", "checkpoints/00001.ckpt", "checkpoints/deep/x",
    "solid_solid0_00004.ply",  # a mesh of the earlier run's solid (its scene.toml names it)
]
USERS = [  # files froth did not write: never removed
    "notes.txt", "render/my notes.txt", "plots/mine.png", "holiday.mp4", "surface_final.ply",
    "render-top/glass/sketch.jpg", "liquid_final.ply", "solid_final.ply", "solid_glass.vtu",
]


def test_rerun_removes_every_output_of_the_earlier_run_and_only_those(copy_run):
    run = copy_run()
    for name in EARLIER + USERS:
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_bytes(b"old")
    scene = run.parent / "tiny.toml"
    scene.write_text((run / "scene.toml").read_text())
    rc, out, err = froth_main("run", scene, "--out", run, "--until", "0.05", "--quiet")
    assert rc == 0, err
    for name in EARLIER:
        assert not (run / name).exists(), name
    for name in USERS:
        assert (run / name).read_bytes() == b"old", name
    # Only the new run's own checkpoints (after frame 0 and at the end) are in checkpoints/.
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["frame_00000.ckpt", "frame_00001.ckpt"]
    assert not (run / "render-top" / "settings.json").exists()
    assert not (run / "render" / "composite").exists(), "an emptied layer folder goes"
    assert "removed the outputs of an earlier run (17 frame files, 2 surfaces, 4 solid meshes, 6 renders, 3 plots, 2 videos, " \
           "2 unfinished writes, checkpoints/)" in err, err
    # The new run's frames are all there is: 2 frames of 0.05 s.
    assert sorted(p.name for p in run.glob("liquid_*.ply")) == ["liquid_00000.ply", "liquid_00001.ply", "liquid_final.ply"]
    rc, _, err = froth_main("run", scene, "--out", run, "--until", "0.05", "--quiet")
    assert rc == 0 and "removed the outputs of an earlier run (11 frame files, 3 solid meshes, checkpoints/)" in err, err
    fresh = run.parent / "fresh"
    rc, _, err = froth_main("run", scene, "--out", fresh, "--until", "0.05", "--quiet")
    assert rc == 0 and "removed" not in err, err


def test_checkpoints_folder_is_left_where_no_earlier_run_was(tmp_path):
    """`checkpoints/` goes only from a directory that held a run (its scene.toml): --out may
    name any folder, one with a checkpoints/ of something else."""
    from conftest import TINY_RUN

    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY_RUN)
    d = tmp_path / "mine"
    (d / "checkpoints").mkdir(parents=True)
    (d / "checkpoints" / "model.pt").write_bytes(b"weights")
    rc, _, err = froth_main("run", scene, "--out", d, "--until", "0.05", "--quiet")
    assert rc == 0, err
    assert (d / "checkpoints" / "model.pt").read_bytes() == b"weights"


# None: the scene check refuses the name itself (exit 2, nothing written).
NAMES = [
    ("../../x", None),
    ("/tmp/escape-abs", None),
    ("..", None),
    ("a/../../b", None),
    ("a\\u0000b\\u0007c\\nd", None),
    ("x" * 300, None),
    ("bière pression", "bière_pression"),
    ("   ", "named-file"),
    ("tiny", "tiny"),
]


@pytest.mark.parametrize("name,folder", NAMES, ids=[n[:20] for n, _ in NAMES])
def test_scene_name_makes_one_safe_folder_under_out(tmp_path, monkeypatch, name, folder):
    from conftest import TINY_RUN

    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    scene = tmp_path / "named-file.toml"
    scene.write_text(TINY_RUN.replace('name = "tiny"', f'name = "{name}"'))
    rc, out, err = froth_main("run", scene, "--until", "0.05", "--quiet", "--preview")
    if folder is None:
        assert rc == 2 and "cannot be part of a file name" in err, err
        assert list(work.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["named-file.toml", "work"]
        return
    assert rc == 0, err
    assert sorted(p.name for p in work.iterdir()) == ["out"]
    assert sorted(p.name for p in (work / "out").iterdir()) == [folder + "-preview"]
    assert (work / "out" / (folder + "-preview") / "liquid_00001.ply").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["named-file.toml", "work"], "nothing outside out/"
    if folder != name:
        assert "is not a folder name; its run directory is out/" in err, err


def test_empty_out_is_refused_and_an_explicit_out_may_be_anywhere(tmp_path, monkeypatch):
    from conftest import TINY_RUN
    from froth.frames import RunDirError
    from froth.run import run

    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    scene = tmp_path / "t.toml"
    scene.write_text(TINY_RUN)
    with pytest.raises(RunDirError, match="--out ''"):
        run(str(scene), out="", until=0.05, progress=False)
    assert not list(work.iterdir())
    rc, _, err = froth_main("run", scene, "--out", "../elsewhere", "--until", "0.05", "--quiet")
    assert rc == 0 and (tmp_path / "elsewhere" / "liquid_00001.ply").is_file(), err


def test_camera_named_like_a_path_renders_inside_the_run_directory(tmp_path):
    """A scene's camera named `../../up` rendered into RUN_DIR/render-../../up, above the run
    directory. The scene check now refuses such a name, so nothing is run or rendered; render's
    folder names stay one safe component besides (`dir_name`)."""
    from conftest import TINY_RUN
    from froth.frames import dir_name

    scene = tmp_path / "cam.toml"
    scene.write_text(TINY_RUN + '[[render.camera]]\nname = "../../up"\nposition = [0.05, -0.4, 0.1]\ntarget = [0.05, 0.05, 0.05]\n')
    run = tmp_path / "a" / "b" / "run"
    rc, _, err = froth_main("run", scene, "--out", run, "--until", "0.05", "--quiet")
    assert rc == 2 and "render.camera[0].name" in err and "cannot be part of a file name" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cam.toml"]
    assert "/" not in dir_name("../../up") and not dir_name("../../up").startswith(".")


def test_a_run_directory_in_use_is_refused_by_a_second_run_and_a_resume(tmp_path):
    """Regression: a second `froth run --out DIR` (or `--resume DIR`) into a directory a live
    run writes emptied it, or cut its frames after a checkpoint, under the first run (two
    reproduce.sh on one OUT did it). The live run holds the directory (`hold_run_dir`); the
    second is refused with exit 2, naming the process, and touches nothing. Once the holder is
    gone, killed included, the directory is free again."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from conftest import TINY_RUN

    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY_RUN.replace("end_time = 0.1", "end_time = 1000.0"))
    run = tmp_path / "run"
    live = subprocess.Popen([sys.executable, "-m", "froth.cli", "run", scene, "--out", run, "--quiet"],
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (run / "liquid_00003.ply").is_file():
            assert live.poll() is None, live.stderr.read()
            assert time.monotonic() < deadline, "the live run wrote no frame 3 in 2 min"
            time.sleep(0.05)
        written = {n: (run / n).read_bytes() for n in ("scene.toml", "liquid_00000.ply", "liquid_00001.ply",
                                                       "bubbles_00002.ply", "checkpoints/frame_00000.ckpt")}
        for args in (("run", scene, "--out", run, "--until", "0.05", "--quiet"), ("run", "--resume", run, "--quiet")):
            rc, _, err = froth_main(*args)
            assert rc == 2, (args, err)
            assert f"{run}: in use by a froth run (process {live.pid} holds .froth-run.lock there)" in err, err
            for n, data in written.items():
                assert (run / n).is_file() and (run / n).read_bytes() == data, f"{args}: {n} changed under the live run"
        assert live.poll() is None, "the live run goes on"
    finally:
        os.kill(live.pid, signal.SIGKILL)
        live.wait()
    rc, _, err = froth_main("run", scene, "--out", run, "--until", "0.05", "--quiet")
    assert rc == 0, err
    assert sorted(p.name for p in run.glob("liquid_0*.ply")) == ["liquid_00000.ply", "liquid_00001.ply"]


def test_one_process_may_run_into_the_same_directory_again(tmp_path):
    """The hold goes with the run that took it: the Python API runs twice into one directory,
    and a run whose scene fails to start leaves the directory free."""
    import froth
    from conftest import TINY_RUN
    from froth.frames import _HELD

    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY_RUN)
    d = tmp_path / "again"
    for _ in range(2):
        sim = froth.Simulation(froth.Scene(scene).set("simulation.end_time", 0.05))
        sim.run(out=d, progress=False)
        assert d.resolve() not in _HELD
    assert (d / "liquid_00001.ply").is_file()
    # The world cannot be made (a seed out of range) after the directory was taken: it is free.
    from froth.run import run

    with pytest.raises(OverflowError):
        run(str(scene), out=d, seed=-1, progress=False)
    assert d.resolve() not in _HELD
    rc, _, err = froth_main("run", scene, "--out", d, "--until", "0.05", "--quiet")
    assert rc == 0, err
