"""``froth bench``: fluid particle-steps per second of froth beside SPlisHSPlasH; with
``--scene``, where the time of a whole scene goes, stage by stage (liquid, gas transfer,
bubble pairs, bubble motion, bubble events).

The setup is SPlisHSPlasH's own dam break: a 1 m cube of water in a corner of a 4 x 3 x 1.5 m
closed tank (SPlisHSPlasH is y-up; froth is z-up, so froth's tank is 4 x 1.5 x 3 m), DFSPH
with the same tolerances (mean density error 0.05 %, divergence 0.1 %), the same particle
radius, CFL factor 1 with a 5 ms cap, viscosity 0.01 m^2/s (SPlisHSPlasH's "standard" model,
froth's laminar model, the same formula), the same simulated time and the same thread count.
The two programs run alternately in the same invocation, with the same particle count; only
the stepping loop is timed.
"""

from __future__ import annotations

import json
import math
import resource
import sys
import tempfile
import time
from pathlib import Path

from froth import _froth

SCENE = """
version = 1
name = "bench-dambreak"
[simulation]
end_time = {t}
fps = 1000
gravity = [0.0, 0.0, -9.81]
[liquid]
particle_radius = {r}
rest_density = 1000.0
viscosity = {{ model = "laminar", kinematic = 0.01 }}
[liquid.pressure]
solver = "dfsph"
max_density_error = 0.0005
max_divergence_error = 0.001
max_iterations = 100
[time_step]
cfl = 1.0
max = 0.005
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [{side}, {side}, {side}]
[[solid]]
name = "tank"
shape = "container"
min = [0.0, 0.0, 0.0]
max = [4.0, 1.5, 3.0]
open_top = false
[domain]
min = [-0.2, -0.2, -0.2]
max = [4.2, 1.7, 3.2]
"""


def radius_for(n: int) -> float:
    """Particle radius giving about n particles in the 1 m cube (SPlisHSPlasH's fill)."""
    per_axis = round(n ** (1.0 / 3.0))
    return 0.5 / (per_axis + 1)


def run_froth(r: float, sim_time: float, threads: int) -> dict:
    # The same particle count as SPlisHSPlasH, which fills the 1 m block with round(1 / 2r) - 1
    # particles per axis (one spacing in from its faces): froth's lattice of that many spacings.
    per_axis = round(1.0 / (2 * r)) - 1
    side = per_axis * 2 * r + 1e-9
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "bench.toml"
        p.write_text(SCENE.format(t=sim_time, r=r, side=side))
        scene = _froth.load_scene(str(p))
        t_setup = time.perf_counter()
        world = _froth.World(scene, threads)
        setup = time.perf_counter() - t_setup
        n = world.n_liquid
        t0 = time.perf_counter()
        particle_steps = 0
        density_its = divergence_its = 0
        while world.time < sim_time - 1e-12:
            k = world.n_liquid
            world.step(sim_time - world.time)
            particle_steps += k
            density_its += world.density_iterations
            divergence_its += world.divergence_iterations
        wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {
        "fluid_particles": n,
        "steps": world.steps,
        "sim_time": world.time,
        "wall_s": wall,
        "setup_s": setup,
        "particle_steps_per_s": particle_steps / wall,
        "density_iterations_per_step": density_its / max(world.steps, 1),
        "divergence_iterations_per_step": divergence_its / max(world.steps, 1),
        "process_peak_rss_mb": rss,  # lifetime peak of this process (sizes run in increasing order)
    }


def run_scene(ref: str, preview: bool, until: float | None, threads: int, every: float) -> dict:
    """Simulates a scene without writing frames; reports where the time goes, stage by stage,
    and the liquid and bubble counts along the way."""
    from froth.scenes_index import scene_path

    path = scene_path(ref)
    overrides = [("simulation.end_time", repr(float(until)))] if until else []
    scene = _froth.load_scene(str(path), overrides, preview)
    world = _froth.World(scene, threads)
    t_end = scene.end_time
    rows = []
    t0 = time.perf_counter()
    next_report = every
    density_its = divergence_its = 0
    while world.time < t_end - 1e-12:
        # The scene's own steps (only the last is cut to land on the end): reports come after the
        # first step past each report time, so an interval shorter than a step reports every step
        # instead of making the steps that short.
        world.step(t_end - world.time)
        density_its += world.density_iterations
        divergence_its += world.divergence_iterations
        if world.time >= next_report - 1e-12 or world.time >= t_end - 1e-12:
            next_report = every * (math.floor((world.time + 1e-12) / every) + 1)
            row = {
                "time": world.time,
                "wall_s": time.perf_counter() - t0,
                "steps": world.steps,
                "n_liquid": world.n_liquid,
                "n_bubbles": world.n_bubbles,
                "bubble_substeps": world.bubble_substeps,
                # The pressure solves' iterations summed over the steps so far.
                "density_iterations": density_its,
                "divergence_iterations": divergence_its,
                "timings": world.timings(),
            }
            rows.append(row)
            t = row["timings"]
            print(f"t={world.time:6.3f} s  wall {row['wall_s']:8.1f} s  steps {world.steps:6d}  liquid {world.n_liquid:7d}  "
                  f"bubbles {world.n_bubbles:7d}  sub-steps {world.bubble_substeps:3d}  "
                  + "  ".join(f"{k} {v:.1f}" for k, v in t.items()), flush=True)
    return {"scene": ref, "preview": preview, "threads": threads, "rows": rows}


# The stage groups of a scene profile (`--scene`): its table and plot, in stacking order.
SCENE_GROUPS = (
    ("neighbours", ("neighbours",)),
    ("density", ("density", "time_step", "bodies")),
    ("divergence solve", ("divergence_solve",)),
    ("non-pressure", ("non_pressure", "streams")),
    ("pressure solve", ("pressure_solve",)),
    ("gas", ("gas_diffusion", "degassing")),
    ("bubbles", ("bubble_grid", "sample", "transfer", "nucleate", "pairs", "motion", "coupling", "events", "commit")),
    ("advect, emit", ("advect", "emit", "remove")),
)


def scene_intervals(res: dict) -> list[dict]:
    """Per report interval of a scene profile: its simulated span, wall time, steps, the counts
    at its end and the wall time of each stage group."""
    out, prev = [], {"time": 0.0, "wall_s": 0.0, "steps": 0, "timings": {}, "density_iterations": 0,
                     "divergence_iterations": 0}
    for row in res["rows"]:
        t0, t1 = prev["timings"], row["timings"]
        groups = {g: sum(t1.get(f"stage.{s}", 0.0) - t0.get(f"stage.{s}", 0.0) for s in stages)
                  for g, stages in SCENE_GROUPS}
        steps = max(row["steps"] - prev["steps"], 1)
        # Iterations a step of each solve over the interval (None in files from before they
        # were recorded).
        its = {k: (row[k] - prev.get(k, 0)) / steps if k in row else None
               for k in ("density_iterations", "divergence_iterations")}
        out.append({"t0": prev["time"], "t1": row["time"], "wall_s": row["wall_s"] - prev["wall_s"],
                    "steps": row["steps"] - prev["steps"], "n_liquid": row["n_liquid"],
                    "n_bubbles": row["n_bubbles"], "groups": groups, "iterations": its})
        prev = row
    return out


def print_scene_table(res: dict) -> None:
    """The scene profile as a table: per interval, wall time, steps, counts, and the share of
    each stage group."""
    iv = scene_intervals(res)
    names = [g for g, _ in SCENE_GROUPS]
    print("\n| t [s] | wall [s] | steps | ms/step | iterations a step (density + divergence) | liquid | bubbles | "
          + " | ".join(names) + " |")
    print("|---|---|---|---|---|---|---|" + "---|" * len(names))
    for r in iv:
        ms = 1e3 * r["wall_s"] / max(r["steps"], 1)
        shares = " | ".join(f"{100 * r['groups'][g] / max(r['wall_s'], 1e-12):.0f} %" for g in names)
        d, v = r["iterations"]["density_iterations"], r["iterations"]["divergence_iterations"]
        its = f"{d:.2f} + {v:.2f}" if d is not None and v is not None else "-"
        print(f"| {r['t0']:.2f}-{r['t1']:.2f} | {r['wall_s']:.1f} | {r['steps']} | {ms:.1f} | {its} | {r['n_liquid']:,} | "
              f"{r['n_bubbles']:,} | {shares} |")
    if res["rows"]:
        last = res["rows"][-1]
        print(f"total: {last['wall_s']:.1f} s wall for {last['time']:.3f} s simulated, {last['steps']} steps")


def plot_scene(res: dict, path: Path) -> None:
    """Where a scene's time goes: wall time per simulated second by stage group (stacked), and
    the liquid and bubble counts, against the simulated time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    iv = scene_intervals(res)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.2))
    if iv:
        left = [r["t0"] for r in iv]
        width = [r["t1"] - r["t0"] for r in iv]
        bottom = [0.0] * len(iv)
        for g, _ in SCENE_GROUPS:
            h = [r["groups"][g] / max(w, 1e-12) for r, w in zip(iv, width)]
            ax.bar(left, h, width=width, bottom=bottom, align="edge", label=g, edgecolor="none")
            bottom = [b + x for b, x in zip(bottom, h)]
        total = [r["wall_s"] / max(w, 1e-12) for r, w in zip(iv, width)]
        ax.step(left + [iv[-1]["t1"]], total + [total[-1]], where="post", color="k", lw=1, label="all (wall)")
        ends = [r["t1"] for r in iv]
        bx.plot(ends, [r["n_liquid"] for r in iv], "o-", label="liquid particles")
        bx.plot(ends, [r["n_bubbles"] for r in iv], "s-", label="bubbles")
        cx = bx.twinx()
        cx.plot(ends, [row["wall_s"] / 60.0 for row in res["rows"]], "k--", label="wall time (right)")
        cx.set_ylabel("wall time since the start [min]")
        cx.set_ylim(bottom=0)
        cx.legend(loc="lower right")
    name = res.get("scene", "scene") + (" (preview)" if res.get("preview") else "")
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("wall seconds per simulated second")
    ax.set_title(f"{name}: where the time goes, {res.get('threads', '?')} threads")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, alpha=0.3)
    bx.set_xlabel("simulated time [s]")
    bx.set_ylabel("count")
    bx.set_title(f"{name}: liquid particles and bubbles")
    bx.grid(True, alpha=0.3)
    bx.legend(loc="upper left")
    fig.tight_layout()
    from froth.plot import save_png

    save_png(fig, path, dpi=120)
    plt.close(fig)


# Fluid particle counts a benchmark run may have: below MIN_SIZE the block is a few particles
# across, above MAX_SIZE one run takes more memory and time than a benchmark should.
MIN_SIZE, MAX_SIZE, MAX_SIZES = 1000, 2_000_000, 16
# Bubble counts of `--bubbles`: below, the box is a few bubbles across; above, the box's
# liquid and bubbles take more memory than a benchmark should.
BUBBLE_MIN, BUBBLE_MAX = 100, 2_000_000


def parse_sizes(spec: str, lo: int = MIN_SIZE, hi: int = MAX_SIZE, what: str = "particles") -> list[int]:
    """`--sizes` (fluid particles) or `--bubbles`: counts, comma separated, each lo to hi."""
    items = [s.strip() for s in str(spec).split(",")]
    if not any(items) or len(items) > MAX_SIZES:
        raise ValueError(f"'{spec}': give 1 to {MAX_SIZES} {what[:-1]} counts, comma separated (e.g. 25000,50000)")
    out = []
    for s in items:
        if not s.isascii() or not s.isdigit():
            raise ValueError(f"'{spec}': '{s}' is not a whole number of {what}")
        n = int(s)
        if not lo <= n <= hi:
            raise ValueError(f"'{spec}': {n} is out of range; allowed {lo} to {hi} {what}")
        out.append(n)
    return out


def _json_target(path: str | None) -> Path | None:
    """The --json file, checked before the benchmark runs (not after an hour of it)."""
    if path is None:
        return None
    p = Path(path)
    if not str(path) or p.is_dir():
        raise OSError(f"cannot write --json {str(path)!r}: a directory; give a file name")
    if not p.parent.is_dir():
        raise OSError(f"cannot write --json {path}: no folder {p.parent}")
    return p


def _write_json(p: Path | None, obj) -> None:
    if p is not None:
        from froth.frames import write_atomic

        write_atomic(p, json.dumps(obj, indent=2).encode())


def plot_scaling(results: list[dict], spans, path: Path) -> None:
    """Cost per particle-step of both programs against the particle count (median and range of
    the repeats), one panel per span: the scaling plot of docs/performance.md."""
    import statistics

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(spans), figsize=(5.2 * len(spans), 4.0), squeeze=False)
    for ax, (span, t) in zip(axes[0], spans):
        key = "" if span == "short" else "flow_"
        for prog, label, style in (("froth", "froth", "o-"), ("splishsplash", "SPlisHSPlasH", "s--")):
            xs, med, lo, hi = [], [], [], []
            for n in dict.fromkeys(r["target"] for r in results):
                vals = [1e6 / r[f"{key}{prog}"]["particle_steps_per_s"] for r in results
                        if r["target"] == n and f"{key}{prog}" in r]
                if vals:
                    xs.append(next(r for r in results if r["target"] == n)["froth"]["fluid_particles"])
                    med.append(statistics.median(vals))
                    lo.append(min(vals))
                    hi.append(max(vals))
            if xs:
                ax.errorbar(xs, med, yerr=[[m - a for m, a in zip(med, lo)], [b - m for m, b in zip(med, hi)]],
                            fmt=style, capsize=3, label=label)
        ax.set_xscale("log")
        counts = sorted({r["froth"]["fluid_particles"] for r in results})
        ax.set_xticks(counts, [f"{c / 1000:.0f}k" for c in counts])
        ax.minorticks_off()
        ax.set_xlabel("fluid particles")
        ax.set_ylabel("wall time per particle-step [us]")
        ax.set_title(f"dam break, {t:g} s simulated ({span})")
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    from froth.plot import save_png

    save_png(fig, path, dpi=120)
    plt.close(fig)


def _print_table(results: list[dict], spans) -> None:
    """Per size and span: both programs' particle-steps/s and the ratio, median and spread."""
    import statistics

    print("\n| n | span | froth particle-steps/s | SPlisHSPlasH particle-steps/s | ratio (median, range) | froth us/particle-step |")
    print("|---|---|---|---|---|---|")
    for n in dict.fromkeys(r["target"] for r in results):
        rows = [r for r in results if r["target"] == n]
        for span, t in spans:
            key = "" if span == "short" else "flow_"
            ours = [r[f"{key}froth"]["particle_steps_per_s"] for r in rows]
            peer = [r[f"{key}splishsplash"]["particle_steps_per_s"] for r in rows if f"{key}splishsplash" in r]
            ratio = [r[f"{key}ratio"] for r in rows if f"{key}ratio" in r]
            fmt = lambda xs: ", ".join(f"{x:.2e}" for x in xs) or "-"
            rr = f"{statistics.median(ratio):.2f} ({min(ratio):.2f}-{max(ratio):.2f})" if ratio else "-"
            cost = statistics.median(1e6 / x for x in ours)
            print(f"| {rows[0]['froth']['fluid_particles']:,} | {span} {t:g} s | {fmt(ours)} | {fmt(peer)} | {rr} | {cost:.2f} |")


def main(args) -> int:
    target = _json_target(args.json)
    _json_target(getattr(args, "plot", None))  # the same checks, before the hour of running
    if getattr(args, "bubbles", None):
        from froth.bench_bubbles import main as bubbles_main

        _write_json(target, bubbles_main(args))
        return 0
    if args.scene:
        res = run_scene(args.scene, args.preview, args.until, args.threads, args.every)
        print_scene_table(res)
        _write_json(target, res)
        if getattr(args, "plot", None):
            plot_scene(res, Path(args.plot))
        return 0
    sizes = args.sizes if isinstance(args.sizes, list) else parse_sizes(args.sizes)
    flow = float(getattr(args, "flow_time", 0.0) or 0.0)
    # The short run (the column at rest, before it has moved much), then the flow: the surge,
    # its impact on the far wall and the slosh (hundreds of steps).
    spans = [("short", args.sim_time)] + ([("flow", flow)] if flow > 0 else [])
    results = []
    peer_error = None
    for n in sizes:
        r = radius_for(n)
        for rep in range(max(1, args.repeats)):
            row = {"target": n, "particle_radius": r, "repeat": rep}
            for span, t in spans:
                ours = run_froth(r, t, args.threads)
                key = "" if span == "short" else "flow_"
                row[f"{key}froth"] = ours
                print(f"n~{n:>7} r={r:.6f} {span} {t:g} s froth: {ours['fluid_particles']} particles, {ours['steps']} steps, "
                      f"{ours['wall_s']:.2f} s, {ours['particle_steps_per_s']:.3e} particle-steps/s", flush=True)
                if not args.no_peer and peer_error is None:
                    try:
                        from froth.bench_peer import run_splishsplash

                        peer = run_splishsplash(particle_radius=r, sim_time=t, threads=args.threads)
                        row[f"{key}splishsplash"] = peer
                        ratio = ours["particle_steps_per_s"] / peer["particle_steps_per_s"]
                        row[f"{key}ratio"] = ratio
                        print(f"{'':>10} SPlisHSPlasH: {peer['fluid_particles']} particles, {peer['steps']} steps, "
                              f"{peer['wall_s']:.2f} s, {peer['particle_steps_per_s']:.3e} particle-steps/s; "
                              f"froth / SPlisHSPlasH = {ratio:.2f}", flush=True)
                    except RuntimeError as e:
                        peer_error = str(e)
                        print(f"froth: SPlisHSPlasH not run: {e}", file=sys.stderr)
            results.append(row)
    _print_table(results, spans)
    plot = getattr(args, "plot", None)
    if plot:
        plot_scaling(results, spans, Path(plot))
    _write_json(target, {"sim_time": args.sim_time, "flow_time": flow, "threads": args.threads, "results": results})
    return 0
