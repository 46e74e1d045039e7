"""Running a scene: frames, stats.csv, progress, clean interruption."""

from __future__ import annotations

import csv
import io
import math
import os
import signal
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from froth import _froth
from froth.errors import FrothError
from froth.frames import (FRAME_RE, PARTIAL_RE, STAGE_NAME, hold_run_dir, keep_whole_frames, prepare_run_dir, release_run_dir,
                          solid_file, solid_stems)
from froth.scenes_index import scene_path
from froth.solids import pvd_entries, run_solids, write_solids

# With output.checkpoint_every = 0: a checkpoint whenever this much wall time has passed.
CHECKPOINT_WALL_S = 120.0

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
    "n_entrained",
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
    try:
        write_text_atomic(out_dir / "scene.toml", sc.to_toml())
        world = _froth.World(sc, threads, seed)
        _note_threads(world, threads)
        r = _Run(world, sc, out_dir, progress)
    except BaseException:
        release_run_dir(out_dir)
        raise
    return r.go()


def resume(run_dir: str | os.PathLike, threads: int = 0, progress: bool = True) -> RunResult:
    """Continues the run in `run_dir` from its newest good checkpoint, with the run's own
    resolved scene: frames after the checkpoint are written again and stats.csv is cut to
    match, so the run directory ends as an uninterrupted run would have left it."""
    out_dir = Path(run_dir)
    scene_file = out_dir / "scene.toml"
    if not scene_file.is_file():
        raise ResumeError(f"{out_dir}: no scene.toml: not a run directory written by `froth run`")
    sc = _froth.load_scene(str(scene_file))
    hold_run_dir(out_dir)  # its frames after the checkpoint go below: not under a live run
    try:
        r = _resume_run(out_dir, threads, sc, progress)
    except BaseException:
        release_run_dir(out_dir)
        raise
    return r.go()


def _resume_run(out_dir: Path, threads: int, sc, progress: bool) -> _Run:
    """The frame loop of `resume`, set at the newest good checkpoint, with the run directory cut
    back to it."""
    world, ck, damaged = _froth.World.resume(str(out_dir), threads, sc)
    for d in damaged:
        print(f"froth: warning: skipping a damaged checkpoint: {d}", file=sys.stderr)
    if world is None:
        raise ResumeError(f"{out_dir}: no checkpoint to resume from in {out_dir / 'checkpoints'} (run the scene again)")
    _note_threads(world, threads)
    frame = int(ck["frame"])
    rows = _read_stats(out_dir / "stats.csv", frame)
    # Frames after the checkpoint are written again; writes a kill cut short go.
    stems = solid_stems(out_dir)
    for p in out_dir.iterdir():
        m = FRAME_RE.fullmatch(p.name)
        solid = solid_file(p.name, stems)
        k = int(m.group(2)) if m else solid[1] if solid else None
        if k is not None and k > frame and p.is_file():
            p.unlink()
    # The stage is made again from the frames at the run's end.
    (out_dir / STAGE_NAME).unlink(missing_ok=True)
    for d in (out_dir, out_dir / "checkpoints"):
        for p in d.glob(".*.partial"):
            if PARTIAL_RE.fullmatch(p.name) and p.is_file():
                p.unlink()
    r = _Run(world, sc, out_dir, progress)
    r.resume_from(frame, list(ck["frame_times"]), rows)
    return r


class ResumeError(FrothError):
    """A run directory that cannot be resumed (the message says why)."""


def _note_threads(world, requested: int) -> None:
    if requested > world.threads:
        print(f"froth: --threads {requested}: using {world.threads}, the cores of this machine", file=sys.stderr)


def _read_stats(path: Path, frame: int) -> list[dict]:
    """The rows of stats.csv up to and including `frame` (a resumed run keeps them)."""
    try:
        with path.open(newline="") as f:
            rows = [r for r in csv.DictReader(f)]
    except OSError as e:
        raise ResumeError(f"{path}: cannot read it ({e.strerror})") from None
    kept = [r for r in rows if r.get("frame", "").isdigit() and int(r["frame"]) <= frame]
    if [int(r["frame"]) for r in kept] != list(range(frame + 1)) or any(None in r or set(r) != set(STATS_COLUMNS) for r in kept):
        raise ResumeError(f"{path}: its rows do not cover frames 0..{frame} of the checkpoint (the file is damaged)")
    return kept


class _Run:
    """The frame loop of a run: steps to each frame time, writes the frame, its stats row and,
    when due, a checkpoint."""

    def __init__(self, world, sc, out_dir: Path, progress: bool, on_frame=None) -> None:
        self.world, self.sc, self.out_dir, self.progress = world, sc, out_dir, progress
        self.on_frame = on_frame  # called with each frame's number once it is written
        self.formats = sc.formats
        # The frame formats ("usd" is a stage made from the PLY frames at the end).
        self.frame_formats = [f for f in self.formats if f in ("ply", "vtk")]
        self.solids = run_solids(tomllib.loads(sc.to_toml()))
        self.solid_exts = [{"ply": "ply", "vtk": "vtu"}[f] for f in self.frame_formats]
        # Solids at rest are written with the first frame this run writes.
        self.solids_at_rest_due = True
        self.n_frames = max(1, int(math.floor(sc.end_time * sc.fps + 1e-9)))
        self.frame_dt = 1.0 / sc.fps
        self.rows: list[dict] = []
        self.pvd: dict[str, list[tuple[float, str]]] = {"liquid": [], "bubbles": []}
        if "vtk" in self.formats:
            self.pvd.update({s.stem: [] for s in self.solids})
        self.frame_times: list[float] = []
        self.first = 0
        self.t0 = time.perf_counter()
        self.every = sc.checkpoint_every
        self.last_checkpoint = time.perf_counter()

    def resume_from(self, frame: int, frame_times: list[float], rows: list[dict]) -> None:
        self.first = frame + 1
        self.frame_times = frame_times
        self.rows = rows
        if "vtk" in self.formats:
            for f, t in enumerate(frame_times):
                self.pvd["liquid"].append((t, f"liquid_{f:05d}.vtu"))
                if self.world.has_bubbles:
                    self.pvd["bubbles"].append((t, f"bubbles_{f:05d}.vtu"))
            for s in self.solids:
                self.pvd[s.stem] = pvd_entries(s, frame_times)
        # wall_s goes on from where the run stopped.
        self.t0 = time.perf_counter() - float(rows[-1]["wall_s"])

    def checkpoint(self, frame: int) -> None:
        self.world.save_checkpoint(str(self.out_dir), frame, self.frame_times)
        self.last_checkpoint = time.perf_counter()

    def due(self, frame: int) -> bool:
        if self.every > 0:
            return frame % self.every == 0
        return time.perf_counter() - self.last_checkpoint >= CHECKPOINT_WALL_S

    def write(self, frame: int) -> None:
        world, out_dir = self.world, self.out_dir
        written = world.write_frame(str(out_dir), frame, self.frame_formats)
        self.frame_times.append(world.time)
        for p in written:
            name = os.path.basename(p)
            if name.endswith(".vtu"):
                self.pvd["bubbles" if name.startswith("bubbles_") else "liquid"].append((world.time, name))
        write_solids(out_dir, self.sc, self.solids, frame, world.time, self.solid_exts, at_rest=self.solids_at_rest_due)
        self.solids_at_rest_due = False
        if "vtk" in self.formats:
            for s in self.solids:
                self.pvd[s.stem].append((world.time, s.path(out_dir, frame, "vtu").name))
        for kind, entries in self.pvd.items():
            if entries:
                _froth.write_pvd(str(out_dir / f"{kind}.pvd"), entries)
        foam = world.foam_summary()
        counts = world.bubble_counts()

        def num(v: float) -> str:
            return "nan" if math.isnan(v) else f"{v:.6g}"

        self.rows.append(
            {
                "frame": frame,
                "time": f"{world.time:.9g}",
                "steps": world.steps,
                "dt": f"{world.last_dt:.6g}",
                "n_liquid": world.n_liquid,
                "wall_s": f"{time.perf_counter() - self.t0:.3f}",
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
                "n_entrained": counts["entrained"],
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
        write_text_atomic(out_dir / "stats.csv", stats_csv(self.rows))

    def go(self) -> RunResult:
        """The frame loop. When it stops while writing a frame (a full disk, a second Ctrl-C),
        the run directory keeps only whole frames, as stats.csv lists them; what was removed is
        added to the exception as a note."""
        try:
            return self._loop()
        except (OSError, KeyboardInterrupt) as e:
            try:
                note = keep_whole_frames(self.out_dir)
            except OSError as e2:
                note = (f"{self.out_dir}: could not set the run directory right ({e2.strerror or e2}); "
                        f"`froth verify {self.out_dir}` lists what is wrong")
            if note:
                e.add_note(note)
            raise
        finally:
            release_run_dir(self.out_dir)

    def _loop(self) -> RunResult:
        world, n_frames = self.world, self.n_frames
        bar = _progress(self.sc.end_time, self.progress)
        if bar is not None:
            bar.update(world.time)
        interrupted = False
        frames = self.first
        with _Interrupt() as stop:
            if self.first == 0:
                self.write(0)
                self.checkpoint(0)
                frames = 1
                if self.on_frame is not None:
                    self.on_frame(0)
            last_wall = time.perf_counter()
            particle_steps = 0.0
            t_start = time.perf_counter()
            for frame in range(max(1, self.first), n_frames + 1):
                target = frame * self.frame_dt
                while world.time < target - 1e-12:
                    n = world.n_liquid
                    world.step(target - world.time)
                    particle_steps += n
                    if bar is not None:
                        now = time.perf_counter()
                        if now - last_wall > 0.5:
                            rate = particle_steps / max(now - t_start, 1e-9)
                            bar.set_postfix_str(
                                f"frame {frame}/{n_frames} step {world.steps} dt {world.last_dt:.2e} s "
                                f"particles {world.n_liquid} bubbles {world.n_bubbles} {rate:.2e} particle-steps/s",
                                refresh=False,
                            )
                            last_wall = now
                        bar.update(world.time - bar.n)
                self.write(frame)
                frames += 1
                if self.on_frame is not None:
                    self.on_frame(frame)
                last = frame == n_frames
                if stop.requested or last or self.due(frame):
                    self.checkpoint(frame)
                if stop.requested:
                    interrupted = not last
                    break
        if bar is not None:
            bar.close()
        if "usd" in self.formats and not interrupted:
            # The whole run as one USD stage, made from its frames (froth export --usd).
            from froth.usd import export_usd

            export_usd(self.out_dir, self.out_dir / STAGE_NAME, progress=False)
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
            out_dir=self.out_dir,
            frames_written=frames,
            frames_planned=n_frames + 1,
            interrupted=interrupted,
            steps=world.steps,
            wall_s=time.perf_counter() - self.t0,
            stats=self.rows,
        )
