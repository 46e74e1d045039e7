"""``froth plot RUN_DIR``: the figures of a run, from its ``stats.csv`` and frames.

Writes into ``RUN_DIR/plots/``:

- ``bubble_counts.png``: bubbles in the liquid (wet) and in the foam (dry), and the running
  totals nucleated, released by sources and burst, over time;
- ``gas_budget.png``: where the gas is over time (dissolved, at sites, in bubbles, released to
  the air, carried out) stacked, with the expected total (initial plus brought in) on top;
- ``head.png``: the liquid level and the head's bottom and top over time;
- ``bubble_sizes.png``: the distribution of bubble diameters at chosen times;
- ``nucleation_rate.png``: bubbles released by the nucleation sites per second, frame to frame
  (it falls once the liquid at the walls is left still: ``docs/design/carbonation.md``);
- ``summary.png``: the five panels together.

The liquid level of a frame is the top of the highest horizontal slab (one particle spacing
thick) that holds at least a quarter as many particles as the fullest slab: the pool's
surface, not the top of a pouring stream or of a splash (froth's scenes are z up).
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, particle_radius, read_ply, read_stats, write_atomic

# A frame's liquid may span at most this many slabs of the level histogram: a run's pool is at
# most a few thousand particles high; a larger span is a frame that is not this run's.
MAX_SLABS = 10_000_000


def pool_level(z: np.ndarray, spacing: float) -> float:
    """Top of the highest slab of thickness `spacing` holding a quarter of the fullest's count."""
    if len(z) == 0:
        return math.nan
    lo = float(z.min())
    bins = max(1, int(math.ceil((float(z.max()) - lo) / spacing)) + 1)
    counts = np.bincount(((z - lo) / spacing).astype(int), minlength=bins)
    full = np.nonzero(counts >= 0.25 * counts.max())[0]
    return lo + (full.max() + 1) * spacing


def liquid_levels(run_dir: Path, frames: np.ndarray) -> np.ndarray:
    spacing = 2.0 * particle_radius(run_dir)
    levels = []
    for k in frames.astype(int):
        p = run_dir / f"liquid_{k:05d}.ply"
        if not p.exists():
            levels.append(math.nan)
            continue
        z = read_ply(p)["z"].astype(float)
        if len(z) and (float(z.max()) - float(z.min())) / spacing > MAX_SLABS:
            raise RunDirError(f"{p}: its particles span {float(z.max()) - float(z.min()):.3g} m in height, "
                              f"{MAX_SLABS:.0e} particle spacings or more: not a frame of this run")
        levels.append(pool_level(z, spacing))
    return np.array(levels)


def bubble_diameters(run_dir: Path, frame: int) -> np.ndarray | None:
    p = run_dir / f"bubbles_{frame:05d}.ply"
    if not p.exists():
        return None
    return 2.0 * read_ply(p)["radius"].astype(float)


def _counts(ax, st: dict, levels: np.ndarray, sizes: list) -> None:
    t = st["time"]
    for col, label in [("n_bubbles_wet", "wet (in the liquid)"), ("n_bubbles_dry", "dry (foam)"),
                       ("n_nucleated", "nucleated (total)"), ("n_sourced", "from sources (total)"),
                       ("n_entrained", "entrained by the pour (total)"), ("n_burst", "burst (total)")]:
        if col in st and np.nansum(st[col]) > 0:
            ax.plot(t, st[col], label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("bubbles")
    ax.set_title("Bubble counts")
    if ax.get_lines():
        ax.legend(fontsize=8)
    else:  # a run without bubbles (a dam break): say so, not an empty legend and its warning
        ax.text(0.5, 0.5, "no bubbles", ha="center", va="center", transform=ax.transAxes)


def _gas(ax, st: dict, levels: np.ndarray, sizes: list) -> None:
    t = st["time"]
    parts = [(c, l) for c, l in [("gas_dissolved", "dissolved"), ("gas_at_sites", "at sites"), ("gas_in_bubbles", "in bubbles"),
                                 ("gas_released", "released to the air"), ("gas_removed", "carried out")] if c in st]
    if parts:
        scale = 1e6  # m^3 -> cm^3 (mL)
        ax.stackplot(t, *[st[c] * scale for c, _ in parts], labels=[l for _, l in parts], alpha=0.8)
        if "gas_expected" in st:
            ax.plot(t, st["gas_expected"] * scale, "k--", lw=1, label="initial + brought in")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("gas [mL at 1 atm]")
    ax.set_title("Gas budget")
    ax.legend(fontsize=8, loc="upper left")


def _head(ax, st: dict, levels: np.ndarray, sizes: list) -> None:
    t = st["time"]
    ax.plot(t, levels * 100, label="liquid level")
    if "head_bottom" in st and np.isfinite(st["head_bottom"]).any():
        ax.plot(t, st["head_bottom"] * 100, label="head bottom")
        ax.plot(t, st["head_top"] * 100, label="head top")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("height [cm]")
    ax.set_title("Liquid level and head")
    ax.legend(fontsize=8)


def _sizes(ax, st: dict, levels: np.ndarray, sizes: list) -> None:
    drawn = False
    for time, d in sizes:
        if d is not None and len(d):
            ax.hist(d * 1e3, bins=40, histtype="step", label=f"t = {time:.2f} s ({len(d)} bubbles)")
            drawn = True
    ax.set_xlabel("bubble diameter [mm]")
    ax.set_ylabel("bubbles")
    ax.set_title("Bubble sizes")
    if drawn:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no bubbles in these frames", ha="center", va="center", transform=ax.transAxes)


def _nucleation(ax, st: dict, levels: np.ndarray, sizes: list) -> None:
    t = st["time"]
    drawn = False
    for col, label in [("n_nucleated", "from nucleation sites"), ("n_entrained", "entrained by the pour")]:
        n = st.get(col)
        if n is None or len(t) < 2 or not np.nansum(n) > 0:
            continue
        dt = np.diff(t)
        ok = dt > 0
        rate = np.diff(n)[ok] / dt[ok]
        mid = 0.5 * (t[1:] + t[:-1])[ok]
        ax.step(mid, rate, where="mid", label=label)
        drawn = True
    if drawn:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no bubbles nucleated", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("bubbles per second")
    ax.set_title("Bubble generation rate")


PANELS = [("bubble_counts", _counts), ("gas_budget", _gas), ("head", _head), ("bubble_sizes", _sizes),
          ("nucleation_rate", _nucleation)]


def plot(run_dir: str | os.PathLike, times: list[float] | None = None) -> list[Path]:
    """Draws the run's figures; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    st = read_stats(run_dir)
    frames, t = st["frame"], st["time"]
    levels = liquid_levels(run_dir, frames)
    if times is None:
        # Four times spread over the run, like the paper's sequences.
        times = [float(t[int(round(q * (len(t) - 1)))]) for q in (0.25, 0.5, 0.75, 1.0)]
    sizes = []
    for want in times:
        k = int(np.argmin(np.abs(t - want)))
        sizes.append((float(t[k]), bubble_diameters(run_dir, int(frames[k]))))
    out_dir = run_dir / "plots"
    try:
        out_dir.mkdir(exist_ok=True)
    except FileExistsError:
        raise OSError(f"cannot make {out_dir}: a file of that name is in the way") from None
    written = []
    for name, draw in PANELS:
        fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
        draw(ax, st, levels, sizes)
        fig.tight_layout()
        written.append(save_png(fig, out_dir / f"{name}.png"))
        plt.close(fig)
    fig, axs = plt.subplots(2, 3, figsize=(18, 8), dpi=110)
    for ax, (_, draw) in zip(axs.flat, PANELS):
        draw(ax, st, levels, sizes)
    for ax in list(axs.flat)[len(PANELS):]:
        ax.axis("off")
    # A folder name of bytes that are not UTF-8 (surrogate escapes) is drawn with U+FFFD for them.
    fig.suptitle(os.fsencode(run_dir.resolve().name).decode("utf-8", "replace"))
    fig.tight_layout()
    written.append(save_png(fig, out_dir / "summary.png"))
    plt.close(fig)
    return written


def compare(run_dirs: list[str | os.PathLike], path: str | os.PathLike) -> Path:
    """One figure of several runs side by side (`froth plot A B --compare FILE`): the head's
    height (its top less its bottom), the nucleation sites' and the pour's bubbles per second,
    and the bubbles in the liquid and in the foam, over time, a line per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from froth.reproduction import generation, head

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise RunDirError(f"{path}: the comparison is written as PNG; give a name ending in .png")
    runs = [Path(r) for r in run_dirs]
    for run in runs:
        if not run.is_dir():
            raise RunDirError(f"{run}: no such run directory")
    # Each run by its folder's name, or by its path where two names are the same.
    names = [os.fsencode(r.resolve().name).decode("utf-8", "replace") for r in runs]
    if len(set(names)) < len(names):
        names = [os.fsencode(str(r)).decode("utf-8", "replace") for r in runs]
    fig, axs = plt.subplots(1, 3, figsize=(18, 4.5), dpi=110)
    for run, name in zip(runs, names):
        h, g, st = head(run), generation(run), read_stats(run)
        line = axs[0].plot(h["time"], h["height"] * 1e3, label=name)[0]
        for key, ls, what in (("nucleated", "-", "sites"), ("entrained", ":", "pour"), ("sourced", "--", "sources")):
            if key == "nucleated" or np.nansum(g[key]) > 0:
                axs[1].step(g["time"], g[key], where="mid", ls=ls, color=line.get_color(), label=f"{name}: {what}")
        for col, ls, what in (("n_bubbles_wet", "-", "wet"), ("n_bubbles_dry", "--", "dry")):
            if col in st:
                axs[2].plot(st["time"], st[col], ls, color=line.get_color(), label=f"{name}: {what}")
    for ax, title, unit in zip(axs, ("Head height", "Bubble generation rate", "Bubbles"), ("mm", "bubbles per second", "bubbles")):
        ax.set_title(title)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(unit)
        ax.legend(fontsize=8)
    fig.tight_layout()
    out = save_png(fig, path)
    plt.close(fig)
    return out


def save_png(fig, path: Path, dpi: float | None = None) -> Path:
    """Saves `fig` as a PNG atomically (`write_atomic`): drawn in memory, then a temporary file
    in the same folder, then a rename."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    write_atomic(path, buf.getvalue())
    return path
