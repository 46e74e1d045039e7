"""Running a scene: frames, stats.csv, progress, clean interruption."""

from __future__ import annotations

import csv
import io
import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from froth import _froth
from froth.frames import prepare_run_dir
from froth.scenes_index import scene_path

STATS_COLUMNS = [
    "frame",
    "time",
    "steps",
    "dt",
    "n_liquid",
    "wall_s",
    "n_emitted",
    "n_removed",
    "density_error",
    "density_iterations",
    "divergence_iterations",
    "steps_over_tolerance",
    "n_bubbles_wet",
    "n_bubbles_dry",
    "n_nucleated",
    "n_sourced",
    "n_burst",
    "n_coalesced",
    "n_split",
    "gas_dissolved",
    "gas_at_sites",
    "gas_in_bubbles",
    "gas_released",
    "gas_removed",
    "gas_total",
    "gas_expected",
    "head_top",
    "head_bottom",
    "mean_bubble_d",
    "max_bubble_d",
]


@dataclass
class RunResult:
    out_dir: Path
    frames_written: int
    frames_planned: int
    interrupted: bool
    steps: int
    wall_s: float
    stats: list = field(default_factory=list)


def write_text_atomic(path: Path, text: str) -> None:
    _froth.write_atomic(str(path), text.encode())


def stats_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=STATS_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


class _Interrupt:
    """First Ctrl-C: finish the frame in progress, then stop. Second: stop at once."""

    def __init__(self) -> None:
        self.requested = False
        self._old = None

    def __enter__(self):
        def handler(signum, frame):
            if self.requested:
                raise KeyboardInterrupt
            self.requested = True
            print("\nfroth: stopping after the frame in progress (Ctrl-C again to stop now)", file=sys.stderr)

        try:
            self._old = signal.signal(signal.SIGINT, handler)
        except ValueError:  # not the main thread
            self._old = None
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


def _progress(total: float, enabled: bool):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(
        total=total,
        unit="s",
        unit_scale=False,
        disable=not enabled,
        file=sys.stderr,
        mininterval=0.5,
        bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s sim [{elapsed}<{remaining}] {postfix}",
    )


def run(
    scene: str | os.PathLike,
    out: str | os.PathLike | None = None,
    preview: bool = False,
    until: float | None = None,
    threads: int = 0,
    seed: int | None = None,
    sets: list[tuple[str, str]] | None = None,
    progress: bool = True,
) -> RunResult:
    """Simulates a scene (a shipped name or a file) and writes its run directory."""
    path = scene_path(str(scene))
    overrides = list(sets or [])
    if until is not None:
        overrides.append(("simulation.end_time", repr(float(until))))
    sc = _froth.load_scene(str(path), overrides, preview)
    # The run directory, emptied of everything froth derived from an earlier run in it.
    out_dir = prepare_run_dir(out, sc.name, path.stem, preview)
    write_text_atomic(out_dir / "scene.toml", sc.to_toml())
    world = _froth.World(sc, threads, seed)
    formats = sc.formats
    fps = sc.fps
    n_frames = max(1, int(math.floor(sc.end_time * fps + 1e-9)))
    frame_dt = 1.0 / fps
    rows: list[dict] = []
    pvd: dict[str, list[tuple[float, str]]] = {"liquid": [], "bubbles": []}
    t0 = time.perf_counter()
    bar = _progress(sc.end_time, progress)

    def write(frame: int) -> None:
        written = world.write_frame(str(out_dir), frame, formats)
        for p in written:
            name = os.path.basename(p)
            if name.endswith(".vtu"):
                pvd["bubbles" if name.startswith("bubbles_") else "liquid"].append((world.time, name))
        for kind, entries in pvd.items():
            if entries:
                _froth.write_pvd(str(out_dir / f"{kind}.pvd"), entries)
        foam = world.foam_summary()
        counts = world.bubble_counts()

        def num(v: float) -> str:
            return "nan" if math.isnan(v) else f"{v:.6g}"

        rows.append(
            {
                "frame": frame,
                "time": f"{world.time:.9g}",
                "steps": world.steps,
                "dt": f"{world.last_dt:.6g}",
                "n_liquid": world.n_liquid,
                "wall_s": f"{time.perf_counter() - t0:.3f}",
                "n_emitted": world.emitted,
                "n_removed": world.removed,
                "density_error": f"{world.density_error:.3e}",
                "density_iterations": world.density_iterations,
                "divergence_iterations": world.divergence_iterations,
                "steps_over_tolerance": world.steps_over_tolerance,
                "n_bubbles_wet": int(foam["wet"]),
                "n_bubbles_dry": int(foam["dry"]),
                "n_nucleated": counts["nucleated"],
                "n_sourced": counts["sourced"],
                "n_burst": counts["burst"],
                "n_coalesced": counts["coalesced"],
                "n_split": counts["split"],
                "gas_dissolved": f"{world.gas_dissolved:.12e}",
                "gas_at_sites": f"{world.gas_at_sites:.12e}",
                "gas_in_bubbles": f"{world.gas_in_bubbles:.12e}",
                "gas_released": f"{world.gas_released:.12e}",
                "gas_removed": f"{world.gas_removed:.12e}",
                "gas_total": f"{world.gas_total:.12e}",
                "gas_expected": f"{world.gas_initial + world.gas_emitted:.12e}",
                "head_top": num(foam["head_top"]),
                "head_bottom": num(foam["head_bottom"]),
                "mean_bubble_d": num(foam["mean_diameter"]),
                "max_bubble_d": num(foam["max_diameter"]),
            }
        )
        write_text_atomic(out_dir / "stats.csv", stats_csv(rows))

    interrupted = False
    frames = 0
    with _Interrupt() as stop:
        write(0)
        frames = 1
        last_wall = time.perf_counter()
        particle_steps = 0.0
        for frame in range(1, n_frames + 1):
            target = frame * frame_dt
            while world.time < target - 1e-12:
                n = world.n_liquid
                world.step(target - world.time)
                particle_steps += n
                if bar is not None:
                    now = time.perf_counter()
                    if now - last_wall > 0.5:
                        rate = particle_steps / max(now - t0, 1e-9)
                        bar.set_postfix_str(
                            f"frame {frame}/{n_frames} step {world.steps} dt {world.last_dt:.2e} s "
                            f"particles {world.n_liquid} bubbles {world.n_bubbles} {rate:.2e} particle-steps/s",
                            refresh=False,
                        )
                        last_wall = now
                    bar.update(world.time - bar.n)
            write(frame)
            frames += 1
            if stop.requested:
                interrupted = frame < n_frames
                break
    if bar is not None:
        bar.close()
    expected = world.gas_initial + world.gas_emitted
    if expected > 0 and abs(world.gas_total - expected) > 1e-9 * expected:
        print(
            f"froth: warning: the gas budget is off by {abs(world.gas_total - expected) / expected:.2e} of the gas "
            f"(gas_total {world.gas_total:.6e} m^3 against {expected:.6e} m^3 in and at the start)",
            file=sys.stderr,
        )
    if world.steps_over_tolerance:
        print(
            f"froth: warning: {world.steps_over_tolerance} of {world.steps} steps ended their density solve above "
            f"liquid.pressure.max_density_error (raise liquid.pressure.max_iterations or lower time_step.max)",
            file=sys.stderr,
        )
    return RunResult(
        out_dir=out_dir,
        frames_written=frames,
        frames_planned=n_frames + 1,
        interrupted=interrupted,
        steps=world.steps,
        wall_s=time.perf_counter() - t0,
        stats=rows,
    )
