"""The beer's cloudiness and its clearing from the bottom, measured on a rendered pour.

    .venv/bin/python validation/look/clearing.py out/ale-preview [--out DIR]

Reads the run's preview layers (`froth render RUN --preview`): the beer's region is where the
last frame's liquid layer is opaque and its foam layer is not, its middle three fifths across,
cut into three bands of height (bottom, middle, top). For every frame the composite's mean
luminance (linear) over each band's pixels that show beer in that frame (its liquid layer
opaque, no foam in front; a band less than half filled is left out) is compared with the same
band's in the last frame, when the beer has cleared: cloudy beer scatters the studio's light back, so a band above its clear value
holds bubbles. Writes `clearing.png` (the bands' luminance against time over a strip of frames)
and prints the table; the paper: "the beer is fairly cloudy [...] much of the beer becoming
clear of bubbles".
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def linear(srgb: np.ndarray) -> np.ndarray:
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def image(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA"), float) / 255.0


def bands(render: Path, frames: list[int]) -> np.ndarray:
    """(frames, 3) mean luminance of the bottom, middle and top bands of the beer."""
    last = frames[-1]
    liquid = image(render / "liquid" / f"{last:05d}.png")[..., 3] > 0.9
    foam_dir = render / "foam"
    foam = image(foam_dir / f"{last:05d}.png")[..., 3] > 0.1 if foam_dir.is_dir() else np.zeros_like(liquid)
    beer = liquid & ~foam
    rows = np.nonzero(beer.any(1))[0]
    cols = np.nonzero(beer.any(0))[0]
    c0, c1 = cols[0] + int(0.2 * len(cols)), cols[-1] - int(0.2 * len(cols))
    cuts = np.linspace(rows[0], rows[-1], 4).astype(int)
    out = np.zeros((len(frames), 3))
    for i, k in enumerate(frames):
        lum = luminance(linear(image(render / "composite" / f"{k:05d}.png")[..., :3]))
        # Only the beer of this frame: its liquid there, no foam in front.
        here = beer & (image(render / "liquid" / f"{k:05d}.png")[..., 3] > 0.9)
        if foam_dir.is_dir():
            here &= image(foam_dir / f"{k:05d}.png")[..., 3] < 0.1
        for b in range(3):
            r0, r1 = cuts[2 - b], cuts[3 - b]  # bottom band: the last rows
            m = here[r0:r1, c0:c1]
            out[i, b] = lum[r0:r1, c0:c1][m].mean() if m.sum() >= 0.5 * beer[r0:r1, c0:c1].sum() else np.nan
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="where clearing.png goes (default: the run directory)")
    a = ap.parse_args(argv)
    render = a.run / "render"
    frames = sorted(int(p.stem) for p in (render / "composite").glob("[0-9]*.png"))
    if len(frames) < 2 or not (render / "liquid").is_dir():
        print(f"clearing: {render}: needs the composite and liquid layers of a rendered run (froth render {a.run} --preview)",
              file=sys.stderr)
        return 2
    import tomllib

    fps = tomllib.loads((a.run / "scene.toml").read_text()).get("simulation", {}).get("fps", 30)
    L = bands(render, frames)
    t = np.array(frames) / fps
    print("frame  t [s]  bottom  middle  top   (luminance over the last frame's)")
    for k, ti, row in zip(frames, t, L / L[-1]):
        if k % 10 == 0:
            print(f"{k:5d}  {ti:5.2f}  " + "  ".join("     -" if np.isnan(v) else f"{v:6.2f}" for v in row))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    strip = [k for k in frames if k % 15 == 0][:7]
    fig = plt.figure(figsize=(12, 6.2))
    for i, k in enumerate(strip):
        ax = fig.add_axes([0.01 + i * 0.14, 0.42, 0.13, 0.56])
        ax.imshow(image(render / "composite" / f"{k:05d}.png"))
        ax.set_axis_off()
        ax.set_title(f"t = {k / fps:.1f} s", fontsize=9)
    ax = fig.add_axes([0.07, 0.08, 0.9, 0.28])
    for b, (name, c) in enumerate(zip(("bottom", "middle", "top"), ("tab:brown", "tab:orange", "gold"))):
        ax.plot(t, L[:, b] / L[-1, b], color=c, label=f"{name} third of the beer")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("luminance / cleared")
    ax.legend(fontsize=8)
    out = (a.out or a.run) / "clearing.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"clearing: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
