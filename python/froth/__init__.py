"""froth: a physically based simulator of bubbling and frothing liquids.

The engine is Rust (``froth._froth``); this package is its Python front. Units are SI
throughout. The API (docs/python.md):

- `Scene` (load a shipped scene or a file, set parameters by dotted name) and `Simulation`
  (step, run, read the state as numpy arrays, write velocities and gas);
- `run` and `resume`, which write a run directory as ``froth run`` does;
- the functions behind the other commands, in their modules: ``froth.surface.surfaces``,
  ``froth.render.render``, ``froth.video.video``, ``froth.plot.plot``, ``froth.usd.export_usd``,
  ``froth.verify.verify``, ``froth.reproduction.summary``;
- one exception tree under `FrothError` (``froth.errors``).
"""

from froth.errors import (  # noqa: F401
    ArgumentError,
    CheckpointError,
    FrothError,
    ParameterError,
    Problem,
    SceneError,
    SimulationError,
    UnknownSceneError,
)
from froth._froth import World, load_scene  # noqa: F401
from froth.api import BubbleState, LiquidState, Scene, Simulation  # noqa: F401
from froth.frames import RunDirError  # noqa: F401
from froth.run import ResumeError, RunResult, resume, run  # noqa: F401
from froth.scenes_index import scene_path, shipped_scenes  # noqa: F401
from froth.wedge import wedge  # noqa: F401

__all__ = [
    "Scene",
    "Simulation",
    "LiquidState",
    "BubbleState",
    "run",
    "resume",
    "wedge",
    "RunResult",
    "FrothError",
    "SceneError",
    "UnknownSceneError",
    "ParameterError",
    "Problem",
    "SimulationError",
    "CheckpointError",
    "ArgumentError",
    "RunDirError",
    "ResumeError",
    "World",
    "load_scene",
    "scene_path",
    "shipped_scenes",
]

__version__ = "0.1.0"

# The modules behind the other commands, imported when first named (`froth.render.render`):
# `import froth` stays quick and needs none of their dependencies.
_COMMAND_MODULES = {"surface", "render", "video", "plot", "usd", "blender", "verify", "reproduction", "validate", "sheet"}


def __getattr__(name: str):
    if name in _COMMAND_MODULES:
        import importlib

        return importlib.import_module(f"froth.{name}")
    raise AttributeError(f"module 'froth' has no attribute {name!r}")
