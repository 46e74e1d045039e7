"""Steps a saved state onwards and prints, step by step, where the liquid is fastest and how
dense it gets: for finding where and how a run diverges.

    .venv/bin/python validation/reproduction/watch_steps.py RUN_DIR/checkpoints/frame_00068.ckpt --until 2.44 [--threads 2]

Each line: the time, the step, the fastest particle's speed and where it is (its distance from
the z axis and its height), the lowest and highest density, and the bubbles. A divergence ends
it with the engine's own report. docs/reproduction.md ("At the paper's scale: the ale") found
the paper-preset ale's failing corner this way.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

import froth  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="a checkpoint file froth wrote (RUN_DIR/checkpoints/frame_NNNNN.ckpt)")
    ap.add_argument("--until", type=float, required=True, help="the time to step to [s]")
    ap.add_argument("--threads", type=int, default=0, help="worker threads (0: all cores)")
    a = ap.parse_args(argv)
    try:
        sim = froth.Simulation.load(a.checkpoint, threads=a.threads)
    except froth.FrothError as e:
        print(f"watch_steps: {e}", file=sys.stderr)
        return 2
    w = sim.world
    if not a.until > w.time:
        print(f"watch_steps: --until {a.until}: the state is at {w.time:.6g} s; allowed a later time", file=sys.stderr)
        return 2
    print(f"t = {w.time:.6f} s: {w.n_liquid} particles, {w.n_bubbles} bubbles", flush=True)
    while w.time < a.until - 1e-12:
        try:
            w.step(a.until - w.time)
        except froth.FrothError as e:
            print(f"diverged: {e}", flush=True)
            return 1
        x, v, rho = w.positions(), w.velocities(), w.densities()
        speed = np.linalg.norm(v, axis=1)
        i = int(np.argmax(speed))
        print(f"{w.time:.6f} s  dt {w.last_dt:.2e}  fastest {speed[i]:.3f} m/s at r = {np.hypot(x[i, 0], x[i, 1]):.4f} m, "
              f"z = {x[i, 2]:.4f} m  density {rho.min():.1f}..{rho.max():.1f} kg/m^3  bubbles {w.n_bubbles}", flush=True)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # `| head`: the reader has what it wanted
        sys.stderr.close()
        sys.exit(141)
