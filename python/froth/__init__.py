"""froth: a physically based simulator of bubbling and frothing liquids.

The engine is Rust (``froth._froth``); this package is its Python front: the ``froth`` command,
scene loading, runs with progress and frame output, and benchmarks; the submodules
``froth.surface``, ``froth.render``, ``froth.video`` and ``froth.plot`` make the pictures of a run
directory. Units are SI throughout.
"""

from froth._froth import CheckpointError, Scene, SceneError, SimulationError, World, load_scene  # noqa: F401

from froth.scenes_index import scene_path, shipped_scenes  # noqa: F401
from froth.run import RunResult, run  # noqa: F401

__all__ = [
    "Scene",
    "SceneError",
    "SimulationError",
    "CheckpointError",
    "World",
    "load_scene",
    "scene_path",
    "shipped_scenes",
    "run",
    "RunResult",
]

__version__ = "0.1.0"
