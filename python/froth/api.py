"""The Python API: a `Scene` to load and change by dotted name, a `Simulation` to step, run and
read (and partly write) as numpy arrays. SI units throughout (docs/python.md).

    scene = froth.Scene.load("ale", preview=True)
    scene.set("bubbles.restitution", 0.3).set("liquid.particle_radius", "3 mm")
    sim = froth.Simulation(scene, threads=2)
    for frame in sim.frames(until=0.5):
        print(sim.time, sim.liquid.n, sim.bubbles.radii.max(initial=0))

Parameters take the dotted names, units and checks of `froth run --set`: a refused one raises
`froth.ParameterError` (a `froth.SceneError`) naming the field, the value and what is allowed.
Arrays are copies, taken when read: the engine reorders its particles along a space-filling
curve and grows its arrays as emitters add particles, so a view into its memory would change
meaning under the reader. Writes (`sim.liquid.velocities = v`, `sim.liquid.gas = g`,
`sim.bubbles.velocities = v`) take effect on the next step, with the engine's own checks.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

from froth import _froth
from froth.errors import ArgumentError, ParameterError, SceneError
from froth.scenes_index import scene_path


def _toml_value(value: object, top: bool = True) -> str:
    """A Python value as the text of a TOML value, as `--set KEY=VALUE` takes it: a string as
    it is (a number, "3 mm", a name), inside a list or table as a TOML string."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        return value if top else json.dumps(value, ensure_ascii=False)  # as --set takes it; in a list, quoted
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, False) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(v, False)}" for k, v in value.items()) + "}"
    raise TypeError(f"{type(value).__name__}: give a number, a string (with a unit, e.g. \"3 mm\"), a bool, "
                    f"or a list or table of these")


class Scene:
    """A scene: a shipped scene's name or a scene file, at full or preview resolution, with
    parameters set by their dotted names. Every change is checked at once, as the engine reads
    the whole scene again with it; the scene is always a valid one."""

    def __init__(self, ref: str | os.PathLike, *, preview: bool = False,
                 sets: Mapping[str, object] | None = None) -> None:
        """`ref`: a shipped scene's name (`froth.shipped_scenes()`) or a scene file (`str` or
        `os.PathLike`); `preview`: the scene's `[preview]` resolution; `sets`: parameters to
        set, as `set` takes them. Raises UnknownSceneError or SceneError."""
        self._path = scene_path(ref)
        self._text: str | None = None  # the scene's TOML where it came from a checkpoint
        self._preview = bool(preview)
        self._sets: list[tuple[str, str]] = []
        self._engine = self._load([])
        for name, value in (sets or {}).items():
            self.set(name, value)

    @classmethod
    def load(cls, ref: str | os.PathLike, preview: bool = False, sets: Mapping[str, object] | None = None) -> Scene:
        """The scene `ref` (a shipped name or a file); see `Scene(...)`."""
        return cls(ref, preview=preview, sets=sets)

    @classmethod
    def _resolved(cls, engine: _froth.Scene, path: Path) -> Scene:
        """A scene already resolved (a checkpoint's): sets apply on top of it, read from `path`."""
        scene = cls.__new__(cls)
        scene._path, scene._text, scene._preview, scene._sets, scene._engine = path, engine.to_toml(), False, [], engine
        return scene

    def _load(self, sets: list[tuple[str, str]]) -> _froth.Scene:
        if self._text is not None:
            return _froth.load_scene_text(self._text, self._path, sets, self._preview)
        return _froth.load_scene(self._path, sets, self._preview)

    def set(self, name: str, value: object) -> Scene:
        """Sets parameter `name` (dotted, as in `--set`: "bubbles.restitution",
        "emitter[0].speed", "preset") to `value`: a number in SI units, a string with a unit
        ("0.3 mm", "1.5 m/s"), a bool, or a list. Returns the scene, so that sets chain.
        Raises ParameterError naming what was refused; the scene is then unchanged."""
        if not isinstance(name, str) or not name.strip():
            raise ParameterError(f"parameter name {name!r}: give a dotted name such as 'bubbles.restitution'",
                                 str(self._path), name=name, value=value)
        try:
            text = _toml_value(value)
        except TypeError as e:
            raise ParameterError(f"{name}: {value!r} is not a parameter value ({e})", str(self._path),
                                 name=name, value=value) from None
        sets = [s for s in self._sets if s[0] != name] + [(name, text)]
        try:
            engine = self._load(sets)
        except SceneError as e:
            raise ParameterError(str(e).rstrip(), e.file, e.problems, name=name, value=value) from None
        self._sets, self._engine = sets, engine
        return self

    def get(self, name: str) -> object:
        """The resolved value of parameter `name` (dotted, e.g. "liquid.particle_radius" or
        "solid[0].shape"), in SI units: defaults filled in, the preset and every set applied.
        Raises ParameterError for a name the resolved scene does not hold."""
        node: object = tomllib.loads(self.to_toml())
        for part in name.split("."):
            key, _, index = part.partition("[")
            try:
                node = node[key]  # type: ignore[index]
                if index:
                    node = node[int(index.rstrip("]"))]  # type: ignore[index]
            except (KeyError, IndexError, TypeError, ValueError):
                raise ParameterError(f"{name}: the resolved scene {self._path} has no such parameter "
                                     f"(every parameter: docs/scene-format.md)", str(self._path),
                                     name=name) from None
        return node

    @property
    def engine(self) -> _froth.Scene:
        """The checked scene as the engine holds it (`froth._froth.Scene`)."""
        return self._engine

    @property
    def path(self) -> Path:
        """The scene file."""
        return self._path

    @property
    def preview(self) -> bool:
        """Whether the scene's `[preview]` resolution is applied."""
        return self._preview

    @property
    def sets(self) -> dict[str, str]:
        """The parameters set on the scene, by name, as the text of their TOML values."""
        return dict(self._sets)

    @property
    def name(self) -> str:
        """The scene's name."""
        return self._engine.name or self._path.stem

    @property
    def description(self) -> str:
        """The scene's one-line description."""
        return self._engine.description

    @property
    def end_time(self) -> float:
        """Simulated time at which a run ends [s]."""
        return self._engine.end_time

    @property
    def fps(self) -> float:
        """Frames per second of simulated time [1/s]."""
        return self._engine.fps

    @property
    def seed(self) -> int:
        """Seed of every random generator."""
        return self._engine.seed

    def to_toml(self) -> str:
        """The resolved scene as TOML (SI units), as a run directory's scene.toml holds it."""
        return self._engine.to_toml()

    def solid_meshes(self, time: float = 0.0, segments: int = 128) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
        """Every solid's closed surface posed at `time` [s]: (name, shape, vertices (n, 3) [m],
        triangles (k, 3))."""
        return self._engine.solid_meshes(time, segments)

    def __repr__(self) -> str:
        sets = "".join(f", {k}={v}" for k, v in self._sets)
        return f"<froth.Scene {self.name}{' (preview)' if self._preview else ''}{sets}>"


class _Store:
    """State of one of the engine's stores as numpy arrays (copies, read when asked)."""

    def __init__(self, world: _froth.World) -> None:
        self._w = world


class LiquidState(_Store):
    """The liquid's particles now, in the engine's order (the same for every array of one read
    between two steps; use `ids` to follow a particle across steps)."""

    @property
    def n(self) -> int:
        """Particles now."""
        return self._w.n_liquid

    @property
    def ids(self) -> np.ndarray:
        """Stable particle ids (n,), uint64."""
        return self._w.ids()

    @property
    def positions(self) -> np.ndarray:
        """Positions [m], (n, 3)."""
        return self._w.positions()

    @property
    def velocities(self) -> np.ndarray:
        """Velocities [m/s], (n, 3). Assign an (n, 3) array to change them from the next step
        (each finite and within the engine's speed guard)."""
        return self._w.velocities()

    @velocities.setter
    def velocities(self, v: np.ndarray) -> None:
        self._w.set_velocities(np.ascontiguousarray(v, dtype=np.float64))

    @property
    def densities(self) -> np.ndarray:
        """Densities [kg/m^3] at the current positions, (n,)."""
        return self._w.densities()

    @property
    def pressures(self) -> np.ndarray:
        """Pressures of the last solve [Pa], (n,)."""
        return self._w.pressures()

    @property
    def gas(self) -> np.ndarray:
        """Dissolved gas (gas volume at 1 atm per liquid volume), (n,). Assign an (n,) array to
        change it from the next step (each finite, at least 0); the change counts as gas brought
        in from outside (`Simulation.gas["emitted"]`), so the gas budget still holds."""
        return self._w.gas()

    @gas.setter
    def gas(self, g: np.ndarray) -> None:
        self._w.set_gas(np.ascontiguousarray(g, dtype=np.float64).reshape(-1))


class BubbleState(_Store):
    """The bubbles now (wet ones in the liquid, dry ones in the head), in the engine's order."""

    @property
    def n(self) -> int:
        """Bubbles now."""
        return self._w.n_bubbles

    @property
    def ids(self) -> np.ndarray:
        """Stable bubble ids (n,), uint64."""
        return self._w.bubble_ids()

    @property
    def positions(self) -> np.ndarray:
        """Centres [m], (n, 3)."""
        return self._w.bubble_positions()

    @property
    def radii(self) -> np.ndarray:
        """Radii [m], (n,)."""
        return self._w.bubble_radii()

    @property
    def velocities(self) -> np.ndarray:
        """Velocities [m/s], (n, 3). Assign an (n, 3) array to change them from the next step."""
        return self._w.bubble_velocities()

    @velocities.setter
    def velocities(self, v: np.ndarray) -> None:
        self._w.set_bubble_velocities(np.ascontiguousarray(v, dtype=np.float64))

    @property
    def dry(self) -> np.ndarray:
        """True for a bubble of the dry foam above the liquid, False for a wet one, (n,) bool."""
        return np.asarray(self._w.bubble_dry(), dtype=bool)

    @property
    def ages(self) -> np.ndarray:
        """Time since each bubble was made [s], (n,)."""
        return self._w.bubble_ages()

    @property
    def gas(self) -> np.ndarray:
        """Gas each bubble holds [m^3 at 1 atm], (n,)."""
        return self._w.bubble_gas()

    @property
    def films(self) -> np.ndarray:
        """Liquid in each dry bubble's films [m^3] (0 for a wet one), (n,)."""
        return self._w.bubble_films()

    def add(self, position, radius: float, velocity=None, dry: bool = False) -> int:
        """Adds a bubble of `radius` [m] at `position` [m] (inside the domain), moving at
        `velocity` [m/s]; returns its id. Its gas counts as gas brought in."""
        v = None if velocity is None else [float(c) for c in velocity]
        return self._w.add_bubble([float(c) for c in position], float(radius), v, bool(dry))


class Simulation:
    """A simulation of a scene, stepped from Python. `liquid`, `bubbles`, `sites` and `solids`
    give its state as numpy arrays; `frames()` and `run()` step it frame by frame."""

    def __init__(self, scene: Scene | str | os.PathLike, threads: int = 0, seed: int | None = None,
                 preview: bool = False) -> None:
        """`scene`: a `Scene`, or a shipped name or scene file (then at `preview` resolution);
        `threads`: worker threads (0: every core); `seed`: overrides the scene's. Results do
        not depend on `threads`. Raises SceneError for a scene too large for this machine."""
        self.scene = scene if isinstance(scene, Scene) else Scene(scene, preview=preview)
        self._threads, self._seed = threads, seed
        self.world = _froth.World(self.scene.engine, threads, seed)
        self.liquid = LiquidState(self.world)
        self.bubbles = BubbleState(self.world)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.world.time

    @property
    def steps(self) -> int:
        """Time steps taken."""
        return self.world.steps

    @property
    def frame(self) -> int:
        """The frame the current time is at or last passed (time x fps, rounded down)."""
        return int(math.floor(self.world.time * self.scene.fps + 1e-9))

    @property
    def sites(self) -> np.ndarray:
        """Nucleation sites' positions [m], (n_sites, 3), on their solids as posed now."""
        return self.world.site_positions()

    @property
    def solids(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Each solid's pose now: (name, position [m] (3,), rotation as a unit quaternion
        (x, y, z, w)), the frame `Scene.solid_meshes` poses its surface in."""
        return [(n, np.array(p), np.array(q)) for n, p, q in self.world.solid_poses()]

    @property
    def gas(self) -> dict[str, float]:
        """The gas budget [m^3 at 1 atm]: dissolved, at_sites, in_bubbles, released, removed,
        total; initial and emitted (total = initial + emitted, to rounding)."""
        w = self.world
        return {"dissolved": w.gas_dissolved, "at_sites": w.gas_at_sites, "in_bubbles": w.gas_in_bubbles,
                "released": w.gas_released, "removed": w.gas_removed, "total": w.gas_total,
                "initial": w.gas_initial, "emitted": w.gas_emitted}

    def step(self, max_dt: float = math.inf) -> float:
        """Takes one time step of at most `max_dt` [s] (the engine picks the step its CFL and
        force limits allow); returns the step taken [s]. Raises SimulationError if it diverges."""
        return self.world.step(max_dt)

    def advance(self, until: float) -> None:
        """Steps until time `until` [s], landing on it exactly."""
        until = float(until)
        if not math.isfinite(until):
            raise ArgumentError(f"until: {until}: give a finite time [s]")
        while self.world.time < until - 1e-12:
            self.world.step(until - self.world.time)

    def frames(self, until: float | None = None) -> Iterator[int]:
        """Steps frame by frame and yields each frame's number once the simulation is at its
        time: the current frame first if the time is on one, then every frame up to `until`
        [s] (default: the scene's end). Read the state inside the loop."""
        end = self.scene.end_time if until is None else float(until)
        dt = 1.0 / self.scene.fps
        k = self.frame
        if abs(self.world.time - k * dt) < 1e-9:
            yield k
        while (k + 1) * dt <= end + 1e-9:
            k += 1
            self.advance(k * dt)
            yield k

    def run(self, until: float | None = None, on_frame: Callable[[Simulation, int], object] | None = None,
            out: str | os.PathLike | None = None, progress: bool = False):
        """Runs to `until` [s] (default: the scene's end), calling `on_frame(sim, frame)` at
        every frame. With `out`, writes the run directory there as `froth run` does (frames,
        stats.csv, scene.toml, checkpoints) and returns its `RunResult`; the simulation must
        then be at time 0 and run the scene to its end (set "simulation.end_time" to run less).
        Without `out`, returns the number of frames passed."""
        if out is None:
            n = 0
            for k in self.frames(until):
                n += 1
                if on_frame is not None:
                    on_frame(self, k)
            return n
        from froth.frames import prepare_run_dir, release_run_dir
        from froth.run import _Run, write_text_atomic

        if self.world.time != 0.0:
            raise ArgumentError(f"out: a run directory starts at time 0; this simulation is at {self.world.time:g} s")
        if until is not None and abs(float(until) - self.scene.end_time) > 1e-12:
            raise ArgumentError(f"until: {until} s with out: a written run goes to the scene's end "
                             f"({self.scene.end_time:g} s); set it with scene.set('simulation.end_time', {until})")
        out_dir = prepare_run_dir(out, self.scene.name, self.scene.path.stem, self.scene.preview)
        hook = None if on_frame is None else (lambda frame: on_frame(self, frame))
        try:
            write_text_atomic(out_dir / "scene.toml", self.scene.to_toml())
            r = _Run(self.world, self.scene.engine, out_dir, progress, on_frame=hook)
        except BaseException:
            release_run_dir(out_dir)
            raise
        return r.go()

    def save(self, path: str | os.PathLike) -> None:
        """Saves the whole state (random generators included) to the checkpoint file `path`;
        `Simulation.load` restores it exactly."""
        self.world.save(path)

    @classmethod
    def load(cls, path: str | os.PathLike, threads: int = 0) -> Simulation:
        """The simulation saved in the checkpoint file `path`, with the scene it holds."""
        world = _froth.World.load(path, threads)
        sim = cls.__new__(cls)
        sim.scene = Scene._resolved(_froth.load_scene_text(world.scene_toml, path), Path(path))
        sim._threads, sim._seed = threads, None
        sim.world = world
        sim.liquid = LiquidState(world)
        sim.bubbles = BubbleState(world)
        return sim

    def __repr__(self) -> str:
        return (f"<froth.Simulation {self.scene.name} t={self.time:.4g} s, {self.liquid.n} particles, "
                f"{self.bubbles.n} bubbles>")
