"""Every numeric (and path) option of every subcommand is checked by the command line: a bad
value ends with exit 2 and a message naming the option, the value and what is allowed; never a
traceback."""

import pytest

from conftest import TINY_RUN, froth_cmd, froth_main


def test_seed_beyond_u64_is_refused_by_the_real_command_line():
    rc, _, err = froth_cmd("run", "dambreak", "--seed", "99999999999999999999999", "--quiet")
    assert rc == 2 and "Traceback" not in err, err
    assert "argument --seed" in err and "99999999999999999999999" in err and "18446744073709551615" in err, err


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("args") / "tiny.toml"
    p.write_text(TINY_RUN)
    return p


# (arguments, words the message must hold). RUN is a tiny valid run directory, SCENE its file.
BAD = [
    # run
    (["run", "SCENE", "--seed", "99999999999999999999999"], ["--seed", "99999999999999999999999", "18446744073709551615"]),
    (["run", "SCENE", "--seed", "-1"], ["--seed", "-1", "allowed 0"]),
    (["run", "SCENE", "--seed", "1.5"], ["--seed", "'1.5' is not a whole number"]),
    (["run", "SCENE", "--threads", "99999999999999999999999"], ["--threads", "allowed 0 (all cores) to 1024"]),
    (["run", "SCENE", "--threads", "-3"], ["--threads", "-3"]),
    (["run", "SCENE", "--until", "inf"], ["--until", "inf", "allowed (0, 1e+06] seconds"]),
    (["run", "SCENE", "--until", "nan"], ["--until", "nan"]),
    (["run", "SCENE", "--until", "-1"], ["--until", "-1"]),
    (["run", "SCENE", "--until", "0"], ["--until", "0"]),
    (["run", "SCENE", "--until", "1e300"], ["--until", "1e300"]),
    (["run", "SCENE", "--until", "soon"], ["--until", "'soon' is not a number"]),
    (["run", "SCENE", "--out", ""], ["--out", "empty"]),
    (["run", ""], ["scene", "empty"]),
    (["run", "SCENE", "--set", "novalue"], ["--set wants KEY=VALUE"]),
    (["run", "SCENE", "--set", "=3"], ["the key is empty"]),
    (["run", "no-such-scene"], ["'no-such-scene' is neither a scene file nor a shipped scene"]),
    (["run", "SCENE", "--set", "simulation.fps=-1"], ["simulation.fps"]),
    # check
    (["check", ""], ["scene", "empty"]),
    (["check", "SCENE", "--set", "liquid.particle_radius=big"], ["liquid.particle_radius"]),
    # surface
    (["surface", ""], ["run_dir", "empty"]),
    (["surface", "RUN", "--frames", ""], ["--frames", "empty"]),
    (["surface", "RUN", "--frames", "1:2:0"], ["--frames '1:2:0'", "must be 1 or more"]),
    (["surface", "RUN", "--frames", "1" * 5000], ["--frames"]),
    # plot
    (["plot", "RUN", "--times", "nan"], ["--times", "nan", "allowed 0 or more seconds"]),
    (["plot", "RUN", "--times", "inf"], ["--times", "inf"]),
    (["plot", "RUN", "--times", "-1"], ["--times", "-1"]),
    (["plot", "RUN", "--times", ","], ["--times", "give 1 to 12 times"]),
    (["plot", "RUN", "--times", ",".join(["1"] * 13)], ["--times", "give 1 to 12 times"]),
    (["plot", "RUN", "--times", "soon"], ["--times", "'soon' is not a number of seconds"]),
    # render
    (["render", "RUN", "--spp", "0"], ["--spp", "allowed 1 to 65536"]),
    (["render", "RUN", "--spp", "99999999999999999999999"], ["--spp", "allowed 1 to 65536"]),
    (["render", "RUN", "--spp", "many"], ["--spp", "'many' is not a whole number"]),
    (["render", "RUN", "--size", "0"], ["--size '0'", "allowed 16 to 8192"]),
    (["render", "RUN", "--size", "99999999999999999999999"], ["--size", "allowed 16 to 8192"]),
    (["render", "RUN", "--size", "-64"], ["--size '-64'"]),
    (["render", "RUN", "--size", "64x"], ["--size '64x'", "not N or WxH"]),
    (["render", "RUN", "--size", ""], ["--size", "empty"]),
    (["render", "RUN", "--layers", ""], ["--layers", "empty"]),
    (["render", "RUN", "--layers", ","], ["--layers ','"]),
    (["render", "RUN", "--camera", ""], ["--camera", "empty"]),
    (["render", "RUN", "--out", ""], ["--out", "empty"]),
    (["render", "RUN", "--look", "lager"], ["--look", "lager"]),
    # video
    (["video", "RUN", "--fps", "inf"], ["--fps", "inf", "allowed [0.01, 1000] frames per second"]),
    (["video", "RUN", "--fps", "nan"], ["--fps", "nan"]),
    (["video", "RUN", "--fps", "0"], ["--fps", "0"]),
    (["video", "RUN", "--fps", "1e-300"], ["--fps", "1e-300"]),
    (["video", "RUN", "--fps", "1e9"], ["--fps", "1e9"]),
    (["video", "RUN", "--out", ""], ["--out", "empty"]),
    (["video", "RUN", "--render-dir", ""], ["--render-dir", "empty"]),
    (["video", "RUN", "--camera", ""], ["--camera", "empty"]),
    (["video", "RUN", "--camera", "../.."], ["render-camera/composite: no rendered frames"]),
    (["video", "RUN", "--layer", ""], ["--layer ''", "allowed: liquid"]),
    # verify
    (["verify", ""], ["run_dir", "empty"]),
    # bench
    (["bench", "--sizes", "abc"], ["--sizes", "'abc' is not a whole number of particles"]),
    (["bench", "--sizes", "0"], ["--sizes", "0 is out of range; allowed 1000 to 2000000 particles"]),
    (["bench", "--sizes", "-5"], ["--sizes", "'-5' is not a whole number"]),
    (["bench", "--sizes", "99999999999999999999"], ["--sizes", "allowed 1000 to 2000000"]),
    (["bench", "--sizes", ""], ["--sizes", "give 1 to 16 particle counts"]),
    (["bench", "--sizes", "1000,,2000"], ["--sizes", "'' is not a whole number"]),
    (["bench", "--sim-time", "inf"], ["--sim-time", "inf", "allowed (0, 60] seconds"]),
    (["bench", "--sim-time", "0"], ["--sim-time", "0"]),
    (["bench", "--threads", "99999999999999999999999"], ["--threads", "allowed 0 (all cores) to 1024"]),
    (["bench", "--repeats", "0"], ["--repeats", "allowed 1 to 100"]),
    (["bench", "--bubbles", "abc"], ["--bubbles", "'abc' is not a whole number of bubbles"]),
    (["bench", "--bubbles", "99"], ["--bubbles", "99 is out of range; allowed 100 to 2000000 bubbles"]),
    (["bench", "--bubble-steps", "0"], ["--bubble-steps", "allowed 1 to 100000"]),
    (["bench", "--flow-time", "-1"], ["--flow-time", "allowed [0, 60] seconds"]),
    (["bench", "--flow-time", "nan"], ["--flow-time", "allowed [0, 60] seconds"]),
    (["bench", "--repeats", "99999999999999999999999"], ["--repeats", "allowed 1 to 100"]),
    (["bench", "--every", "nan"], ["--every", "nan"]),
    (["bench", "--every", "inf"], ["--every", "inf"]),
    (["bench", "--every", "1e-320"], ["--every", "1e-320"]),  # an infinite count of intervals: a traceback
    (["bench", "--until", "inf"], ["--until", "inf"]),
    (["bench", "--json", ""], ["--json", "empty"]),
    (["bench", "--scene", ""], ["--scene", "empty"]),
    (["bench", "--scene", "SCENE", "--json", "RUN"], ["cannot write --json", "a directory"]),
    (["bench", "--scene", "SCENE", "--json", "RUN/no/such/folder.json"], ["cannot write --json", "no folder"]),
    # any subcommand
    (["run", "SCENE\x00"], ["NUL"]),
    (["nonsense"], ["invalid choice: 'nonsense'"]),
    ([], ["the following arguments are required: command"]),
]


@pytest.mark.parametrize("argv,words", BAD, ids=[" ".join(a)[:60] or "(none)" for a, _ in BAD])
def test_bad_argument_is_refused_with_a_message(argv, words, tiny_run, scene_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may land in the test's folder
    argv = [a.replace("SCENE", str(scene_file)).replace("RUN", str(tiny_run)) for a in argv]
    rc, out, err = froth_main(*argv)
    assert rc in (1, 2), (rc, err)
    assert "Traceback" not in err + out, err
    for w in words:
        assert w in err, (w, err)
    assert not list(tmp_path.iterdir()), "a refused command wrote nothing"
    if argv and argv[0] in ("bench", "run", "check", "surface", "plot", "render", "video", "verify"):
        assert rc == 2 or "cannot write" in err


def test_a_run_with_the_largest_seed_and_thread_limit_runs(scene_file, tmp_path):
    """The bounds themselves are allowed: seed 2^64-1 reaches the engine as a u64."""
    rc, out, err = froth_main("run", scene_file, "--seed", str(2**64 - 1), "--threads", "1", "--until", "0.05",
                              "--out", tmp_path / "r", "--quiet")
    assert rc == 0, err
    assert "2 frames" in out


def test_bench_report_interval_shorter_than_a_step_reports_every_step(scene_file):
    """`--every` below the time step used to cut every step to the report interval (1e-9 s: a
    million steps per millisecond simulated); the scene's own steps are taken and each is
    reported."""
    from froth.bench import run_scene

    res = run_scene(str(scene_file), False, 0.003, 1, 1e-9)
    rows = res["rows"]
    assert abs(rows[-1]["time"] - 0.003) < 1e-12
    assert [r["steps"] for r in rows] == list(range(1, len(rows) + 1))
    assert 3 <= len(rows) <= 30, len(rows)


def test_names_of_bytes_that_are_not_utf8_are_refused_where_the_engine_reads_them(tiny_run, tmp_path):
    """A file name of bytes that are not UTF-8 reaches Python as surrogate escapes, which the
    engine's bindings could not take (UnicodeEncodeError); `surface` and `plot`, which read in
    Python, take such a run directory."""
    import os
    import shutil
    import subprocess
    import sys

    odd = tmp_path / os.fsdecode(b"run-\xff")
    shutil.copytree(tiny_run, odd)
    scene = tmp_path / os.fsdecode(b"s\xfe.toml")
    scene.write_text(TINY_RUN)
    cases = [
        (["verify", odd], 2, "the run's scene"),
        (["render", odd, "--size", "16", "--spp", "1", "--quiet"], 2, "not UTF-8"),
        (["video", odd], 2, "no rendered frames"),
        (["check", scene], 2, "scene"),
        (["run", scene, "--out", tmp_path / "r"], 2, "not UTF-8"),
        (["run", tmp_path / "tiny.toml", "--out", tmp_path / os.fsdecode(b"r\xff")], 2, "--out"),
        (["check", tmp_path / "tiny.toml", "--set", os.fsdecode(b"liquid.particle_radius=\xff")], 2, "--set"),
        (["surface", odd, "--quiet"], 0, ""),
        (["plot", odd, "--times", "0.1"], 0, ""),  # its title is the folder's name
    ]
    (tmp_path / "tiny.toml").write_text(TINY_RUN)
    for args, code, words in cases:
        rc, out, err = froth_main(*args)
        assert rc == code and words in out + err and "Traceback" not in err, (args, rc, out, err)
    # The same through a real command line, which gives Python the bytes.
    p = subprocess.run([sys.executable, "-m", "froth.cli", "verify", os.fsencode(odd)], capture_output=True)
    assert p.returncode == 2 and b"not UTF-8" in p.stdout and b"Traceback" not in p.stderr, p


def test_output_into_a_closed_pipe_ends_quietly():
    """`froth scenes | head -1`: the reader leaves before froth writes. froth said "froth:
    Broken pipe" on stderr; it must stop without a word, with SIGPIPE's exit status, 141."""
    import subprocess
    import sys

    for args in (["scenes"], ["--help"], ["run", "--help"]):
        p = subprocess.Popen([sys.executable, "-m", "froth.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        p.stdout.close()  # before the interpreter has started: every write meets a closed pipe
        err = p.stderr.read().decode()
        rc = p.wait(timeout=60)
        assert err == "", (args, err)
        assert rc in (0, 141), (args, rc)
    p = subprocess.Popen([sys.executable, "-m", "froth.cli", "scenes"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    assert (p.wait(timeout=60), p.stderr.read()) == (141, b"")


def test_a_folder_named_like_a_shipped_scene_does_not_hide_it(tmp_path, monkeypatch):
    """`froth run ale` in a directory holding an `ale/` folder (an earlier run's output) took the
    folder for the scene file and failed; the shipped scene is meant."""
    from froth.scenes_index import SCENES_DIR, scene_path

    monkeypatch.chdir(tmp_path)
    (tmp_path / "ale").mkdir()
    assert scene_path("ale") == SCENES_DIR / "ale.toml"
    (tmp_path / "mine").write_text("")  # a file of that name is the user's own scene file
    assert str(scene_path("mine")) == "mine"
