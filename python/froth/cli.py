"""The ``froth`` command.

Bad input never ends in a traceback: every option is checked here (argparse prints the option,
the value and what is allowed, exit 2), and what the commands find wrong with a scene or a run
directory comes back as `SceneError` or `RunDirError` (exit 2) with the file and what is wrong;
a file that cannot be written is exit 1, a simulation that diverges 3.
"""

from __future__ import annotations

import argparse
import io
import math
import sys

EXIT_SCENE = 2
EXIT_SIM = 3
EXIT_IO = 1

U64_MAX = 2**64 - 1
MAX_THREADS = 1024
MAX_TIMES = 12

# What a command imports beyond the core install (numpy, tqdm), and the extra of pyproject.toml
# that brings each module: with only the core, such a command says what to install before it
# starts (exit 2, as for a missing bpy or Mitsuba before), never a traceback.
EXTRA_OF = {"matplotlib": "plot", "mitsuba": "render", "drjit": "render", "pysplashsurf": "render",
            "imageio_ffmpeg": "render", "PIL": "render", "bpy": "blender", "pxr": "usd", "dask": "cluster",
            "distributed": "cluster"}


def _needs(args) -> list[str]:
    """The modules beyond the core that the command of `args` imports."""
    if args.command == "render":  # surfaces made on the way, Mitsuba's inside test, PNGs; Cycles by default
        return ["mitsuba", "pysplashsurf", "PIL"] + (["bpy"] if (args.renderer or "cycles") == "cycles" else [])
    return {"surface": ["pysplashsurf"], "video": ["imageio_ffmpeg", "PIL"], "plot": ["matplotlib"],
            "validate": ["matplotlib"], "export": ["pxr"], "blender": ["bpy", "pxr", "PIL"], "wedge": ["distributed", "matplotlib", "PIL"],
            "bench": ["matplotlib"] if getattr(args, "plot", None) else []}.get(args.command, [])


def _extra_message(command: str, modules: list[str]) -> str:
    """What `froth COMMAND` needs that is not installed here (`modules`), and how to install it."""
    if "matplotlib" in modules:  # the plot extra's matplotlib brings Pillow too
        modules = [m for m in modules if m != "PIL"]
    extras = list(dict.fromkeys(EXTRA_OF[m] for m in modules))
    then = "pip install 'froth[render]' and " if "render" in extras else ""
    if "blender" in extras:
        extras = [e for e in extras if e != "render"]  # the blender extra brings the render extra
        if sys.version_info[:2] != (3, 11):
            v = ".".join(map(str, sys.version_info[:2]))
            what = ": Cycles, the default renderer, needs" if command == "render" else " needs"
            return (f"froth {command}{what} Blender's bpy 5.0.1, which needs Python 3.11 (this is {v})"
                    + (f": {then}render with --renderer mitsuba" if command == "render" else ""))
        if command == "render":
            return (f"froth render: Cycles, the default renderer, needs Blender's bpy 5.0.1: pip install 'froth[blender]' "
                    f"(the blender extra; it brings the render extra too), or {then}render with --renderer mitsuba")
    names = extras[0] if len(extras) == 1 else ", ".join(extras[:-1]) + " and " + extras[-1]
    return (f"froth {command} needs the {names} extra{'s' if len(extras) > 1 else ''}: "
            f"pip install 'froth[{','.join(extras)}]'")


def _missing(args) -> str | None:
    import importlib.util

    gone = [m for m in _needs(args) if importlib.util.find_spec(m) is None]
    return _extra_message(args.command, gone) if gone else None


def _kv(s: str) -> tuple[str, str]:
    if "=" not in s:
        raise argparse.ArgumentTypeError(f"--set wants KEY=VALUE (e.g. liquid.particle_radius=0.003), got '{s}'")
    k, v = s.split("=", 1)
    if not k.strip():
        raise argparse.ArgumentTypeError(f"--set '{s}': the key is empty")
    return k.strip(), v.strip()


def _whole(lo: int, hi: int, what: str, note: str = ""):
    """An argparse type: a whole number in [lo, hi]."""

    def parse(s: str) -> int:
        t = s.strip()
        if not (t.isascii() and (t.isdigit() or (t[:1] in "+-" and t[1:].isdigit()))):
            raise argparse.ArgumentTypeError(f"'{s}' is not a whole number; allowed {lo}{note} to {hi} {what}")
        if len(t.lstrip("+-")) > 30:  # beyond every limit here; int() of it is no question
            raise argparse.ArgumentTypeError(f"'{s[:40]}...' is out of range; allowed {lo}{note} to {hi} {what}")
        v = int(t)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is out of range; allowed {lo}{note} to {hi} {what}")
        return v

    return parse


def _number(lo: float, hi: float, what: str, low_open: bool = True):
    """An argparse type: a finite number in (lo, hi] (or [lo, hi])."""

    def parse(s: str) -> float:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{s}' is not a number of {what}") from None
        ok = math.isfinite(v) and (v > lo if low_open else v >= lo) and v <= hi
        if not ok:
            raise argparse.ArgumentTypeError(f"{s.strip()}: out of range; allowed {'(' if low_open else '['}{lo:g}, {hi:g}] {what}")
        return v

    return parse


def _text(what: str):
    """An argparse type: a non-empty string (a path, a name, a list)."""

    def parse(s: str) -> str:
        if not s.strip():
            raise argparse.ArgumentTypeError(f"{s!r}: empty; give {what}")
        return s

    return parse


def _times(s: str) -> list[float]:
    items = [x.strip() for x in s.split(",")]
    if not any(items) or len(items) > MAX_TIMES:
        raise argparse.ArgumentTypeError(f"'{s}': give 1 to {MAX_TIMES} times in seconds, comma separated (e.g. 0.5,1,2)")
    out = []
    for x in items:
        try:
            v = float(x)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{s}': '{x}' is not a number of seconds") from None
        if not (math.isfinite(v) and v >= 0):
            raise argparse.ArgumentTypeError(f"'{s}': {x} s is out of range; allowed 0 or more seconds")
        out.append(v)
    return out


def _sizes(s: str) -> list[int]:
    from froth.bench import parse_sizes

    try:
        return parse_sizes(s)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _bubble_sizes(s: str) -> list[int]:
    from froth.bench import parse_sizes, BUBBLE_MIN, BUBBLE_MAX

    try:
        return parse_sizes(s, BUBBLE_MIN, BUBBLE_MAX, "bubbles")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def parser() -> argparse.ArgumentParser:
    from froth.bench import MAX_SIZE, MIN_SIZE, BUBBLE_MIN, BUBBLE_MAX

    threads = _whole(0, MAX_THREADS, "threads", " (all cores)")
    seconds = _number(0.0, 1e6, "seconds")
    path = _text("a path")
    frames = _text("frames as A:B, A:B:STEP, N or a comma list")
    p = argparse.ArgumentParser(prog="froth", description="Simulate bubbling and frothing liquids (SI units).")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="simulate a scene and write its frames")
    r.add_argument("scene", nargs="?", type=_text("a scene name or file"), help="a shipped scene name (see `froth scenes`) or a scene file")
    r.add_argument("--resume", metavar="RUN_DIR", type=path,
                   help="continue the run in RUN_DIR from its newest checkpoint, with its own scene (no SCENE, --out, --set, --preview, --until or --seed)")
    r.add_argument("--out", type=path, help="run directory (default: out/NAME[-preview])")
    r.add_argument("--preview", action="store_true", help="use the scene's preview resolution")
    r.add_argument("--until", type=seconds, help="simulate until this time [s], (0, 1e6]")
    r.add_argument("--threads", type=threads, default=0, help=f"worker threads (0 = all cores, at most {MAX_THREADS})")
    r.add_argument("--seed", type=_whole(0, U64_MAX, "(a 64-bit seed)"), help="seed of every random generator, 0 to 2^64-1")
    r.add_argument("--set", dest="sets", type=_kv, action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene parameter by its dotted name, e.g. liquid.particle_radius=3mm")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    sub.add_parser("scenes", help="list the shipped scenes")

    wd = sub.add_parser("wedge", help="run the variants of a scene (the cross product of --vary) on a Dask cluster, with "
                                      "wedge.csv, a contact sheet and plots (docs/cluster.md)")
    wd.add_argument("scene", type=_text("a scene name or file"), help="a shipped scene name or a scene file")
    wd.add_argument("--vary", action="append", default=[], type=_text("NAME=V1,V2,..."), metavar="NAME=V1,V2,...",
                    help="a parameter by its dotted name and its values (units as in --set; commas inside [...] stay)")
    wd.add_argument("--out", type=path, required=True, help="the wedge's directory: a run directory per variant")
    wd.add_argument("--preview", action="store_true", help="the scene's preview resolution")
    wd.add_argument("--until", type=seconds, help="simulate until this time [s], (0, 1e6]")
    wd.add_argument("--set", dest="sets", type=_kv, action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter fixed for every variant")
    wd.add_argument("--seed", type=_whole(0, U64_MAX, "(a 64-bit seed)"), help="seed of every random generator")
    wd.add_argument("--scheduler", type=_text("a scheduler address"),
                    help="a Dask scheduler's address (tcp://HOST:8786); default: a local cluster on this machine")
    wd.add_argument("--workers", type=_whole(1, 4096, "workers"), help="the local cluster's worker processes (default 1)")
    wd.add_argument("--threads-per-run", type=threads, help="each run's threads (default: this machine's cores / workers)")
    wd.add_argument("--render", action="store_true", help="render each variant's last frame (preview composite) for the sheet")
    wd.add_argument("--gather", action="store_true", help="copy each variant's files back through Dask (no shared filesystem)")
    wd.add_argument("--quiet", action="store_true", help="no progress bar")

    sf = sub.add_parser("surface", help="reconstruct the liquid's surface mesh of every frame (splashsurf)")
    sf.add_argument("run_dir", type=path, help="a run directory written by `froth run`")
    sf.add_argument("--frames", type=frames, help="A:B (inclusive), A:B:STEP, one frame number, or a comma list of these; default: all")
    sf.add_argument("--force", action="store_true", help="redo frames that already have a surface")
    sf.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = sub.add_parser("plot", help="draw a run's bubble counts, gas budget, head, liquid level and bubble sizes")
    pl.add_argument("run_dirs", type=path, nargs="+", metavar="run_dir", help="run directories written by `froth run`")
    pl.add_argument("--compare", type=path, metavar="FILE", help="also one PNG of the runs side by side: head height, generation rate, "
                    "bubbles over time")
    pl.add_argument("--times", type=_times, help=f"times [s] of the bubble-size distributions, comma separated, at most {MAX_TIMES} "
                    "(default: four over the run)")

    me = sub.add_parser("measure", help="the figures docs/reproduction.md sets beside the paper's claims, for one or more runs")
    me.add_argument("run_dirs", type=path, nargs="+", metavar="run_dir", help="run directories written by `froth run`")
    me.add_argument("--json", type=path, help="also write the figures to this JSON file")

    rd = sub.add_parser("render", help="render a run's frames with Cycles (or Mitsuba 3), in layers: liquid, bubbles, foam, glass, composite")
    rd.add_argument("run_dir", type=path, help="a run directory written by `froth run`")
    rd.add_argument("--look", choices=["ale", "stout", "champagne", "water"], help="materials (default: the scene's render.look)")
    rd.add_argument("--layers", type=_text("layers, comma separated"), help="comma separated, of liquid,bubbles,foam,glass,composite (default: all five)")
    rd.add_argument("--preview", action="store_true", help="fast: a small image (320 px) and few samples per pixel (Cycles 8, Mitsuba 12)")
    rd.add_argument("--renderer", choices=["cycles", "mitsuba"], help="Blender's Cycles, denoised (default), or Mitsuba 3's volumetric path tracer")
    rd.add_argument("--denoise", action=argparse.BooleanOptionalAction, default=None,
                    help="Open Image Denoise with albedo and normal passes (Cycles only; default on)")
    rd.add_argument("--frames", type=frames, help="A:B (inclusive), A:B:STEP, one frame number, or a comma list of these; default: all")
    rd.add_argument("--camera", type=_text("a camera name"), help="a camera of the scene's [[render.camera]] (default: its first, else a side view)")
    rd.add_argument("--size", type=_text("N or WxH pixels"), help="N: pixels of the image's longer side (default 960; preview 320), or WxH; 16 to 8192")
    rd.add_argument("--spp", type=_whole(1, 65536, "samples per pixel"),
                    help="samples per pixel (default: Cycles 16, preview 8; Mitsuba 128, preview 12), 1 to 65536")
    rd.add_argument("--force", action="store_true", help="render frames that already have images")
    rd.add_argument("--out", type=path, help="write the layers under this directory (default: RUN_DIR/render, with --camera RUN_DIR/render-NAME)")
    rd.add_argument("--quiet", action="store_true", help="no progress bar")

    from froth.video import MAX_FPS, MIN_FPS

    vd = sub.add_parser("video", help="an MP4 of a run's rendered frames, at the scene's frame rate")
    vd.add_argument("run_dir", type=path, help="a run directory rendered by `froth render`")
    vd.add_argument("--layer", default="composite", help="which layer's frames (default: composite)")
    vd.add_argument("--camera", type=_text("a camera name"), help="the frames rendered with `froth render --camera NAME` (default: those without --camera)")
    vd.add_argument("--render-dir", type=path, help="the frames of `froth render --out DIR` (default: RUN_DIR/render)")
    vd.add_argument("--out", type=path, help="the MP4 file (default: RUN_DIR/LAYER.mp4)")
    vd.add_argument("--fps", type=_number(MIN_FPS, MAX_FPS, "frames per second", low_open=False),
                    help=f"frame rate, {MIN_FPS:g} to {MAX_FPS:g} (default: the scene's simulation.fps)")

    ex = sub.add_parser("export", help="a run directory as one USD stage: liquid, bubbles, surface and solids over time (docs/pipelines.md)")
    ex.add_argument("run_dir", type=path, help="a run directory written by `froth run`")
    ex.add_argument("--usd", type=path, metavar="FILE", help="the stage to write: .usdc (binary), .usda (text) or .usd (default: RUN_DIR/stage.usdc)")
    ex.add_argument("--frames", type=frames, help="A:B (inclusive), A:B:STEP, one frame number, or a comma list of these; default: all")
    ex.add_argument("--quiet", action="store_true", help="no progress bar")

    bl = sub.add_parser("blender", help="a run as a ready-to-render Blender scene (.blend): beer, bubbles instanced on points, "
                                        "foam, glass, camera and lights, streamed from its USD stage (docs/pipelines.md)")
    bl.add_argument("run_dir", type=path, help="a run directory written by `froth run`")
    bl.add_argument("--out", type=path, metavar="FILE.blend", help="the Blender file (default: RUN_DIR/scene.blend)")
    bl.add_argument("--render", type=_whole(0, 10**7, "a frame number"), metavar="FRAME",
                    help="also render this frame with Cycles, to blender_NNNNN.png beside the .blend")
    bl.add_argument("--camera", type=_text("a camera name"), help="a [[render.camera]] of the scene (default: its first)")
    bl.add_argument("--look", choices=["ale", "stout", "champagne", "water"], help="materials (default: the scene's render.look)")
    bl.add_argument("--size", type=_text("N or WxH pixels"), help="of --render's image: N (the longer side of a 4:5 portrait, default 480) or WxH")
    bl.add_argument("--spp", type=_whole(1, 65536, "samples per pixel"), default=16, help="of --render's image (default 16, denoised)")
    bl.add_argument("--quiet", action="store_true", help="no progress bar (the stage's export)")

    c = sub.add_parser("check", help="check a scene file and print every problem")
    c.add_argument("scene", type=_text("a scene name or file"))
    c.add_argument("--preview", action="store_true")
    c.add_argument("--set", dest="sets", type=_kv, action="append", default=[], metavar="KEY=VALUE")

    v = sub.add_parser("verify", help="check a run directory: every frame, index and statistics row; list what is missing or damaged")
    v.add_argument("run_dir", type=path, help="a run directory written by `froth run`")

    va = sub.add_parser("validate", help="the bubble laws against experiments and published correlations: a table, plots and JSON")
    va.add_argument("--out", type=path, default="validation", help="directory for validation.json and the plots (default: validation)")
    va.add_argument("--head", type=_number(0.0, 3600.0, "seconds", low_open=False), default=0.0, metavar="SECONDS",
                    help="also run the head of a settled ale and a stout for this long [s] (300 took 3 min for the ale and 20 for the stout here, beside other runs) "
                         "and compare its half-life with beer foam's; 0 (default): not")

    b = sub.add_parser("bench", help="particle-steps per second, froth beside SPlisHSPlasH")
    b.add_argument("--sizes", type=_sizes, default="25000,50000,100000,200000",
                   help=f"fluid particle counts, comma separated, each {MIN_SIZE} to {MAX_SIZE}")
    b.add_argument("--sim-time", type=_number(0.0, 60.0, "seconds"), default=0.1, help="simulated time per run [s], (0, 60]")
    b.add_argument("--threads", type=threads, default=2, help=f"worker threads (0 = all cores, at most {MAX_THREADS})")
    b.add_argument("--flow-time", type=_number(0.0, 60.0, "seconds", low_open=False), default=0.5,
                   help="then a second run of the dam break's flow, the surge and its impact, this long [s], [0, 60]; 0: the short run only")
    b.add_argument("--repeats", type=_whole(1, 100, "repeats"), default=1, help="alternating repeats per size, 1 to 100")
    b.add_argument("--no-peer", action="store_true", help="do not run SPlisHSPlasH")
    b.add_argument("--json", type=path, help="also write the results to this JSON file")
    b.add_argument("--plot", type=path, help="also draw a PNG: with --sizes the cost per particle-step of both programs against the count; with --scene where the time goes over the run")
    b.add_argument("--scene", type=_text("a scene name or file"), help="instead: profile this scene (name or file), stage by stage, no frames written")
    b.add_argument("--preview", action="store_true", help="with --scene: the preview resolution")
    b.add_argument("--until", type=seconds, help="with --scene: simulate until this time [s]")
    # At least a microsecond: the next report time is a whole number of intervals, and an
    # interval of 1e-320 s made that number infinite (a traceback; tests/test_cli_fuzz.py).
    b.add_argument("--every", type=_number(1e-6, 1e6, "seconds", low_open=False), default=0.5,
                   help="with --scene: report every this many simulated seconds (at least 1e-6)")
    b.add_argument("--bubbles", type=_bubble_sizes, help="instead: the bubble phase in a bubbly box of about N bubbles "
                   f"(comma separated, each {BUBBLE_MIN} to {BUBBLE_MAX}), beside LAMMPS on the raft's contacts")
    b.add_argument("--bubble-steps", type=_whole(1, 100000, "steps"), default=20, help="with --bubbles: timed liquid steps")
    b.add_argument("--bubble-warmup", type=_whole(0, 100000, "steps"), default=5, help="with --bubbles: untimed steps first")
    return p


def _os_message(e: OSError) -> str:
    """An OSError in one line, naming the file."""
    if e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    if e.strerror:  # OSError(errno, message): froth's own, the message names the file
        return e.strerror
    return str(e).splitlines()[0] if str(e) else type(e).__name__


def _safe_streams() -> None:
    # A path given as bytes that are not UTF-8 comes in with surrogate escapes; echoing it back
    # must not fail after the work is done.
    for stream in (sys.stdout, sys.stderr):
        if isinstance(stream, io.TextIOWrapper) and stream.errors == "strict":
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, io.UnsupportedOperation):
                pass


def _reader_gone() -> int:
    """The reader of froth's output left (`froth scenes | head -1`): stop without a word, as a
    Unix tool stopped by SIGPIPE does (exit 128 + 13). What is still buffered goes nowhere, so
    that the interpreter's last flush does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, io.UnsupportedOperation):  # not a file descriptor (in-process)
        pass
    return 141


def _engine_args(args) -> None:
    """What the engine reads must be UTF-8 (a file name of other bytes comes as surrogate
    escapes): RunDirError naming the argument, not a UnicodeEncodeError from the bindings."""
    from froth.frames import engine_text

    if getattr(args, "scene", None) is not None:
        engine_text(args.scene, "scene")
    for k, v in getattr(args, "sets", []):
        engine_text(f"{k}={v}", "--set")
    if args.command == "run" and args.out is not None:
        engine_text(args.out, "--out")


def main(argv: list[str] | None = None) -> int:
    _safe_streams()
    argv = list(sys.argv[1:] if argv is None else argv)
    for i, a in enumerate(argv):
        if "\x00" in a:  # only possible in-process: no command line can hold one
            print(f"froth: argument {i + 1} ({a!r}) holds a NUL character; no file or value can", file=sys.stderr)
            return EXIT_SCENE
    args = parser().parse_args(argv)
    missing = _missing(args)
    if missing:
        print(missing, file=sys.stderr)
        return EXIT_SCENE
    from froth import _froth
    from froth.frames import RunDirError
    from froth.run import ResumeError
    from froth.scenes_index import UnknownSceneError

    try:
        if args.command in ("run", "check", "bench"):
            _engine_args(args)
        if args.command == "scenes":
            from froth.scenes_index import shipped_scenes

            for name, desc in shipped_scenes().items():
                print(f"{name:12s} {desc}")
            return 0
        if args.command == "check":
            from froth.scenes_index import scene_path

            path = scene_path(args.scene)
            sc = _froth.load_scene(str(path), args.sets, args.preview)
            # The size estimate `froth run` refuses with, before anything is allocated.
            size = sc.estimate()
            if size["refused"]:
                print(f"froth: {path}: {size['refused']}", file=sys.stderr)
                return EXIT_SCENE
            counts = {what: n for what, n, _, _ in size["parts"]}
            liquid = counts.get("liquid particles", 0)
            bubbles = sum(n for what, n in counts.items() if "bubbles" in what)
            print(f"{path}: ok ({sc.name or path.stem}: {sc.end_time:g} s at {sc.fps:g} frames/s; at most about "
                  f"{liquid:.3g} particles, {bubbles:.3g} bubbles, {size['bytes'] / 1e9:.3g} GB)")
            return 0
        if args.command == "verify":
            from froth.verify import verify

            problems = verify(args.run_dir)
            for line in problems:
                print(line)
            if problems:
                print(f"froth: {args.run_dir}: {len(problems)} problem{'s' if len(problems) > 1 else ''}", file=sys.stderr)
                return EXIT_SCENE
            print(f"{args.run_dir}: ok")
            return 0
        if args.command == "surface":
            from froth.surface import surfaces

            done = surfaces(args.run_dir, args.frames, args.force, progress=not args.quiet)
            print(f"froth: {len(done)} surface meshes written to {args.run_dir}")
            return 0
        if args.command == "render":
            from froth.render import render

            done = render(args.run_dir, look=args.look, layers=args.layers, preview=args.preview, frames=args.frames,
                          camera=args.camera, force=args.force, progress=not args.quiet, size=args.size, spp=args.spp,
                          out=args.out, renderer=args.renderer, denoise=args.denoise)
            where = done[0].parents[1] if done else (args.out or args.run_dir)
            print(f"froth: {len(done)} images written to {where}")
            return 0
        if args.command == "blender":
            from froth.blender import build_blend

            blend, image = build_blend(args.run_dir, args.out, args.render, camera=args.camera, look=args.look,
                                       size=args.size, spp=args.spp, progress=not args.quiet)
            print(f"froth: {blend}" + (f" and {image}" if image else ""))
            return 0
        if args.command == "export":
            from froth.usd import export_usd

            print(f"froth: {export_usd(args.run_dir, args.usd, args.frames, progress=not args.quiet)}")
            return 0
        if args.command == "video":
            from froth.video import video

            path, n = video(args.run_dir, layer=args.layer, camera=args.camera, out=args.out, fps=args.fps,
                            render_dir_=args.render_dir)
            print(f"froth: {n} frames -> {path}")
            return 0
        if args.command == "plot":
            from froth.plot import compare, plot

            for d in args.run_dirs:
                for p in plot(d, args.times):
                    print(p)
            if args.compare:
                print(compare(args.run_dirs, args.compare))
            return 0
        if args.command == "measure":
            from froth.reproduction import report, summary, to_json

            rows = [summary(d) for d in args.run_dirs]
            for line in report(rows):
                print(line)
            if args.json:
                from froth.frames import write_atomic

                write_atomic(args.json, to_json(rows).encode())
            return 0
        if args.command == "validate":
            from froth.validate import report, validate

            results = validate(args.out, head_seconds=args.head, progress=lambda m: print(m, file=sys.stderr, flush=True))
            for line in report(results):
                print(line)
            bad = list(dict.fromkeys(r["case"] + (f" ({r['preset']})" if "preset" in r else "") for r in results if not r["ok"]))
            print(f"froth: {args.out}: validation.json, " + ", ".join(dict.fromkeys(f"{r['case']}.png" for r in results))
                  + (f"; out of tolerance: {', '.join(bad)}" if bad else "; every comparison within its tolerance"))
            return 1 if bad else 0
        if args.command == "run":
            return _run(args)
        if args.command == "wedge":
            return _wedge(args)
        if args.command == "bench":
            from froth.bench import main as bench_main

            return bench_main(args)
    except _froth.SceneError as e:
        print(f"froth: {e}".rstrip(), file=sys.stderr)
        return EXIT_SCENE
    except RunDirError as e:  # a run directory that cannot be read: the message says why
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except (_froth.CheckpointError, ResumeError) as e:  # a run that cannot be resumed: the message says why
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except UnknownSceneError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except _froth.SimulationError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SIM
    except ModuleNotFoundError as e:  # an extra's module that _needs does not list
        top = (e.name or "").split(".")[0]
        if top not in EXTRA_OF:
            raise
        print(_extra_message(args.command, [top]), file=sys.stderr)
        return EXIT_SCENE
    except BrokenPipeError:
        return _reader_gone()
    except OSError as e:
        print(f"froth: {_os_message(e)}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print("froth: interrupted", file=sys.stderr)
        return 130
    return 0


def _wedge(args) -> int:
    """`froth wedge`: the table's summary on stdout, a line per variant."""
    from froth.wedge import WedgeError, parse_vary, wedge

    try:
        vary = dict(parse_vary(v) for v in args.vary)
        table = wedge(args.scene, vary, args.out, preview=args.preview, until=args.until, sets=args.sets, seed=args.seed,
                      scheduler=args.scheduler, workers=args.workers, threads_per_run=args.threads_per_run,
                      render=args.render, gather=args.gather, progress=not args.quiet)
    except WedgeError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    rows = table.to_dict("records") if hasattr(table, "to_dict") else table
    for r in rows:
        h = r.get("head_height")
        head = "no bubble frames" if h is None or h != h else f"head {1e3 * h:.1f} mm"  # pandas reads None as nan
        print(f"{r['variant']}: {r['status']}" + (f" ({r['error']})" if r.get("error") else
                                                 f", {r['bubbles_created']} bubbles, {head}"))
    bad = sum(r["status"] != "done" for r in rows)
    print(f"froth: {len(rows) - bad} of {len(rows)} variants done -> {args.out}/wedge.csv, contact_sheet.png")
    return EXIT_SIM if bad else 0


def _run(args) -> int:
    """`froth run`, or `froth run --resume RUN_DIR`."""
    from froth.run import resume, run
    from froth.scenes_index import scene_path

    if args.resume is not None:
        clash = [o for o, v in (("SCENE", args.scene), ("--out", args.out), ("--set", args.sets), ("--preview", args.preview),
                                ("--until", args.until), ("--seed", args.seed)) if v]
        if clash:
            print(f"froth: run --resume {args.resume}: {', '.join(clash)} cannot be given; a resumed run keeps its own "
                  f"scene ({args.resume}/scene.toml)", file=sys.stderr)
            return EXIT_SCENE
    elif args.scene is None:
        print("froth: run: give a SCENE (a shipped name or a scene file), or --resume RUN_DIR", file=sys.stderr)
        return EXIT_SCENE
    # The scene is found before the run starts: a name that is neither a file nor a shipped scene
    # is bad input (exit 2), not one of the run's failed writes handled below.
    scene = scene_path(args.scene) if args.resume is None else None
    try:
        if args.resume is not None:
            res = resume(args.resume, threads=args.threads, progress=not args.quiet)
        else:
            res = run(scene, out=args.out, preview=args.preview, until=args.until, threads=args.threads,
                      seed=args.seed, sets=args.sets, progress=not args.quiet)
    except (OSError, KeyboardInterrupt) as e:
        print(f"froth: {_os_message(e)}" if isinstance(e, OSError) else "froth: interrupted", file=sys.stderr)
        # The run loop kept only whole frames and says what it removed.
        for note in getattr(e, "__notes__", []):
            print(f"froth: {note}", file=sys.stderr)
        return EXIT_IO if isinstance(e, OSError) else 130
    state = "interrupted" if res.interrupted else "done"
    print(f"froth: {state}: {res.frames_written} frames, {res.steps} steps in {res.wall_s:.1f} s -> {res.out_dir}")
    return 130 if res.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
