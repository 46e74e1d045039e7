"""froth's exceptions: one tree under `FrothError`, for the engine's errors and the package's.

    FrothError
    ├── SceneError (also ValueError): a scene, or a parameter set on one, has problems
    │   ├── UnknownSceneError (also FileNotFoundError): neither a scene file nor a shipped name
    │   └── ParameterError: a parameter set by name (`Scene.set`, `--set`) was refused
    ├── SimulationError (also RuntimeError): the simulation cannot go on (it diverged)
    ├── CheckpointError (also ValueError): a checkpoint that cannot be restored
    ├── ArgumentError (also ValueError): a call's argument out of range or of the wrong shape
    ├── RunDirError (froth.frames): a run directory that cannot be read (also RenderError,
    │                               froth.usd's UsdError)
    ├── WedgeError (froth.wedge, also ValueError): a wedge that cannot be set up
    └── ResumeError (froth.run): a run that cannot be resumed

The engine (``froth._froth``) raises these same classes: a Rust error arrives as one of them,
never as a crash. Each message names the file, the field, the value and what is allowed. A
file that cannot be read or written raises OSError (with its errno), as Python's own I/O does.
"""

from __future__ import annotations

from typing import NamedTuple


class FrothError(Exception):
    """Any error froth reports: catch this to catch them all."""


class Problem(NamedTuple):
    """One problem of a scene: the dotted field (e.g. ``liquid.particle_radius``, or ``""`` for
    the file as a whole), what is wrong and what is allowed, and the line of the file (None
    where the field came from an override or a default)."""

    field: str
    message: str
    line: int | None


class SceneError(FrothError, ValueError):
    """A scene file, or a parameter set on a scene, has problems; the message lists each one.

    `file` is the scene file (or reference) and `problems` the list of `Problem`s, one per field
    that was refused (empty where the error is not about one field)."""

    def __init__(self, message: str = "", file: str | None = None, problems: list | tuple = ()) -> None:
        super().__init__(message)
        self.file = file
        self.problems = [Problem(*p) for p in problems]


class UnknownSceneError(SceneError, FileNotFoundError):
    """A scene reference that is neither a file nor a shipped scene's name."""

    def __init__(self, message: str = "", file: str | None = None, problems: list | tuple = ()) -> None:
        SceneError.__init__(self, message, file, problems)


class ParameterError(SceneError):
    """A parameter set by its dotted name (`Scene.set`, `froth run --set`) was refused: an
    unknown name, a value of the wrong type or unit, or one out of range. `name` and `value`
    are what was given."""

    def __init__(self, message: str = "", file: str | None = None, problems: list | tuple = (),
                 name: str | None = None, value: object = None) -> None:
        super().__init__(message, file, problems)
        self.name = name
        self.value = value


class SimulationError(FrothError, RuntimeError):
    """The simulation cannot go on (it diverged or was set up wrongly)."""


class CheckpointError(FrothError, ValueError):
    """A checkpoint that cannot be read or does not belong to this scene and engine."""


class ArgumentError(FrothError, ValueError):
    """An argument of a call that is out of range or of the wrong shape (an array with another
    length than the store's, a speed beyond the engine's guard, a time that is not finite)."""
