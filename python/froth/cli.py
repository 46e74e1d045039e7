"""The ``froth`` command."""

from __future__ import annotations

import argparse
import sys

EXIT_SCENE = 2
EXIT_SIM = 3
EXIT_IO = 1


def _kv(s: str) -> tuple[str, str]:
    if "=" not in s:
        raise argparse.ArgumentTypeError(f"--set wants KEY=VALUE (e.g. liquid.particle_radius=0.003), got '{s}'")
    k, v = s.split("=", 1)
    if not k.strip():
        raise argparse.ArgumentTypeError(f"--set '{s}': the key is empty")
    return k.strip(), v.strip()


def _positive_int(s: str) -> int:
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{s}' is not a whole number")
    if v < 0:
        raise argparse.ArgumentTypeError(f"{v} is negative; allowed: 0 (all cores) or more")
    return v


def _positive_float(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{s}' is not a number of seconds")
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{v} s: must be positive")
    return v


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="froth", description="Simulate bubbling and frothing liquids (SI units).")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="simulate a scene and write its frames")
    r.add_argument("scene", nargs="?", help="a shipped scene name (see `froth scenes`) or a scene file")
    r.add_argument("--resume", metavar="RUN_DIR",
                   help="continue the run in RUN_DIR from its newest checkpoint, with its own scene (no SCENE, --set, --preview, --until or --seed)")
    r.add_argument("--out", help="run directory (default: out/NAME[-preview])")
    r.add_argument("--preview", action="store_true", help="use the scene's preview resolution")
    r.add_argument("--until", type=_positive_float, help="simulate until this time [s]")
    r.add_argument("--threads", type=_positive_int, default=0, help="worker threads (0 = all cores)")
    r.add_argument("--seed", type=_positive_int, help="seed of every random generator")
    r.add_argument("--set", dest="sets", type=_kv, action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene parameter by its dotted name, e.g. liquid.particle_radius=3mm")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    sub.add_parser("scenes", help="list the shipped scenes")

    sf = sub.add_parser("surface", help="reconstruct the liquid's surface mesh of every frame (splashsurf)")
    sf.add_argument("run_dir", help="a run directory written by `froth run`")
    sf.add_argument("--frames", help="A:B (inclusive), A:B:STEP, one frame number, or a comma list of these; default: all")
    sf.add_argument("--force", action="store_true", help="redo frames that already have a surface")
    sf.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = sub.add_parser("plot", help="draw a run's bubble counts, gas budget, head, liquid level and bubble sizes")
    pl.add_argument("run_dir", help="a run directory written by `froth run`")
    pl.add_argument("--times", help="times [s] of the bubble-size distributions, comma separated (default: four over the run)")

    rd = sub.add_parser("render", help="render a run's frames with Mitsuba 3, in layers: liquid, bubbles, glass, composite")
    rd.add_argument("run_dir", help="a run directory written by `froth run`")
    rd.add_argument("--look", choices=["ale", "stout", "champagne", "water"], help="materials (default: the scene's render.look)")
    rd.add_argument("--layers", help="comma separated, of liquid,bubbles,glass,composite (default: all four)")
    rd.add_argument("--preview", action="store_true", help="fast: a small image (320 px) and 12 samples per pixel")
    rd.add_argument("--frames", help="A:B (inclusive), A:B:STEP, one frame number, or a comma list of these; default: all")
    rd.add_argument("--camera", help="a camera of the scene's [[render.camera]] (default: its first, else a side view)")
    rd.add_argument("--size", help="N: pixels of the image's longer side (default 960; preview 320), or WxH")
    rd.add_argument("--spp", type=_positive_int, help="samples per pixel (default 128; preview 12)")
    rd.add_argument("--force", action="store_true", help="render frames that already have images")
    rd.add_argument("--out", help="write the layers under this directory (default: RUN_DIR/render, with --camera RUN_DIR/render-NAME)")
    rd.add_argument("--quiet", action="store_true", help="no progress bar")

    vd = sub.add_parser("video", help="an MP4 of a run's rendered frames, at the scene's frame rate")
    vd.add_argument("run_dir", help="a run directory rendered by `froth render`")
    vd.add_argument("--layer", default="composite", help="which layer's frames (default: composite)")
    vd.add_argument("--camera", help="the frames rendered with `froth render --camera NAME` (default: those without --camera)")
    vd.add_argument("--render-dir", help="the frames of `froth render --out DIR` (default: RUN_DIR/render)")
    vd.add_argument("--out", help="the MP4 file (default: RUN_DIR/LAYER.mp4)")
    vd.add_argument("--fps", type=_positive_float, help="frame rate (default: the scene's simulation.fps)")

    c = sub.add_parser("check", help="check a scene file and print every problem")
    c.add_argument("scene")
    c.add_argument("--preview", action="store_true")
    c.add_argument("--set", dest="sets", type=_kv, action="append", default=[], metavar="KEY=VALUE")

    b = sub.add_parser("bench", help="particle-steps per second, froth beside SPlisHSPlasH")
    b.add_argument("--sizes", default="25000,50000,100000,200000", help="fluid particle counts, comma separated")
    b.add_argument("--sim-time", type=_positive_float, default=0.1, help="simulated time per run [s]")
    b.add_argument("--threads", type=_positive_int, default=2)
    b.add_argument("--repeats", type=_positive_int, default=1, help="alternating repeats per size")
    b.add_argument("--no-peer", action="store_true", help="do not run SPlisHSPlasH")
    b.add_argument("--json", help="also write the results to this JSON file")
    b.add_argument("--scene", help="instead: profile this scene (name or file), stage by stage, no frames written")
    b.add_argument("--preview", action="store_true", help="with --scene: the preview resolution")
    b.add_argument("--until", type=_positive_float, help="with --scene: simulate until this time [s]")
    b.add_argument("--every", type=_positive_float, default=0.5, help="with --scene: report every this many simulated seconds")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    from froth import _froth
    from froth.frames import RunDirError
    from froth.run import ResumeError

    try:
        if args.command == "scenes":
            from froth.scenes_index import shipped_scenes

            for name, desc in shipped_scenes().items():
                print(f"{name:12s} {desc}")
            return 0
        if args.command == "check":
            from froth.scenes_index import scene_path

            path = scene_path(args.scene)
            sc = _froth.load_scene(str(path), args.sets, args.preview)
            print(f"{path}: ok ({sc.name or path.stem}: {sc.end_time:g} s at {sc.fps:g} frames/s)")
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
                          out=args.out)
            where = done[0].parents[1] if done else (args.out or args.run_dir)
            print(f"froth: {len(done)} images written to {where}")
            return 0
        if args.command == "video":
            from froth.video import video

            path, n = video(args.run_dir, layer=args.layer, camera=args.camera, out=args.out, fps=args.fps,
                            render_dir_=args.render_dir)
            print(f"froth: {n} frames -> {path}")
            return 0
        if args.command == "plot":
            from froth.plot import plot

            times = None
            if args.times:
                try:
                    times = [float(x) for x in args.times.split(",") if x.strip()]
                except ValueError:
                    print(f"froth: --times '{args.times}': not a list of numbers of seconds", file=sys.stderr)
                    return EXIT_SCENE
            for p in plot(args.run_dir, times):
                print(p)
            return 0
        if args.command == "run":
            from froth.run import resume, run

            if args.resume is not None:
                clash = [o for o, v in (("SCENE", args.scene), ("--out", args.out), ("--set", args.sets), ("--preview", args.preview),
                                        ("--until", args.until), ("--seed", args.seed)) if v]
                if clash:
                    print(f"froth: run --resume {args.resume}: {', '.join(clash)} cannot be given; a resumed run keeps its own "
                          f"scene ({args.resume}/scene.toml)", file=sys.stderr)
                    return EXIT_SCENE
                res = resume(args.resume, threads=args.threads, progress=not args.quiet)
            elif args.scene is None:
                print("froth: run: give a SCENE (a shipped name or a scene file), or --resume RUN_DIR", file=sys.stderr)
                return EXIT_SCENE
            else:
                res = run(args.scene, out=args.out, preview=args.preview, until=args.until, threads=args.threads,
                          seed=args.seed, sets=args.sets, progress=not args.quiet)
            state = "interrupted" if res.interrupted else "done"
            print(f"froth: {state}: {res.frames_written} frames, {res.steps} steps in {res.wall_s:.1f} s -> {res.out_dir}")
            return 130 if res.interrupted else 0
        if args.command == "bench":
            from froth.bench import main as bench_main

            return bench_main(args)
    except _froth.SceneError as e:
        print(f"froth: {e}".rstrip(), file=sys.stderr)
        return EXIT_SCENE
    except (_froth.CheckpointError, ResumeError) as e:  # a run that cannot be resumed: the message says why
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except RunDirError as e:  # a run directory that cannot be read: the message says why
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except FileNotFoundError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SCENE
    except _froth.SimulationError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_SIM
    except OSError as e:
        print(f"froth: {e}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print("froth: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
