"""The paper's claims measured on a run directory (docs/reproduction.md).

Each function reads what `froth run` wrote (the resolved scene, `stats.csv` and the bubble
frames) and returns plain numbers in SI units, so that the same figures serve the preview
checks in the tests, `froth measure` and `scripts/reproduce.sh`:

- `generation`: bubbles made per second, nucleated and entrained, frame to frame, and the
  nucleation rate during the pour against after it (section 4: "as the dissolved gas is used,
  the bubble generation rate slows");
- `wall_nucleation`: how far from the glass the bubbles the sites have just released are;
- `head`: the head's bottom, top and height over time (its foam layer in the frames);
- `rim_crossing`: dry foam above a glass's rim and outside its wall (the overpour);
- `cloud_under`: bubbles below a moving object against the same depth band beside it (the
  tank, Fig. 3);
- `clearing`: bubbles in the liquid's lower and upper thirds after the pour (the ale's beer
  clearing from the bottom while a dilute band still rises in its upper third).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, frame_numbers, read_ply, read_stats, run_scene

#: A dry bubble outside a glass whose surface is this close to the glass's outer wall clings
#: to it [m].
CLINGING = 0.003

#: A bubble the sites released this long ago or less counts as just released [s]: a few steps.
YOUNG = 0.005


def _run(run_dir: str | os.PathLike) -> Path:
    p = Path(run_dir)
    if not p.is_dir():
        raise RunDirError(f"{p}: no such run directory")
    return p


def _bubbles(run: Path, frame: int) -> dict | None:
    p = run / f"bubbles_{frame:05d}.ply"
    return read_ply(p) if p.exists() else None


def _stats(run: Path, need: tuple[str, ...]) -> dict:
    """The run's stats.csv, with the columns `need` (a RunDirError names one it lacks)."""
    st = read_stats(run)
    for k in need:
        if k not in st:
            raise RunDirError(f"{run / 'stats.csv'}: no column '{k}' in its header (froth run writes it)")
    return st


def _times(run: Path) -> dict[int, float]:
    st = read_stats(run)
    return {int(f): float(t) for f, t in zip(st["frame"], st["time"])}


def pour_window(run_dir: str | os.PathLike) -> tuple[float, float] | None:
    """The first pour emitter's start and stop times [s] from the run's scene, or None."""
    from froth.frames import read_scene_toml

    for e in read_scene_toml(_run(run_dir)).get("emitter", []) or []:
        if isinstance(e, dict) and e.get("type") == "pour":
            return float(e.get("start", 0.0)), float(e.get("stop", math.inf))
    return None


def generation(run_dir: str | os.PathLike) -> dict:
    """Bubbles made per second, frame to frame: `time` (the interval's middle), `nucleated`,
    `entrained`, `sourced`; with a pour, `rate_during` (mean nucleation rate from a quarter of
    the pour to its stop) and `rate_after` (from a fifth of a second after the stop to the end),
    and `after_first`/`after_last` (the first and last halves of that after-window)."""
    st = _stats(_run(run_dir), ("n_nucleated", "n_entrained", "n_sourced"))
    t = st["time"]
    out: dict = {"time": 0.5 * (t[1:] + t[:-1])}
    dt = np.diff(t)
    dt[dt <= 0] = np.nan
    for k in ("nucleated", "entrained", "sourced"):
        out[k] = np.diff(st[f"n_{k}"]) / dt
    pour = pour_window(run_dir)
    if pour is not None:
        start, stop = pour
        n, end = st["n_nucleated"], float(t[-1])

        def mean_rate(a: float, b: float) -> float:
            if not b > a:
                return math.nan
            return float((np.interp(b, t, n) - np.interp(a, t, n)) / (b - a))

        a = start + 0.25 * (min(stop, end) - start)
        out["rate_during"] = mean_rate(a, min(stop, end))
        after = stop + 0.2
        mid = 0.5 * (after + end)
        out["rate_after"] = mean_rate(after, end)
        out["after_first"] = mean_rate(after, mid)
        out["after_last"] = mean_rate(mid, end)
    return out


def wall_nucleation(run_dir: str | os.PathLike, young: float = YOUNG) -> dict:
    """Distances [m] from the nearest solid surface of every bubble that a site released at
    most `young` seconds before a frame: `count`, `median`, `p90`, and `radius` (the median
    radius of those bubbles, the distance a bubble released on the glass starts at)."""
    from froth._froth import World

    run = _run(run_dir)
    world = World(run_scene(run), threads=1)
    dist, radii = [], []
    for f in frame_numbers(run, "bubbles"):
        c = _bubbles(run, f)
        if c is None or len(c["x"]) == 0:
            continue
        sel = (c["site"] > 0) & (c["age"] <= young)
        if not sel.any():
            continue
        pts = np.column_stack([c["x"][sel], c["y"][sel], c["z"][sel]]).astype(float)
        dist.extend(world.solid_distance(pts.tolist()))
        radii.extend(c["radius"][sel].tolist())
    d = np.asarray(dist)
    if len(d) == 0:
        return {"count": 0, "median": math.nan, "p90": math.nan, "radius": math.nan}
    return {
        "count": int(len(d)),
        "median": float(np.median(d)),
        "p90": float(np.quantile(d, 0.9)),
        "radius": float(np.median(radii)),
    }


#: A head's layer: the horizontal slabs around its fullest that hold at least this share of
#: the fullest slab's foam (gas and film liquid).
HEAD_SLAB_SHARE = 0.15


def head_layer(z: np.ndarray, radius: np.ndarray, volume: np.ndarray) -> tuple[float, float]:
    """The bottom and top [m] of the foam layer that dry bubbles at heights `z` (radii,
    volumes of gas and film) make: slabs one median diameter thick (at least 1 mm), the run of
    contiguous slabs around the fullest that hold at least `HEAD_SLAB_SHARE` of its volume,
    from its lowest bubble's bottom to its highest bubble's top. Foam left on the glass above
    or below it, or a splash, is not the head. (nan, nan) without dry bubbles."""
    if len(z) == 0:
        return math.nan, math.nan
    h = max(2.0 * float(np.median(radius)), 1e-3)
    lo = float(z.min())
    k = np.floor((z - lo) / h).astype(int)
    slabs = np.bincount(k, weights=volume)
    m = int(np.argmax(slabs))
    a = b = m
    while a > 0 and slabs[a - 1] >= HEAD_SLAB_SHARE * slabs[m]:
        a -= 1
    while b + 1 < len(slabs) and slabs[b + 1] >= HEAD_SLAB_SHARE * slabs[m]:
        b += 1
    inside = (k >= a) & (k <= b)
    return float((z - radius)[inside].min()), float((z + radius)[inside].max())


def head(run_dir: str | os.PathLike) -> dict:
    """The head per frame: `time`, `bottom`, `top` and `height` [m] of its foam layer
    (`head_layer`; nan before any foam), and `volume` [m^3], all dry bubbles' gas and film
    liquid."""
    run = _run(run_dir)
    times = _times(run)
    rows = []
    for f in frame_numbers(run, "bubbles"):
        c = _bubbles(run, f)
        if c is None or f not in times:
            continue
        d = c["dry"].astype(bool)
        bottom, top = head_layer(c["z"][d].astype(float), c["radius"][d].astype(float), (c["gas"] + c["film"])[d].astype(float))
        rows.append((times[f], bottom, top, float((c["gas"] + c["film"])[d].sum())))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"time": a[:, 0], "bottom": a[:, 1], "top": a[:, 2], "height": a[:, 2] - a[:, 1], "volume": a[:, 3]}


def glass_rim(run_dir: str | os.PathLike, solid: str | None = None) -> tuple[float, float]:
    """A glass's rim height and outer radius [m] from its mesh (the first glass, or `solid`)."""
    scene = run_scene(_run(run_dir))
    for name, kind, v, _ in scene.solid_meshes(0.0):
        if (solid is None and kind == "glass") or name == solid:
            return float(v[:, 2].max()), float(np.hypot(v[:, 0], v[:, 1]).max())
    raise RunDirError(f"{run_dir}: no glass{'' if solid is None else f' named {solid!r}'} in its scene")


def rim_crossing(run_dir: str | os.PathLike, solid: str | None = None) -> dict:
    """Per frame: `time`, `above` (dry bubbles whose centre is above the rim), `outside`
    (dry bubbles outside the glass's outer wall and below its rim: foam running down the
    outside), `clinging` (those of them within `CLINGING` of the wall), `dry` (all dry
    bubbles), `top` (the highest bubble top [m]); and `rim`,
    `outer_radius` and `first_over` (the first time a twentieth of the dry bubbles are
    outside the wall, nan if never: a pour's splash throws out a few)."""
    run = _run(run_dir)
    rim, outer = glass_rim(run, solid)
    times = _times(run)
    rows = []
    for f in frame_numbers(run, "bubbles"):
        c = _bubbles(run, f)
        if c is None:
            continue
        dry = c["dry"].astype(bool)
        r = np.hypot(c["x"], c["y"])
        above = dry & (c["z"] > rim)
        outside = dry & (r > outer) & (c["z"] <= rim)
        clinging = outside & (r - c["radius"] <= outer + CLINGING)
        top = float((c["z"] + c["radius"]).max()) if len(r) else math.nan
        rows.append((times.get(f, math.nan), int(above.sum()), int(outside.sum()), top, int(dry.sum()), int(clinging.sum())))
    a = np.array(rows, dtype=float).reshape(-1, 6)
    over = a[:, 2] > 0.05 * a[:, 4]
    return {
        "time": a[:, 0],
        "above": a[:, 1],
        "outside": a[:, 2],
        "top": a[:, 3],
        "dry": a[:, 4],
        "clinging": a[:, 5],
        "rim": rim,
        "outer_radius": outer,
        "first_over": float(a[over, 0][0]) if over.any() else math.nan,
    }


def cloud_under(run_dir: str | os.PathLike, solid: str, depth: float = 0.04) -> dict:
    """Per frame: the number density [1/m^3] of wet bubbles in the band `depth` deep below the
    moving `solid` (across its width in x, the whole tank in y) against the same band beside
    it (the rest of the liquid at those heights, at least half the solid's width away), and
    their `ratio`."""
    run = _run(run_dir)
    scene = run_scene(run)
    times = _times(run)
    from froth.frames import read_scene_toml

    # The liquid's extent: the container's inside as the scene gives it (its mesh adds walls).
    tanks = [d for d in read_scene_toml(run).get("solid", []) if isinstance(d, dict) and d.get("shape") == "container"]
    if not tanks:
        raise RunDirError(f"{run_dir}: no container in its scene")
    inner_lo, inner_hi = np.asarray(tanks[0]["min"], float), np.asarray(tanks[0]["max"], float)
    rows = []
    for f in frame_numbers(run, "bubbles"):
        t = times.get(f)
        c = _bubbles(run, f)
        if t is None or c is None:
            continue
        box = [v for name, _, v, _ in scene.solid_meshes(t) if name == solid]
        if not box:
            raise RunDirError(f"{run_dir}: no solid named {solid!r} in its scene")
        lo, hi = box[0].min(axis=0), box[0].max(axis=0)
        wet = ~c["dry"].astype(bool)
        x, z = c["x"][wet], c["z"][wet]
        band = (z < lo[2]) & (z >= lo[2] - depth)
        width = hi[0] - lo[0]
        under = band & (x >= lo[0]) & (x <= hi[0])
        side = band & ((x < lo[0] - 0.5 * width) | (x > hi[0] + 0.5 * width)) & (x > inner_lo[0]) & (x < inner_hi[0])
        side_len = max(lo[0] - 0.5 * width - inner_lo[0], 0.0) + max(inner_hi[0] - hi[0] - 0.5 * width, 0.0)
        area_y = inner_hi[1] - inner_lo[1]
        v_under = width * depth * area_y
        v_side = side_len * depth * area_y
        d_under = under.sum() / v_under
        d_side = side.sum() / v_side if v_side > 0 else math.nan
        rows.append((t, d_under, d_side, d_under / d_side if d_side > 0 else math.nan))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"time": a[:, 0], "under": a[:, 1], "beside": a[:, 2], "ratio": a[:, 3]}


def plume(run_dir: str | os.PathLike) -> dict:
    """The plume where the stream meets the glass, per frame while the first pour runs (from a
    tenth of a second on): `time`, and wet bubbles in the glass's half on the stream's side
    (`near`, the side its axis is offset to from the glass's axis) and in the other (`far`),
    and `ratio` near/far (the two halves hold the same liquid)."""
    from froth.frames import read_scene_toml

    run = _run(run_dir)
    pours = [e for e in read_scene_toml(run).get("emitter", []) or [] if isinstance(e, dict) and e.get("type") == "pour"]
    if not pours:
        raise RunDirError(f"{run_dir}: no pour in its scene")
    start, stop = float(pours[0].get("start", 0.0)), float(pours[0].get("stop", math.inf))
    axis = np.asarray(pours[0]["position"][:2], float)
    if not np.hypot(*axis) > 0:
        raise RunDirError(f"{run_dir}: the pour falls on the glass's axis: it has no side")
    side = axis / np.hypot(*axis)
    times = _times(run)
    rows = []
    for f in frame_numbers(run, "bubbles"):
        t = times.get(f)
        if t is None or not (start + 0.1 <= t < stop):
            continue
        c = _bubbles(run, f)
        wet = ~c["dry"].astype(bool)
        s = c["x"][wet] * side[0] + c["y"][wet] * side[1]
        near, far = int((s > 0).sum()), int((s < 0).sum())
        rows.append((t, near, far, near / far if far else math.nan))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"time": a[:, 0], "near": a[:, 1], "far": a[:, 2], "ratio": a[:, 3]}


def clearing(run_dir: str | os.PathLike, frame: int | None = None) -> dict:
    """At `frame` (the last by default): wet bubbles in the lower, middle and upper thirds of
    the liquid column under the head (from the glass's floor, the lowest liquid particle, to
    the head's bottom), and the column's bounds [m]."""
    run = _run(run_dir)
    frames = frame_numbers(run, "bubbles")
    if not frames:
        raise RunDirError(f"{run_dir}: no bubble frames")
    f = frames[-1] if frame is None else frame
    c = _bubbles(run, f)
    liq = read_ply(run / f"liquid_{f:05d}.ply")
    if c is None or len(liq["z"]) == 0:
        raise RunDirError(f"{run_dir}: frame {f} has no bubbles or no liquid")
    floor = float(liq["z"].min())
    dry = c["dry"].astype(bool)
    surface = float(np.quantile(c["z"][dry] - c["radius"][dry], 0.01)) if dry.any() else float(liq["z"].max())
    z = c["z"][~dry]
    edges = floor + (surface - floor) * np.array([0.0, 1 / 3, 2 / 3, 1.0])
    counts = np.histogram(z, bins=edges)[0]
    return {"frame": f, "floor": floor, "surface": surface, "lower": int(counts[0]), "middle": int(counts[1]), "upper": int(counts[2])}


def _moving_solids(run: Path) -> list[str]:
    from froth.frames import read_scene_toml

    return [str(d.get("name")) for d in read_scene_toml(run).get("solid", []) or []
            if isinstance(d, dict) and d.get("motion") and d.get("name")]


def _has_glass(run: Path) -> bool:
    from froth.frames import read_scene_toml

    return any(isinstance(d, dict) and d.get("shape") == "glass" for d in read_scene_toml(run).get("solid", []) or [])


def summary(run_dir: str | os.PathLike) -> dict:
    """The figures docs/reproduction.md sets beside the paper's, for one run: counts at the end,
    bubble sizes, the generation rates, the head, and where the scene has them the glass's rim,
    the clearing beer and the cloud under a moving solid. Plain numbers (SI units), for JSON."""
    run = _run(run_dir)
    counts = ("n_liquid", "n_bubbles_wet", "n_bubbles_dry", "n_nucleated", "n_entrained", "n_sourced", "n_burst")
    st = _stats(run, counts)
    last = {k: float(v[-1]) for k, v in st.items()}
    bad = [k for k in counts if not (math.isfinite(last[k]) and last[k] >= 0)]
    if bad:
        raise RunDirError(f"{run / 'stats.csv'}: last row, {bad[0]}: {last[bad[0]]}; allowed a count of 0 or more")
    out: dict = {
        "run": str(run),
        "time": last["time"],
        "liquid_particles": int(last["n_liquid"]),
        "bubbles": int(last["n_bubbles_wet"] + last["n_bubbles_dry"]),
        "bubbles_dry": int(last["n_bubbles_dry"]),
        "created": int(sum(last[f"n_{k}"] for k in ("nucleated", "entrained", "sourced"))),
        "nucleated": int(last["n_nucleated"]),
        "entrained": int(last["n_entrained"]),
        "burst": int(last["n_burst"]),
    }
    frames = frame_numbers(run, "bubbles")
    c = _bubbles(run, frames[-1]) if frames else None
    if c is not None and len(c["x"]):
        dry = c["dry"].astype(bool)
        out["max_dry_diameter"] = float(2 * c["radius"][dry].max()) if dry.any() else math.nan
        out["median_dry_diameter"] = float(2 * np.median(c["radius"][dry])) if dry.any() else math.nan
    g = generation(run)
    for k in ("rate_during", "rate_after", "after_first", "after_last"):
        if k in g:
            out[f"nucleation_{k}"] = g[k]
    h = head(run)
    height = np.nan_to_num(h["height"], nan=0.0)
    if len(h["time"]):
        for q in (0.25, 0.5, 0.75):
            k = int(np.argmin(np.abs(h["time"] - q * out["time"])))
            out[f"foam_volume_at_{q:g}"] = float(h["volume"][k])
    out["head_height_end"] = float(height[-1]) if len(height) else math.nan
    out["foam_volume_end"] = float(h["volume"][-1]) if len(h["volume"]) else 0.0
    out["head_top_end"] = float(h["top"][-1])
    if out["nucleated"]:
        w = wall_nucleation(run)
        out["nucleation_diameter"] = 2 * w["radius"]
        out["nucleation_wall_distance_median"] = w["median"]
    if _has_glass(run):
        r = rim_crossing(run)
        out["rim"] = r["rim"]
        out["foam_above_rim_max"] = int(r["above"].max()) if len(r["above"]) else 0
        out["foam_outside_glass_max"] = int(r["outside"].max()) if len(r["outside"]) else 0
        out["foam_outside_glass_end"] = int(r["outside"][-1]) if len(r["outside"]) else 0
        out["foam_clinging_end"] = int(r["clinging"][-1]) if len(r["clinging"]) else 0
        out["first_over_rim"] = r["first_over"]
        if pour_window(run) is not None:
            pl = plume(run)
            start, stop = pour_window(run)
            late = pl["time"] >= 0.5 * (start + min(stop, out["time"]))
            if late.any():
                out["plume_side_ratio"] = float(np.nanmedian(pl["ratio"][late]))
        if frames:
            cl = clearing(run)
            out.update({f"wet_{k}_third": cl[k] for k in ("lower", "middle", "upper")})
    for name in _moving_solids(run):
        cu = cloud_under(run, name)
        late = cu["time"] >= 0.25 * out["time"]
        out[f"cloud_under_{name}_ratio_median"] = float(np.nanmedian(cu["ratio"][late])) if late.any() else math.nan
    return out


#: How `report` prints each figure: a label, a scale and a unit.
_UNITS = {
    "time": ("end time", 1, "s"), "rim": ("rim", 1e3, "mm"),
    "max_dry_diameter": ("largest dry bubble", 1e3, "mm across"),
    "median_dry_diameter": ("median dry bubble", 1e3, "mm across"),
    "nucleation_diameter": ("bubbles at release", 1e3, "mm across"),
    "nucleation_wall_distance_median": ("released bubbles' centres from the wall", 1e3, "mm"),
    "head_height_end": ("head at the end", 1e3, "mm"),     "head_top_end": ("head's top at the end", 1e3, "mm"),
    "foam_volume_end": ("foam (dry bubbles' gas and films) at the end", 1e6, "mL"),
    "foam_volume_at_0.25": ("foam at a quarter of the run", 1e6, "mL"),
    "foam_volume_at_0.5": ("foam at half the run", 1e6, "mL"),
    "foam_volume_at_0.75": ("foam at three quarters of the run", 1e6, "mL"),
    "plume_side_ratio": ("wet bubbles on the stream's side over the other side, the pour's second half (median)", 1, ""), "first_over_rim": ("foam first outside the glass", 1, "s"),
}


def report(rows: list[dict]) -> list[str]:
    """One block of lines a run: each figure with its unit."""
    lines = []
    for row in rows:
        lines.append(f"{row['run']}:")
        for k, v in row.items():
            if k == "run":
                continue
            label, scale, unit = _UNITS.get(k, (k.replace("_", " "), 1, "1/s" if k.startswith("nucleation_") else ""))
            if isinstance(v, float):
                text = "nan" if math.isnan(v) else f"{v * scale:.4g}"
            else:
                text = str(v)
            lines.append(f"  {label}: {text}{(' ' + unit) if unit else ''}")
    return lines
