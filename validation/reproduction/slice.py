"""A vertical slice through a pour: the liquid particles, wet bubbles and dry bubbles within a
few millimetres of a plane through the glass's axis, frame by frame, one row per run.

    .venv/bin/python validation/reproduction/slice.py OUT.png RUN_DIR [RUN_DIR ...] --frames 6,10,14,18,21 [--labels A,B]

It shows how the beer fills the glass: where the stream lands, how high the liquid climbs the
far wall, where the foam sits. docs/reproduction.md ("At the paper's scale: the ale") compares
the full-resolution ale with free-slip and no-slip glass walls this way. For each frame it also
prints how high the liquid away from the stream reaches (the 99.9th percentile of its
particles' heights: a stray droplet is not the beer) and its median speed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from froth import reproduction as R  # noqa: E402
from froth.frames import read_ply  # noqa: E402

HALF_WIDTH = 4e-3  # the slab's half thickness [m]: a few particle diameters at the paper's scale


def _stream(run: Path) -> tuple[np.ndarray, float] | None:
    """The first pour emitter's (x, y) and radius [m], from the run's scene."""
    e = R._pour(run)
    return None if e is None else (np.asarray(e["position"][:2], float), 0.5 * float(e["diameter"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the PNG to write")
    ap.add_argument("runs", type=Path, nargs="+", help="run directories written by `froth run`")
    ap.add_argument("--frames", required=True, help="comma-separated frame numbers")
    ap.add_argument("--labels", help="comma-separated row titles, one a run (default: the run directories' names)")
    a = ap.parse_args(argv)
    labels = [r.name for r in a.runs] if a.labels is None else a.labels.split(",")
    if len(labels) != len(a.runs):
        print(f"slice: --labels {a.labels!r}: {len(labels)} labels for {len(a.runs)} runs; allowed one a run", file=sys.stderr)
        return 2
    try:
        frames = [int(f) for f in a.frames.split(",")]
    except ValueError:
        print(f"slice: --frames {a.frames!r}: allowed comma-separated whole numbers", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(a.runs), len(frames), figsize=(2.6 * len(frames), 3.9 * len(a.runs)), squeeze=False)
    for row, run, label in zip(axes, a.runs, labels):
        axis, rim, outer = R._glass(R._run(run))  # a run directory froth wrote, its scene checked
        stream = _stream(run)
        times = R._times(run)
        for ax, f in zip(row, frames):
            c = read_ply(run / f"liquid_{f:05d}.ply", {"x": "f", "y": "f", "z": "f", "velocity_x": "f",
                                                        "velocity_y": "f", "velocity_z": "f"})
            b = read_ply(run / f"bubbles_{f:05d}.ply", {"x": "f", "y": "f", "z": "f", "dry": "i"})
            m = np.abs(c["y"] - axis[1]) < HALF_WIDTH
            ax.scatter(c["x"][m] - axis[0], c["z"][m], s=0.15, c="tab:blue", linewidths=0)
            slab = np.abs(b["y"] - axis[1]) < HALF_WIDTH
            for dry, colour in ((0, "tab:orange"), (1, "tab:red")):
                mb = slab & (b["dry"] == dry)
                ax.scatter(b["x"][mb] - axis[0], b["z"][mb], s=0.3, c=colour, linewidths=0)
            ax.axhline(rim, c="k", lw=0.5)
            for s in (-outer, outer):
                ax.axvline(s, c="k", lw=0.5)
            ax.set_xlim(-1.6 * outer, 1.6 * outer)
            ax.set_ylim(0, rim * 1.5)
            ax.set_aspect("equal")
            ax.set_title(f"{label}, t = {times.get(f, float('nan')):.2f} s", fontsize=8)
            ax.set_xticks([-outer, 0.0, outer])
            ax.tick_params(labelsize=7)
            away = np.ones(len(c["x"]), bool)
            if stream is not None:
                away = np.hypot(c["x"] - stream[0][0], c["y"] - stream[0][1]) > 1.5 * stream[1]
            if away.any():
                v = np.sqrt(c["velocity_x"] ** 2 + c["velocity_y"] ** 2 + c["velocity_z"] ** 2)[away]
                print(f"{run} frame {f}: liquid away from the stream up to {1e3 * np.percentile(c['z'][away], 99.9):.0f} mm "
                      f"(rim {1e3 * rim:.0f}), median speed {np.median(v):.2f} m/s")
        row[0].set_ylabel("height [m]", fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print(f"slice: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
