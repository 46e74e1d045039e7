"""The command line, fuzzed in this process (`froth.cli.main(argv)`): random argument lists for
every subcommand (unicode, huge, negative and not-a-number values, empty strings, garbage files
and garbage run directories made here) never let an exception out of `main` but SystemExit 0, 1
or 2 (argparse), never print a traceback, and each takes a bounded time.

`run` and `bench` are given only invalid values or tiny valid ones (`--until 0.01` on a tiny
scene), `render` a 16-pixel, 1-sample image, so no example simulates or renders for long.

Default: 2,000 examples, the same every time (derandomized; about 20 s on 2 cores). More,
random ones:

    FROTH_FUZZ_EXAMPLES=10000 .venv/bin/python -m pytest -q tests/test_cli_fuzz.py

(about a minute on 2 cores); `FROTH_FUZZ_SECONDS` (default 30) is the time one example may take
before it counts as a hang.
"""

import contextlib
import io
import math
import os
import shutil
import signal
import struct
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import TINY_RUN, froth_main
from froth.scenes_index import shipped_scenes

EXAMPLES = int(os.environ.get("FROTH_FUZZ_EXAMPLES", "2000"))
# A hang ends its example (SIGALRM), not the whole test run.
SECONDS_PER_EXAMPLE = float(os.environ.get("FROTH_FUZZ_SECONDS", "30"))


class Hang(BaseException):
    """An example that ran past SECONDS_PER_EXAMPLE (BaseException: nothing in main catches it)."""


# ---------------------------------------------------------------------------------------------
# The files the fuzzer points at, made once.


class Place:
    def __init__(self, root):
        self.root = root


@pytest.fixture(scope="module")
def place(tmp_path_factory, tiny_run):
    root = tmp_path_factory.mktemp("fuzz")
    pl = Place(root)
    rng = np.random.default_rng(11)
    # A tiny valid scene, its valid run (with rendered frames for `video`), and copies to damage.
    (root / "tiny.toml").write_text(TINY_RUN)
    valid = root / "valid"
    shutil.copytree(tiny_run, valid)
    rc, _, err = froth_main("render", valid, "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet")
    assert rc == 0, err

    def damaged(name, how):
        d = root / name
        shutil.copytree(valid, d)
        how(d)
        return d

    def garbage_frames(d):
        for p in d.glob("*_*.ply"):
            data = p.read_bytes()
            end = data.index(b"end_header\n") + 11
            p.write_bytes(data[:end] + rng.bytes(len(data) - end))
        for p in d.glob("*.vtu"):
            p.write_bytes(rng.bytes(p.stat().st_size))

    def nan_frames(d):
        for p in d.glob("liquid_*.ply"):
            data = p.read_bytes()
            end = data.index(b"end_header\n") + 11
            p.write_bytes(data[:end] + struct.pack("<f", math.nan) + data[end + 4:])

    def everything_garbage(d):
        for p in d.rglob("*"):
            if p.is_file():
                p.write_bytes(rng.bytes(int(rng.integers(0, 2 * p.stat().st_size + 2))))

    def everything_empty(d):
        for p in d.rglob("*"):
            if p.is_file():
                p.write_bytes(b"")

    def no_scene(d):
        (d / "scene.toml").unlink()

    def frames_are_folders(d):
        for p in list(d.glob("liquid_*.ply")) + list(d.glob("render/liquid/*.png")) + [d / "stats.csv"]:
            p.unlink()
            p.mkdir()

    def tampered_headers(d):
        for p in d.glob("*_*.ply"):
            p.write_bytes(p.read_bytes().replace(b"element vertex", b"element vertex 99999999999 ", 1))
        (d / "stats.csv").write_text("frame,time\n1e400,nan\n-1,1\n")
        (d / "scene.toml").write_text("version = 1\n[liquid]\nparticle_radius = -1\n[simulation]\nfps = 0\n")

    def huge_coordinates(d):
        for p in d.glob("*_*.ply"):
            data = p.read_bytes()
            end = data.index(b"end_header\n") + 11
            p.write_bytes(data[:end] + struct.pack("<fff", 3e38, -3e38, 1e30) + data[end + 12:])

    pl.run_dirs = [
        valid,
        damaged("garbage-frames", garbage_frames),
        damaged("nan-frames", nan_frames),
        damaged("all-garbage", everything_garbage),
        damaged("all-empty", everything_empty),
        damaged("no-scene", no_scene),
        damaged("folders", frames_are_folders),
        damaged("tampered", tampered_headers),
        damaged("huge", huge_coordinates),
        root / "empty-dir",
        root / "tiny.toml",  # a file, not a directory
        root / "missing",
        root / "ünïcödé ☃",
        root / os.fsdecode(b"not-utf8-\xff"),  # a name of bytes that are not UTF-8, as a command line brings it
    ]
    (root / "empty-dir").mkdir()
    (root / "ünïcödé ☃").mkdir()
    shutil.copytree(valid, root / os.fsdecode(b"not-utf8-\xff"))
    (root / os.fsdecode(b"not-utf8-\xff.toml")).write_text(TINY_RUN)
    # Scene files: the tiny one and garbage ones.
    scenes = {"garbage.toml": rng.bytes(300), "empty.toml": b"", "nul.toml": b"name = \"a\x00b\"\n",
              "latin1.toml": "name = 'bière'\n".encode("latin-1"), "deep.toml": b"[" * 5000,
              "huge-numbers.toml": TINY_RUN.replace('"10 mm"', "1e308").encode(),
              "unit-garbage.toml": TINY_RUN.replace('"10 mm"', '"10 parsecs"').encode()}
    for name, data in scenes.items():
        (root / name).write_bytes(data)
    (root / "a-folder.toml").mkdir()
    pl.scenes = [root / "tiny.toml", *(root / n for n in scenes), root / "a-folder.toml", root / "missing.toml",
                 root / os.fsdecode(b"not-utf8-\xff.toml")]
    # Where outputs may go: new folders, a regular file, below a regular file.
    pl.outputs = [root / "outs" / "a", root / "outs" / "b.mp4", root / "tiny.toml", root / "tiny.toml" / "below",
                  root / "empty-dir", root / "outs" / "ü ☃", root / "outs" / os.fsdecode(b"\xfe\xff")]
    pl.cwd = root / "cwd"
    pl.cwd.mkdir()
    return pl


# ---------------------------------------------------------------------------------------------
# Strategies


WEIRD = ["", " ", "-", "--", "-1", "0", "1", "nan", "NaN", "inf", "-inf", "+inf", "1e308", "1e-308", "4e-324",
         "99999999999999999999999", "-99999999999999999999999", "18446744073709551616", "1_000", "0x10", "1e",
         "١٢٣", "½", "∞", "\udcff", "\u202e", "\x7f", "a\nb", ":", "::", ",", "1,", ",1",
         "0:2", "2:0", "0:2:0", "-1:-5", "0:99999999999999999999", "64x64", "64x", "x64", "16x16x16", "0x0",
         "../..", "/", ".", "~", "$HOME", "%s", "{}", "\\", "\x00"]
# Bytes that are not UTF-8 reach Python as surrogate escapes (U+DC80 to U+DCFF).
not_utf8 = st.lists(st.one_of(st.characters(), st.integers(0xDC80, 0xDCFF).map(chr)), min_size=1, max_size=8).map("".join)
# Long ones made on the way, so that a failing example's strategy prints short.
long = st.sampled_from([300, 5000]).flatmap(lambda n: st.sampled_from(["x" * n, "9" * n, "1," * n]))
text = st.one_of(st.sampled_from(WEIRD), st.text(max_size=20), st.text(alphabet="0123456789.:,-+xe", max_size=12), not_utf8, long)
number = st.one_of(st.sampled_from(WEIRD),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.integers(min_value=-(2**70), max_value=2**70).map(str))
invalid_seconds = st.one_of(st.sampled_from(["nan", "inf", "-inf", "0", "-1", "1e7", "1e300", "", "soon", "\udcff"]),
                            st.floats(max_value=0.0).map(repr), st.floats(min_value=1e6, exclude_min=True).map(repr))
safe_threads = st.one_of(st.sampled_from(["0", "1", "2"]), st.sampled_from(["-1", "1025", "99999999999999999999", "x", ""]))


def flags(names):
    return st.lists(st.sampled_from(names), max_size=3)


def options(pairs):
    """A list of `--option value` pairs drawn from (option, value strategy)."""
    return st.lists(st.sampled_from(range(len(pairs))).flatmap(lambda i: pairs[i][1].map(lambda v, i=i: [pairs[i][0], v])),
                    max_size=4).map(lambda xs: [a for x in xs for a in x])


# Names that would start real work: a shipped scene simulates at full resolution, a bare
# `bench` benchmarks for minutes.
SHIPPED = set(shipped_scenes())
COMMANDS = {"run", "scenes", "surface", "plot", "measure", "render", "video", "check", "verify", "bench", "export"}


def argv_strategy(pl):
    # Mostly the files made for it (each branch of one_of is about as likely as the others).
    dirs = st.sampled_from([str(p) for p in pl.run_dirs] + ["", "."])
    run_dir = st.one_of(dirs, dirs, dirs, text)
    scenes = st.sampled_from([str(p) for p in pl.scenes] + ["no-such-scene", "", "."])
    scene = st.one_of(scenes, scenes, text.filter(lambda s: s.strip() not in SHIPPED))
    frames = st.one_of(text, st.sampled_from(["0", "1", "2", "0:2", "1:", ":1", "0:2:2", "0,2", "5", "2:1"]))
    times = st.one_of(text, number, st.sampled_from(["0", "0.05", "0,0.1", "0.1,0.05,0", "100"]))
    out = st.sampled_from([str(p) for p in pl.outputs] + ["", "."])
    sets = st.one_of(text, st.tuples(text, text).map("=".join),
                     st.tuples(st.sampled_from(["liquid.particle_radius", "simulation.fps", "simulation.end_time",
                                                "emitter.0.speed", "bubbles.source.0.rate", "output.formats", "name"]),
                               st.sampled_from(["", "big", "nan", "inf", "-1", "[1,", "\"x\"", "1 parsec", "\udcff"]))
                     .map("=".join))
    tiny = str(pl.root / "tiny.toml")

    run = st.tuples(scene, options([("--out", out), ("--until", invalid_seconds | st.just("0.01")),
                                    ("--threads", safe_threads), ("--seed", number), ("--set", sets)]),
                    flags(["--preview", "--quiet", "--help"])).map(
        lambda t: ["run", t[0], "--until", "0.01", "--quiet", *t[1], *t[2]])
    check = st.tuples(scene, options([("--set", sets)]), flags(["--preview"])).map(lambda t: ["check", t[0], *t[1], *t[2]])
    surface = st.tuples(run_dir, options([("--frames", frames)]), flags(["--force", "--quiet"])).map(
        lambda t: ["surface", t[0], "--quiet", *t[1], *t[2]])
    plot = st.tuples(run_dir, options([("--times", times)])).map(lambda t: ["plot", t[0], *t[1]])
    # --json: anywhere but the tiny scene the other examples read.
    json_out = st.sampled_from([str(p) for p in pl.outputs if p != pl.root / "tiny.toml"] + ["", "."])
    measure = st.tuples(st.lists(run_dir, min_size=1, max_size=2), options([("--json", json_out)])).map(
        lambda t: ["measure", *t[0], *t[1]])
    render = st.tuples(run_dir, options([("--look", text | st.sampled_from(["ale", "stout"])), ("--layers", text | st.just("bubbles,glass")),
                                         ("--frames", frames), ("--camera", text | st.just("default")), ("--out", out),
                                         ("--size", st.sampled_from(["16", "16x16"]) | text.filter(lambda s: not _valid_size(s))),
                                         ("--spp", st.just("1") | number.filter(lambda s: not _valid_spp(s)))]),
                       flags(["--preview", "--force", "--quiet"])).map(
        lambda t: ["render", t[0], "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet", *t[1], *t[2]])
    video = st.tuples(run_dir, options([("--layer", text | st.just("liquid")), ("--camera", text), ("--render-dir", run_dir),
                                        ("--out", out), ("--fps", number)])).map(lambda t: ["video", t[0], *t[1]])
    verify = run_dir.map(lambda d: ["verify", d])
    usd = st.one_of(out, text, st.sampled_from([str(pl.root / "outs" / "s.usda"), str(pl.root / "outs" / "s.usdz")]))
    export = st.tuples(run_dir, options([("--usd", usd), ("--frames", frames)])).map(lambda t: ["export", t[0], "--quiet", *t[1]])
    # bench: either profiling the tiny scene for 0.01 s, or the benchmark with one bad value at least.
    bench_scene = st.tuples(options([("--every", number), ("--threads", safe_threads), ("--json", out),
                                     ("--until", invalid_seconds | st.just("0.01"))]), flags(["--preview"])).map(
        lambda t: ["bench", "--scene", tiny, "--until", "0.01", *t[0], *t[1]])
    bad_bench = st.sampled_from([("--sizes", text.filter(lambda s: not _valid_sizes(s))), ("--sim-time", invalid_seconds),
                                 ("--repeats", st.sampled_from(["0", "-1", "101", "x", "", "1e3"])),
                                 ("--threads", st.sampled_from(["-1", "1025", "x"])), ("--every", invalid_seconds)]).flatmap(
        lambda p: p[1].map(lambda v, o=p[0]: [o, v]))
    bench_sizes = st.tuples(options([("--sizes", st.just("1000")), ("--json", out), ("--scene", scene.filter(lambda s: s != tiny))]),
                            bad_bench, flags(["--no-peer", "--preview"])).map(lambda t: ["bench", *t[0], *t[2], *t[1]])
    listing = st.lists(text, max_size=2).map(lambda xs: ["scenes", *xs])
    nonsense = st.lists(text.filter(lambda s: s.strip() not in SHIPPED | COMMANDS), max_size=3)
    return st.one_of(run, check, surface, plot, measure, render, video, verify, export,
                     st.one_of(bench_scene, bench_sizes).map(list),
                     st.one_of(listing, nonsense).map(list))


def _valid_size(s):
    try:
        parts = [int(x) for x in s.lower().split("x")]
    except ValueError:
        return False
    return 0 < len(parts) <= 2 and all(16 <= p <= 8192 for p in parts) and parts != [16] and parts != [16, 16]


def _valid_spp(s):
    try:
        return 1 < int(s.strip()) <= 65536
    except ValueError:
        return False


def _valid_sizes(s):
    """Whether `bench --sizes s` would be taken (it would then benchmark for minutes)."""
    items = s.split(",")
    return 0 < len(items) <= 16 and all(x.strip().isascii() and x.strip().isdigit() and len(x.strip()) <= 7
                                        and 1000 <= int(x) <= 2_000_000 for x in items)


# ---------------------------------------------------------------------------------------------


def call(argv):
    def hang(signum, frame):
        raise Hang(f"ran past {SECONDS_PER_EXAMPLE} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, SECONDS_PER_EXAMPLE)
    try:
        return froth_main(*argv)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def test_fuzzed_command_line_never_escapes_main(place, monkeypatch):
    monkeypatch.chdir(place.cwd)
    slowest = [0.0, None]

    @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize="FROTH_FUZZ_EXAMPLES" not in os.environ,
              suppress_health_check=list(HealthCheck), print_blob=True)
    @given(argv=argv_strategy(place))
    def one(argv):
        t0 = time.perf_counter()
        rc, out, err = call(argv)
        dt = time.perf_counter() - t0
        if dt > slowest[0]:
            slowest[:] = [dt, argv]
        assert rc in (0, 1, 2), (rc, err[-2000:])
        assert "Traceback" not in err and "Traceback" not in out, err[-4000:]
        if rc != 0 and argv and argv[0] not in ("scenes",):
            assert err.strip(), "a refusal says why"

    with contextlib.redirect_stderr(io.StringIO()):  # tqdm and warnings from third parties
        one()
    print(f"{EXAMPLES} examples; slowest {slowest[0]:.2f} s: {slowest[1]!r}")
