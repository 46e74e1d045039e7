"""The paper's claims measured on a run directory (docs/reproduction.md).

Each function reads what `froth run` wrote (the resolved scene, `stats.csv` and the bubble
frames) and returns plain numbers in SI units, so that the same figures serve the preview
checks in the tests, `froth measure` and `scripts/reproduce.sh`:

- `generation`: bubbles made per second, nucleated, entrained and sourced, frame to frame, and
  the nucleation rate during the pour against after it (section 3.2: "as the dissolved gas is
  used, the bubble generation rate slows");
- `wall_nucleation`: how far from the solids the bubbles the sites have just released are;
- `head`: the head's bottom, top, height and volume over time (its foam layer in the frames);
- `rim_crossing`: dry foam above a glass's rim and outside its wall (the overpour);
- `plume`: wet bubbles in the glass's half on the stream's side against the other half, and in
  the column under the stream against the same column across the glass;
- `clearing`: wet bubbles in the lower, middle and upper thirds of the beer under the head;
- `cloud_under`: bubbles below a moving object against the same depth band beside it (the
  tank, Fig. 3).

The scene is read through the engine (`run_scene`): its values are the resolved ones, in SI
units, checked, whatever the file spells.
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

import numpy as np

from froth.frames import RunDirError, frame_numbers, read_ply, read_stats, run_scene

#: A bubble the sites released this long ago or less counts as just released [s]: a few steps.
YOUNG = 0.005

#: A dry bubble outside a glass whose surface is this close to the glass's outer wall clings
#: to it [m].
CLINGING = 0.003

#: The plume's column: wet bubbles in the glass within this horizontal distance of the
#: stream's axis [m] (the ale's stream is 16 mm across), against as far from its mirror image
#: across the glass's axis.
PLUME_COLUMN = 0.015

#: A head's layer: the horizontal slabs around its fullest that hold at least this share of
#: the fullest slab's foam (gas and film liquid).
HEAD_SLAB_SHARE = 0.15

#: The foam of a frame may span at most this many slabs: more is not a head in a scene.
MAX_SLABS = 1_000_000

#: The bubble frames' columns these measures read, with their PLY types.
COLUMNS = {"x": "f", "y": "f", "z": "f", "radius": "f", "dry": "i", "age": "f", "gas": "f", "film": "f", "site": "i"}


def _run(run_dir: str | os.PathLike) -> Path:
    p = Path(run_dir)
    if not p.is_dir():
        raise RunDirError(f"{p}: no such run directory")
    return p


def _bubbles(run: Path, frame: int) -> dict | None:
    p = run / f"bubbles_{frame:05d}.ply"
    if not p.exists():
        return None
    c = read_ply(p, COLUMNS)
    for k in ("gas", "film", "age"):
        if len(c[k]) and not np.isfinite(c[k]).all():
            raise RunDirError(f"{p}: property '{k}' holds a value that is not finite")
    return c


_CACHE: dict = {}


def _cached(path: Path, load):
    """`load(path)`, read once while the file stays as it was (its size and modification
    time): every measure of a run reads the same scene and statistics."""
    try:
        st = path.stat()
        key = (str(path.resolve()), load.__name__, st.st_mtime_ns, st.st_size)
    except OSError:
        return load(path)
    if key not in _CACHE:
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[key] = load(path)
    return _CACHE[key]


def _scene_loaded(scene_toml: Path):
    """The run's scene as the engine loads it, and as a table of its resolved values."""
    scene = run_scene(scene_toml.parent)
    return scene, tomllib.loads(scene.to_toml())


def _engine_scene(run: Path):
    return _cached(run / "scene.toml", _scene_loaded)[0]


def _stats_of(stats_csv: Path) -> dict:
    return read_stats(stats_csv.parent)


def _stats(run: Path, need: tuple[str, ...]) -> dict:
    """The run's stats.csv, with the columns `need` (a RunDirError names one it lacks) and
    times that increase from row to row."""
    st = _cached(run / "stats.csv", _stats_of)
    for k in need:
        if k not in st:
            raise RunDirError(f"{run / 'stats.csv'}: no column '{k}' in its header (froth run writes it)")
    t = st["time"]
    if len(t) > 1 and not (np.diff(t) > 0).all():
        i = int(np.argmax(~(np.diff(t) > 0))) + 1
        raise RunDirError(f"{run / 'stats.csv'}: row {i + 1} (line {i + 2}), time: {t[i]!r} after {t[i - 1]!r}; "
                          "allowed times that increase row by row")
    return st


def _times(run: Path) -> dict[int, float]:
    st = _cached(run / "stats.csv", _stats_of)
    return {int(f): float(t) for f, t in zip(st["frame"], st["time"])}


def _frames(run: Path):
    """(frame, time, bubble columns) of every bubble frame with a stats row, in order."""
    times = _times(run)
    for f in frame_numbers(run, "bubbles"):
        c = _bubbles(run, f)
        if c is not None and f in times:
            yield f, times[f], c


def _scene(run: Path) -> dict:
    """The run's scene as the engine resolves it (every value in SI units, checked)."""
    return _cached(run / "scene.toml", _scene_loaded)[1]


def _pour(run: Path) -> dict | None:
    for e in _scene(run).get("emitter", []):
        if e.get("type") == "pour":
            return e
    return None


def pour_window(run_dir: str | os.PathLike) -> tuple[float, float] | None:
    """The first pour emitter's start and stop times [s] from the run's scene, or None."""
    e = _pour(_run(run_dir))
    return None if e is None else (float(e["start"]), float(e["stop"]))


def _glass(run: Path, solid: str | None = None) -> tuple[np.ndarray, float, float]:
    """A glass's axis (x, y), rim height and outer radius [m] from its mesh (the first glass,
    or the solid named `solid`)."""
    for name, kind, v, _ in _engine_scene(run).solid_meshes(0.0):
        if (solid is None and kind == "glass") or name == solid:
            axis = 0.5 * (v[:, :2].min(axis=0) + v[:, :2].max(axis=0))
            return axis, float(v[:, 2].max()), float(np.hypot(*(v[:, :2] - axis).T).max())
    raise RunDirError(f"{run}: no glass{'' if solid is None else f' named {solid!r}'} in its scene")


def glass_rim(run_dir: str | os.PathLike, solid: str | None = None) -> tuple[float, float]:
    """A glass's rim height and outer radius [m] (the first glass, or `solid`)."""
    _, rim, outer = _glass(_run(run_dir), solid)
    return rim, outer


def generation(run_dir: str | os.PathLike) -> dict:
    """Bubbles made per second, frame to frame: `time` (the interval's middle), `nucleated`,
    `entrained`, `sourced`; with a pour, `rate_during` (mean nucleation rate from a quarter of
    the pour to its stop) and `rate_after` (from a fifth of a second after the stop to the end),
    and `after_first`/`after_last` (the first and last halves of that after-window); nan where
    the run does not reach a window."""
    run = _run(run_dir)
    st = _stats(run, ("n_nucleated", "n_entrained", "n_sourced"))
    t = st["time"]
    out: dict = {"time": 0.5 * (t[1:] + t[:-1])}
    dt = np.diff(t)
    for k in ("nucleated", "entrained", "sourced"):
        out[k] = np.diff(st[f"n_{k}"]) / dt
    pour = pour_window(run)
    if pour is not None:
        start, stop = pour
        n, end = st["n_nucleated"], float(t[-1])

        def mean_rate(a: float, b: float) -> float:
            if not (b > a and b <= end):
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
    world = World(_engine_scene(run), threads=1)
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
    span = (float(z.max()) - lo) / h
    if not span < MAX_SLABS:
        raise RunDirError(f"dry bubbles from z = {lo:.6g} m to {float(z.max()):.6g} m: more than {MAX_SLABS} slabs of "
                          f"{h * 1e3:.3g} mm; not a head (is a frame damaged?)")
    k = np.floor((z - lo) / h).astype(np.int64)
    slabs = np.bincount(k, weights=volume)
    m = int(np.argmax(slabs))
    a = b = m
    while a > 0 and slabs[a - 1] >= HEAD_SLAB_SHARE * slabs[m]:
        a -= 1
    while b + 1 < len(slabs) and slabs[b + 1] >= HEAD_SLAB_SHARE * slabs[m]:
        b += 1
    inside = (k >= a) & (k <= b)
    return float((z - radius)[inside].min()), float((z + radius)[inside].max())


def _layer(run: Path, frame: int, c: dict) -> tuple[float, float]:
    """`head_layer` of a frame's dry bubbles; a frame it refuses is named."""
    d = c["dry"].astype(bool)
    try:
        return head_layer(c["z"][d].astype(float), c["radius"][d].astype(float), (c["gas"] + c["film"])[d].astype(float))
    except RunDirError as e:
        raise RunDirError(f"{run / f'bubbles_{frame:05d}.ply'}: {e}") from None


def head(run_dir: str | os.PathLike) -> dict:
    """The head per frame: `time`, `bottom`, `top` and `height` [m] of its foam layer
    (`head_layer`; nan before any foam), and `volume` [m^3], all dry bubbles' gas and film
    liquid."""
    run = _run(run_dir)
    rows = []
    for f, t, c in _frames(run):
        bottom, top = _layer(run, f, c)
        rows.append((t, bottom, top, float((c["gas"] + c["film"])[c["dry"].astype(bool)].sum())))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"time": a[:, 0], "bottom": a[:, 1], "top": a[:, 2], "height": a[:, 2] - a[:, 1], "volume": a[:, 3]}


def final_head(run_dir: str | os.PathLike) -> tuple[float, float]:
    """The bottom and top [m] of the head's foam layer (`head_layer`) in the run's last bubble
    frame; (nan, nan) without dry bubbles or bubble frames."""
    run = _run(run_dir)
    frames = frame_numbers(run, "bubbles")
    c = _bubbles(run, frames[-1]) if frames else None
    return _layer(run, frames[-1], c) if c is not None else (math.nan, math.nan)


def rim_crossing(run_dir: str | os.PathLike, solid: str | None = None) -> dict:
    """Per frame: `time`, `above` (dry bubbles whose centre is above the rim), `outside`
    (dry bubbles outside the glass's outer wall and below its rim: foam running down the
    outside), `clinging` (those of them within `CLINGING` of the wall), `dry` (all dry
    bubbles), `top` (the highest dry bubble's top [m]); and `rim`, `outer_radius` and
    `first_over` (the first time a twentieth of the dry bubbles are outside the wall, nan if
    never: a pour's splash throws out a few)."""
    run = _run(run_dir)
    axis, rim, outer = _glass(run, solid)
    rows = []
    for _, t, c in _frames(run):
        dry = c["dry"].astype(bool)
        r = np.hypot(c["x"] - axis[0], c["y"] - axis[1])
        above = dry & (c["z"] > rim)
        outside = dry & (r > outer) & (c["z"] <= rim)
        clinging = outside & (r - c["radius"] <= outer + CLINGING)
        top = float((c["z"] + c["radius"])[dry].max()) if dry.any() else math.nan
        rows.append((t, int(above.sum()), int(outside.sum()), top, int(dry.sum()), int(clinging.sum())))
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


def _in_glass(c: dict, axis: np.ndarray, rim: float, outer: float) -> np.ndarray:
    return (np.hypot(c["x"] - axis[0], c["y"] - axis[1]) < outer) & (c["z"] < rim)


def plume(run_dir: str | os.PathLike) -> dict:
    """The plume where the stream meets the glass, per frame while the first pour runs (from a
    tenth of a second on): `time`; wet bubbles inside the glass in its half on the stream's
    side (`near`: the side the stream's axis is offset to from the glass's) and in the other
    (`far`), and `ratio` near/far (the two halves hold the same liquid); and wet bubbles in the
    glass within `PLUME_COLUMN` of the stream's axis (`column`, the plume itself: the pour
    falls straight down) and of its mirror image across the glass's axis (`mirror`, clipped by
    the glass as the column is), and `column_ratio` column/mirror. Half the glass holds the
    bubbles the circulation carries round it as well as the plume; the column holds the plume.
    Empty arrays when the scene has no pour or the stream falls on the glass's axis."""
    run = _run(run_dir)
    pour = _pour(run)
    axis, rim, outer = _glass(run)
    keys = ("time", "near", "far", "ratio", "column", "mirror", "column_ratio")
    empty = {k: np.zeros(0) for k in keys}
    if pour is None:
        return empty
    offset = np.asarray(pour["position"][:2], float) - axis
    if not np.hypot(*offset) > 0:
        return empty
    side = offset / np.hypot(*offset)
    stream, across = axis + offset, axis - offset
    start, stop = float(pour["start"]), float(pour["stop"])
    rows = []
    for _, t, c in _frames(run):
        if not (start + 0.1 <= t < stop):
            continue
        wet = ~c["dry"].astype(bool) & _in_glass(c, axis, rim, outer)
        x, y = c["x"][wet], c["y"][wet]
        s = (x - axis[0]) * side[0] + (y - axis[1]) * side[1]
        near, far = int((s > 0).sum()), int((s < 0).sum())
        col = int((np.hypot(x - stream[0], y - stream[1]) < PLUME_COLUMN).sum())
        mir = int((np.hypot(x - across[0], y - across[1]) < PLUME_COLUMN).sum())
        rows.append((t, near, far, near / far if far else math.nan, col, mir, col / mir if mir else math.nan))
    a = np.array(rows, dtype=float).reshape(-1, len(keys))
    return {k: a[:, i] for i, k in enumerate(keys)}


def clearing(run_dir: str | os.PathLike, frame: int | None = None) -> dict | None:
    """At `frame` (the last by default): wet bubbles inside the glass in the lower, middle and
    upper thirds of the beer under the head, from the lowest liquid particle in the glass to
    the head's bottom (`head_layer`; the highest liquid particle in the glass without a head),
    and the column's bounds [m]. None when the frame has no liquid in the glass or no column."""
    run = _run(run_dir)
    frames = frame_numbers(run, "bubbles")
    if not frames:
        return None
    f = frames[-1] if frame is None else frame
    c = _bubbles(run, f)
    lp = run / f"liquid_{f:05d}.ply"
    if c is None or not lp.exists():
        return None
    liq = read_ply(lp)
    axis, rim, outer = _glass(run)
    in_glass = _in_glass(liq, axis, rim, outer)
    if not in_glass.any():
        return None
    floor = float(liq["z"][in_glass].min())
    dry = c["dry"].astype(bool)
    bottom, _ = _layer(run, f, c)
    surface = bottom if math.isfinite(bottom) else float(liq["z"][in_glass].max())
    if not surface > floor:
        return None
    z = c["z"][~dry & _in_glass(c, axis, rim, outer)]
    edges = floor + (surface - floor) * np.array([0.0, 1 / 3, 2 / 3, 1.0])
    counts = np.histogram(z, bins=edges)[0]
    return {"frame": f, "floor": floor, "surface": surface, "lower": int(counts[0]), "middle": int(counts[1]), "upper": int(counts[2])}


def cloud_under(run_dir: str | os.PathLike, solid: str, depth: float = 0.04) -> dict:
    """Per frame: the number density [1/m^3] of wet bubbles in the band `depth` deep below the
    moving `solid` (across its width in x, the whole container in y) against the same band
    beside it (the rest of the container's width at those heights, at least half the solid's
    width away), and their `ratio` (nan where the band beside it is empty of room)."""
    run = _run(run_dir)
    scene = _engine_scene(run)
    # The liquid's extent: the first container's inside as the scene gives it (its mesh adds
    # walls).
    tanks = [d for d in _scene(run).get("solid", []) if d.get("shape") == "container"]
    if not tanks:
        raise RunDirError(f"{run}: no container in its scene: the band beside the solid is not defined")
    tank = tanks[0]
    if any(abs(a) > 0 for a in tank.get("rotation", [0.0, 0.0, 0.0])):
        raise RunDirError(f"{run}: its container is rotated: the cloud under a solid is measured in an upright one")
    pos, scale = np.asarray(tank.get("position", [0.0] * 3), float), float(tank.get("scale", 1.0))
    inner_lo, inner_hi = pos + scale * np.asarray(tank["min"], float), pos + scale * np.asarray(tank["max"], float)
    rows = []
    for _, t, c in _frames(run):
        box = [v for name, _, v, _ in scene.solid_meshes(t) if name == solid]
        if not box:
            raise RunDirError(f"{run}: no solid named {solid!r} in its scene")
        lo, hi = box[0].min(axis=0), box[0].max(axis=0)
        wet = ~c["dry"].astype(bool)
        x, z = c["x"][wet], c["z"][wet]
        band = (z < lo[2]) & (z >= lo[2] - depth)
        width = hi[0] - lo[0]
        under = band & (x >= lo[0]) & (x <= hi[0])
        side = band & ((x < lo[0] - 0.5 * width) | (x > hi[0] + 0.5 * width)) & (x > inner_lo[0]) & (x < inner_hi[0])
        side_len = max(lo[0] - 0.5 * width - inner_lo[0], 0.0) + max(inner_hi[0] - hi[0] - 0.5 * width, 0.0)
        area_y = inner_hi[1] - inner_lo[1]
        d_under = under.sum() / (width * depth * area_y)
        d_side = side.sum() / (side_len * depth * area_y) if side_len > 0 else math.nan
        rows.append((t, d_under, d_side, d_under / d_side if d_side > 0 else math.nan))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"time": a[:, 0], "under": a[:, 1], "beside": a[:, 2], "ratio": a[:, 3]}


def _median(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.median(x)) if len(x) else math.nan


def summary(run_dir: str | os.PathLike) -> dict:
    """The figures docs/reproduction.md sets beside the paper's, for one run: counts at the end,
    bubble sizes, the generation rates, the head (at the end and every half second), and
    where the scene has them the glass's rim, the plume, the clearing beer and the cloud under
    a moving solid. Plain numbers (SI units; nan where a figure is not defined), for JSON."""
    run = _run(run_dir)
    sc = _scene(run)  # the engine checks the scene first: a damaged one is named as such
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
    if len(h["time"]):
        out["head_height_end"] = float(h["height"][-1])
        out["head_top_end"] = float(h["top"][-1])
        out["foam_volume_end"] = float(h["volume"][-1])
        for i in range(1, int(math.floor(2 * out["time"] + 1e-9)) + 1):
            s = 0.5 * i
            k = int(np.argmin(np.abs(h["time"] - s)))
            if abs(h["time"][k] - s) < 1e-6:
                out[f"head_height_at_{s:g}s"] = float(h["height"][k])
                out[f"foam_volume_at_{s:g}s"] = float(h["volume"][k])
    if out["nucleated"]:
        w = wall_nucleation(run)
        out["nucleation_diameter"] = 2 * w["radius"]
        out["nucleation_wall_distance_median"] = w["median"]
        out["nucleation_wall_distance_p90"] = w["p90"]
    solids = sc.get("solid", [])
    if any(d.get("shape") == "glass" for d in solids):
        r = rim_crossing(run)
        out["rim"] = r["rim"]
        if len(r["time"]):
            out["foam_above_rim_max"] = int(r["above"].max())
            out["foam_outside_glass_max"] = int(r["outside"].max())
            out["foam_outside_glass_end"] = int(r["outside"][-1])
            out["foam_clinging_end"] = int(r["clinging"][-1])
        out["first_over_rim"] = r["first_over"]
        pl = plume(run)
        window = pour_window(run)
        if len(pl["time"]) and window is not None:
            late = pl["time"] >= 0.5 * (window[0] + min(window[1], out["time"]))
            out["plume_side_ratio"] = _median(pl["ratio"][late])
            out["plume_column_ratio"] = _median(pl["column_ratio"][late])
        cl = clearing(run)
        if cl is not None:
            out.update({f"wet_{k}_third": cl[k] for k in ("lower", "middle", "upper")})
    if any(d.get("shape") == "container" for d in solids):
        for d in solids:
            if d.get("motion") and d.get("name") and d.get("shape") != "container":
                cu = cloud_under(run, str(d["name"]))
                late = cu["time"] >= 0.25 * out["time"]
                out[f"cloud_under_{d['name']}_ratio_median"] = _median(cu["ratio"][late])
    return out


#: How `report` prints each figure: a label, a scale and a unit.
_UNITS = {
    "time": ("end time", 1, "s"), "rim": ("rim", 1e3, "mm"),
    "max_dry_diameter": ("largest dry bubble", 1e3, "mm across"),
    "median_dry_diameter": ("median dry bubble", 1e3, "mm across"),
    "nucleation_diameter": ("bubbles at release", 1e3, "mm across"),
    "nucleation_wall_distance_median": ("released bubbles' centres from the solids, median", 1e3, "mm"),
    "nucleation_wall_distance_p90": ("released bubbles' centres from the solids, 90th percentile", 1e3, "mm"),
    "head_height_end": ("head at the end", 1e3, "mm"),
    "head_top_end": ("head's top at the end", 1e3, "mm"),
    "foam_volume_end": ("foam (dry bubbles' gas and films) at the end", 1e6, "mL"),
    "plume_side_ratio": ("wet bubbles on the stream's side over the other side, the pour's second half (median)", 1, ""),
    "plume_column_ratio": ("wet bubbles in the column under the stream over the same column across the glass, the pour's second half (median)", 1, ""),
    "first_over_rim": ("a twentieth of the foam outside the glass at", 1, "s"),
}


def _unit(key: str) -> tuple[str, float, str]:
    if key in _UNITS:
        return _UNITS[key]
    if key.startswith("head_height_at_"):
        return (f"head at {key.removeprefix('head_height_at_').removesuffix('s')} s", 1e3, "mm")
    if key.startswith("foam_volume_at_"):
        return (f"foam at {key.removeprefix('foam_volume_at_').removesuffix('s')} s", 1e6, "mL")
    return (key.replace("_", " "), 1, "1/s" if key.startswith("nucleation_") else "")


def report(rows: list[dict]) -> list[str]:
    """One block of lines a run: each figure with its unit."""
    lines = []
    for row in rows:
        lines.append(f"{row['run']}:")
        for k, v in row.items():
            if k == "run":
                continue
            label, scale, unit = _unit(k)
            text = ("nan" if math.isnan(v) else f"{v * scale:.4g}") if isinstance(v, float) else str(v)
            lines.append(f"  {label}: {text}{(' ' + unit) if unit else ''}")
    return lines


def to_json(rows: list[dict]) -> str:
    """The rows as JSON, figures that are not defined (nan) as null."""
    import json

    def clean(v):
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return json.dumps([{k: clean(v) for k, v in r.items()} for r in rows], indent=1, allow_nan=False) + "\n"
