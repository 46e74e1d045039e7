"""Kill a run at random moments, resume it each time, and compare it with an uninterrupted run.

    .venv/bin/python scripts/kill_resume.py --kills 20            # the documented long check
    .venv/bin/python scripts/kill_resume.py --kills 3 --seed 1    # what the tests run

1. An uninterrupted reference run of the scene (`froth run SCENE --preview`).
2. The same run, killed with SIGKILL (or stopped with SIGINT, `--signal int`) at `--kills`
   random moments spread over it: the moments are drawn uniformly over the run's frames
   (a frame number and a fraction of a frame's wall time past it), sorted; each time the run
   is killed once it has written that frame and slept that fraction, and
   `froth run --resume` continues it. The last resume runs to the end.
3. Every frame file (PLY, VTU, PVD) must be byte-identical to the reference, with the same
   set of files, stats.csv rows identical apart from `wall_s`, and no partial file left.
Prints one line per kill and a summary; exits 0 when everything matched, 1 otherwise. With
`--json FILE` it also writes the kill points and the result.
"""

from __future__ import annotations

import argparse
import csv
import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

FRAME_GLOBS = ("liquid_*.ply", "liquid_*.vtu", "bubbles_*.ply", "bubbles_*.vtu", "*.pvd")


def froth(*args: str) -> list[str]:
    return [sys.executable, "-m", "froth.cli", *args]


def run_args(a, out: Path) -> list[str]:
    args = ["run", a.scene, "--out", str(out), "--quiet", "--threads", str(a.threads),
            "--set", f"output.checkpoint_every={a.checkpoint_every}"]
    if a.preview:
        args.append("--preview")
    if a.until:
        args += ["--until", str(a.until)]
    return args


def frames(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for g in FRAME_GLOBS for p in d.glob(g)}


def stats(d: Path) -> list[dict]:
    with (d / "stats.csv").open(newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def compare(ref: Path, got: Path) -> list[str]:
    """What differs between two run directories (empty: nothing)."""
    problems = []
    a, b = frames(ref), frames(got)
    if set(a) != set(b):
        problems.append(f"frame files differ: only in the reference {sorted(set(a) - set(b))[:5]}, "
                        f"only in the resumed run {sorted(set(b) - set(a))[:5]}")
    for name in sorted(set(a) & set(b)):
        if a[name] != b[name]:
            problems.append(f"{name} differs")
    sa, sb = stats(ref), stats(got)
    if sa != sb:
        k = next((i for i, (x, y) in enumerate(zip(sa, sb)) if x != y), min(len(sa), len(sb)))
        problems.append(f"stats.csv differs from row {k} ({len(sa)} rows against {len(sb)})")
    partial = [p.name for p in got.rglob(".*.partial")]
    if partial:
        problems.append(f"partial files left: {partial}")
    return problems


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="tank")
    p.add_argument("--preview", action=argparse.BooleanOptionalAction, default=True)
    p.add_argument("--until", type=float, help="simulate until this time [s] (default: the scene's end)")
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--signal", choices=["kill", "int"], default="kill")
    p.add_argument("--seed", type=int, default=None, help="seed of the kill moments (default: random)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--resume-threads", type=int, help="threads of the resumed runs (default: --threads): the frames must not depend on it")
    p.add_argument("--checkpoint-every", type=int, default=5, help="frames between checkpoints")
    p.add_argument("--out", default="out/kill-resume")
    p.add_argument("--reference", help="an existing uninterrupted run directory of the same command to compare with")
    p.add_argument("--json")
    a = p.parse_args(argv)
    seed = a.seed if a.seed is not None else random.randrange(1 << 30)
    rng = random.Random(seed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.reference:
        ref = Path(a.reference)
        ref_wall = float(list(csv.DictReader((ref / "stats.csv").open()))[-1]["wall_s"])
    else:
        ref = out / "reference"
        t = time.perf_counter()
        subprocess.run(froth(*run_args(a, ref)), check=True, capture_output=True, text=True)
        ref_wall = time.perf_counter() - t
    print(f"reference: {ref} ({ref_wall:.1f} s); kill seed {seed}", flush=True)
    got = out / "killed"
    sig = signal.SIGKILL if a.signal == "kill" else signal.SIGINT
    planned = max(2, len(list(ref.glob("liquid_*.ply"))))
    per_frame = ref_wall / planned
    moments = sorted(rng.uniform(1.0, planned - 1.0) for _ in range(a.kills))
    points = []
    cmd = froth(*run_args(a, got))
    for k, moment in enumerate(moments + [None]):
        started = time.time()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if moment is None:
            _, err = proc.communicate()
            if proc.returncode != 0:
                print(f"the final resume failed ({proc.returncode}): {err}", file=sys.stderr)
                return 1
            break
        frame, fraction = int(moment), moment - int(moment)
        deadline = time.perf_counter() + 10 * ref_wall + 60
        while proc.poll() is None and time.perf_counter() < deadline:
            f = got / f"liquid_{frame:05d}.ply"
            # Written by this process (a resume first deletes the frames after its checkpoint).
            if f.exists() and f.stat().st_mtime >= started - 0.01:
                break
            time.sleep(0.01)
        time.sleep(fraction * per_frame)
        if proc.poll() is not None:
            _, err = proc.communicate()
            if proc.returncode != 0:
                print(f"run {k} ended by itself with {proc.returncode}: {err}", file=sys.stderr)
                return 1
            print(f"kill {k + 1}: the run ended before it", flush=True)
            points.append({"kill": k, "moment": round(moment, 3), "ended_first": True})
        else:
            proc.send_signal(sig)
            proc.communicate()
            ck = sorted((got / "checkpoints").glob("*.ckpt"))
            point = {"kill": k, "moment": round(moment, 3), "frames_written": len(list(got.glob("liquid_*.ply"))),
                     "newest_checkpoint": ck[-1].name if ck else None, "exit": proc.returncode}
            points.append(point)
            print(f"kill {k + 1}: {a.signal} at frame {moment:.2f}, {point['frames_written']} frames written, "
                  f"resuming from {point['newest_checkpoint']}", flush=True)
        cmd = froth("run", "--resume", str(got), "--quiet", "--threads", str(a.resume_threads or a.threads))
    killed = sum(1 for p in points if not p.get("ended_first"))
    problems = compare(ref, got)
    n = len(frames(ref))
    if problems:
        print(f"FAILED after {killed} kills:", *problems, sep="\n  ", file=sys.stderr)
    else:
        print(f"ok: {killed} kills, {n} frame files byte-identical to the uninterrupted run, stats identical but wall_s")
    if a.json:
        Path(a.json).write_text(json.dumps({"scene": a.scene, "seed": seed, "kills": points, "killed": killed,
                                            "files": n, "problems": problems}, indent=2))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
