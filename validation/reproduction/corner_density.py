"""The densest liquid particle in a glass's inside corner, where its wall meets its floor, frame
by frame: how far the boundary there lets the pressure solve squeeze the beer.

    .venv/bin/python validation/reproduction/corner_density.py RUN_DIR [RUN_DIR ...] --frames 30,60,90,105

The corner is the ring within BAND of both the wall (radius RADIUS) and the floor (height FLOOR);
the defaults are the shipped mug's (crates/froth-scene/src/profiles.rs). For each frame it prints
that ring's densest particle, the densest in the glass and how far each stands over the liquid's
rest density. docs/reproduction.md ("At the paper's scale") compares the runs made with the
glass's corner in the half-space form and with its section integral this way
(docs/design/boundaries.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from froth.frames import RunDirError, read_ply, read_scene_toml  # noqa: E402


def corner_densities(run: Path, frame: int, radius: float, floor: float, band: float) -> tuple[float, float, int]:
    """The densest particle in the corner ring and in the glass [kg/m^3], and the ring's count."""
    v = read_ply(run / f"liquid_{frame:05d}.ply")
    r = np.hypot(v["x"], v["y"])
    glass = (r < radius) & (v["z"] > floor)
    ring = glass & (r > radius - band) & (v["z"] < floor + band)
    rho = v["density"]
    return (float(rho[ring].max()) if ring.any() else float("nan"),
            float(rho[glass].max()) if glass.any() else float("nan"), int(ring.sum()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+", help="run directories written by `froth run`")
    ap.add_argument("--frames", required=True, help="comma-separated frame numbers")
    ap.add_argument("--radius", type=float, default=0.040, help="the glass's inner radius [m] (the mug's: 0.040)")
    ap.add_argument("--floor", type=float, default=0.015, help="the height of its inside floor [m] (the mug's: 0.015)")
    ap.add_argument("--band", type=float, default=0.004, help="the ring's width from the wall and the floor [m]")
    a = ap.parse_args(argv)
    try:
        frames = [int(f) for f in a.frames.split(",")]
    except ValueError:
        print(f"corner_density: --frames {a.frames!r}: allowed comma-separated frame numbers", file=sys.stderr)
        return 2
    for run in a.runs:
        try:
            rest = float(read_scene_toml(run)["liquid"]["rest_density"])
        except RunDirError as e:
            print(f"corner_density: {e}", file=sys.stderr)
            return 2
        except KeyError:
            print(f"corner_density: {run}/scene.toml: no liquid.rest_density; allowed a scene written by `froth run`", file=sys.stderr)
            return 2
        print(f"{run} (rest density {rest:g} kg/m^3)")
        for f in frames:
            if not (run / f"liquid_{f:05d}.ply").is_file():
                print(f"corner_density: {run}: no frame {f}", file=sys.stderr)
                return 2
            ring, glass, n = corner_densities(run, f, a.radius, a.floor, a.band)
            print(f"  frame {f}: corner {ring:.0f} kg/m^3 ({100 * (ring / rest - 1):+.1f} %, {n} particles), "
                  f"glass {glass:.0f} kg/m^3 ({100 * (glass / rest - 1):+.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
